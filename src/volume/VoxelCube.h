#pragma once
/// @file VoxelCube.h
/// @brief The 3 x 3 x 3 cube of voxels around one (index space): marching tetrahedra reads a
/// cube's corners and diagonals, so the samplers keep signs right on all 26 neighbours.

#include <openvdb/math/Coord.h>

namespace handvdb {

/// @brief Calls visit(n) for c itself and each of its 26 neighbours, in x, y, z order.
template <class Visit> void forEachInCube(const openvdb::Coord& c, Visit visit) {
    for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz)
                visit(c.offsetBy(dx, dy, dz));
}

} // namespace handvdb

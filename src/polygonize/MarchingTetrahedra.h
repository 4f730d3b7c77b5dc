#pragma once
/// @file MarchingTetrahedra.h
/// @brief Iso-surface of a sparse OpenVDB level set by marching tetrahedra (paper: "the space
/// around the hand is divided into tetrahedra, and the mesh is derived from the function values at
/// their vertices").

#include "core/TriangleMesh.h"

#include <openvdb/openvdb.h>

namespace handvdb {

struct MarchingTetrahedraOptions {
    /// Iso value in the grid's value units (mm for a level set). A voxel counts as inside when its
    /// value is strictly below it, so values equal to the iso value are outside.
    double isoValue = 0.0;
    /// Per-vertex normals from the grid's gradient (central differences, world space, unit,
    /// outward). When false the mesh's normals are left empty.
    bool computeNormals = true;
};

/// @brief Triangulates the iso-surface {value == isoValue} of a level set grid (negative inside,
/// GRID_LEVEL_SET; inactive voxels read as +/- background, which only needs the right sign).
/// @details Every voxel cube spanning the voxel centres (i,j,k)..(i+1,j+1,k+1) that touches an
/// active voxel is split into 6 tetrahedra around its main diagonal (Kuhn/Freudenthal split, the
/// same in every cube, so neighbouring cubes share their face triangulations). One vertex is made
/// per crossed tetrahedron edge (linear interpolation, kept at least 1e-3 of the edge away from
/// its ends so that no two vertices coincide and no triangle has zero area) and shared by all
/// triangles around that edge.
/// The result is closed, 2-manifold and consistently oriented wherever the level set is valid
/// (its sign changes only next to active voxels). Where it is not, a tetrahedron whose crossed
/// edges do not all have an active end is left out (the mesh gets a hole there, but every index
/// is valid and no edge has more than two triangles). Active tiles are marched like voxels.
/// Output: vertices in world mm (grid.transform().indexToWorld), triangles counter-clockwise seen
/// from outside (the positive side), normals outward. Multithreaded with TBB over leaf-sized
/// blocks written at ranges fixed by prefix sums, so the output is identical for any thread count.
/// Throws Error when the grid has a leaf beyond +-(2^23 - 24) voxels (8.4 million) on an axis.
/// The output arrays may have spare capacity (rounded up to whole 2 MiB pages for transparent
/// huge pages, see docs/meshing.md); it is never touched.
TriangleMesh marchingTetrahedra(const openvdb::FloatGrid& grid,
                                const MarchingTetrahedraOptions& options = {});

} // namespace handvdb

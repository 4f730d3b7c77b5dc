#pragma once
/// @file MoveLevelSet.h
/// @brief Moving a rigid organ's level set instead of sampling its function again: a distance
/// is invariant under rigid motion, so a bone's grid sampled once can be carried to any pose.

#include "core/Types.h"

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace handvdb {

/// @brief The level set `source` (GRID_LEVEL_SET, negative inside, world = index x voxel size,
/// mm) moved by the rigid transform movedFromSource (world mm to world mm), on the same lattice,
/// with the given background (mm, > 0, at most the source's). Each voxel of the moved band gets
/// the source's trilinear value at the voxel's preimage and is kept where that lies within the
/// background and within its half width (background / voxel) of a sign change, as the sampler's
/// band (trimLevelSetBand); the rest are inactive, with the sign of the side they are on
/// (signedFloodFill). A source band a voxel wider than the background gives every kept voxel all
/// eight of its interpolation corners inside the source's band (none reads its background). An
/// identity transform copies the values. The interpolation error is about curvature x voxel^2 /
/// 8 (0.03 mm for a 1 mm radius at 0.5 mm voxels).
openvdb::FloatGrid::Ptr moveLevelSet(const openvdb::FloatGrid& source, const Rigid& movedFromSource,
                                     float background);

/// @brief The union of level sets that share one lattice and background (world mm, negative
/// inside), by OpenVDB's CSG union: the minimum, which outside the union is the exact distance to
/// it when the inputs are distances. The inputs are read, not changed (leaves are copied where
/// the union needs them); the result does not depend on their order. Voxels left at the
/// background (one body's band deep inside another) are made inactive. Named `name`.
openvdb::FloatGrid::Ptr unionOfLevelSets(const std::vector<openvdb::FloatGrid::ConstPtr>& sources,
                                         const std::string& name);

} // namespace handvdb

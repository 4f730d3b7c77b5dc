#pragma once
/// @file BoneLevelSet.h
/// @brief The bones' level set in a pose, from each bone's level set sampled once in the rest
/// pose and moved rigidly (volume/MoveLevelSet.h): bones are rigid, so a pose costs a resampling
/// of the bones that moved and a CSG union, not an evaluation of their HRBFs.

#include "io/RigFile.h"
#include "volume/NarrowBandSampler.h"

#include <openvdb/openvdb.h>

#include <vector>

namespace handvdb {

/// @brief Every bone's level set in the rig's rest pose (GRID_LEVEL_SET named "bone", world mm
/// on the lattice of options.voxelSizeMm, negative inside), sampled from its own HRBF
/// (sampleNarrowBand, renormalised), with the rest pose's bone transforms.
struct RestBoneLevelSets {
    double voxelSizeMm = 0;
    double halfWidthVoxels = 0;
    std::vector<Rigid> worldFromBoneRest;
    /// Sampled with a band a voxel wider than halfWidthVoxels: what a moved bone interpolates.
    std::vector<openvdb::FloatGrid::ConstPtr> sources;
    /// The same trimmed to halfWidthVoxels: a bone at its rest transform.
    std::vector<openvdb::FloatGrid::ConstPtr> bones;
    NarrowBandStats stats; ///< summed over the bones
};

/// @brief Samples every bone of the rig alone in the rest pose; marginMm: the primitives' bound
/// margin (frameMarginMm).
RestBoneLevelSets restBoneLevelSets(const Rig& rig, const NarrowBandOptions& options,
                                    double marginMm);

/// @brief Each bone's level set as last moved, with the transform it was moved by: a bone whose
/// transform is the same in the next frame is not moved again.
struct MovedBoneLevelSets {
    std::vector<Rigid> movedFromRest;
    std::vector<openvdb::FloatGrid::ConstPtr> bones;
};

/// @brief The bones' level set ("bone") in the pose given by worldFromBone (one transform per
/// bone, world mm): each rest grid moved by worldFromBone x worldFromBoneRest^-1 (not at all
/// where the two are equal) and all joined by a CSG union. `moved` (optional, kept across the
/// frames of a sequence) spares moving a bone whose transform it already holds; the result is
/// the same with or without it. The moved count is added to *movedBonesOut when given.
openvdb::FloatGrid::Ptr posedBoneLevelSet(const RestBoneLevelSets& rest,
                                          const std::vector<Rigid>& worldFromBone,
                                          MovedBoneLevelSets* moved = nullptr,
                                          size_t* movedBonesOut = nullptr);

} // namespace handvdb

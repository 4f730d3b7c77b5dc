#pragma once
/// @file Frame.h
/// @brief One frame of the per-frame loop (paper section 2): pose the bones, build each organ's
/// function, sample it into a sparse level set. Grids are named after the organs ("bone", ...).

#include "io/RigFile.h"
#include "pipeline/BoneLevelSet.h"
#include "skeleton/Pose.h"
#include "skin/SkinField.h"
#include "volume/NarrowBandSampler.h"
#include "volume/SmoothLevelSet.h"

#include <openvdb/openvdb.h>

#include <map>
#include <string>
#include <vector>

namespace handvdb {

struct FrameOptions {
    double voxelSizeMm = 0.5;
    double halfWidthVoxels = 3.0;
    /// Smooths the skin's level set at this length (mm, about a Gaussian's standard deviation;
    /// 0, the default: not smoothed) with smoothLevelSetSurface, keeping every other organ 1 mm
    /// inside it: ripples and steps of the fitted skin narrower than that flatten, and the skin
    /// is then thinner than its requested thickness over bumps (docs/skin.md, "Smoothing").
    double skinSmoothingMm = 0.0;
};

struct OrganSampling {
    std::string organ;
    NarrowBandStats stats; ///< for the bones: the rest grids' sampling, when done this frame
    double seconds = 0;
    size_t bonesMoved = 0; ///< the bone organ: bones resampled from their rest grid this frame
};

struct FrameResult {
    openvdb::GridPtrVec grids; ///< one FloatGrid level set per organ
    std::vector<OrganSampling> organs;
    SkinFrameStats skin; ///< the skin's control points and fits (when the rig has a skin)
    LevelSetSmoothingStats skinSmoothing; ///< FrameOptions::skinSmoothingMm's smoothing
    nlohmann::json pose;                  ///< the pose as given
    double voxelSizeMm = 0;
};

/// @brief Rough upper estimate of the bytes a frame's grids need at this voxel size, from the
/// bones' bounds (surface area x band thickness x bytes per voxel).
double estimateFrameBytes(const Rig& rig, const FrameOptions& options);

/// @brief The margin (mm) by which sampleFrame dilates the organs' primitive bounds
/// (organFields' marginMm): max(4, (half width + 1) x voxel size), so that the band is covered.
double frameMarginMm(const FrameOptions& options);

/// @brief What a frame of a sequence leaves for the next: each bone's level set in the rest
/// pose and as last moved (the bones' grid of a frame is their union, BoneLevelSet.h: only the
/// bones that moved are resampled), the skin's region fits, and each other organ's function with
/// the raw values its sampling evaluated. The next frame solves only the skin regions that did
/// not move rigidly, and copies the raw values wherever no primitive of the organ changed
/// (changedBounds) instead of evaluating them again: where one finger moves, the tendons and
/// muscles are evaluated only near it (the skin mostly everywhere: its refitted regions reach
/// far, docs/performance.md). Frames are the same with or without it, voxel for voxel.
/// For one rig (the bones' primitives point into it): use a new cache for another rig.
struct FrameCache {
    SkinFitCache skinFits;
    RestBoneLevelSets restBones; ///< empty until a frame is sampled; redone at another voxel size
    MovedBoneLevelSets movedBones;
    struct Organ {
        OrganField field;
        openvdb::FloatGrid::Ptr evaluated;
    };
    std::map<std::string, Organ> organs;
};

/// @brief Throws handvdb::Error (one line naming the option) for a voxel size that is not a
/// positive number of mm up to 20, a skin smoothing outside [0, 20] mm, or a skin smoothing for a
/// rig without a skin. sampleFrame calls it; callers that plan several frames call it before any
/// work.
void checkFrameOptions(const Rig& rig, const FrameOptions& options);

/// @brief Samples every organ of the rig in the pose. Refuses (handvdb::Error, before allocating)
/// voxel sizes whose estimate exceeds the machine's available memory. cache (optional, kept
/// across the frames of a sequence, see FrameCache) makes the next frames cheaper; the result is
/// the same with or without it.
FrameResult sampleFrame(const Rig& rig, const Pose& pose, const FrameOptions& options,
                        FrameCache* cache = nullptr);

/// @brief Writes the frame's grids and metadata (units, voxel size, pose) to a .vdb atomically.
void writeFrameVdb(const FrameResult& frame, const std::string& path, bool halfFloat = false);

} // namespace handvdb

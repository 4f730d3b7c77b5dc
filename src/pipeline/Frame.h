#pragma once
/// @file Frame.h
/// @brief One frame of the per-frame loop (paper section 2): pose the bones, build each organ's
/// function, sample it into a sparse level set. Grids are named after the organs ("bone", ...).

#include "io/RigFile.h"
#include "skeleton/Pose.h"
#include "skin/SkinField.h"
#include "volume/NarrowBandSampler.h"

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace handvdb {

struct FrameOptions {
    double voxelSizeMm = 0.5;
    double halfWidthVoxels = 3.0;
};

struct OrganSampling {
    std::string organ;
    NarrowBandStats stats;
    double seconds = 0;
};

struct FrameResult {
    openvdb::GridPtrVec grids; ///< one FloatGrid level set per organ
    std::vector<OrganSampling> organs;
    SkinFrameStats skin; ///< the skin's control points and fits (when the rig has a skin)
    nlohmann::json pose; ///< the pose as given
    double voxelSizeMm = 0;
};

/// @brief Rough upper estimate of the bytes a frame's grids need at this voxel size, from the
/// bones' bounds (surface area x band thickness x bytes per voxel).
double estimateFrameBytes(const Rig& rig, const FrameOptions& options);

/// @brief The margin (mm) by which sampleFrame dilates the organs' primitive bounds
/// (organFields' marginMm): max(4, (half width + 1) x voxel size), so that the band is covered.
double frameMarginMm(const FrameOptions& options);

/// @brief Samples every organ of the rig in the pose. Refuses (handvdb::Error, before allocating)
/// voxel sizes whose estimate exceeds the machine's available memory. skinCache (optional, kept
/// across the frames of a sequence) lets skin regions that moved rigidly skip their solve; the
/// result is the same with or without it.
FrameResult sampleFrame(const Rig& rig, const Pose& pose, const FrameOptions& options,
                        SkinFitCache* skinCache = nullptr);

/// @brief Writes the frame's grids and metadata (units, voxel size, pose) to a .vdb atomically.
void writeFrameVdb(const FrameResult& frame, const std::string& path, bool halfFloat = false);

} // namespace handvdb

#pragma once
/// @file SmoothLevelSet.h
/// @brief Smoothing a level set's surface at a length given in millimetres (OpenVDB's
/// LevelSetFilter), whatever the voxel size, while it keeps covering other level sets.

#include <openvdb/openvdb.h>

#include <vector>

namespace handvdb {

/// What smoothLevelSetSurface did.
struct LevelSetSmoothingStats {
    int boxHalfWidthVoxels = 0; ///< the Gaussian's box passes' half width (0: not smoothed)
    double sigmaMm = 0;         ///< the standard deviation that width gives at this voxel size
    size_t coverVoxels = 0;     ///< voxels lowered so that the covered level sets stay inside
};

/// @brief Smooths the level set's surface with a Gaussian of standard deviation about sigmaMm
/// (mm, in the grid's world frame; negative inside, as before): OpenVDB's separable Gaussian
/// (LevelSetFilter::gaussian: four box passes of half width w voxels, sigma^2 = 4 w (w + 1) / 3
/// voxels^2) with w chosen for sigmaMm at this voxel size (at least 1), renormalised and its band
/// rebuilt by the filter's tracker, then trimmed to the grid's half width (background / voxel
/// size) as trimLevelSetBand does after sampling. Ripples and steps narrower than about sigmaMm
/// flatten; a convex surface of radius R moves inward by about sigmaMm^2 / (2 R) (a cylinder) to
/// sigmaMm^2 / R (a sphere), a bump of about sigmaMm's width by most of its height.
/// covered: level sets on the same voxel grid (negative inside) that must stay inside: the
/// result is united with each one's surface moved out by coverMm (at most two voxels, so that it
/// stays within their band), then renormalised again if that changed anything. sigmaMm <= 0
/// leaves the grid as it is.
LevelSetSmoothingStats
smoothLevelSetSurface(openvdb::FloatGrid& grid, double sigmaMm,
                      const std::vector<openvdb::FloatGrid::ConstPtr>& covered = {},
                      double coverMm = 0);

} // namespace handvdb

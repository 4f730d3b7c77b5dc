#include "volume/SmoothLevelSet.h"

#include "volume/NarrowBandSampler.h"

#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/LevelSetTracker.h>

#include <algorithm>
#include <cmath>

namespace handvdb {

LevelSetSmoothingStats
smoothLevelSetSurface(openvdb::FloatGrid& grid, double sigmaMm,
                      const std::vector<openvdb::FloatGrid::ConstPtr>& covered, double coverMm) {
    LevelSetSmoothingStats stats;
    if (!(sigmaMm > 0) || grid.activeVoxelCount() == 0) return stats;
    const double voxelMm = grid.voxelSize()[0];
    const double sigmaVoxels = sigmaMm / voxelMm;
    // w (w + 1) = 3 sigma^2 / 4, to the nearest whole half width.
    const int width =
        std::max(1, int(std::lround(std::sqrt(0.75 * sigmaVoxels * sigmaVoxels + 0.25) - 0.5)));
    stats.boxHalfWidthVoxels = width;
    stats.sigmaMm = std::sqrt(4.0 * width * (width + 1) / 3.0) * voxelMm;
    {
        openvdb::tools::LevelSetFilter<openvdb::FloatGrid> filter(grid);
        filter.gaussian(width);
    }
    // The covered surfaces moved out by coverMm: where one lies outside the smoothed surface
    // (smoothing lowered a bump over it), the union lifts the surface back over it.
    const float cover = float(std::clamp(coverMm, 0.0, 2.0 * voxelMm));
    const float background = grid.background();
    auto acc = grid.getAccessor();
    for (const openvdb::FloatGrid::ConstPtr& organ : covered) {
        if (!organ) continue;
        for (auto it = organ->cbeginValueOn(); it; ++it) {
            if (!it.isVoxelValue()) continue;
            const openvdb::Coord c = it.getCoord();
            const float current = acc.getValue(c);
            const float lifted = std::max(*it - cover, -background);
            if (lifted < current) { // deep inside (-background) already covers it
                acc.setValue(c, lifted);
                ++stats.coverVoxels;
            }
        }
    }
    if (stats.coverVoxels > 0) {
        openvdb::tools::LevelSetTracker<openvdb::FloatGrid> tracker(grid);
        tracker.track();
    }
    // The trackers' band may reach past the grid's half width (its background): trimmed back
    // to it, as sampled.
    trimLevelSetBand(grid, int(std::ceil(grid.background() / voxelMm - 1e-6)));
    return stats;
}

} // namespace handvdb

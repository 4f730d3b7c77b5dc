// smoothLevelSetSurface: a bumpy sphere loses its bumps, keeps its radius within the expected
// shrinkage, gives the same surface at two voxel sizes, and keeps a covered level set inside.

#include "volume/NarrowBandSampler.h"
#include "volume/SmoothLevelSet.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace handvdb;

namespace {

constexpr float kRadiusMm = 10.0f, kBumpRadiusMm = 0.8f;

openvdb::FloatGrid::Ptr sphere(float radiusMm, const openvdb::Vec3f& centreMm, float voxelMm) {
    return openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(radiusMm, centreMm, voxelMm,
                                                                    3.0f);
}

// Unit directions of the bumps: six on the axes.
std::vector<openvdb::Vec3f> bumpDirections() {
    return {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
}

// A sphere of 10 mm with a bump of 0.8 mm (a small sphere centred on its surface) on each axis.
openvdb::FloatGrid::Ptr bumpySphere(float voxelMm) {
    auto grid = sphere(kRadiusMm, openvdb::Vec3f(0), voxelMm);
    for (const openvdb::Vec3f& d : bumpDirections()) {
        auto bump = sphere(kBumpRadiusMm, d * kRadiusMm, voxelMm);
        openvdb::tools::csgUnion(*grid, *bump);
    }
    return grid;
}

// Distance (mm) from the origin to the surface along the unit direction d (trilinear values,
// 0.005 mm steps then bisection).
double surfaceRadius(const openvdb::FloatGrid& grid, const openvdb::Vec3d& d) {
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(grid);
    double t = 5.0;
    while (t < 15.0 && sampler.wsSample(d * (t + 0.005)) < 0)
        t += 0.005;
    double lo = t, hi = t + 0.005;
    for (int i = 0; i < 30; ++i) {
        const double mid = 0.5 * (lo + hi);
        (sampler.wsSample(d * mid) < 0 ? lo : hi) = mid;
    }
    return lo;
}

} // namespace

TEST(SmoothLevelSet, FlattensBumpsAndKeepsTheSphere) {
    for (const float voxelMm : {0.5f, 0.25f}) {
        SCOPED_TRACE("voxel " + std::to_string(voxelMm));
        auto grid = bumpySphere(voxelMm);
        const openvdb::Vec3d between = openvdb::Vec3d(1, 1, 1).unit(); // far from every bump
        EXPECT_NEAR(surfaceRadius(*grid, openvdb::Vec3d(1, 0, 0)), kRadiusMm + kBumpRadiusMm,
                    0.5 * voxelMm);
        EXPECT_NEAR(surfaceRadius(*grid, between), kRadiusMm, 0.5 * voxelMm);
        const LevelSetSmoothingStats stats = smoothLevelSetSurface(*grid, 1.5);
        EXPECT_GE(stats.boxHalfWidthVoxels, 1);
        EXPECT_NEAR(stats.sigmaMm, 1.5, 0.35); // the nearest whole box width
        EXPECT_EQ(stats.coverVoxels, 0u);
        EXPECT_EQ(levelSetProblems(*grid, 8), "");
        EXPECT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
        EXPECT_FLOAT_EQ(grid->background(), 3.0f * voxelMm);
        size_t outsideTheBand = 0; // trimmed to the half width, as sampled
        for (auto it = grid->cbeginValueOn(); it; ++it)
            outsideTheBand += !(std::abs(*it) < grid->background());
        EXPECT_EQ(outsideTheBand, 0u);
        // The sphere shrinks by about sigma^2 / R (0.225 mm), the bumps lose most of their height.
        const double away = surfaceRadius(*grid, between);
        EXPECT_GT(away, kRadiusMm - 0.45);
        EXPECT_LT(away, kRadiusMm - 0.05);
        double highest = 0;
        for (const openvdb::Vec3f& d : bumpDirections()) {
            const double bump = surfaceRadius(*grid, openvdb::Vec3d(d)) - away;
            EXPECT_GT(bump, 0.0);
            EXPECT_LT(bump, 0.35 * kBumpRadiusMm);
            highest = std::max(highest, bump);
        }
        std::printf("voxel %.2f mm: box half width %d (sigma %.2f mm), radius %.3f mm away from "
                    "the bumps, bumps %.3f mm high at most (%.1f before)\n",
                    voxelMm, stats.boxHalfWidthVoxels, stats.sigmaMm, away, highest, kBumpRadiusMm);
    }
    // The same length in mm at both voxel sizes: the same surface within a voxel of the coarser.
    auto coarse = bumpySphere(0.5f), fine = bumpySphere(0.25f);
    smoothLevelSetSurface(*coarse, 1.5);
    smoothLevelSetSurface(*fine, 1.5);
    for (const openvdb::Vec3d& d :
         {openvdb::Vec3d(1, 0, 0), openvdb::Vec3d(0, 0, -1), openvdb::Vec3d(1, 1, 1).unit()})
        EXPECT_NEAR(surfaceRadius(*coarse, d), surfaceRadius(*fine, d), 0.15);
}

TEST(SmoothLevelSet, KeepsCoveredLevelSetsInside) {
    const float voxelMm = 0.25f;
    // An "organ" filling the bump on +x, up to 0.2 mm under its top.
    const openvdb::Vec3f bumpCentre(kRadiusMm, 0, 0);
    auto organ = sphere(kBumpRadiusMm - 0.2f, bumpCentre, voxelMm);
    auto countOutside = [&](const openvdb::FloatGrid& skin) {
        size_t outside = 0;
        auto acc = skin.getConstAccessor();
        for (auto it = organ->cbeginValueOn(); it; ++it)
            outside += *it < 0 && acc.getValue(it.getCoord()) >= 0;
        return outside;
    };
    auto plain = bumpySphere(voxelMm);
    ASSERT_EQ(countOutside(*plain), 0u);
    smoothLevelSetSurface(*plain, 1.5);
    EXPECT_GT(countOutside(*plain), 10u); // the smoothing lowers the bump through the organ
    auto covered = bumpySphere(voxelMm);
    const LevelSetSmoothingStats stats = smoothLevelSetSurface(*covered, 1.5, {organ}, 0.3);
    EXPECT_GT(stats.coverVoxels, 0u);
    EXPECT_EQ(countOutside(*covered), 0u);
    EXPECT_EQ(levelSetProblems(*covered, 8), "");
    // Covered by about coverMm at the organ's top, and the rest as without the organ.
    const double top = surfaceRadius(*covered, openvdb::Vec3d(1, 0, 0));
    EXPECT_GT(top, kRadiusMm + kBumpRadiusMm - 0.2 + 0.3 - 0.5 * voxelMm);
    std::printf("organ's top at %.3f mm, covered skin's at %.3f mm (%zu voxels lowered)\n",
                kRadiusMm + kBumpRadiusMm - 0.2, top, stats.coverVoxels);
    const openvdb::Vec3d between = openvdb::Vec3d(1, 1, 1).unit();
    EXPECT_NEAR(surfaceRadius(*covered, between), surfaceRadius(*plain, between), 1e-3);
}

TEST(SmoothLevelSet, ZeroSigmaLeavesTheGridAsItIs) {
    auto grid = bumpySphere(0.5f);
    auto copy = grid->deepCopy();
    const LevelSetSmoothingStats stats = smoothLevelSetSurface(*grid, 0.0);
    EXPECT_EQ(stats.boxHalfWidthVoxels, 0);
    EXPECT_EQ(grid->activeVoxelCount(), copy->activeVoxelCount());
    auto acc = copy->getConstAccessor();
    size_t differing = 0;
    for (auto it = grid->cbeginValueOn(); it; ++it)
        differing += *it != acc.getValue(it.getCoord());
    EXPECT_EQ(differing, 0u);
}

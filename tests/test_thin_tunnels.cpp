#include "AnalyticLevelSets.h"
#include "TestUtil.h"

#include "polygonize/MarchingTetrahedra.h"
#include "volume/LevelSetPieces.h"
#include "volume/NarrowBandSampler.h"
#include "volume/ThinTunnels.h"

#include <cmath>

using namespace handvdb;
using handvdb::test::sampledLevelSet;
using handvdb::test::torusSdf;

namespace {

MeshTopology topologyOf(const openvdb::FloatGrid& grid) {
    return meshTopology(marchingTetrahedra(grid));
}

// Voxels (index space) whose value differs between two grids of the same transform.
std::vector<openvdb::Coord> changedVoxels(const openvdb::FloatGrid& a,
                                          const openvdb::FloatGrid& b) {
    std::vector<openvdb::Coord> changed;
    auto bAcc = b.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it)
        if (*it != bAcc.getValue(it.getCoord())) changed.push_back(it.getCoord());
    return changed;
}

const double kVoxel = 0.5;
const double kMaxValue = 0.5; // mm: tunnels up to about 1 mm wide

} // namespace

// A torus whose hole is 0.2 mm across, thinner than a voxel: the lattice points on its axis lie
// outside, so marching tetrahedra sees a tunnel (Euler characteristic 0). Closed, it is a sphere
// topologically, and only voxels next to the axis moved.
TEST(ThinTunnels, ClosesAPinholeThroughATorus) {
    auto grid = sampledLevelSet([](const Vec3& p) { return torusSdf(p, Vec3::Zero(), 6.0, 5.9); },
                                Aabb{Vec3(-12, -12, -6), Vec3(12, 12, 6)}, kVoxel);
    ASSERT_EQ(topologyOf(*grid).eulerCharacteristic, 0);
    const auto before = grid->deepCopy();
    ThinTunnelStats stats;
    closeThinTunnels(*grid, kMaxValue, &stats);
    const MeshTopology after = topologyOf(*grid);
    EXPECT_EQ(after.eulerCharacteristic, 2);
    EXPECT_EQ(after.components, 1u);
    EXPECT_EQ(after.boundaryEdges, 0u);
    EXPECT_EQ(after.nonManifoldEdges, 0u);
    EXPECT_EQ(insidePieces(*grid).size(), 1u); // face neighbours: no voxel joined by an edge only
    EXPECT_GE(stats.tunnels, 1u);
    const std::vector<openvdb::Coord> changed = changedVoxels(*grid, *before);
    EXPECT_EQ(changed.size(), stats.voxelsMoved);
    EXPECT_GE(changed.size(), 1u);
    EXPECT_LE(changed.size(), 20u); // the membrane across the hole and its neighbours (7)
    std::cout << "pinhole torus: " << stats.candidates << " candidates, " << stats.tunnels
              << " tunnel voxels, " << stats.voxelsMoved << " voxels moved\n";
    for (const openvdb::Coord& c : changed) {
        EXPECT_LE(std::hypot(c.x(), c.y()) * kVoxel, 2.0) << c;
        EXPECT_LT(grid->tree().getValue(c), 0.0f);
    }
    EXPECT_EQ(levelSetProblems(*grid, 8), "");
}

namespace {
// Closing finds no tunnel in `grid` and changes no voxel of it.
void expectUntouched(openvdb::FloatGrid& grid) {
    const auto before = grid.deepCopy();
    ThinTunnelStats stats;
    closeThinTunnels(grid, kMaxValue, &stats);
    EXPECT_GT(stats.candidates, 1000u);
    EXPECT_EQ(stats.tunnels, 0u);
    EXPECT_EQ(changedVoxels(grid, *before).size(), 0u);
}
} // namespace

// A torus with a real hole (8 mm across) keeps it, and nothing moves.
TEST(ThinTunnels, KeepsAWideHole) {
    auto grid = sampledLevelSet([](const Vec3& p) { return torusSdf(p, Vec3::Zero(), 6.0, 2.0); },
                                Aabb{Vec3(-9, -9, -3), Vec3(9, 9, 3)}, kVoxel);
    expectUntouched(*grid);
    EXPECT_EQ(topologyOf(*grid).eulerCharacteristic, 0);
}

// Two spheres 0.3 mm apart stay two: closing never joins two parts of the inside, however close.
TEST(ThinTunnels, NeverJoinsTwoPieces) {
    const double r = 4.0, gap = 0.3;
    auto twoSpheres = [&](const Vec3& p) {
        const double a = (p - Vec3(-r - 0.5 * gap, 0.1, 0.2)).norm() - r;
        const double b = (p - Vec3(r + 0.5 * gap, 0.1, 0.2)).norm() - r;
        return std::min(a, b);
    };
    auto grid = sampledLevelSet(twoSpheres, Aabb{Vec3(-9, -5, -5), Vec3(9, 5, 5)}, kVoxel);
    ASSERT_EQ(topologyOf(*grid).components, 2u);
    const auto before = grid->deepCopy();
    ThinTunnelStats stats;
    closeThinTunnels(*grid, kMaxValue, &stats);
    EXPECT_EQ(stats.tunnels, 0u);
    EXPECT_EQ(changedVoxels(*grid, *before).size(), 0u);
    const MeshTopology after = topologyOf(*grid);
    EXPECT_EQ(after.components, 2u);
    EXPECT_EQ(after.eulerCharacteristic, 4);
}

// A cavity smaller than a voxel (one lattice point outside, inside a ball) is filled: one
// surface instead of two.
TEST(ThinTunnels, FillsASubVoxelCavity) {
    auto hollowBall = [](const Vec3& p) {
        return std::max(p.norm() - 4.0, 0.2 - p.norm()); // the lattice point at 0 is outside
    };
    auto grid = sampledLevelSet(hollowBall, Aabb{Vec3(-5, -5, -5), Vec3(5, 5, 5)}, kVoxel);
    ASSERT_EQ(topologyOf(*grid).eulerCharacteristic, 4);
    ThinTunnelStats stats;
    closeThinTunnels(*grid, kMaxValue, &stats);
    EXPECT_EQ(stats.tunnels, 1u);
    EXPECT_EQ(stats.voxelsMoved, 1u);
    const MeshTopology after = topologyOf(*grid);
    EXPECT_EQ(after.eulerCharacteristic, 2);
    EXPECT_EQ(after.components, 1u);
}

// A sphere has no tunnel: nothing moves.
TEST(ThinTunnels, LeavesASphereAlone) {
    auto grid =
        sampledLevelSet([](const Vec3& p) { return (p - Vec3(0.1, 0.2, 0.3)).norm() - 5.0; },
                        Aabb{Vec3(-6, -6, -6), Vec3(6, 6, 6)}, kVoxel);
    expectUntouched(*grid);
}

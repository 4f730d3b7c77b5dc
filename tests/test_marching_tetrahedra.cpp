#include "AnalyticLevelSets.h"
#include "TestUtil.h"

#include "core/Error.h"
#include "polygonize/MarchingTetrahedra.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

using namespace handvdb;
using handvdb::test::sampledLevelSet;
using handvdb::test::torusSdf;

namespace {

struct VdbInit {
    VdbInit() { openvdb::initialize(); }
};
const VdbInit vdbInit;

openvdb::FloatGrid::Ptr sphereGrid(double radius, const Vec3& center, double voxel) {
    return openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        float(radius), openvdb::Vec3f(float(center.x()), float(center.y()), float(center.z())),
        float(voxel), 3.0f);
}

void expectClosedManifold(const TriangleMesh& mesh, long long euler) {
    ASSERT_FALSE(mesh.triangles.empty());
    const MeshTopology topo = meshTopology(mesh);
    EXPECT_EQ(topo.boundaryEdges, 0u);
    EXPECT_EQ(topo.nonManifoldEdges, 0u);
    EXPECT_EQ(topo.misorientedEdges, 0u);
    EXPECT_EQ(topo.degenerateTriangles, 0u);
    EXPECT_EQ(topo.eulerCharacteristic, euler);
    EXPECT_EQ(topo.components, 1u);
    // No two vertices at the same place (one vertex per edge, never at an edge end).
    std::vector<Vec3> sorted = mesh.vertices;
    std::sort(sorted.begin(), sorted.end(), [](const Vec3& a, const Vec3& b) {
        return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    });
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
    // Also not in float (as written to PLY/OBJ): the smallest triangle keeps a positive area.
    size_t floatDegenerate = 0;
    for (const auto& t : mesh.triangles) {
        const Vec3f a = mesh.vertices[t[0]].cast<float>(), b = mesh.vertices[t[1]].cast<float>(),
                    c = mesh.vertices[t[2]].cast<float>();
        if ((b - a).cross(c - a).norm() == 0.0f) ++floatDegenerate;
    }
    EXPECT_EQ(floatDegenerate, 0u);
}

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    // Region tests on the barycentric coordinates (vertex, edge, or face region).
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
    const double denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Largest distance from a vertex of `from` to the surface of `to` (triangles hashed in cells).
double maxVertexToSurface(const TriangleMesh& from, const TriangleMesh& to, double cell) {
    auto key = [](long long x, long long y, long long z) {
        return (uint64_t(x & 0x1FFFFF) << 42) | (uint64_t(y & 0x1FFFFF) << 21) |
               uint64_t(z & 0x1FFFFF);
    };
    std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
    for (uint32_t i = 0; i < to.triangles.size(); ++i) {
        Aabb b;
        for (uint32_t v : to.triangles[i])
            b.expand(to.vertices[v]);
        const Eigen::Array3d lo = (b.lo / cell).array().floor(), hi = (b.hi / cell).array().floor();
        for (long long x = (long long)lo.x(); x <= (long long)hi.x(); ++x)
            for (long long y = (long long)lo.y(); y <= (long long)hi.y(); ++y)
                for (long long z = (long long)lo.z(); z <= (long long)hi.z(); ++z)
                    cells[key(x, y, z)].push_back(i);
    }
    double worst = 0.0;
    for (const Vec3& p : from.vertices) {
        const Eigen::Array3d c = (p / cell).array().floor();
        double best = std::numeric_limits<double>::infinity();
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    auto it = cells.find(
                        key((long long)c.x() + dx, (long long)c.y() + dy, (long long)c.z() + dz));
                    if (it == cells.end()) continue;
                    for (uint32_t t : it->second) {
                        const auto& tri = to.triangles[t];
                        const Vec3 q = closestPointOnTriangle(
                            p, to.vertices[tri[0]], to.vertices[tri[1]], to.vertices[tri[2]]);
                        best = std::min(best, (q - p).norm());
                    }
                }
        worst = std::max(worst, best);
    }
    return worst;
}

TriangleMesh openvdbMesh(const openvdb::FloatGrid& grid) {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(grid, points, tris, quads, 0.0, 0.0);
    TriangleMesh m;
    for (const auto& p : points)
        m.vertices.emplace_back(p.x(), p.y(), p.z());
    for (const auto& t : tris)
        m.triangles.push_back({t[0], t[1], t[2]});
    for (const auto& q : quads) {
        m.triangles.push_back({q[0], q[1], q[2]});
        m.triangles.push_back({q[0], q[2], q[3]});
    }
    return m;
}

bool sameMesh(const TriangleMesh& a, const TriangleMesh& b) {
    return a.vertices == b.vertices && a.normals == b.normals && a.triangles == b.triangles;
}

} // namespace

TEST(MarchingTetrahedra, SphereIsClosedAndAccurate) {
    const double voxel = 0.5, radius = 10.0; // radius / voxel = 20
    const Vec3 center(1.3, -2.1, 0.7);
    const auto grid = sphereGrid(radius, center, voxel);
    const TriangleMesh mesh = marchingTetrahedra(*grid);
    expectClosedManifold(mesh, 2);

    const double area = 4 * kPi * radius * radius, volume = 4.0 / 3.0 * kPi * std::pow(radius, 3);
    EXPECT_NEAR(meshArea(mesh) / area, 1.0, 0.005);
    EXPECT_NEAR(meshVolume(mesh) / volume, 1.0, 0.005);

    ASSERT_EQ(mesh.normals.size(), mesh.vertices.size());
    double worstDot = 1.0, worstRadius = 0.0;
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        const Vec3 radial = (mesh.vertices[i] - center).normalized();
        EXPECT_NEAR(mesh.normals[i].norm(), 1.0, 1e-9);
        worstDot = std::min(worstDot, mesh.normals[i].dot(radial));
        worstRadius = std::max(worstRadius, std::abs((mesh.vertices[i] - center).norm() - radius));
    }
    EXPECT_GT(worstDot, 0.95);            // outward, and close to the true normal
    EXPECT_LT(worstRadius, 0.05 * voxel); // linear interpolation of a distance is near exact
}

TEST(MarchingTetrahedra, TorusIsClosedAndAccurate) {
    const double voxel = 0.25, R = 10.0, r = 5.0; // minor radius / voxel = 20
    const Vec3 c(-0.4, 0.9, 2.2);
    const auto grid =
        sampledLevelSet([&](const Vec3& p) { return torusSdf(p, c, R, r); },
                        Aabb{c - Vec3(R + r, R + r, r), c + Vec3(R + r, R + r, r)}, voxel);
    const TriangleMesh mesh = marchingTetrahedra(*grid);
    expectClosedManifold(mesh, 0);
    EXPECT_NEAR(meshArea(mesh) / (4 * kPi * kPi * R * r), 1.0, 0.005);
    EXPECT_NEAR(meshVolume(mesh) / (2 * kPi * kPi * R * r * r), 1.0, 0.005);
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        // Outward: away from the nearest point of the core circle.
        Vec3 q = mesh.vertices[i] - c;
        const Vec3 core = R * Vec3(q.x(), q.y(), 0).normalized();
        ASSERT_GT(mesh.normals[i].dot((q - core).normalized()), 0.9) << "vertex " << i;
    }
}

TEST(MarchingTetrahedra, SameSurfaceAsVolumeToMesh) {
    const double voxel = 0.5;
    const auto sphere = sphereGrid(10.0, Vec3(0.2, 0.1, -0.3), voxel);
    const TriangleMesh ours = marchingTetrahedra(*sphere), theirs = openvdbMesh(*sphere);
    EXPECT_LT(maxVertexToSurface(ours, theirs, voxel), 0.1 * voxel);
    EXPECT_LT(maxVertexToSurface(theirs, ours, voxel), 0.1 * voxel);

    const Vec3 c(0, 0, 0);
    const auto torus = sampledLevelSet([&](const Vec3& p) { return torusSdf(p, c, 8.0, 4.0); },
                                       Aabb{Vec3(-12, -12, -4), Vec3(12, 12, 4)}, 0.25);
    const TriangleMesh oursT = marchingTetrahedra(*torus), theirsT = openvdbMesh(*torus);
    EXPECT_LT(maxVertexToSurface(oursT, theirsT, 0.25), 0.1 * 0.25);
    EXPECT_LT(maxVertexToSurface(theirsT, oursT, 0.25), 0.1 * 0.25);
}

TEST(MarchingTetrahedra, SameMeshForAnyThreadCount) {
    const auto grid = sphereGrid(12.0, Vec3(0.31, 0.17, -0.4), 0.25);
    TriangleMesh one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = marchingTetrahedra(*grid);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = marchingTetrahedra(*grid);
    }
    ASSERT_GT(one.triangles.size(), 10000u);
    EXPECT_TRUE(sameMesh(one, two));
    EXPECT_TRUE(sameMesh(one, marchingTetrahedra(*grid)));
}

TEST(MarchingTetrahedra, ValuesExactlyAtIsoGiveNoDegenerateTriangles) {
    // A cube whose faces lie on voxel centres: many values are exactly 0 (the iso value).
    const double voxel = 1.0, half = 6.0;
    const auto grid = sampledLevelSet([&](const Vec3& p) { return p.cwiseAbs().maxCoeff() - half; },
                                      Aabb{Vec3::Constant(-half), Vec3::Constant(half)}, voxel);
    const TriangleMesh mesh = marchingTetrahedra(*grid);
    expectClosedManifold(mesh, 2);
    // Zero counts as outside, so the surface sits just inside the faces; linear interpolation
    // chamfers the 12 edges by about a quarter voxel^2 per unit length (12 * 12 * 0.25 = 36).
    const double cube = std::pow(2 * half, 3);
    EXPECT_LT(meshVolume(mesh), cube);
    EXPECT_GT(meshVolume(mesh), cube - 12 * 2 * half * 0.5 * voxel * voxel);

    // A sphere centred on a voxel with a radius of whole voxels hits 0 exactly on the axes.
    const auto sphere = sphereGrid(8.0, Vec3::Zero(), 1.0);
    ASSERT_EQ(sphere->tree().getValue(openvdb::Coord(8, 0, 0)), 0.0f);
    expectClosedManifold(marchingTetrahedra(*sphere), 2);
}

TEST(MarchingTetrahedra, IsoValueOffsetsTheSurface) {
    const auto grid = sphereGrid(6.0, Vec3::Zero(), 0.25);
    MarchingTetrahedraOptions options;
    options.isoValue = 0.5; // the sphere of radius 6.5, still inside the 0.75 mm band
    options.computeNormals = false;
    const TriangleMesh mesh = marchingTetrahedra(*grid, options);
    EXPECT_TRUE(mesh.normals.empty());
    expectClosedManifold(mesh, 2);
    EXPECT_NEAR(meshVolume(mesh) / (4.0 / 3.0 * kPi * std::pow(6.5, 3)), 1.0, 0.005);
}

TEST(MarchingTetrahedra, MirroredTransformKeepsOutwardWinding) {
    openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
    m.setToScale(openvdb::Vec3d(-0.5, 0.5, 0.5));
    m.setTranslation(openvdb::Vec3d(3, 4, 5));
    const auto xf = openvdb::math::Transform::createLinearTransform(m);
    const Vec3 c(1, 2, 3);
    const auto grid = sampledLevelSet([&](const Vec3& p) { return (p - c).norm() - 5.0; },
                                      Aabb{c - Vec3::Constant(5), c + Vec3::Constant(5)}, 0.5, xf);
    const TriangleMesh mesh = marchingTetrahedra(*grid);
    expectClosedManifold(mesh, 2);
    EXPECT_NEAR(meshVolume(mesh) / (4.0 / 3.0 * kPi * 125.0), 1.0, 0.02);
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
        ASSERT_GT(mesh.normals[i].dot((mesh.vertices[i] - c).normalized()), 0.9);
}

TEST(MarchingTetrahedra, EmptyAndAllInsideGridsGiveEmptyMeshes) {
    auto empty = openvdb::FloatGrid::create(1.5f);
    empty->setGridClass(openvdb::GRID_LEVEL_SET);
    EXPECT_TRUE(marchingTetrahedra(*empty).triangles.empty());
    // Active voxels but no sign change.
    empty->tree().setValue(openvdb::Coord(3, 4, 5), 1.0f);
    EXPECT_TRUE(marchingTetrahedra(*empty).triangles.empty());
}

TEST(MarchingTetrahedra, ActiveTilesAreMarchedLikeVoxels) {
    // A 16^3-voxel box filled through the tree: its 8 leaf-sized blocks become active tiles.
    auto grid = openvdb::FloatGrid::create(1.5f);
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->tree().fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(15)), -1.0f, true);
    ASSERT_TRUE(grid->tree().hasActiveTiles());
    const TriangleMesh mesh = marchingTetrahedra(*grid);
    expectClosedManifold(mesh, 2);
    // Crossings 0.4 voxel beyond the box's outer voxel centres, i.e. a box of 15.8 voxels.
    EXPECT_NEAR(meshVolume(mesh), std::pow(15.8, 3), 0.01 * std::pow(15.8, 3));

    openvdb::FloatGrid voxels(*grid);
    voxels.tree().voxelizeActiveTiles();
    ASSERT_FALSE(voxels.tree().hasActiveTiles());
    EXPECT_TRUE(sameMesh(mesh, marchingTetrahedra(voxels)));
}

TEST(MarchingTetrahedra, GridsFarFromTheOriginWorkUpToTheIndexLimit) {
    // 4 * 10^6 voxels from the origin on every axis (the limit is 2^23, about 8.4 * 10^6).
    const double voxel = 0.5, r = 4.0;
    auto sphereAt = [&](const Vec3& c) {
        return sampledLevelSet([&](const Vec3& p) { return (p - c).norm() - r; },
                               Aabb{c - Vec3::Constant(r), c + Vec3::Constant(r)}, voxel);
    };
    const Vec3 far(2.0e6, -2.0e6, 2.0e6);
    const TriangleMesh mesh = marchingTetrahedra(*sphereAt(far));
    const MeshTopology topo = meshTopology(mesh); // (float rounding would merge vertices here)
    EXPECT_EQ(topo.boundaryEdges, 0u);
    EXPECT_EQ(topo.nonManifoldEdges, 0u);
    EXPECT_EQ(topo.misorientedEdges, 0u);
    EXPECT_EQ(topo.degenerateTriangles, 0u);
    EXPECT_EQ(topo.eulerCharacteristic, 2);
    TriangleMesh centred = mesh;
    for (Vec3& v : centred.vertices)
        v -= far;
    EXPECT_NEAR(meshVolume(centred) / (4.0 / 3.0 * kPi * r * r * r), 1.0, 0.02);

    EXPECT_THROW(marchingTetrahedra(*sphereAt(Vec3(5.0e6, 0, 0))), Error);
}

TEST(MarchingTetrahedra, InvalidLevelSetsGiveValidIndicesAndNoCrash) {
    // Random values and random active states: sign changes between inactive voxels, holes
    // and islands everywhere. The mesh may be open, but every index is valid, no triangle is
    // degenerate, no edge has more than two triangles, and the result does not depend on the
    // thread count.
    for (unsigned seed : {1u, 2u, 3u}) {
        auto grid = openvdb::FloatGrid::create(1.0f);
        grid->setGridClass(openvdb::GRID_LEVEL_SET);
        auto acc = grid->getAccessor();
        uint32_t state = seed * 2654435761u;
        auto next = [&state] {
            state = state * 1664525u + 1013904223u;
            return state >> 8;
        };
        for (int x = -13; x < 13; ++x)
            for (int y = -9; y < 17; ++y)
                for (int z = -5; z < 21; ++z) {
                    const float v = float(int(next() % 2001) - 1000) / 1000.0f;
                    acc.setValue(openvdb::Coord(x, y, z), v);
                    if (next() % 3 == 0) acc.setValueOff(openvdb::Coord(x, y, z));
                }
        TriangleMesh one, two;
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
            one = marchingTetrahedra(*grid);
        }
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
            two = marchingTetrahedra(*grid);
        }
        ASSERT_GT(one.triangles.size(), 1000u) << "seed " << seed;
        EXPECT_TRUE(sameMesh(one, two)) << "seed " << seed;
        for (const auto& t : one.triangles)
            for (uint32_t v : t)
                ASSERT_LT(v, one.vertices.size());
        const MeshTopology topo = meshTopology(one);
        EXPECT_EQ(topo.nonManifoldEdges, 0u) << "seed " << seed;
        EXPECT_EQ(topo.misorientedEdges, 0u) << "seed " << seed;
        EXPECT_EQ(topo.degenerateTriangles, 0u) << "seed " << seed;
    }
}

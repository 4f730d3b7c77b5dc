// compare/: closest points on meshes, surface distances between level sets, heat maps, and the
// convergence of sampled iso-surfaces to their functions (analytic spheres, small grids), plus
// the compare and converge subcommands.
#include "TestUtil.h"

#include "compare/Convergence.h"
#include "compare/HeatMap.h"
#include "compare/MeshDistance.h"
#include "compare/SurfaceDistance.h"
#include "core/Error.h"
#include "io/MeshWriter.h"
#include "io/RigFile.h"
#include "io/SvgPlot.h"
#include "io/VdbFile.h"
#include "polygonize/MarchingTetrahedra.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

namespace handvdb {
namespace {

openvdb::FloatGrid::Ptr sphereLevelSet(double radius, double voxel,
                                       const Vec3& center = Vec3::Zero(),
                                       const std::string& name = "sphere") {
    auto g = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        float(radius), openvdb::Vec3f(float(center.x()), float(center.y()), float(center.z())),
        float(voxel), 3.0f);
    g->setName(name);
    return g;
}

/// |p - c| - r with its exact gradient: an exact signed distance.
class MarginSpherePrimitive : public FieldPrimitive {
  public:
    MarginSpherePrimitive(Vec3 c, double r, double margin)
        : c_(std::move(c)), r_(r), margin_(margin) {}
    Aabb bounds() const override {
        Aabb b;
        b.expand(c_ - Vec3::Constant(r_ + margin_));
        b.expand(c_ + Vec3::Constant(r_ + margin_));
        return b;
    }
    double value(const Vec3& p) const override { return (p - c_).norm() - r_; }
    Vec3 gradient(const Vec3& p) const override { return (p - c_).normalized(); }

  private:
    Vec3 c_;
    double r_, margin_;
};

OrganField sphereField(const Vec3& c, double r) {
    OrganField f("sphere", {std::make_shared<MarginSpherePrimitive>(c, r, 5.0)});
    f.setSurfacePoints({c + Vec3(r, 0, 0)});
    return f;
}

TEST(MeshDistance, ClosestPointOnTriangleRegions) {
    const Vec3 a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
    Vec3 bary;
    // Above the interior: straight down, barycentric weights of the foot point.
    Vec3 q = closestPointOnTriangle(Vec3(0.5, 0.5, 3), a, b, c, &bary);
    EXPECT_NEAR((q - Vec3(0.5, 0.5, 0)).norm(), 0, 1e-12);
    EXPECT_NEAR(bary.sum(), 1.0, 1e-12);
    EXPECT_NEAR((bary[0] * a + bary[1] * b + bary[2] * c - q).norm(), 0, 1e-12);
    // Beyond a corner and beyond an edge.
    q = closestPointOnTriangle(Vec3(-1, -1, 1), a, b, c, &bary);
    EXPECT_NEAR((q - a).norm(), 0, 1e-12);
    EXPECT_NEAR(bary[0], 1.0, 1e-12);
    q = closestPointOnTriangle(Vec3(2, 2, 0), a, b, c, &bary);
    EXPECT_NEAR((q - Vec3(1, 1, 0)).norm(), 0, 1e-12);
    EXPECT_NEAR(bary[1], 0.5, 1e-12);
    EXPECT_NEAR(bary[2], 0.5, 1e-12);
    // A degenerate (collinear) triangle still gives the nearest point of its segment.
    q = closestPointOnTriangle(Vec3(1, 1, 0), a, b, Vec3(1, 0, 0));
    EXPECT_NEAR((q - Vec3(1, 0, 0)).norm(), 0, 1e-12);
    // A vertex of the triangle is its own closest point, exactly.
    EXPECT_EQ(closestPointOnTriangle(b, a, b, c), b);
}

TEST(MeshDistance, EmbreeQueryMatchesBruteForce) {
    const TriangleMesh mesh = marchingTetrahedra(*sphereLevelSet(3.0, 0.5));
    ASSERT_GT(mesh.triangles.size(), 100u);
    const MeshDistanceQuery query(mesh);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-6, 6);
    for (int k = 0; k < 200; ++k) {
        const Vec3 p(u(rng), u(rng), u(rng));
        double best = std::numeric_limits<double>::infinity();
        for (const auto& t : mesh.triangles)
            best = std::min(best,
                            (p - closestPointOnTriangle(p, mesh.vertices[t[0]], mesh.vertices[t[1]],
                                                        mesh.vertices[t[2]]))
                                .norm());
        const ClosestPoint cp = query.closest(p);
        EXPECT_NEAR(cp.distance, best, 1e-6) << p.transpose();
        EXPECT_NEAR((cp.point - p).norm(), cp.distance, 1e-9);
        const auto& t = mesh.triangles[cp.triangle];
        const Vec3 fromBary = cp.barycentric[0] * mesh.vertices[t[0]] +
                              cp.barycentric[1] * mesh.vertices[t[1]] +
                              cp.barycentric[2] * mesh.vertices[t[2]];
        EXPECT_NEAR((fromBary - cp.point).norm(), 0, 1e-9);
    }
    const TriangleMesh empty;
    EXPECT_TRUE(std::isinf(MeshDistanceQuery(empty).closest(Vec3::Zero()).distance));
}

TEST(SurfaceDistance, WeightedStatistics) {
    // Weights 1, 1, 2: mean |d| = (1 + 2 + 2*4) / 4, rms = sqrt((1 + 4 + 2*16) / 4).
    const std::vector<double> d = {1, -2, 4}, w = {1, 1, 2};
    const DistanceStats s = distanceStats(d, w);
    EXPECT_EQ(s.samples, 3u);
    EXPECT_DOUBLE_EQ(s.weightMm2, 4.0);
    EXPECT_DOUBLE_EQ(s.meanMm, 11.0 / 4);
    EXPECT_DOUBLE_EQ(s.rmsMm, std::sqrt(37.0 / 4));
    EXPECT_DOUBLE_EQ(s.signedMeanMm, (1 - 2 + 8) / 4.0);
    EXPECT_DOUBLE_EQ(s.maxMm, 4.0);
    EXPECT_DOUBLE_EQ(s.p95Mm, 4.0); // half the weight is at 4
    // The 95th percentile ignores a rare outlier: 99 samples of 0.1, one of 10.
    std::vector<double> d2(99, 0.1), w2(100, 1.0);
    d2.push_back(10.0);
    const DistanceStats s2 = distanceStats(d2, w2);
    EXPECT_DOUBLE_EQ(s2.p95Mm, 0.1);
    EXPECT_DOUBLE_EQ(s2.maxMm, 10.0);
    EXPECT_THROW(distanceStats({1, 2}, {1}), Error);
    // Vertex areas add up to the mesh area.
    const TriangleMesh mesh = marchingTetrahedra(*sphereLevelSet(3.0, 0.5));
    double total = 0;
    for (double a : vertexAreas(mesh))
        total += a;
    EXPECT_NEAR(total, meshArea(mesh), 1e-9 * meshArea(mesh));
}

TEST(SurfaceDistance, GridComparedWithItselfIsZero) {
    const auto g = sphereLevelSet(6.0, 0.4);
    const SurfaceComparison c = compareSurfaces(*g, *g);
    EXPECT_GT(c.a.triangles.size(), 1000u);
    for (const DistanceStats* s : {&c.aToBStats, &c.bToAStats, &c.symmetric}) {
        EXPECT_EQ(s->maxMm, 0.0);
        EXPECT_EQ(s->meanMm, 0.0);
        EXPECT_EQ(s->rmsMm, 0.0);
        EXPECT_EQ(s->p95Mm, 0.0);
    }
    EXPECT_EQ(c.measuresA.areaMm2, c.measuresB.areaMm2);
    EXPECT_EQ(c.measuresA.volumeMm3, c.measuresB.volumeMm3);
    EXPECT_EQ(c.symmetric.samples, 2 * c.a.vertices.size());
}

TEST(SurfaceDistance, SphereAndSphereLargerByPoint3MmAtOtherVoxelSize) {
    const double r = 10.0;
    const auto a = sphereLevelSet(r, 0.25), b = sphereLevelSet(r + 0.3, 0.3);
    const SurfaceComparison c = compareSurfaces(*a, *b);
    // Marching tetrahedra on exact distances is off by about h^2 / (8 r) < 0.002 mm here.
    for (const DistanceStats* s : {&c.aToBStats, &c.bToAStats, &c.symmetric}) {
        EXPECT_NEAR(s->meanMm, 0.3, 0.005);
        EXPECT_NEAR(s->rmsMm, 0.3, 0.005);
        EXPECT_NEAR(s->p95Mm, 0.3, 0.006);
        EXPECT_NEAR(s->maxMm, 0.3, 0.01);
    }
    EXPECT_NEAR(c.aToBStats.signedMeanMm, -0.3, 0.005); // A lies inside B
    EXPECT_NEAR(c.bToAStats.signedMeanMm, 0.3, 0.005);
    EXPECT_NEAR(c.measuresA.voxelSizeMm, 0.25, 1e-6);
    EXPECT_NEAR(c.measuresB.voxelSizeMm, 0.3, 1e-6); // stored as float
    const double pi = 3.14159265358979323846;
    const double dArea = 4 * pi * ((r + 0.3) * (r + 0.3) - r * r);
    EXPECT_NEAR(c.measuresB.areaMm2 - c.measuresA.areaMm2, dArea, 0.02 * dArea);
    const double dVol = 4.0 / 3 * pi * (std::pow(r + 0.3, 3) - r * r * r);
    EXPECT_NEAR(c.measuresB.volumeMm3 - c.measuresA.volumeMm3, dVol, 0.02 * dVol);
    ASSERT_FALSE(c.largest.empty());
    EXPECT_NEAR(std::abs(c.largest[0].signedDistanceMm), c.symmetric.maxMm, 1e-12);
    for (size_t i = 1; i < c.largest.size(); ++i)
        for (size_t j = 0; j < i; ++j)
            EXPECT_GE((c.largest[i].position - c.largest[j].position).norm(), 3.0 - 1e-9);
    const nlohmann::json j = comparisonJson(c);
    EXPECT_NEAR(j["symmetric"]["mean_mm"].get<double>(), 0.3, 0.005);
    EXPECT_EQ(j["largest_differences"].size(), c.largest.size());
}

TEST(SurfaceDistance, ShiftedSphereLocatesTheLargestDifference) {
    // B moved by 0.5 mm along +x: the distance is largest on the x axis, about 0.5 mm.
    const auto a = sphereLevelSet(6.0, 0.25), b = sphereLevelSet(6.0, 0.25, Vec3(0.5, 0, 0));
    const SurfaceComparison c = compareSurfaces(*a, *b);
    EXPECT_NEAR(c.symmetric.maxMm, 0.5, 0.02);
    ASSERT_FALSE(c.largest.empty());
    EXPECT_GT(std::abs(c.largest[0].position.x()) / c.largest[0].position.norm(), 0.95);
    EXPECT_LT(c.symmetric.meanMm, 0.3); // most of the surface moves less than the maximum
    const auto empty = openvdb::FloatGrid::create(0.75f);
    empty->setGridClass(openvdb::GRID_LEVEL_SET);
    EXPECT_THROW(compareSurfaces(*a, *empty), Error);
}

TEST(HeatMap, ColoursAndImage) {
    const Rgb zero = divergingColor(0, 1), hi = divergingColor(5, 1), lo = divergingColor(-5, 1);
    EXPECT_EQ(zero.r, zero.g);
    EXPECT_GT(hi.r, 150);
    EXPECT_LT(hi.b, 60);
    EXPECT_GT(lo.b, 150);
    EXPECT_LT(lo.r, 60);
    EXPECT_EQ(divergingColor(1, 1), hi); // saturates at the scale

    const TriangleMesh mesh = marchingTetrahedra(*sphereLevelSet(4.0, 0.5));
    const MeshDistanceQuery q(mesh);
    // Red where x > 0, blue where x < 0.
    std::vector<double> values;
    for (const Vec3& v : mesh.vertices)
        values.push_back(v.x());
    const Camera camera = cameraPreset("palmar", mesh.bounds(), 120, 120);
    HeatMapImageOptions options;
    options.colorBar = false;
    const PngImage img = heatMapImage(q, values, 4.0, camera, options);
    ASSERT_EQ(img.width, 120);
    // palmar looks along +Z with -Y up: image right is world ... find it from the camera.
    double px = 0, py = 0;
    ASSERT_TRUE(camera.project(Vec3(3.0, 0, -2.0), px, py));
    const uint8_t* plusX = img.at(int(px), int(py));
    ASSERT_TRUE(camera.project(Vec3(-3.0, 0, -2.0), px, py));
    const uint8_t* minusX = img.at(int(px), int(py));
    EXPECT_GT(plusX[0], plusX[2] + 40);
    EXPECT_GT(minusX[2], minusX[0] + 40);
    const uint8_t* corner = img.at(0, 0); // background
    EXPECT_EQ(corner[0], 115);
    EXPECT_THROW(heatMapImage(q, {1.0}, 1.0, camera), Error);
}

TEST(HeatMap, PlyWithVertexColours) {
    const TriangleMesh mesh = marchingTetrahedra(*sphereLevelSet(3.0, 0.5));
    std::vector<Rgb> colors(mesh.vertices.size(), Rgb{1, 2, 3});
    colors[0] = Rgb{200, 100, 50};
    const std::string dir = test::scratchDir("compare_ply");
    const std::string path = dir + "/heat.ply";
    writeMeshPlyVertexColors(mesh, colors, path);
    const std::string s = test::slurp(path);
    const size_t body = s.find("end_header\n");
    ASSERT_NE(body, std::string::npos);
    EXPECT_NE(s.find("element vertex " + std::to_string(mesh.vertices.size())), std::string::npos);
    // First vertex: 6 floats, then its colour.
    EXPECT_EQ(uint8_t(s[body + 11 + 24]), 200);
    EXPECT_EQ(uint8_t(s[body + 11 + 25]), 100);
    EXPECT_EQ(uint8_t(s[body + 11 + 26]), 50);
    EXPECT_EQ(uint8_t(s[body + 11 + 27 + 24]), 1);
    colors.pop_back();
    EXPECT_THROW(writeMeshPlyVertexColors(mesh, colors, dir + "/bad.ply"), Error);
    EXPECT_FALSE(std::filesystem::exists(dir + "/bad.ply"));
}

TEST(Convergence, OrdersFromErrors) {
    EXPECT_NEAR(observedOrder(1.0, 0.04, 0.5, 0.01), 2.0, 1e-12);
    EXPECT_TRUE(std::isnan(observedOrder(1.0, 0.0, 0.5, 0.01)));
    EXPECT_NEAR(fittedOrder({2, 1, 0.5}, {0.8, 0.2, 0.05}), 2.0, 1e-12);
    EXPECT_TRUE(std::isnan(fittedOrder({1}, {1})));
    const auto v = convergenceVoxelSizes({0.5, 2, 1, 2}, "converge");
    EXPECT_EQ(v, (std::vector<double>{2, 1, 0.5}));
    EXPECT_THROW(convergenceVoxelSizes({}, "converge"), Error);
    EXPECT_THROW(convergenceVoxelSizes({1, -0.5}, "converge"), Error);
}

TEST(Convergence, SphereErrorFallsWithOrderNearTwo) {
    const OrganField field = sphereField(Vec3(0.3, -0.2, 0.1), 8.0);
    EXPECT_NEAR(fieldDistanceEstimate(field, Vec3(0.3, -0.2, 9.6)), 1.5, 1e-12);
    const OrganConvergence c = convergeField(field, {2, 1, 0.5, 0.25});
    ASSERT_EQ(c.resolutions.size(), 4u);
    for (size_t i = 1; i < c.resolutions.size(); ++i) {
        const ResolutionResult &coarse = c.resolutions[i - 1], &fine = c.resolutions[i];
        EXPECT_LT(fine.voxelSizeMm, coarse.voxelSizeMm);
        EXPECT_LT(fine.error.meanMm, coarse.error.meanMm);
        EXPECT_LT(fine.error.rmsMm, coarse.error.rmsMm);
        EXPECT_LT(fine.error.maxMm, coarse.error.maxMm);
        EXPECT_GT(fine.activeVoxels, 3 * coarse.activeVoxels);
        EXPECT_GT(fine.gridBytes, coarse.gridBytes);
    }
    EXPECT_NEAR(c.fittedOrderMean, 2.0, 0.2); // measured 2.01
    EXPECT_NEAR(c.fittedOrderRms, 2.0, 0.2);
    for (double p : c.orderRms)
        EXPECT_NEAR(p, 2.0, 0.3);
    const ResolutionResult& finest = c.resolutions.back();
    EXPECT_LT(finest.error.maxMm, 0.25 * 0.25); // well below a voxel
    const double pi = 3.14159265358979323846;
    EXPECT_NEAR(finest.areaMm2, 4 * pi * 64, 0.01 * 4 * pi * 64);

    ConvergenceReport report;
    report.source = "sphere r = 8 mm";
    report.organs.push_back(c);
    const nlohmann::json j = convergenceJson(report);
    EXPECT_EQ(j["organs"][0]["resolutions"].size(), 4u);
    EXPECT_EQ(j["organs"][0]["order_rms"].size(), 3u);
    const std::string md = convergenceMarkdown(report);
    EXPECT_NE(md.find("| 0.25 |"), std::string::npos) << md;
    const std::string svg = convergencePlotSvg(report);
    EXPECT_NE(svg.find("<svg"), std::string::npos);
    EXPECT_NE(svg.find("sphere mean"), std::string::npos);
    EXPECT_NE(svg.find("slope 2"), std::string::npos);
}

TEST(SvgPlot, LogLogPanels) {
    PlotPanel p;
    p.title = "t & <u>";
    p.series.push_back({"a", {1, 2, 4}, {1, 4, 16}, "#123456", "", true});
    p.series.push_back({"skipped", {1, 2}, {0, -1}, "#000", "", true}); // nothing positive
    const std::string svg = logLogPlotSvg({p, p}, "title");
    EXPECT_NE(svg.find("t &amp; &lt;u&gt;"), std::string::npos);
    EXPECT_EQ(std::count(svg.begin(), svg.end(), '\n') > 10, true);
    size_t polylines = 0;
    for (size_t at = svg.find("<polyline"); at != std::string::npos;
         at = svg.find("<polyline", at + 1))
        ++polylines;
    EXPECT_EQ(polylines, 2u); // one per panel; the all-negative series draws nothing
    p.series.push_back({"bad", {1, 2}, {1}, "#000", "", true});
    EXPECT_THROW(logLogPlotSvg({p}, "x"), Error);
}

TEST(CompareCli, SpheresJsonHeatMapsAndErrors) {
    const std::string dir = test::scratchDir("compare_cli");
    writeVdbFile({sphereLevelSet(8.0, 0.25)}, {}, dir + "/a.vdb");
    writeVdbFile({sphereLevelSet(8.3, 0.4)}, {}, dir + "/b.vdb");
    ASSERT_EQ(test::runCli("compare " + dir + "/a.vdb " + dir + "/b.vdb --json", dir + "/out.json",
                           dir + "/err.txt"),
              0)
        << test::slurp(dir + "/err.txt");
    const nlohmann::json j = nlohmann::json::parse(test::slurp(dir + "/out.json"));
    ASSERT_EQ(j["grids"].size(), 1u);
    EXPECT_NEAR(j["grids"][0]["symmetric"]["mean_mm"].get<double>(), 0.3, 0.01);
    EXPECT_NEAR(j["grids"][0]["symmetric"]["max_mm"].get<double>(), 0.3, 0.02);
    EXPECT_GT(j["grids"][0]["area_difference_mm2"].get<double>(), 0);

    ASSERT_EQ(test::runCli("compare " + dir + "/a.vdb " + dir + "/b.vdb --grid sphere --out-dir " +
                               dir + "/heat --views palmar --width 96 --height 96",
                           dir + "/out.txt", dir + "/err.txt"),
              0)
        << test::slurp(dir + "/err.txt");
    const std::string text = test::slurp(dir + "/out.txt");
    EXPECT_NE(text.find("Hausdorff"), std::string::npos) << text;
    for (const char* f :
         {"comparison.json", "comparison.md", "sphere_a_to_b.ply", "sphere_b_to_a.ply",
          "sphere_a_to_b_palmar.png", "sphere_b_to_a_palmar.png"})
        EXPECT_TRUE(std::filesystem::exists(dir + "/heat/" + f)) << f;
    EXPECT_EQ(readPng(dir + "/heat/sphere_a_to_b_palmar.png").width, 96);
    EXPECT_NE(test::slurp(dir + "/heat/comparison.md").find("symmetric"), std::string::npos);

    // One line and a non-zero exit for a missing file, an unknown grid, an unknown view.
    for (const std::string& bad :
         {"compare " + dir + "/a.vdb " + dir + "/missing.vdb",
          "compare " + dir + "/a.vdb " + dir + "/b.vdb --grid skin",
          "compare " + dir + "/a.vdb " + dir + "/b.vdb --out-dir " + dir + "/x --views sideways"}) {
        EXPECT_NE(test::runCli(bad, dir + "/out.txt", dir + "/err.txt"), 0) << bad;
        const std::string err = test::slurp(dir + "/err.txt");
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    }
    EXPECT_NE(test::slurp(dir + "/err.txt").find("sideways"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir + "/x"));
}

TEST(ConvergeCli, BuiltInHandAtCoarseVoxels) {
    const std::string dir = test::scratchDir("converge_cli");
    writeRigFile(buildRig(buildDefaultHandSkeleton()), dir + "/rig.json");
    ASSERT_EQ(test::runCli("converge --rig " + dir + "/rig.json --voxels 1,2 --out-dir " + dir +
                               "/conv --quiet",
                           dir + "/out.txt", dir + "/err.txt"),
              0)
        << test::slurp(dir + "/err.txt");
    const nlohmann::json j = nlohmann::json::parse(test::slurp(dir + "/conv/convergence.json"));
    ASSERT_GE(j["organs"].size(), 1u);
    EXPECT_EQ(j["organs"][0]["organ"], "bone");
    for (const auto& organ : j["organs"]) {
        const auto& r = organ["resolutions"];
        ASSERT_EQ(r.size(), 2u);
        EXPECT_EQ(r[0]["voxel_size_mm"].get<double>(), 2.0); // coarse to fine
        EXPECT_LT(r[1]["error"]["mean_mm"].get<double>(), r[0]["error"]["mean_mm"].get<double>())
            << organ["organ"];
        EXPECT_GT(r[1]["active_voxels"].get<double>(), 2.5 * r[0]["active_voxels"].get<double>());
        EXPECT_GT(r[0]["sample_seconds"].get<double>(), 0);
        EXPECT_GT(r[0]["grid_bytes"].get<double>(), 0);
        EXPECT_TRUE(organ["order_mean"][0].is_number());
    }
    EXPECT_NE(test::slurp(dir + "/conv/convergence.md").find("## bone"), std::string::npos);
    EXPECT_NE(test::slurp(dir + "/conv/convergence.svg").find("bone mean"), std::string::npos);
    EXPECT_NE(test::slurp(dir + "/out.txt").find("fitted order"), std::string::npos);

    for (const std::string& bad :
         {"converge --rig " + dir + "/rig.json --voxels 1,zero --out-dir " + dir + "/bad",
          "converge --rig " + dir + "/missing.json --voxels 1 --out-dir " + dir + "/bad"}) {
        EXPECT_NE(test::runCli(bad, dir + "/out.txt", dir + "/err.txt"), 0) << bad;
        const std::string err = test::slurp(dir + "/err.txt");
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    }
    EXPECT_FALSE(std::filesystem::exists(dir + "/bad"));
}

} // namespace
} // namespace handvdb

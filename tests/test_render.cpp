// Renderer: mesh and function paths agree on analytic shapes, thin parts are not skipped,
// cameras frame their bounds, PNG round trip, transparency, validation metrics, CLI.
#include "TestUtil.h"

#include "core/Error.h"
#include "io/PngIo.h"
#include "polygonize/MarchingTetrahedra.h"
#include "render/Camera.h"
#include "render/DemoScene.h"
#include "render/EmbreeScene.h"
#include "render/FieldRayMarch.h"
#include "render/ImageCompare.h"
#include "render/PixelRandom.h"
#include "render/Renderer.h"
#include "render/Validation.h"

#include <openvdb/io/File.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

namespace handvdb {
namespace {

RenderOptions fastOptions() {
    RenderOptions o;
    o.aoSamples = 0;
    o.shadows = false;
    return o;
}

OrganField namedSphereField(const std::string& name, const Vec3& c, double r) {
    return OrganField(name, {std::make_shared<const SpherePrimitive>(c, r)});
}

TriangleMesh sphereMesh(const Vec3& c, double r, double voxel) {
    openvdb::initialize();
    auto grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        float(r), openvdb::Vec3f(float(c.x()), float(c.y()), float(c.z())), float(voxel), 3.0f);
    return marchingTetrahedra(*grid);
}

/// Analytic first intersection of a unit ray with a sphere (inf on miss).
double raySphere(const Vec3& o, const Vec3& d, const Vec3& c, double r) {
    const Vec3 oc = o - c;
    const double b = oc.dot(d), q = oc.squaredNorm() - r * r, disc = b * b - q;
    if (disc < 0) return std::numeric_limits<double>::infinity();
    return -b - std::sqrt(disc);
}

TEST(RenderMarch, FirstCrossingOfSphereMatchesAnalyticWithinTolerance) {
    const Vec3 c(1, 2, 3);
    const SpherePrimitive sphere(c, 7.0);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    FieldMarchOptions opt;
    int hits = 0;
    for (int k = 0; k < 500; ++k) {
        const Vec3 o = c + Vec3(u(rng), u(rng), -1.0).normalized() * 40.0;
        const Vec3 target = c + 8.0 * Vec3(u(rng), u(rng), u(rng));
        const Vec3 d = (target - o).normalized();
        const double expected = raySphere(o, d, c, 7.0);
        const auto t = firstFieldCrossing(sphere, o, d, 0.0, 1e9, opt);
        ASSERT_EQ(bool(t), std::isfinite(expected)) << "ray " << k;
        if (t) {
            ++hits;
            EXPECT_NEAR(*t, expected, 1e-4) << "ray " << k;
        }
    }
    EXPECT_GT(hits, 100);
}

TEST(RenderMarch, RayGrazingThinTendonStillHits) {
    // Tendon-like capsule of radius 0.6 mm along X; rays along Z pass 0.1 mm inside its surface
    // (chord ~0.66 mm), from several start offsets so the step phase varies.
    const double r = 0.6;
    const auto prim = std::make_shared<const CapsulePrimitive>(Vec3(-10, 0, 0), Vec3(10, 0, 0), r);
    OrganField tendon("tendon", {prim});
    RenderScene scene;
    scene.organs.push_back(fieldOrgan("tendon", tendon));
    const EmbreeScene embree(scene, FieldMarchOptions{});
    const double offset = r - 0.1;
    const double expected = -std::sqrt(r * r - offset * offset);
    for (int k = 0; k < 50; ++k) {
        const Vec3 o(-3.0 + 0.123 * k, offset, -30.0 - 0.0137 * k);
        const SurfaceHit hit = embree.intersect(o, Vec3(0, 0, 1), 0.0, 1e9);
        ASSERT_TRUE(hit) << "ray " << k << " skipped the tendon";
        EXPECT_NEAR(o.z() + hit.t, expected, 1e-4);
        EXPECT_GT(hit.normal.y(), 0.5); // gradient normal points out, towards the ray's side
    }
    // And a ray 0.1 mm outside misses.
    EXPECT_FALSE(embree.intersect(Vec3(0, r + 0.1, -30), Vec3(0, 0, 1), 0.0, 1e9));
}

// A bundle of tendons joined by a smooth union (as tendon and muscle organs are): the normal at
// every hit is the union's, by central differences of its value, also where the march found the
// surface while crossing another capsule's blend zone. (It was the hit capsule's own gradient:
// `render --rig` drew tendon bundles dark, lit from the side.)
TEST(RenderMarch, BlendedBundleNormalsAreTheUnions) {
    std::vector<FieldPrimitivePtr> capsules;
    for (int k = 0; k < 4; ++k) // radius 1 mm, 2.4 mm apart: 0.4 mm gaps, blend radius 1.5 mm
        capsules.push_back(std::make_shared<const CapsulePrimitive>(
            Vec3(-10, 2.4 * k, 0.3 * (k % 2)), Vec3(10, 2.4 * k, 0.3 * (k % 2)), 1.0));
    const OrganField bundle("tendon", capsules, 1.5);
    RenderScene scene;
    scene.organs.push_back(fieldOrgan("tendon", bundle));
    const EmbreeScene embree(scene, FieldMarchOptions{});
    int hits = 0;
    double worstCos = 1;
    for (int i = 0; i < 400; ++i) {
        const Vec3 o(-5.0 + 0.025 * i, -1.5 + 0.0265 * i, -30.0);
        const SurfaceHit hit = embree.intersect(o, Vec3(0, 0, 1), 0.0, 1e9);
        if (!hit) continue;
        ++hits;
        const Vec3 p = o + hit.t * Vec3(0, 0, 1);
        EXPECT_NEAR(bundle.value(p), 0.0, 1e-3);
        Vec3 g;
        for (int a = 0; a < 3; ++a) {
            Vec3 e = Vec3::Zero();
            e[a] = 1e-4;
            g[a] = (bundle.value(p + e) - bundle.value(p - e)) / 2e-4;
        }
        worstCos = std::min(worstCos, hit.normal.dot(g.normalized()));
    }
    EXPECT_GT(hits, 300);
    EXPECT_GT(worstCos, 0.99);
}

/// A function that is not a distance: |value| overestimates it by up to `factor` far from the
/// surface (exact at it), like the HRBFs away from their centres.
class OverestimatingPrimitive : public FieldPrimitive {
  public:
    OverestimatingPrimitive(FieldPrimitivePtr inner, double factor)
        : inner_(inner), factor_(factor) {}
    Aabb bounds() const override { return inner_->bounds(); }
    double value(const Vec3& p) const override {
        const double d = inner_->value(p);
        return d * (1.0 + (factor_ - 1.0) * std::min(1.0, std::abs(d)));
    }

  private:
    FieldPrimitivePtr inner_;
    double factor_;
};

TEST(RenderMarch, OverestimatingFunctionStillHitsThinTendon) {
    const double r = 0.6, offset = r - 0.1;
    const auto capsule =
        std::make_shared<const CapsulePrimitive>(Vec3(-10, 0, 0), Vec3(10, 0, 0), r, 4.0);
    const OverestimatingPrimitive prim(capsule, 1.9); // below 1 / stepFraction = 2
    FieldMarchOptions opt;
    int hits = 0;
    for (int k = 0; k < 200; ++k) {
        // Oblique rays too, so that the approach is long and the steps large.
        const Vec3 o(-3.0 + 0.031 * k, offset, -4.3 - 0.0071 * k);
        const Vec3 d = Vec3(0.02 * (k % 7), 0, 1).normalized();
        const auto t = firstFieldCrossing(prim, o, d, 0.0, 100.0, opt);
        if (!t) continue;
        ++hits;
        EXPECT_LT(std::abs(capsule->value(o + *t * d)), 1e-4);
    }
    EXPECT_EQ(hits, 200);
}

TEST(RenderMarch, UnionHasNoInnerSurfaces) {
    // Two overlapping balls in one organ: a ray starting inside A must not stop at B's surface
    // where it lies inside A, but at B's surface once outside... here B's entry is inside A.
    OrganField organ("bone", {std::make_shared<const SpherePrimitive>(Vec3(0, 0, 0), 5.0),
                              std::make_shared<const SpherePrimitive>(Vec3(4, 0, 0), 3.0)});
    FieldMarchOptions opt;
    // From the centre of A towards +X: B's surface is entered at x = 1 (inside A): no surface.
    EXPECT_FALSE(firstFieldCrossing(organ, Vec3(0, 0, 0), Vec3(1, 0, 0), 0.0, 100.0, opt));
    // Without the union test the inner crossing would be found.
    EXPECT_TRUE(
        firstFieldCrossing(*organ.primitives()[1], Vec3(0, 0, 0), Vec3(1, 0, 0), 0.0, 100.0, opt));
    // From outside, the union's entry is A's surface.
    auto t = firstFieldCrossing(organ, Vec3(-20, 0, 0), Vec3(1, 0, 0), 0.0, 100.0, opt);
    ASSERT_TRUE(t);
    EXPECT_NEAR(*t, 15.0, 1e-4);
}

TEST(RenderSphere, MeshAndFunctionAgree) {
    const Vec3 c(2, -3, 1);
    const double r = 8.0;
    RenderScene fieldScene, meshScene;
    fieldScene.organs.push_back(fieldOrgan("bone", namedSphereField("bone", c, r)));
    const double voxel = 0.15;
    meshScene.organs.push_back(meshOrgan("bone", sphereMesh(c, r, voxel)));
    // Odd size so that the centre pixel's ray passes through the sphere's centre.
    const Camera cam = lookAtCamera(c + Vec3(0, 0, -60), c, Vec3(0, -1, 0), 30.0, 201, 201);
    const RenderImage f = renderScene(fieldScene, cam, fastOptions());
    const RenderImage m = renderScene(meshScene, cam, fastOptions());
    const ImageComparison cmp = compareRenders(m, f);
    EXPECT_GT(cmp.coveredBoth, 5000u);
    EXPECT_LT(cmp.silhouetteMismatchPercent, 0.5);
    EXPECT_LT(cmp.meanDepthDifference, 0.02);
    const size_t centre = f.index(100, 100);
    EXPECT_NEAR(f.depth[centre], 60.0 - r, 1e-3);
    EXPECT_NEAR(m.depth[centre], 60.0 - r, 0.1 * voxel);
    EXPECT_EQ(f.organ[centre], 0);
    EXPECT_EQ(f.organ[0], -1);
    EXPECT_TRUE(std::isinf(f.depth[0]));
    // Background colour at a corner, something brighter/different at the centre.
    EXPECT_NE(f.rgb[3 * centre], f.rgb[0]);
}

TEST(RenderSphere, ReversedMeshWindingRendersTheSame) {
    const Vec3 c(0, 0, 0);
    TriangleMesh mesh = sphereMesh(c, 5.0, 0.25);
    TriangleMesh reversed = mesh;
    for (auto& t : reversed.triangles)
        std::swap(t[1], t[2]);
    for (auto& n : reversed.normals)
        n = -n;
    RenderScene a, b;
    a.organs.push_back(meshOrgan("bone", mesh));
    b.organs.push_back(meshOrgan("bone", reversed));
    const Camera cam = lookAtCamera(Vec3(0, 0, -40), c, Vec3(0, -1, 0), 30.0, 64, 64);
    const RenderImage ia = renderScene(a, cam, fastOptions());
    const RenderImage ib = renderScene(b, cam, fastOptions());
    const ImageComparison cmp = compareRenders(ia, ib);
    EXPECT_EQ(cmp.coveredOnlyA + cmp.coveredOnlyB, 0u);
    EXPECT_GT(cmp.coveredBoth, 300u);
    EXPECT_EQ(ia.rgb, ib.rgb);
}

TEST(RenderTransparency, InnerSphereShowsThroughSemiTransparentSkin) {
    const Vec3 c(0, 0, 0);
    const Camera cam = lookAtCamera(Vec3(0, 0, -50), c, Vec3(0, -1, 0), 30.0, 65, 65);
    auto render = [&](double opacity, bool withBone) {
        RenderScene s;
        if (withBone) s.organs.push_back(fieldOrgan("bone", namedSphereField("bone", c, 4.0)));
        s.organs.push_back(fieldOrgan("skin", namedSphereField("skin", c, 9.0), opacity));
        return renderScene(s, cam, RenderOptions{});
    };
    const RenderImage opaque = render(1.0, true);
    const RenderImage half = render(0.5, true);
    const RenderImage skinOnly = render(0.5, false);
    const size_t i = opaque.index(32, 32);
    // First surface is the skin either way (organ index 1) at the skin's depth.
    EXPECT_EQ(opaque.organ[i], 1);
    EXPECT_EQ(half.organ[i], 1);
    EXPECT_NEAR(half.depth[i], 41.0, 1e-3);
    const auto colourDiff = [&](const RenderImage& a, const RenderImage& b) {
        int d = 0;
        for (int ch = 0; ch < 3; ++ch)
            d += std::abs(int(a.rgb[3 * i + ch]) - int(b.rgb[3 * i + ch]));
        return d;
    };
    EXPECT_GT(colourDiff(opaque, half), 15);
    EXPECT_GT(colourDiff(half, skinOnly), 15); // the bone, not the background, is behind the skin
    // At opacity 1 the bone is invisible: same pixel as a skin-only opaque render.
    RenderScene s;
    s.organs.push_back(fieldOrgan("skin", namedSphereField("skin", c, 9.0), 1.0));
    s.organs.push_back(fieldOrgan("bone", namedSphereField("bone", c, 4.0))); // order irrelevant
    const RenderImage skinFirst = renderScene(s, cam, RenderOptions{});
    EXPECT_EQ(colourDiff(opaque, skinFirst), 0);
}

TEST(RenderTransparency, SemiTransparentOrgansCastNoShadowsOnEitherPath) {
    // A shadow ray through a skin sphere is blocked only when the skin is opaque (ray masks), for
    // a mesh skin and a field skin alike.
    for (bool asMesh : {false, true})
        for (double opacity : {1.0, 0.5}) {
            RenderScene scene;
            if (asMesh)
                scene.organs.push_back(
                    meshOrgan("skin", sphereMesh(Vec3::Zero(), 9.0, 0.3), opacity));
            else
                scene.organs.push_back(
                    fieldOrgan("skin", namedSphereField("skin", Vec3::Zero(), 9.0), opacity));
            const EmbreeScene embree(scene, FieldMarchOptions{});
            const Vec3 o(0, 0, 30), d(0, 0, -1);
            EXPECT_EQ(embree.occluded(o, d, 0.0, 100.0, EmbreeScene::kShadowMask), opacity >= 1.0)
                << (asMesh ? "mesh" : "field") << " opacity " << opacity;
            // Primary rays see it either way (from outside).
            const SurfaceHit hit = embree.intersect(Vec3(0, 0, -30), Vec3(0, 0, 1), 0.0, 1e9);
            ASSERT_TRUE(hit);
            EXPECT_NEAR(hit.t, 21.0, asMesh ? 0.03 : 1e-4);
            EXPECT_TRUE(hit.frontFacing);
            EXPECT_LT(hit.normal.z(), -0.99);
        }
}

TEST(RenderDeterminism, SameImageForAnyThreadCount) {
    auto organs = fingerDemoOrgans();
    RenderScene scene;
    for (const auto& o : organs)
        scene.organs.push_back(fieldOrgan(o.name(), o, o.name() == "skin" ? 0.5 : 1.0));
    const Camera cam = cameraPreset("three-quarter", scene.bounds(), 48, 64);
    RenderOptions opt; // AO and shadows on: the random directions must not depend on scheduling
    opt.aoSamples = 4;
    const RenderImage parallel = renderScene(scene, cam, opt);
    RenderImage serial;
    {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        serial = renderScene(scene, cam, opt);
    }
    EXPECT_EQ(parallel.rgb, serial.rgb);
    EXPECT_EQ(parallel.organ, serial.organ);
    EXPECT_EQ(parallel.depth, serial.depth);
}

TEST(PixelRandom, NeighbouringPixelsDrawUnrelatedNumbers) {
    // Streams seeded i and i + k (k = 1..3) share no value among their first 16 draws; before
    // the seed was hashed, they shared 16 - k of them.
    size_t shared = 0;
    double sum = 0;
    for (uint64_t i = 0; i < 1000; ++i) {
        std::vector<double> draws[4];
        for (uint64_t k = 0; k < 4; ++k) {
            PixelRandom rng(i + k);
            for (int n = 0; n < 16; ++n)
                draws[k].push_back(rng.next());
        }
        for (double u : draws[0]) {
            EXPECT_GE(u, 0.0);
            EXPECT_LT(u, 1.0);
            sum += u;
            for (uint64_t k = 1; k < 4; ++k)
                shared += std::count(draws[k].begin(), draws[k].end(), u);
        }
    }
    EXPECT_EQ(shared, 0u);
    EXPECT_NEAR(sum / 16000.0, 0.5, 0.01);
}

TEST(RenderAmbientOcclusion, NoiseIsNotCorrelatedAlongRows) {
    // The noise of a 4-ray AO render (its difference from a 256-ray one, less its local mean) is
    // uncorrelated between pixels two apart, along a row as along a column. With the unhashed
    // per-pixel seeds those pixels shared 7 of their 8 random numbers' pairs, and the
    // correlation along a row was 0.46: streaks in every render.
    constexpr int kSide = 192;
    auto organs = fingerDemoOrgans();
    RenderScene scene;
    for (const auto& o : organs)
        scene.organs.push_back(fieldOrgan(o.name(), o, 1.0));
    const Camera cam = cameraPreset("three-quarter", scene.bounds(), kSide, kSide);
    RenderOptions noisy;
    noisy.aoSamples = 4;
    noisy.shadows = false;
    RenderOptions reference = noisy;
    reference.aoSamples = 256;
    const RenderImage a = renderScene(scene, cam, noisy), b = renderScene(scene, cam, reference);
    const auto at = [&](int x, int y) { return size_t(y * kSide + x); };
    std::vector<double> noise(size_t(kSide * kSide), std::nan(""));
    for (size_t i = 0; i < noise.size(); ++i)
        if (a.organ[i] >= 0 && a.organ[i] == b.organ[i])
            noise[i] = double(a.rgb[3 * i]) - double(b.rgb[3 * i]);
    // Less its mean over 7 x 7 pixels: the 4-ray estimate's bias after tone mapping varies
    // smoothly over the image and would read as correlation.
    std::vector<double> highPass(noise.size(), std::nan(""));
    for (int y = 0; y < kSide; ++y)
        for (int x = 0; x < kSide; ++x) {
            if (std::isnan(noise[at(x, y)])) continue;
            double sum = 0;
            int n = 0;
            for (int v = std::max(0, y - 3); v <= std::min(kSide - 1, y + 3); ++v)
                for (int u = std::max(0, x - 3); u <= std::min(kSide - 1, x + 3); ++u)
                    if (!std::isnan(noise[at(u, v)])) sum += noise[at(u, v)], ++n;
            highPass[at(x, y)] = noise[at(x, y)] - sum / n;
        }
    const auto correlation = [&](int dx, int dy) {
        double sxy = 0, sxx = 0, syy = 0, sx = 0, sy = 0;
        size_t n = 0;
        for (int y = 0; y + dy < kSide; ++y)
            for (int x = 0; x + dx < kSide; ++x) {
                const double u = highPass[at(x, y)], v = highPass[at(x + dx, y + dy)];
                if (std::isnan(u) || std::isnan(v)) continue;
                sx += u, sy += v, sxx += u * u, syy += v * v, sxy += u * v, ++n;
            }
        EXPECT_GT(n, 2000u);
        const double mx = sx / double(n), my = sy / double(n);
        return (sxy / double(n) - mx * my) /
               std::sqrt((sxx / double(n) - mx * mx) * (syy / double(n) - my * my));
    };
    const double alongRow = correlation(2, 0), alongColumn = correlation(0, 2);
    std::cout << "AO noise correlation two pixels apart: along a row " << alongRow
              << ", along a column " << alongColumn << "\n";
    EXPECT_LT(std::abs(alongRow), 0.15);
    EXPECT_LT(std::abs(alongColumn), 0.15);
}

TEST(RenderCamera, PresetsFrameTheBoundsAndOrientTheHand) {
    Aabb hand;
    hand.expand(Vec3(-45, -190, -18));
    hand.expand(Vec3(55, 5, 22));
    for (const auto& name : cameraPresetNames()) {
        for (auto [w, h] : {std::pair{320, 240}, std::pair{200, 400}}) {
            const Camera cam = cameraPreset(name, hand, w, h);
            double maxFill = 0.0;
            for (int k = 0; k < 8; ++k) {
                const Vec3 p = hand.corner(k);
                double px, py;
                ASSERT_TRUE(cam.project(p, px, py)) << name;
                EXPECT_GE(px, 0.0) << name;
                EXPECT_LE(px, w) << name;
                EXPECT_GE(py, 0.0) << name;
                EXPECT_LE(py, h) << name;
                maxFill = std::max({maxFill, std::abs(px - 0.5 * w) / (0.5 * w),
                                    std::abs(py - 0.5 * h) / (0.5 * h)});
            }
            EXPECT_GT(maxFill, 0.9) << name << ": framing is not tight";
            // Fingers (-Y) point up in the image.
            double cx, cy, fx, fy;
            ASSERT_TRUE(cam.project(hand.center(), cx, cy));
            ASSERT_TRUE(cam.project(hand.center() + Vec3(0, -10, 0), fx, fy));
            EXPECT_LT(fy, cy - 1.0) << name;
        }
    }
    const Camera palmar = cameraPreset("palmar", hand, 100, 100);
    const Camera dorsal = cameraPreset("dorsal", hand, 100, 100);
    EXPECT_GT(palmar.forward().z(), 0.99); // looks from -Z toward +Z
    EXPECT_LT(dorsal.forward().z(), -0.99);
    EXPECT_LT(cameraPreset("radial", hand, 100, 100).forward().x(), -0.99); // from +X
    EXPECT_GT(cameraPreset("ulnar", hand, 100, 100).forward().x(), 0.99);
    // Thumb side (+X) is on the right seen from the palm, on the left seen from the back.
    EXPECT_GT(palmar.right().x(), 0.99);
    EXPECT_LT(dorsal.right().x(), -0.99);
    try {
        cameraPreset("sideways", hand, 100, 100);
        FAIL() << "no error for an unknown view";
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("sideways"), std::string::npos);
        for (const auto& name : cameraPresetNames())
            EXPECT_NE(msg.find(name), std::string::npos);
    }
    EXPECT_THROW(cameraPreset("palmar", Aabb(), 10, 10), Error);
    EXPECT_THROW(lookAtCamera(Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(0, 1, 0), 30, 10, 10), Error);
}

TEST(RenderCamera, ProjectInvertsRayDirection) {
    const Camera cam =
        lookAtCamera(Vec3(10, 20, -80), Vec3(0, -50, 0), Vec3(0, -1, 0), 40, 300, 200);
    for (double px : {0.5, 77.25, 299.5})
        for (double py : {0.5, 100.0, 199.5}) {
            const Vec3 p = cam.eye + 123.0 * cam.rayDirection(px, py);
            double qx, qy;
            ASSERT_TRUE(cam.project(p, qx, qy));
            EXPECT_NEAR(qx, px, 1e-9);
            EXPECT_NEAR(qy, py, 1e-9);
        }
}

TEST(RenderPng, RoundTripKeepsPixels) {
    const std::string dir = test::scratchDir("render_png");
    std::mt19937 rng(3);
    for (int channels : {3, 4}) {
        PngImage img;
        img.width = 37;
        img.height = 21;
        img.channels = channels;
        img.pixels.resize(size_t(37) * 21 * channels);
        for (auto& b : img.pixels)
            b = uint8_t(rng() & 0xFF);
        const std::string path = dir + "/img" + std::to_string(channels) + ".png";
        writePng(path, img);
        const PngImage back = readPng(path, channels);
        EXPECT_EQ(back.width, 37);
        EXPECT_EQ(back.height, 21);
        EXPECT_EQ(back.pixels, img.pixels);
    }
    // Only the final files: no temporaries left behind.
    size_t files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        (void)e, ++files;
    EXPECT_EQ(files, 2u);
    EXPECT_THROW(readPng(dir + "/missing.png"), Error);
    std::ofstream(dir + "/bad.png") << "not a png";
    EXPECT_THROW(readPng(dir + "/bad.png"), Error);
    PngImage bad;
    bad.width = 2;
    bad.height = 2;
    EXPECT_THROW(writePng(dir + "/x.png", bad), Error);
}

TEST(RenderCompare, MetricsFollowTheirDefinitions) {
    RenderImage a, b;
    a.width = b.width = 10;
    a.height = b.height = 10;
    a.rgb.assign(300, 0);
    b.rgb = a.rgb;
    a.depth.assign(100, std::numeric_limits<double>::infinity());
    b.depth = a.depth;
    a.organ.assign(100, -1);
    b.organ = a.organ;
    for (int i = 0; i < 30; ++i)
        a.organ[i] = 0, a.depth[i] = 10.0; // a covers 0..29
    for (int i = 20; i < 40; ++i)
        b.organ[i] = 0, b.depth[i] = 10.0 + 0.01 * (i - 20); // b 20..39
    const ImageComparison c = compareRenders(a, b);
    EXPECT_EQ(c.coveredBoth, 10u);
    EXPECT_EQ(c.coveredOnlyA, 20u);
    EXPECT_EQ(c.coveredOnlyB, 10u);
    EXPECT_NEAR(c.silhouetteMismatchPercent, 100.0 * 30 / 40, 1e-12);
    EXPECT_NEAR(c.silhouetteMismatchPercentOfImage, 30.0, 1e-12);
    EXPECT_NEAR(c.maxDepthDifference, 0.09, 1e-12);
    EXPECT_NEAR(c.meanDepthDifference, 0.045, 1e-12);
    const PngImage d = diffImage(a, b, 0.1);
    EXPECT_EQ(d.at(0, 0)[0], 230); // only a: red
    EXPECT_EQ(d.at(5, 3)[2], 230); // only b (index 35): blue
    EXPECT_EQ(d.at(9, 9)[0], 255); // neither: white
    b.width = 11;
    EXPECT_THROW(compareRenders(a, b), Error);
}

TEST(RenderDemo, FingerRendersBothWaysAndAgrees) {
    const auto organs = fingerDemoOrgans();
    ASSERT_EQ(organs.size(), 4u);
    std::vector<TriangleMesh> meshes;
    for (const auto& o : organs)
        meshes.push_back(marchingTetrahedra(*denseLevelSet(o, 0.25)));
    Aabb bounds;
    for (const auto& o : organs)
        bounds.expand(o.bounds());
    RenderOptions opt = fastOptions();
    const auto results =
        validateRenders(organs, meshes, {"palmar", "radial"}, bounds, 96, 160, opt);
    ASSERT_EQ(results.size(), 8u);
    for (const auto& v : results) {
        EXPECT_GT(v.comparison.coveredBoth, 50u) << v.organ << " " << v.view;
        EXPECT_LT(v.comparison.silhouetteMismatchPercent, 3.0) << v.organ << " " << v.view;
        EXPECT_LT(v.comparison.meanDepthDifference, 0.05) << v.organ << " " << v.view;
    }
    const std::string dir = test::scratchDir("render_validate");
    writeValidation(dir, results);
    EXPECT_TRUE(std::filesystem::exists(dir + "/validation.json"));
    EXPECT_TRUE(std::filesystem::exists(dir + "/tendon_palmar_diff.png"));
    const PngImage back = readPng(dir + "/bone_radial_field.png");
    EXPECT_EQ(back.width, 96);
    EXPECT_EQ(back.height, 160);
}

TEST(RenderCli, RendersVdbAndReportsErrorsInOneLine) {
    openvdb::initialize();
    const std::string dir = test::scratchDir("render_cli");
    auto bone = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        6.0f, openvdb::Vec3f(0, -20, 0), 0.3f, 3.0f);
    bone->setName("bone");
    auto skin = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        10.0f, openvdb::Vec3f(0, -20, 0), 0.3f, 3.0f);
    skin->setName("skin");
    openvdb::io::File(dir + "/hand.vdb").write({bone, skin});
    const std::string err = dir + "/err.txt";

    ASSERT_EQ(test::runCli("render --vdb " + dir + "/hand.vdb --view dorsal --out " + dir +
                               "/out.png --width 64 --height 48 --skin-opacity 0.4",
                           "/dev/null", err),
              0)
        << test::slurp(err);
    const PngImage img = readPng(dir + "/out.png");
    EXPECT_EQ(img.width, 64);
    EXPECT_EQ(img.height, 48);

    // Explicit camera: the sphere at (0,-20,0) seen from -Z fills the centre pixel.
    ASSERT_EQ(test::runCli("render --vdb " + dir +
                               "/hand.vdb --organs bone --eye 0,-20,-60 --target 0,-20,0 "
                               "--fov 20 --out " +
                               dir + "/eye.png --width 33 --height 33 --ao 0 --no-shadows --alpha",
                           "/dev/null", err),
              0)
        << test::slurp(err);
    const PngImage eye = readPng(dir + "/eye.png", 4);
    EXPECT_EQ(eye.at(16, 16)[3], 255);
    EXPECT_EQ(eye.at(0, 0)[3], 0);
    EXPECT_EQ(
        test::runCli("render --vdb " + dir + "/hand.vdb --target 0,0,0 --out " + dir + "/x.png",
                     "/dev/null", err),
        1);

    EXPECT_EQ(
        test::runCli("render --vdb " + dir + "/nope.vdb --view palmar --out " + dir + "/x.png",
                     "/dev/null", err),
        1);
    std::string msg = test::slurp(err);
    EXPECT_NE(msg.find("nope.vdb"), std::string::npos) << msg;
    EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << msg;

    EXPECT_EQ(test::runCli("render --vdb " + dir +
                               "/hand.vdb --organs bone,muscle --view palmar --out " + dir +
                               "/x.png",
                           "/dev/null", err),
              1);
    msg = test::slurp(err);
    EXPECT_NE(msg.find("muscle"), std::string::npos) << msg;

    std::ofstream(dir + "/corrupt.vdb") << "garbage";
    EXPECT_EQ(test::runCli("render --vdb " + dir + "/corrupt.vdb --out " + dir + "/x.png",
                           "/dev/null", err),
              1);
    EXPECT_EQ(
        test::runCli("render --vdb " + dir + "/hand.vdb --view sideways --out " + dir + "/x.png",
                     "/dev/null", err),
        1);
    EXPECT_NE(test::slurp(err).find("three-quarter"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir + "/x.png"));
}

} // namespace
} // namespace handvdb

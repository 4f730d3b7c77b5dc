// Tendons and muscles: curve geometry, wraps, fields, volume preservation, anatomy files, the
// built-in anatomy and MyoHand's tendons on real bones.
#include "TestUtil.h"

#include "core/Error.h"
#include "io/AnatomyFile.h"
#include "io/MyoHandTendons.h"
#include "io/RigFile.h"
#include "io/SkeletonObj.h"
#include "organs/AnatomyBinding.h"
#include "organs/BoneField.h"
#include "organs/CurveField.h"
#include "organs/CurvePath.h"
#include "organs/DefaultAnatomy.h"
#include "pipeline/OrganFields.h"
#include "pipeline/Prepare.h"
#include "skeleton/DefaultHand.h"
#include "volume/NarrowBandSampler.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <openvdb/tools/LevelSetMeasure.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>

using namespace handvdb;

namespace {

// The built-in hand with its anatomy, rigged once for all tests here.
const PreparedRig& builtinPrepared() {
    static const PreparedRig prepared = prepareRig(PrepareOptions{});
    return prepared;
}

// Every bone has rest transform; a fist bends every finger joint.
Pose fistPose(const Rig& rig) {
    Pose pose = restPose(rig);
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        const RigBone& b = rig.bones[i];
        if (b.joint.empty() || b.kind != BoneKind::Phalanx) continue;
        pose.angles[i].flexDeg = b.digit == 1 ? 40.0 : 80.0;
    }
    return pose;
}

constexpr double kPiForTests = 3.14159265358979323846;

double levelSetVolume(const openvdb::FloatGrid& grid) {
    openvdb::tools::LevelSetMeasure<openvdb::FloatGrid> measure(grid);
    return measure.volume(true);
}

} // namespace

TEST(CurveGeometry, TaperedCapsuleIsTheDistanceToACapsule) {
    const TaperedCapsulePrimitive capsule(Vec3(0, 0, 0), Vec3(10, 0, 0), 2.0, 2.0, 1.0);
    EXPECT_NEAR(capsule.value(Vec3(5, 3, 0)), 1.0, 1e-12);  // beside the shaft
    EXPECT_NEAR(capsule.value(Vec3(5, 0, 0)), -2.0, 1e-12); // on the axis
    EXPECT_NEAR(capsule.value(Vec3(13, 4, 0)), 3.0, 1e-12); // beyond the end cap: |(3,4)| - 2
    EXPECT_NEAR(capsule.value(Vec3(-2, 0, 0)), 0.0, 1e-12); // on the far cap
    EXPECT_TRUE((capsule.gradient(Vec3(5, 3, 0)) - Vec3(0, 1, 0)).norm() < 1e-9);
    // Taper: radius 1 at a, 3 at b, so 2 in the middle.
    const TaperedCapsulePrimitive cone(Vec3(0, 0, 0), Vec3(10, 0, 0), 1.0, 3.0, 1.0);
    EXPECT_NEAR(cone.value(Vec3(5, 2, 0)), 0.0, 1e-12);
    // The analytic gradient matches central differences.
    const Vec3 p(4, 2.5, 1.0);
    Vec3 numeric;
    for (int a = 0; a < 3; ++a) {
        Vec3 d = Vec3::Zero();
        d[a] = 1e-6;
        numeric[a] = (cone.value(p + d) - cone.value(p - d)) / 2e-6;
    }
    EXPECT_LT((cone.gradient(p) - numeric).norm(), 1e-6);
}

TEST(CurveGeometry, CatmullRomGoesThroughItsControlPointsInShortPieces) {
    const std::vector<Vec3> pts = {Vec3(0, 0, 0), Vec3(10, 5, 0), Vec3(20, 0, 3), Vec3(25, -8, 0)};
    const std::vector<Vec3> line = catmullRomPolyline(pts, 0.5);
    for (const Vec3& p : pts) {
        double nearest = 1e9;
        for (const Vec3& q : line)
            nearest = std::min(nearest, (q - p).norm());
        EXPECT_LT(nearest, 1e-12);
    }
    EXPECT_TRUE((line.front() - pts.front()).norm() < 1e-12);
    EXPECT_TRUE((line.back() - pts.back()).norm() < 1e-12);
    for (size_t i = 1; i < line.size(); ++i)
        EXPECT_LE((line[i] - line[i - 1]).norm(), 0.6);
    // Collinear points give a straight line.
    for (const Vec3& q : catmullRomPolyline({Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(9, 0, 0)}, 1.0))
        EXPECT_NEAR(q.y(), 0.0, 1e-12);
}

TEST(CurveGeometry, SphereWrapIsTheShortestPathAroundTheSphere) {
    WrapObject sphere;
    sphere.type = WrapType::Sphere;
    sphere.center = Vec3(0, 0, 0);
    sphere.radiusMm = 5.0;
    const Vec3 a(-10, 1, 0), b(10, 1, 0);
    const std::vector<Vec3> arc = wrapPath(sphere, a, b, 0.2);
    ASSERT_GT(arc.size(), 10u);
    for (const Vec3& p : arc)
        EXPECT_NEAR(p.norm(), 5.0, 1e-9);
    std::vector<Vec3> path{a};
    path.insert(path.end(), arc.begin(), arc.end());
    path.push_back(b);
    double len = 0;
    for (size_t i = 1; i < path.size(); ++i)
        len += (path[i] - path[i - 1]).norm();
    // Tangent lines plus the great-circle arc between the tangent points, on the +y side.
    const double d = a.norm(), tangent = std::sqrt(d * d - 25.0);
    const double theta = std::acos(-1.0 * (a.dot(b)) / (d * d)); // angle a-centre-b is pi - theta
    const double arcAngle = (kPi - theta) - 2 * std::acos(5.0 / d);
    EXPECT_NEAR(len, 2 * tangent + 5.0 * arcAngle, 0.01);
    for (const Vec3& p : arc)
        EXPECT_GT(p.y(), 0.0); // the shorter way: the side a-b passes on
    // A segment that misses the sphere needs no wrap.
    EXPECT_TRUE(wrapPath(sphere, Vec3(-10, 6, 0), Vec3(10, 6, 0), 0.2).empty());
}

TEST(CurveGeometry, CylinderWrapFollowsTheHelix) {
    WrapObject cyl;
    cyl.type = WrapType::Cylinder;
    cyl.center = Vec3(0, 0, 0);
    cyl.axis = Vec3(0, 0, 1);
    cyl.radiusMm = 3.0;
    cyl.halfLengthMm = 20.0;
    const std::vector<Vec3> arc = wrapPath(cyl, Vec3(-8, -0.5, -4), Vec3(8, -0.5, 4), 0.2);
    ASSERT_GT(arc.size(), 5u);
    for (size_t i = 0; i < arc.size(); ++i) {
        EXPECT_NEAR(std::hypot(arc[i].x(), arc[i].y()), 3.0, 1e-9);
        if (i > 0) {
            EXPECT_GT(arc[i].z(), arc[i - 1].z()); // height rises steadily
        }
        EXPECT_LT(arc[i].y(), 0.0);
    }
    // Beyond the cylinder's end: no wrap.
    EXPECT_TRUE(wrapPath(cyl, Vec3(-8, 0, 40), Vec3(8, 0, 40), 0.2).empty());
}

TEST(CurveField, NearestFirstSearchGivesTheSameUnionAsEveryCapsule) {
    // Hundreds of capsules (the search over their boxes kicks in at 32), in groups that blend:
    // the organ's value and gradient must equal the plain evaluation over all of them.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-30.0, 30.0), radius(0.5, 2.5);
    std::vector<PosedCurve> curves(12);
    for (PosedCurve& c : curves) {
        Vec3 x(u(rng), u(rng), u(rng));
        for (int k = 0; k < 40; ++k) {
            c.points.push_back(x);
            c.radii.push_back(radius(rng));
            x += Vec3(u(rng), u(rng), u(rng)) * 0.05;
        }
    }
    size_t nearCurves = 0;
    for (double blend : {0.0, 1.5}) {
        const OrganField organ = curveOrgan("tendon", curves, 4.0, blend);
        for (int i = 0; i < 3000; ++i) {
            const Vec3 p(u(rng), u(rng), u(rng));
            // Brute force: best and the best of the other curves, among the boxes holding p.
            double best = OrganField::kFarOutside, second = OrganField::kFarOutside;
            size_t prim = 0, bestCurve = 0;
            for (size_t c = 0; c < curves.size(); ++c) {
                double curveBest = OrganField::kFarOutside;
                for (size_t k = 0; k + 1 < curves[c].points.size(); ++k, ++prim) {
                    const FieldPrimitive& f = *organ.primitives()[prim];
                    if (f.bounds().contains(p)) curveBest = std::min(curveBest, f.value(p));
                }
                if (curveBest < best) {
                    second = best;
                    best = curveBest;
                    bestCurve = c;
                } else {
                    second = std::min(second, curveBest);
                }
            }
            (void)bestCurve;
            double expected = best;
            if (blend > 0 && second < OrganField::kFarOutside) {
                const double h = std::max(blend - (second - best), 0.0) / blend;
                expected = best - 0.25 * blend * h * h;
            }
            ASSERT_EQ(organ.value(p), expected) << p.transpose() << " blend " << blend;
            nearCurves += expected < 4.0;
            // Below a bound (the other organs' minimum): exact under it, above it otherwise.
            for (double below : {-1.0, 0.5, 2.0, 6.0}) {
                const double v = organ.valueBelow(p, below);
                if (expected < below)
                    ASSERT_EQ(v, expected);
                else
                    ASSERT_GE(v, below);
            }
        }
    }
    EXPECT_GT(nearCurves, 300u); // enough points where the capsules decide the value
}

namespace {

// curve from the origin of bone 0 to the origin of bone 1 (the tests set their transforms),
// with its rest length.
AnatomyCurve straightBetweenTwoBones(AnatomyCurve curve, double restLengthMm) {
    PathElement a, b;
    a.bone = 0;
    b.bone = 1;
    curve.path = {a, b};
    curve.restLengthMm = restLengthMm;
    return curve;
}

// The volume (mm^3, LevelSetMeasure) of the curve sampled as a muscle, which must be a valid
// level set.
double muscleVolume(const PosedCurve& curve, const NarrowBandOptions& nb) {
    const OrganField field = curveOrgan("muscle", {curve});
    auto grid = sampleNarrowBand(field, field.surfacePoints(), "muscle", nb);
    EXPECT_EQ(levelSetProblems(*grid), "");
    return levelSetVolume(*grid);
}

} // namespace

TEST(CurveField, MuscleVolumeIsPreservedWhenItsLengthChanges) {
    // A muscle between two "bones" whose transforms we set: straight, so its length is exact.
    Anatomy anatomy;
    AnatomyCurve m;
    m.name = "test";
    m.kind = CurveKind::Muscle;
    m.radiusProfile = {{0.0, 1.0}, {0.25, 3.4}, {0.5, 4.0}, {0.75, 3.4}, {1.0, 1.0}};
    const double restLength = 40.0;
    anatomy.curves.push_back(straightBetweenTwoBones(m, restLength));
    NarrowBandOptions nb;
    nb.voxelSizeMm = 0.25;
    std::map<int, double> volume;
    for (int percent : {80, 100, 120}) {
        std::vector<Rigid> world(2, Rigid::Identity());
        world[1].translation() = Vec3(restLength * percent / 100.0, 0, 0);
        const PosedCurve curve = poseCurve(anatomy.curves[0], anatomy, world, nullptr);
        EXPECT_NEAR(curve.lengthMm, restLength * percent / 100.0, 1e-9);
        EXPECT_NEAR(curve.radiusScale, std::sqrt(100.0 / percent), 1e-9);
        volume[percent] = muscleVolume(curve, nb);
    }
    EXPECT_NEAR(volume[80] / volume[100], 1.0, 0.02);
    EXPECT_NEAR(volume[120] / volume[100], 1.0, 0.02);
    // The radius really changed: bulging when short.
    EXPECT_GT(volume[100], 0.0);
}

// A muscle-tendon unit between two "bones" (straight, so lengths are exact): the tendon part
// keeps its rest length, the belly takes up the change of length and keeps its volume, and
// the organs get the belly as muscle and the rest as tendon.
TEST(CurveField, BellyTakesUpTheLengthChangeAndKeepsItsVolume) {
    Anatomy anatomy;
    AnatomyCurve unit;
    unit.name = "unit";
    unit.kind = CurveKind::Tendon;
    unit.radiusMm = 1.0;
    unit.bellyRadiusMm = 5.0;
    unit.bellyFraction = 0.5;
    // Forearm-long: a belly's taper is gentle, and the capsules' union is then its volume.
    const double restLength = 300.0;
    anatomy.curves.push_back(straightBetweenTwoBones(unit, restLength));
    NarrowBandOptions nb;
    nb.voxelSizeMm = 0.25;
    std::map<int, double> bellyVolume;
    for (int percent : {85, 100, 110}) {
        std::vector<Rigid> world(2, Rigid::Identity());
        const double length = restLength * percent / 100.0;
        world[1].translation() = Vec3(length, 0, 0);
        const PosedCurve curve = poseCurve(anatomy.curves[0], anatomy, world, nullptr);
        ASSERT_GT(curve.bellyEnd, 0u);
        ASSERT_LT(curve.bellyEnd + 1, curve.points.size());
        const double tendonLength = restLength * (1 - unit.bellyFraction);
        EXPECT_NEAR(curve.bellyLengthMm, length - tendonLength, 1e-9) << percent;
        // The junction is the first curve point at or beyond the belly's length (1 mm steps).
        const double junction = curve.points[curve.bellyEnd].x();
        EXPECT_GE(junction, curve.bellyLengthMm - 1e-9) << percent;
        EXPECT_LE(junction, curve.bellyLengthMm + 1.0 + 1e-9) << percent;
        const double scale = std::sqrt(unit.bellyFraction * restLength / curve.bellyLengthMm);
        EXPECT_NEAR(curve.radiusScale, scale, 1e-9) << percent;
        double widest = 0;
        for (size_t i = 0; i <= curve.bellyEnd; ++i)
            widest = std::max(widest, curve.radii[i]);
        EXPECT_NEAR(widest, 5.0 * scale, 0.05) << percent;
        for (size_t i = curve.bellyEnd; i < curve.points.size(); ++i)
            EXPECT_EQ(curve.radii[i], 1.0) << percent;
        const PosedCurve belly = curvePiece(curve, 0, curve.bellyEnd);
        const PosedCurve tendon = curvePiece(curve, curve.bellyEnd, curve.points.size() - 1);
        EXPECT_NEAR(belly.lengthMm + tendon.lengthMm, length, 1e-9);
        EXPECT_NEAR(tendon.lengthMm, length - junction, 1e-9);
        bellyVolume[percent] = muscleVolume(belly, nb);
    }
    // Within the junction's 1 mm steps (the belly's last millimetre is tendon-thin).
    EXPECT_NEAR(bellyVolume[85] / bellyVolume[100], 1.0, 0.02);
    EXPECT_NEAR(bellyVolume[110] / bellyVolume[100], 1.0, 0.02);
    EXPECT_GT(bellyVolume[100], 0.4 * kPiForTests * 25.0 * 150.0); // a belly, not a tendon
}

TEST(AnatomyFile, DescriptionRoundTripsThroughJson) {
    AnatomyDescription a = builtinPrepared().anatomy;
    // One muscle-tendon unit, so that a belly goes through the file too.
    for (AnatomyCurve& c : a.curves)
        if (c.kind == CurveKind::Tendon && c.bellyRadiusMm == 0) {
            c.bellyRadiusMm = 4.5;
            c.bellyFraction = 0.3;
            break;
        }
    const std::string path = test::scratchDir("anatomy_roundtrip") + "/anatomy.json";
    writeAnatomyFile(a, path);
    const AnatomyDescription b = readAnatomyFile(path);
    ASSERT_EQ(a.curves.size(), b.curves.size());
    for (size_t i = 0; i < a.curves.size(); ++i) {
        EXPECT_EQ(a.curves[i].name, b.curves[i].name);
        EXPECT_EQ(a.curves[i].kind, b.curves[i].kind);
        ASSERT_EQ(a.curves[i].path.size(), b.curves[i].path.size());
        for (size_t k = 0; k < a.curves[i].path.size(); ++k) {
            EXPECT_EQ(a.curves[i].path[k].boneName, b.curves[i].path[k].boneName);
            EXPECT_LT((a.curves[i].path[k].position - b.curves[i].path[k].position).norm(), 1e-9);
            EXPECT_EQ(a.curves[i].path[k].pulley, b.curves[i].path[k].pulley);
        }
        EXPECT_EQ(a.curves[i].radiusAt(0.5), b.curves[i].radiusAt(0.5));
        EXPECT_EQ(a.curves[i].bellyRadiusMm, b.curves[i].bellyRadiusMm);
        EXPECT_EQ(a.curves[i].bellyFraction, b.curves[i].bellyFraction);
    }
    EXPECT_EQ(std::count_if(b.curves.begin(), b.curves.end(),
                            [](const AnatomyCurve& c) { return c.hasBelly(); }),
              1);
}

TEST(AnatomyFile, BadInputIsOneLineNamingTheKey) {
    const std::string dir = test::scratchDir("anatomy_bad");
    auto expectError = [&](const std::string& text, const std::string& needle) {
        const std::string path = dir + "/bad.json";
        { std::ofstream(path) << text; }
        try {
            const AnatomyDescription d = readAnatomyFile(path);
            bindAnatomy(d, builtinPrepared().rig, path);
            ADD_FAILURE() << "accepted: " << text;
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find(needle), std::string::npos) << what;
            EXPECT_EQ(what.find('\n'), std::string::npos) << what;
            EXPECT_EQ(what.rfind(path, 0), 0u) << what;
        }
    };
    const std::string head = R"({"format": "handvdb-anatomy", "version": 1, )";
    expectError(head + R"("tendons": [{"name": "t", "radius_mm": -1, "path": []}]})", "radius_mm");
    expectError(
        head +
            R"("tendons": [{"name": "t", "radius_mm": 1, "path": [{"bone": "nope", "pos_mm": [0,0,0]}, {"bone": "2mc", "pos_mm": [0,0,0]}]}]})",
        "unknown bone 'nope'");
    expectError(
        head +
            R"("tendons": [{"name": "t", "radius_mm": 1, "path": [{"bone": "2mc", "pos_mm": [0,0,0]}]}]})",
        "at least two control points");
    expectError(
        head +
            R"("tendons": [{"name": "t", "radius_mm": 1, "path": [{"bone": "2mc", "pos_mm": [0,0,0]}, {"wrap": "w"}, {"bone": "2mc", "pos_mm": [1,0,0]}]}]})",
        "unknown wrap 'w'");
    expectError(
        head +
            R"("muscles": [{"name": "m", "radius_profile_mm": [[0, 1], [0.5, 2]], "path": []}]})",
        "radius_profile_mm");
    expectError(head + R"("tendons": [{"name": "t", "radius_mm": "thick", "path": []}]})",
                "expected a number");
    expectError(
        head +
            R"("tendons": [{"name": "t", "radius_mm": 1, "belly": {"radius_mm": 5, "fraction": 1.5}, "path": []}]})",
        "belly.fraction: must be in (0, 1)");
    expectError(
        head +
            R"("tendons": [{"name": "t", "radius_mm": 2, "belly": {"radius_mm": 1, "fraction": 0.5}, "path": []}]})",
        "belly.radius_mm");
    expectError(
        head +
            R"("tendons": [{"name": "t", "radius_mm": 1, "belly": {"radius_mm": 5}, "path": []}]})",
        "fraction");
    expectError(R"({"format": "something else", "version": 1})", "not a handvdb anatomy");
}

TEST(DefaultAnatomy, HasTheFlexorsExtensorsAndIntrinsicMusclesOnTheRightSides) {
    const Rig& rig = builtinPrepared().rig;
    std::map<std::string, const AnatomyCurve*> byName;
    for (const AnatomyCurve& c : rig.anatomy.curves)
        byName[c.name] = &c;
    for (const char* name : {"FDP2", "FDP5", "FDS3_radial", "FDS3_ulnar",  "EDC4", "FPL",  "EPL",
                             "LU1",  "LU4",  "DI1",         "DI4",         "PI1",  "PI3",  "APB",
                             "FPB",  "OP",   "ADP",         "ADP_oblique", "ADM",  "FDMB", "ODM"})
        EXPECT_TRUE(byName.count(name)) << name;
    for (int d = 2; d <= 5; ++d) {
        const AnatomyCurve& fdp = *byName.at("FDP" + std::to_string(d));
        EXPECT_EQ(fdp.kind, CurveKind::Tendon);
        std::vector<std::string> pulleys;
        for (const PathElement& e : fdp.path) {
            if (e.isWrap) continue; // no bone (e.bone is -1)
            if (!e.pulley.empty()) pulleys.push_back(e.pulley);
            // Phalanx and metacarpal points of the flexor lie palmar of their bone's axis (+y),
            // the extensor's dorsal (-y).
            const RigBone& b = rig.bones[size_t(e.bone)];
            if (b.kind == BoneKind::Phalanx || b.kind == BoneKind::Metacarpal) {
                EXPECT_GT(e.position.y(), b.boundsBone.center().y()) << fdp.name;
            }
        }
        EXPECT_EQ(pulleys, (std::vector<std::string>{"A1", "A2", "A3", "A4", "A5"}));
        for (const PathElement& e : byName.at("EDC" + std::to_string(d))->path) {
            if (e.isWrap) continue;
            const RigBone& b = rig.bones[size_t(e.bone)];
            if (b.kind == BoneKind::Phalanx || b.kind == BoneKind::Metacarpal) {
                EXPECT_LT(e.position.y(), b.boundsBone.center().y());
            }
        }
        EXPECT_GT(fdp.restLengthMm, 100.0);
    }
    EXPECT_EQ(byName.at("DI1")->kind, CurveKind::Muscle);
}

TEST(DefaultAnatomy, CommittedSampleMatchesTheGenerator) {
    const std::string path = std::string(HANDVDB_SOURCE_DIR) + "/samples/default_hand/anatomy.json";
    const AnatomyDescription committed = readAnatomyFile(path);
    const AnatomyDescription& generated = builtinPrepared().anatomy;
    // The sample was written by the Release build (GCC). The sanitizer build (clang) rounds
    // differently, so the greedy HRBF centre selection of a few bones may pick another vertex and
    // move the points placed on them: measured 0.024 mm (index flexors) and 0.12 mm (APL).
    const double sampleToleranceMm = test::sanitizedRun() ? 0.25 : 1e-6;
    ASSERT_EQ(committed.curves.size(), generated.curves.size())
        << "regenerate with: handvdb prepare --anatomy-out samples/default_hand/anatomy.json --out "
           "rig.json";
    for (size_t i = 0; i < committed.curves.size(); ++i) {
        EXPECT_EQ(committed.curves[i].name, generated.curves[i].name);
        ASSERT_EQ(committed.curves[i].path.size(), generated.curves[i].path.size());
        for (size_t k = 0; k < committed.curves[i].path.size(); ++k)
            EXPECT_LT((committed.curves[i].path[k].position - generated.curves[i].path[k].position)
                          .norm(),
                      sampleToleranceMm)
                << committed.curves[i].name;
    }
}

TEST(RigFile, AnatomyRoundTripsThroughRigJson) {
    const Rig& rig = builtinPrepared().rig;
    const std::string path = test::scratchDir("rig_anatomy") + "/rig.json";
    writeRigFile(rig, path);
    const Rig back = readRigFile(path);
    ASSERT_EQ(back.anatomy.curves.size(), rig.anatomy.curves.size());
    ASSERT_EQ(back.anatomy.wraps.size(), rig.anatomy.wraps.size());
    for (size_t i = 0; i < rig.anatomy.curves.size(); ++i) {
        const AnatomyCurve &a = rig.anatomy.curves[i], &b = back.anatomy.curves[i];
        EXPECT_EQ(a.name, b.name);
        EXPECT_NEAR(a.restLengthMm, b.restLengthMm, 1e-9);
        ASSERT_EQ(a.path.size(), b.path.size());
        for (size_t k = 0; k < a.path.size(); ++k) {
            EXPECT_EQ(a.path[k].bone, b.path[k].bone);
            EXPECT_LT((a.path[k].position - b.path[k].position).norm(), 1e-9);
        }
    }
}

namespace {

// No tendon point lies inside a bone (beyond a tolerance) in the pose.
void expectTendonsClearOfBones(const Rig& rig, const Pose& pose, const std::string& what) {
    const std::vector<Rigid> world = worldFromBone(rig, pose);
    const OrganField bones = boneField(rig, world);
    const std::vector<PosedCurve> curves = poseAnatomy(rig.anatomy, world, &bones);
    for (size_t i = 0; i < curves.size(); ++i) {
        if (rig.anatomy.curves[i].kind != CurveKind::Tendon) continue;
        const PosedCurve& c = curves[i];
        // A muscle-tendon unit's belly is muscle: like the muscles it may stay pressed against a
        // bone it lies on (MyoHand's ECRB by 0.26 mm at the elbow), its tendon may not.
        double tendonPenetration = 0, bellyPenetration = 0;
        for (size_t k = 0; k < c.points.size(); ++k) {
            const double depth = c.radii[k] - bones.value(c.points[k]);
            double& worst = k < c.bellyEnd ? bellyPenetration : tendonPenetration;
            worst = std::max(worst, depth);
        }
        EXPECT_LT(tendonPenetration, 0.1) << what << ": " << rig.anatomy.curves[i].name;
        EXPECT_LT(bellyPenetration, 0.5) << what << ": " << rig.anatomy.curves[i].name;
        // The curve's centre line is outside every bone.
        for (const Vec3& p : c.points)
            ASSERT_GT(bones.value(p), 0.0) << what << ": " << rig.anatomy.curves[i].name;
    }
}

// An organ's surface must not depend on how far its primitives' boxes reach (the sampling
// margin): the skin's copy of the internal structure uses wider boxes than the sampled organs.
void expectSurfacesIndependentOfMargin(const Rig& rig, const Pose& pose, const std::string& what) {
    const std::vector<Rigid> world = worldFromBone(rig, pose);
    const auto narrow = internalOrganFields(rig, world, 4.0);
    const auto wide = internalOrganFields(rig, world, 23.0);
    ASSERT_EQ(narrow.size(), wide.size()) << what;
    for (size_t o = 0; o < narrow.size(); ++o) {
        const std::vector<Vec3>& points = narrow[o].second.surfacePoints();
        ASSERT_FALSE(points.empty()) << what << " " << narrow[o].first;
        double worst = 0;
        for (const Vec3& p : points)
            worst = std::max(worst, std::abs(narrow[o].second.value(p) - wide[o].second.value(p)));
        EXPECT_LT(worst, 1e-6) << what << " " << narrow[o].first << ": mm";
    }
}

} // namespace

TEST(DefaultAnatomy, TendonsStayOutOfTheBonesAtRestAndInAFist) {
    const Rig& rig = builtinPrepared().rig;
    expectTendonsClearOfBones(rig, restPose(rig), "rest");
    expectTendonsClearOfBones(rig, fistPose(rig), "fist");
}

TEST(DefaultAnatomy, OrganSurfacesDoNotDependOnTheSamplingMargin) {
    const Rig& rig = builtinPrepared().rig;
    expectSurfacesIndependentOfMargin(rig, restPose(rig), "rest");
    expectSurfacesIndependentOfMargin(rig, fistPose(rig), "fist");
}

TEST(DefaultAnatomy, TendonAndMuscleGridsAreValidLevelSets) {
    const Rig& rig = builtinPrepared().rig;
    const auto organs = organFields(rig, fistPose(rig), 4.0);
    ASSERT_EQ(organs.size(), 3u);
    EXPECT_EQ(organs[1].first, "tendon");
    EXPECT_EQ(organs[2].first, "muscle");
    NarrowBandOptions nb;
    nb.voxelSizeMm = 0.5;
    for (size_t i = 1; i < organs.size(); ++i) {
        auto grid = sampleNarrowBand(organs[i].second, organs[i].second.surfacePoints(),
                                     organs[i].first, nb);
        EXPECT_EQ(levelSetProblems(*grid, 8), "") << organs[i].first;
        EXPECT_GT(grid->activeVoxelCount(), 10000) << organs[i].first;
        // Check 9 (Eikonal) flags a few voxels where curves touch (issue 2's open point).
        EXPECT_LT(double(eikonalViolations(*grid)), 5e-4 * double(grid->activeVoxelCount()))
            << organs[i].first;
    }
}

namespace {

// MyoHand's bones with its tendons imported, prepared once per process for the tests below.
const PreparedRig& myohandPrepared(const std::string& dir) {
    static const PreparedRig prepared = [&] {
        PrepareOptions options;
        options.skeleton = dir + "/bones.obj";
        options.myohandTendons = dir + "/tendons.json";
        return prepareRig(options);
    }();
    return prepared;
}

} // namespace

TEST(MyoHandTendons, ImportsEveryPathAndWrapOntoTheRealBones) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const PreparedRig& prepared = myohandPrepared(dir);
    const Anatomy& anatomy = prepared.rig.anatomy;
    EXPECT_EQ(anatomy.curves.size(), 39u);
    EXPECT_EQ(anatomy.wraps.size(), 30u);
    size_t muscles = 0;
    for (const AnatomyCurve& c : anatomy.curves) {
        muscles += c.kind == CurveKind::Muscle;
        EXPECT_GT(c.restLengthMm, 10.0) << c.name;
    }
    EXPECT_EQ(muscles, 15u); // RI2-5, LU_RB2-5, UI_UB2-5, OP, PT, PQ
    // Cylinder axes are unit vectors turned by the quaternions.
    for (const WrapObject& w : prepared.anatomy.wraps)
        EXPECT_NEAR(w.axis.norm(), 1.0, 1e-9);
    expectTendonsClearOfBones(prepared.rig, restPose(prepared.rig), "MyoHand rest");
    expectTendonsClearOfBones(prepared.rig, fistPose(prepared.rig), "MyoHand fist");
    expectSurfacesIndependentOfMargin(prepared.rig, restPose(prepared.rig), "MyoHand rest");
    expectSurfacesIndependentOfMargin(prepared.rig, fistPose(prepared.rig), "MyoHand fist");
}

// The model ends at the elbow: MyoHand's paths from the humerus (not in bones.obj) start where
// their rest path (through the wraps) crosses the elbow's level, y = 0 in the data's frame,
// instead of up to 41 mm past it, where the skin wrapped them in a tongue
// (docs/anatomy-format.md, "MyoHand import"). Distal of the elbow the data's points are kept.
TEST(MyoHandTendons, PathsFromTheHumerusStartAtTheElbow) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const AnatomyDescription imported = readMyoHandTendons(dir + "/tendons.json");
    std::ifstream in(dir + "/tendons.json");
    const nlohmann::json raw = nlohmann::json::parse(in);
    ASSERT_EQ(raw["tendons"].size(), imported.curves.size());
    auto wrapNamed = [&](const std::string& name) {
        for (const WrapObject& w : imported.wraps)
            if (w.name == name) return w;
        ADD_FAILURE() << "no wrap " << name;
        return WrapObject{};
    };
    auto positionOf = [](const nlohmann::json& e) {
        return Vec3(e["pos_mm"][0].get<double>(), e["pos_mm"][1].get<double>(),
                    e["pos_mm"][2].get<double>());
    };
    size_t cut = 0;
    for (size_t i = 0; i < imported.curves.size(); ++i) {
        const AnatomyCurve& c = imported.curves[i];
        const nlohmann::json& given = raw["tendons"][i]["path"];
        std::vector<Vec3> kept;
        for (const PathElement& e : c.path)
            if (!e.isWrap) kept.push_back(e.position);
        ASSERT_GE(kept.size(), 2u) << c.name;
        for (const Vec3& p : kept)
            EXPECT_LE(p.y(), 1e-9) << c.name << ": a control point past the elbow";
        if (positionOf(given[0]).y() <= 0) {
            EXPECT_EQ(c.path.size(), given.size()) << c.name << " starts distal of the elbow";
            continue;
        }
        ++cut;
        // The data's elements from its first point distal of the elbow on are all kept.
        size_t firstDistal = 0;
        while (given[firstDistal].contains("wrap") || positionOf(given[firstDistal]).y() > 0)
            ++firstDistal;
        const size_t tail = given.size() - firstDistal;
        ASSERT_GT(c.path.size(), tail) << c.name;
        for (size_t k = 0; k < tail; ++k) {
            const nlohmann::json& g = given[firstDistal + k];
            const PathElement& e = c.path[c.path.size() - tail + k];
            ASSERT_EQ(e.isWrap, g.contains("wrap")) << c.name;
            if (!e.isWrap) {
                EXPECT_EQ(e.position, positionOf(g)) << c.name;
            }
        }
        // The new start lies at y = 0 on the rest path into that point: straight lines and the
        // arcs of the wraps between it and the last point past the elbow.
        size_t lastPast = firstDistal - 1;
        while (given[lastPast].contains("wrap"))
            --lastPast;
        std::vector<Vec3> route{positionOf(given[lastPast])};
        const Vec3 into = positionOf(given[firstDistal]);
        for (size_t k = lastPast + 1; k < firstDistal; ++k)
            for (const Vec3& q : wrapPath(wrapNamed(given[k]["wrap"]), route.back(), into,
                                          2.0 * CurvePathOptions{}.stepMm))
                route.push_back(q);
        route.push_back(into);
        const Vec3 start = c.path.front().position;
        EXPECT_NEAR(start.y(), 0.0, 1e-9) << c.name;
        double offRouteMm = 1e9;
        for (size_t k = 1; k < route.size(); ++k) {
            const Vec3 d = route[k] - route[k - 1];
            const double t = std::clamp((start - route[k - 1]).dot(d) / d.squaredNorm(), 0.0, 1.0);
            offRouteMm = std::min(offRouteMm, (route[k - 1] + t * d - start).norm());
        }
        EXPECT_LT(offRouteMm, 1e-6) << c.name;
    }
    // ECRL, ECRB, ECU, EDC2-5, EDM from the lateral epicondyle and its ridge; FCR, FCU, PL, PT,
    // FDS4-5 from the medial one.
    EXPECT_EQ(cut, 14u);
    // Posed, no tendon or muscle reaches past the elbow by more than its start's rounding.
    const PreparedRig& prepared = myohandPrepared(dir);
    const std::vector<Rigid> rest = worldFromBone(prepared.rig, restPose(prepared.rig));
    const OrganField bones = boneField(prepared.rig, rest);
    for (const PosedCurve& posed : poseAnatomy(prepared.rig.anatomy, rest, &bones))
        for (const Vec3& p : posed.points)
            EXPECT_LE(p.y(), 0.5);
}

// With forearm bellies (prepare --forearm-bellies) every extrinsic muscle is a muscle-tendon
// unit: its belly ends in the forearm, stays clear of the bones, and in a fist the flexors'
// bellies shorten and thicken while the extensors' lengthen and thin.
TEST(MyoHandTendons, ForearmBelliesEndInTheForearmAndBulgeInAFist) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    PrepareOptions options;
    options.skeleton = dir + "/bones.obj";
    options.myohandTendons = dir + "/tendons.json";
    options.myohandForearmBellies = true;
    const PreparedRig prepared = prepareRig(options);
    const Rig& rig = prepared.rig;
    size_t bellies = 0;
    for (const AnatomyCurve& c : rig.anatomy.curves)
        bellies += c.hasBelly();
    EXPECT_EQ(bellies, 24u); // FDS, FDP, EDC (4 each), EDM, EIP, the thumb's 4, the wrist's 6
    expectTendonsClearOfBones(rig, restPose(rig), "MyoHand bellies rest");
    expectTendonsClearOfBones(rig, fistPose(rig), "MyoHand bellies fist");
    const std::vector<Rigid> rest = worldFromBone(rig, restPose(rig));
    const std::vector<Rigid> fist = worldFromBone(rig, fistPose(rig));
    const OrganField restBones = boneField(rig, rest), fistBones = boneField(rig, fist);
    const std::vector<PosedCurve> atRest = poseAnatomy(rig.anatomy, rest, &restBones);
    const std::vector<PosedCurve> inFist = poseAnatomy(rig.anatomy, fist, &fistBones);
    for (size_t i = 0; i < rig.anatomy.curves.size(); ++i) {
        const AnatomyCurve& c = rig.anatomy.curves[i];
        if (!c.hasBelly()) continue;
        // Junctions between the elbow (y = 0) and the wrist (y = -235 mm), proximal of the hand.
        const double junctionY = atRest[i].points[atRest[i].bellyEnd].y();
        EXPECT_LT(junctionY, -60.0) << c.name;
        EXPECT_GT(junctionY, -230.0) << c.name;
        EXPECT_NEAR(atRest[i].radiusScale, 1.0, 1e-3) << c.name; // pushed off the bones alike
        if (c.name.rfind("FDP", 0) == 0 || c.name.rfind("FDS", 0) == 0) {
            EXPECT_GT(inFist[i].radiusScale, 1.02) << c.name;
        }
        if (c.name.rfind("EDC", 0) == 0) {
            EXPECT_LT(inFist[i].radiusScale, 0.99) << c.name;
        }
    }
    // The bellies are muscle: a valid level set, much more of it than without them.
    const auto organs = organFields(rig, fistPose(rig), 4.0);
    ASSERT_EQ(organs.size(), 3u);
    NarrowBandOptions nb;
    nb.voxelSizeMm = 1.0;
    const auto muscle =
        sampleNarrowBand(organs[2].second, organs[2].second.surfacePoints(), "muscle", nb);
    EXPECT_EQ(levelSetProblems(*muscle, 8), "");
    const auto without = organFields(myohandPrepared(dir).rig, fistPose(rig), 4.0);
    const auto plain =
        sampleNarrowBand(without[2].second, without[2].second.surfacePoints(), "muscle", nb);
    EXPECT_GT(levelSetVolume(*muscle), 3.0 * levelSetVolume(*plain));
}

TEST(AnatomyCli, PrepareWithMyoHandTendonsThenSampleWritesAllThreeGrids) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const std::string out = test::scratchDir("anatomy_cli");
    const std::string cli = test::cliPath();
    ASSERT_EQ(std::system((cli + " prepare --skeleton " + dir + "/bones.obj --myohand-tendons " +
                           dir + "/tendons.json --out " + out + "/rig.json > " + out + "/log.txt")
                              .c_str()),
              0);
    ASSERT_EQ(std::system((cli + " sample --rig " + out + "/rig.json --voxel 2 --out " + out +
                           "/hand.vdb >> " + out + "/log.txt")
                              .c_str()),
              0);
    openvdb::initialize();
    openvdb::io::File file(out + "/hand.vdb");
    file.open();
    std::vector<std::string> names;
    for (auto it = file.beginName(); it != file.endName(); ++it)
        names.push_back(*it);
    file.close();
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"bone", "muscle", "tendon"}));
    // --anatomy and --myohand-tendons exclude each other, --forearm-bellies needs
    // --myohand-tendons: one line, non-zero exit, no output.
    for (const std::string args :
         {" prepare --anatomy none --myohand-tendons x.json", " prepare --forearm-bellies"}) {
        EXPECT_NE(
            std::system((cli + args + " --out " + out + "/r2.json 2> " + out + "/err.txt").c_str()),
            0)
            << args;
        EXPECT_EQ(test::lineCount(test::slurp(out + "/err.txt")), 1u) << args;
        EXPECT_FALSE(std::filesystem::exists(out + "/r2.json")) << args;
    }
}

namespace {

// Fraction of the tendon grid's inside voxels that lie more than 0.5 mm inside a bone.
double tendonVoxelsDeepInBone(const Rig& rig, const Pose& pose, double voxelMm) {
    const auto organs = organFields(rig, pose, 4.0);
    const OrganField* bone = nullptr;
    const OrganField* tendon = nullptr;
    for (const auto& [name, field] : organs) {
        if (name == "bone") bone = &field;
        if (name == "tendon") tendon = &field;
    }
    EXPECT_TRUE(bone && tendon);
    if (!bone || !tendon) return 1.0;
    NarrowBandOptions nb;
    nb.voxelSizeMm = voxelMm;
    auto grid = sampleNarrowBand(*tendon, tendon->surfacePoints(), "tendon", nb);
    size_t inside = 0, deep = 0;
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        if (!(*it < 0)) continue;
        ++inside;
        const openvdb::Vec3d p = grid->indexToWorld(it.getCoord());
        deep += bone->value(Vec3(p.x(), p.y(), p.z())) < -0.5;
    }
    EXPECT_GT(inside, 1000u);
    return inside ? double(deep) / double(inside) : 1.0;
}

} // namespace

TEST(DefaultAnatomy, FewerThanOnePercentOfTendonVoxelsAreDeepInBone) {
    const Rig& rig = builtinPrepared().rig;
    const double voxelMm = test::sanitizedVoxel(0.5, 1.0);
    EXPECT_LT(tendonVoxelsDeepInBone(rig, restPose(rig), voxelMm), 0.01);
    EXPECT_LT(tendonVoxelsDeepInBone(rig, fistPose(rig), voxelMm), 0.01);
}

TEST(MyoHandTendons, FewerThanOnePercentOfTendonVoxelsAreDeepInBone) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandPrepared(dir).rig;
    // 1 mm voxels keep this test short; the tendons from the elbow make MyoHand's grid large.
    const double voxelMm = test::sanitizedVoxel(1.0, 2.0);
    EXPECT_LT(tendonVoxelsDeepInBone(rig, restPose(rig), voxelMm), 0.01);
    EXPECT_LT(tendonVoxelsDeepInBone(rig, fistPose(rig), voxelMm), 0.01);
}

TEST(DefaultAnatomy, TendonsFollowTheirBonesAndFlexorsShortenInFlexion) {
    const Rig& rig = builtinPrepared().rig;
    Pose flexed = restPose(rig);
    const int pp = rig.find("2proxph"), mp = rig.find("2midph"), dp = rig.find("2distph");
    ASSERT_TRUE(pp >= 0 && mp >= 0 && dp >= 0);
    for (int b : {pp, mp, dp})
        flexed.angles[size_t(b)].flexDeg = 60;
    std::map<std::string, double> restLength, flexedLength;
    for (const Pose* pose : {&flexed}) {
        const std::vector<Rigid> world = worldFromBone(rig, *pose);
        const OrganField bones = boneField(rig, world);
        const std::vector<PosedCurve> curves = poseAnatomy(rig.anatomy, world, &bones);
        for (size_t i = 0; i < curves.size(); ++i) {
            const AnatomyCurve& c = rig.anatomy.curves[i];
            restLength[c.name] = c.restLengthMm;
            flexedLength[c.name] = curves[i].lengthMm;
            if (c.name != "FDP2") continue;
            // The insertion moved with the distal phalanx (within the push clearance).
            const PathElement& last = c.path.back();
            ASSERT_EQ(last.bone, dp);
            const Vec3 insertion = world[size_t(dp)] * last.position;
            EXPECT_LT((curves[i].points.back() - insertion).norm(), c.radiusMm + 0.5);
            const Vec3 restInsertion = rig.bones[size_t(dp)].worldFromBoneRest() * last.position;
            EXPECT_GT((insertion - restInsertion).norm(), 10.0); // the fingertip really moved
        }
    }
    // Flexing the finger shortens its flexors (they lengthen on extension) and stretches its
    // extensor; the other fingers' tendons do not change.
    EXPECT_LT(flexedLength["FDP2"], restLength["FDP2"] - 5.0);
    EXPECT_LT(flexedLength["FDS2_radial"], restLength["FDS2_radial"] - 3.0);
    EXPECT_GT(flexedLength["EDC2"], restLength["EDC2"] + 5.0);
    EXPECT_NEAR(flexedLength["FDP4"], restLength["FDP4"], 0.05);
    // At rest every muscle has its rest length, so its radius scale is exactly 1.
    const std::vector<Rigid> rest = worldFromBone(rig, restPose(rig));
    const OrganField bones = boneField(rig, rest);
    const std::vector<PosedCurve> atRest = poseAnatomy(rig.anatomy, rest, &bones);
    for (const PosedCurve& c : atRest)
        EXPECT_NEAR(c.radiusScale, 1.0, 1e-9);
}

// The built-in anatomy starts the extrinsic tendons at most 80 mm up the forearm. On a skeleton
// with a whole forearm (MyoHand's bones without their tendons) the rest is bare bone, and the skin
// there wraps the radius and the ulna separately (a window between them: Euler characteristic 0
// at rest, docs/skin.md "Known limits"), so prepare says so. The built-in hand's short forearm,
// and MyoHand's bones with their own tendons, get no warning.
TEST(DefaultAnatomy, PrepareWarnsWhenItLeavesTheForearmBare) {
    PrepareOptions builtin;
    builtin.skin = "builtin";
    const PreparedRig hand = prepareRig(builtin);
    EXPECT_TRUE(hand.warnings.empty());
    EXPECT_LT(defaultAnatomyBareForearmMm(hand.rig), 30.0);
    HANDVDB_REQUIRE_MYOHAND(dir);
    if (test::sanitizedRun()) GTEST_SKIP() << "MyoHand's skin rig: Release suite only";
    PrepareOptions bones = builtin;
    bones.skeleton = dir + "/bones.obj";
    const PreparedRig bare = prepareRig(bones);
    ASSERT_EQ(bare.warnings.size(), 1u);
    EXPECT_NE(bare.warnings[0].find("mm of this forearm without tendons or muscles"),
              std::string::npos);
    // MyoHand's ulna is 266 mm long; the tendons start within 80 mm of the capitate (203 bare).
    EXPECT_GT(defaultAnatomyBareForearmMm(bare.rig), 150.0);
    PrepareOptions withTendons = bones;
    withTendons.myohandTendons = dir + "/tendons.json";
    EXPECT_TRUE(prepareRig(withTendons).warnings.empty());
}

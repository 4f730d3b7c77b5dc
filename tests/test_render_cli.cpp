// render --rig and validate on real rigs: the built-in hand (always) and MyoHand (when present).
// Images are small and voxels coarse (1 mm) so that these stay quick on two shared cores.
#include "TestUtil.h"

#include "core/Error.h"
#include "io/PngIo.h"
#include "io/RigFile.h"
#include "io/SkeletonObj.h"
#include "organs/BoneField.h"
#include "pipeline/HandBounds.h"
#include "pipeline/OrganFields.h"
#include "render/Camera.h"
#include "render/Renderer.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace handvdb {
namespace {

const Rig& builtInRig() {
    static const Rig rig = buildRig(buildDefaultHandSkeleton());
    return rig;
}

/// rig.json of the built-in hand in a scratch folder (written once per test process).
std::string builtInRigFile() {
    static const std::string path = [] {
        const std::string dir = test::scratchDir("render_rig");
        writeRigFile(builtInRig(), dir + "/rig.json");
        return dir + "/rig.json";
    }();
    return path;
}

RenderOptions silhouetteOptions() {
    RenderOptions o;
    o.aoSamples = 0;
    o.shadows = false;
    return o;
}

TEST(RenderRigOrgans, BuiltInHandHasBoneAndSelectionNamesWhatExists) {
    const Rig& rig = builtInRig();
    const auto organs = organFields(rig, restPose(rig));
    ASSERT_EQ(organs.size(), 1u);
    EXPECT_EQ(organs[0].first, "bone");
    EXPECT_EQ(organs[0].second.primitives().size(), rig.bones.size());
    EXPECT_EQ(selectOrgans(organs, {}, "render").size(), 1u);
    EXPECT_EQ(selectOrgans(organs, {"bone", "bone"}, "render").size(), 1u);
    try {
        selectOrgans(organs, {"bone", "tendonz"}, "render");
        FAIL() << "no error for an unknown organ";
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("tendonz"), std::string::npos) << msg;
        EXPECT_NE(msg.find("bone"), std::string::npos) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
}

TEST(RenderRigOrgans, HandFrameKeepsAllHandBonesAndOnlyTheWristEndOfTheForearm) {
    const Rig& rig = builtInRig();
    const auto world = worldFromBone(rig, restPose(rig));
    const Aabb all = handViewBounds(rig, world, "all");
    const Aabb hand = handViewBounds(rig, world, "hand", 30.0);
    ASSERT_FALSE(hand.empty());
    EXPECT_TRUE(all.contains(hand.lo) && all.contains(hand.hi));
    // Fingers point -Y: the wrist side is +Y. The box reaches past the hand bones into the
    // forearm, but by no more than the 30 mm asked for (a few mm of slack: the hand axis is not
    // exactly -Y).
    ASSERT_GT(-rig.hand.distal.normalized().y(), 0.95);
    double handBonesMaxY = -1e300;
    for (size_t i = 0; i < rig.bones.size(); ++i)
        for (const Vec3& c : rig.bones[i].hrbf.centres()) {
            const Vec3 p = world[i] * c;
            if (rig.bones[i].kind == BoneKind::Forearm) continue;
            EXPECT_TRUE(hand.dilated(1e-9).contains(p)) << rig.bones[i].name;
            handBonesMaxY = std::max(handBonesMaxY, p.y());
        }
    EXPECT_GT(hand.hi.y(), handBonesMaxY + 10.0);
    EXPECT_LT(hand.hi.y(), handBonesMaxY + 30.0 + 5.0);
    EXPECT_LE(hand.hi.y(), all.hi.y());
    EXPECT_THROW(handViewBounds(rig, world, "elbow"), Error);
}

TEST(RenderRig, BoneSurfacePointsProjectOntoCoveredPixels) {
    // Every posed bone surface point is either seen or hidden behind another bone: its pixel must
    // be covered (give or take the one-pixel outline).
    const Rig& rig = builtInRig();
    const Pose pose = restPose(rig);
    const auto world = worldFromBone(rig, pose);
    RenderScene scene;
    for (auto& [name, field] : organFields(rig, pose))
        scene.organs.push_back(fieldOrgan(name, field));
    const Camera camera = cameraPreset("palmar", handViewBounds(rig, world), 160, 240);
    const RenderImage image = renderScene(scene, camera, silhouetteOptions());
    const std::vector<Vec3> points = boneSurfacePoints(rig, world);
    size_t inside = 0, onCovered = 0;
    for (const Vec3& p : points) {
        double px, py;
        if (!camera.project(p, px, py) || px < 0 || py < 0 || px >= 160 || py >= 240) continue;
        ++inside;
        // Outline points sit on a pixel edge: a covered pixel within one of it counts.
        bool near = false;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int x = int(px) + dx, y = int(py) + dy;
                near = near || (x >= 0 && y >= 0 && x < 160 && y < 240 && image.covered(x, y));
            }
        onCovered += near;
    }
    ASSERT_GT(inside, points.size() * 9 / 10);
    EXPECT_GT(double(onCovered) / inside, 0.995) << onCovered << " of " << inside;
    size_t covered = 0;
    for (int id : image.organ)
        covered += id >= 0;
    // Thin bones: plenty of background between the fingers.
    EXPECT_GT(covered, image.organ.size() / 20);
    EXPECT_LT(covered, image.organ.size() / 2);
}

TEST(RenderRigCli, RendersBuiltInHandWithPlausibleCoverage) {
    const std::string dir = test::scratchDir("render_rig_cli");
    const std::string out = dir + "/out.txt", err = dir + "/err.txt";
    ASSERT_EQ(test::runCli("render --rig " + builtInRigFile() + " --view palmar --out " + dir +
                               "/palmar.png --width 160 --height 240 --ao 0 --no-shadows --alpha",
                           out, err),
              0)
        << test::slurp(err);
    const PngImage img = readPng(dir + "/palmar.png", 4);
    ASSERT_EQ(img.width, 160);
    ASSERT_EQ(img.height, 240);
    size_t covered = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            covered += img.at(x, y)[3] > 0;
    const double fraction = double(covered) / (160.0 * 240.0);
    EXPECT_GT(fraction, 0.05);
    EXPECT_LT(fraction, 0.5);
    // The thumb (+X) is on the image's right in a palmar view: more bone in the right half of the
    // thumb's rows. Compare columns right and left of the centre over the whole image instead of
    // locating the thumb: the hand's mass is ulnar-heavy, so check the thumb tip's side by the
    // rightmost covered pixel's distance from the centre being larger than the leftmost's.
    int left = 160, right = -1;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            if (img.at(x, y)[3] > 0) left = std::min(left, x), right = std::max(right, x);
    EXPECT_GT(right - 80, 80 - left) << "thumb not on the right in the palmar view";
    EXPECT_NE(test::slurp(out).find("palmar"), std::string::npos);

    // Organs and frames.
    EXPECT_EQ(test::runCli("render --rig " + builtInRigFile() +
                               " --organs bone --frame all --view dorsal"
                               " --out " +
                               dir + "/dorsal.png --width 80 --height 120 --ao 0",
                           out, err),
              0)
        << test::slurp(err);
    EXPECT_TRUE(std::filesystem::exists(dir + "/dorsal.png"));
}

TEST(RenderRigCli, BadOrganMissingRigAndBadFrameAreOneLineErrors) {
    const std::string dir = test::scratchDir("render_rig_errors");
    const std::string out = dir + "/out.txt", err = dir + "/err.txt";
    EXPECT_EQ(test::runCli("render --rig " + builtInRigFile() + " --organs bone,gristle --out " +
                               dir + "/x.png --width 32 --height 32",
                           out, err),
              1);
    std::string msg = test::slurp(err);
    EXPECT_NE(msg.find("gristle"), std::string::npos) << msg;
    EXPECT_NE(msg.find("bone"), std::string::npos) << msg;
    EXPECT_EQ(test::lineCount(msg), 1u) << msg;

    EXPECT_EQ(test::runCli("render --rig " + dir + "/nope.json --out " + dir + "/x.png", out, err),
              1);
    msg = test::slurp(err);
    EXPECT_NE(msg.find("nope.json"), std::string::npos) << msg;
    EXPECT_EQ(test::lineCount(msg), 1u) << msg;

    EXPECT_EQ(
        test::runCli("render --rig " + builtInRigFile() + " --frame elbow --out " + dir + "/x.png",
                     out, err),
        1);
    EXPECT_EQ(test::lineCount(test::slurp(err)), 1u) << test::slurp(err);

    EXPECT_EQ(test::runCli("validate --rig " + dir + "/nope.json --voxel 1 --out-dir " + dir + "/v",
                           out, err),
              1);
    msg = test::slurp(err);
    EXPECT_NE(msg.find("nope.json"), std::string::npos) << msg;
    EXPECT_EQ(test::lineCount(msg), 1u) << msg;

    EXPECT_EQ(test::runCli("validate --rig " + builtInRigFile() +
                               " --organs skin --voxel 1 --out-dir " + dir + "/v",
                           out, err),
              1);
    msg = test::slurp(err);
    EXPECT_NE(msg.find("skin"), std::string::npos) << msg;
    EXPECT_NE(msg.find("bone"), std::string::npos) << msg;
    EXPECT_EQ(test::lineCount(msg), 1u) << msg;

    EXPECT_EQ(test::runCli("validate --rig " + builtInRigFile() +
                               " --views palmar,upside --voxel 1 "
                               "--out-dir " +
                               dir + "/v",
                           out, err),
              1);
    EXPECT_NE(test::slurp(err).find("three-quarter"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir + "/x.png"));
    EXPECT_FALSE(std::filesystem::exists(dir + "/v/validation.json"));
}

/// Runs validate and checks the files and the bone metrics against a voxel of 1 mm.
/// Under the sanitizers the images are a quarter of the pixels (ray marching the bone functions is
/// what costs there), same checks.
void validateAndCheck(const std::string& rigFile, const std::string& dir, double maxMismatch) {
    const std::string out = dir + "/out.txt", err = dir + "/err.txt";
    const int width = test::sanitizedRun() ? 80 : 160, height = 3 * width / 2;
    ASSERT_EQ(test::runCli("validate --rig " + rigFile +
                               " --voxel 1 --views palmar,dorsal --out-dir " + dir + "/v --width " +
                               std::to_string(width) + " --height " + std::to_string(height) +
                               " --ao 0",
                           out, err),
              0)
        << test::slurp(err);
    const nlohmann::json report = nlohmann::json::parse(test::slurp(dir + "/v/validation.json"));
    EXPECT_EQ(report["context"]["voxel_size_mm"].get<double>(), 1.0);
    ASSERT_EQ(report["results"].size(), 2u);
    for (const auto& r : report["results"]) {
        const std::string stem =
            dir + "/v/" + r["organ"].get<std::string>() + "_" + r["view"].get<std::string>();
        EXPECT_EQ(r["organ"], "bone");
        EXPECT_GT(r["covered_both"].get<size_t>(), size_t(width * height / 20)) << r.dump();
        EXPECT_LT(r["silhouette_mismatch_percent_of_union"].get<double>(), maxMismatch) << r.dump();
        EXPECT_LT(r["mean_depth_difference_mm"].get<double>(), 1.0) << r.dump();
        for (const char* kind : {"_mesh.png", "_field.png", "_diff.png"}) {
            const PngImage png = readPng(stem + kind);
            EXPECT_EQ(png.width, width);
            EXPECT_EQ(png.height, height);
        }
    }
    const std::string md = test::slurp(dir + "/v/validation.md");
    EXPECT_NE(md.find("| bone | palmar |"), std::string::npos) << md;
    const std::string table = test::slurp(out);
    EXPECT_NE(table.find("dorsal"), std::string::npos) << table;
    // Atomic writes leave no temporary files behind.
    for (const auto& entry : std::filesystem::directory_iterator(dir + "/v")) {
        const std::string name = entry.path().filename().string();
        EXPECT_TRUE(name.size() > 4 && (name.substr(name.size() - 4) == ".png" ||
                                        name.substr(name.size() - 3) == ".md" ||
                                        name.substr(name.size() - 5) == ".json"))
            << name;
    }
}

TEST(ValidateCli, BuiltInHandBonesMeshMatchesFunction) {
    validateAndCheck(builtInRigFile(), test::scratchDir("validate_builtin"), 2.0);
}

TEST(ValidateCli, MyoHandBonesMeshMatchesFunction) {
    HANDVDB_REQUIRE_MYOHAND(data);
    const std::string dir = test::scratchDir("validate_myohand");
    writeRigFile(buildRig(readSkeleton(data + "/bones.obj")), dir + "/rig.json");
    // Real bones have thinner ends than the built-in ones: the 1 mm grid loses a little more.
    validateAndCheck(dir + "/rig.json", dir, 3.0);
}

} // namespace
} // namespace handvdb

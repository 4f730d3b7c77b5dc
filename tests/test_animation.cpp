// Animation files, interpolation, joint ranges, the animate pipeline and CLI, and the demo.
// Sequences use 2 mm voxels and a few frames so that these stay quick on two shared cores.
#include "TestUtil.h"

#include "animation/Animation.h"
#include "animation/JointLimits.h"
#include "core/Error.h"
#include "io/JsonUtil.h"
#include "io/PngIo.h"
#include "io/RigFile.h"
#include "io/VdbFile.h"
#include "pipeline/Animate.h"
#include "pipeline/Demo.h"
#include "pipeline/OrganFields.h"
#include "pipeline/Prepare.h"
#include "pipeline/ProgressBar.h"
#include "render/ContactSheet.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"
#include "volume/NarrowBandSampler.h"

#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

namespace handvdb {
namespace {

namespace fs = std::filesystem;

/// rig.json of the built-in hand in a scratch folder (written once per test process); every test
/// reads it back so that library and CLI runs use the very same rig.
const Rig& rig() {
    static const Rig r = readRigFile(test::builtinRigFile());
    return r;
}

std::string writeJson(const std::string& path, const nlohmann::json& doc) {
    std::ofstream(path) << doc.dump(2);
    return path;
}

std::set<std::string> filesIn(const std::string& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) names.insert(fs::relative(e.path(), dir).string());
    return names;
}

/// A four-frame index wave within the ranges: 0, +12, -6, 0 degrees of MCP abduction.
nlohmann::json smallWave() {
    return nlohmann::json::parse(R"({"interpolation": "linear", "keyframes": [
        {"frame": 1, "pose": {}},
        {"frame": 2, "pose": {"2proxph": {"abd": 12}}},
        {"frame": 3, "pose": {"2proxph": {"abd": -6}}},
        {"frame": 4, "pose": {}}]})");
}

int boneIndex(const std::string& name) {
    const int b = rig().find(name);
    EXPECT_GE(b, 0) << name;
    return b;
}

// ---------------------------------------------------------------------------------------------
// Interpolation

TEST(AnimationInterpolation, LinearAndSmoothHitKeyframesExactly) {
    const std::vector<double> t = {1, 4, 9, 12}, v = {0, 20, -10, 0.3};
    for (Interpolation mode : {Interpolation::Linear, Interpolation::Smooth})
        for (size_t i = 0; i < t.size(); ++i)
            EXPECT_EQ(interpolateKeys(t, v, mode, t[i]), v[i]) << interpolationName(mode) << i;
}

TEST(AnimationInterpolation, MidpointsQuartersAndHolds) {
    const std::vector<double> t = {1, 5}, v = {10, 30};
    EXPECT_DOUBLE_EQ(interpolateKeys(t, v, Interpolation::Linear, 3), 20);
    EXPECT_DOUBLE_EQ(interpolateKeys(t, v, Interpolation::Linear, 2), 15);
    // Two keys, zero slope at both ends: the cubic is smoothstep 3s^2 - 2s^3.
    EXPECT_DOUBLE_EQ(interpolateKeys(t, v, Interpolation::Smooth, 3), 20);
    EXPECT_DOUBLE_EQ(interpolateKeys(t, v, Interpolation::Smooth, 2), 10 + 20 * 0.15625);
    EXPECT_DOUBLE_EQ(interpolateKeys(t, v, Interpolation::Smooth, 4), 10 + 20 * 0.84375);
    // Before the first and after the last key the end values hold.
    for (Interpolation mode : {Interpolation::Linear, Interpolation::Smooth}) {
        EXPECT_EQ(interpolateKeys(t, v, mode, 0), 10);
        EXPECT_EQ(interpolateKeys(t, v, mode, 9), 30);
        EXPECT_EQ(interpolateKeys({3}, {7}, mode, 1), 7);
    }
    EXPECT_THROW(interpolateKeys({}, {}, Interpolation::Linear, 1), Error);
}

TEST(AnimationInterpolation, SmoothNeverOvershootsAndIsContinuous) {
    const std::vector<double> t = {1, 3, 4, 10, 12}, v = {0, 40, 45, -20, -20};
    double previous = interpolateKeys(t, v, Interpolation::Smooth, 1);
    for (double f = 1; f <= 12; f += 0.01) {
        const double x = interpolateKeys(t, v, Interpolation::Smooth, f);
        size_t k = 0;
        while (k + 2 < t.size() && f >= t[k + 1])
            ++k;
        EXPECT_GE(x, std::min(v[k], v[k + 1]) - 1e-9) << f;
        EXPECT_LE(x, std::max(v[k], v[k + 1]) + 1e-9) << f;
        EXPECT_LT(std::abs(x - previous), 0.5) << f; // no jumps at 0.01 frame steps
        previous = x;
    }
    // A monotone run through an interior key keeps moving there (non-zero slope), unlike linear
    // interpolation's kink: the curve is above the chord just after key 1 (slope eased in).
    EXPECT_GT(interpolateKeys(t, v, Interpolation::Smooth, 3.5),
              interpolateKeys(t, v, Interpolation::Linear, 3.5));
}

// ---------------------------------------------------------------------------------------------
// Animation files

TEST(AnimationFile, ParsesKeyframesAndInterpolatesJointsLeftOutTowardZero) {
    const Animation a = animationFromJson(rig(), nlohmann::json::parse(R"({
        "format": "handvdb-animation", "version": 1, "fps": 30, "interpolation": "linear",
        "keyframes": [
          {"frame": 1, "pose": {"2proxph": {"flex": 40}}},
          {"frame": 5, "pose": {"3midph": {"flex": 80, "twist": 0}}}]})"),
                                          "a.json");
    EXPECT_EQ(a.frameCount(), 5);
    EXPECT_EQ(a.fps, 30);
    EXPECT_EQ(a.interpolation, Interpolation::Linear);
    const Pose mid = poseAtFrame(rig(), a, 3);
    EXPECT_DOUBLE_EQ(mid.angles[size_t(boneIndex("2proxph"))].flexDeg, 20);
    EXPECT_DOUBLE_EQ(mid.angles[size_t(boneIndex("3midph"))].flexDeg, 40);
    EXPECT_EQ(mid.angles[size_t(boneIndex("4midph"))].flexDeg, 0);
    EXPECT_DOUBLE_EQ(mid.source["2proxph"]["flex"].get<double>(), 20);
    EXPECT_FALSE(mid.source.contains("4midph"));
    const Pose last = poseAtFrame(rig(), a, 5);
    EXPECT_EQ(last.angles[size_t(boneIndex("2proxph"))].flexDeg, 0);
    EXPECT_EQ(last.angles[size_t(boneIndex("3midph"))].flexDeg, 80);
    // Defaults: smooth, 24 fps.
    const Animation d = animationFromJson(
        rig(), nlohmann::json::parse(R"({"keyframes": [{"frame": 3, "pose": {}}]})"), "d.json");
    EXPECT_EQ(d.interpolation, Interpolation::Smooth);
    EXPECT_EQ(d.fps, 24);
    EXPECT_EQ(d.frameCount(), 3);
}

TEST(AnimationFile, BadDocumentsAreOneLineErrorsNamingFileAndKey) {
    const std::vector<std::pair<std::string, std::string>> cases = {
        {R"({"fps": 24})", "keyframes"},
        {R"({"keyframes": []})", "at least one"},
        {R"({"keyframes": [{"frame": 0, "pose": {}}]})", "keyframes[0].frame"},
        {R"({"keyframes": [{"frame": 2.5, "pose": {}}]})", "whole number"},
        {R"({"keyframes": [{"frame": 3, "pose": {}}, {"frame": 3, "pose": {}}]})",
         "does not come after"},
        {R"({"keyframes": [{"frame": 1, "pose": {"9proxph": {"flex": 1}}}]})", "9proxph"},
        {R"({"keyframes": [{"frame": 1, "pose": {"2proxph": {"bend": 1}}}]})", "bend"},
        {R"({"keyframes": [{"frame": 1, "pose": {"lunate": {"flex": 1}}}]})", "rigid"},
        {R"({"keyframes": [{"frame": 1}]})", "pose"},
        {R"({"interpolation": "cubic", "keyframes": [{"frame": 1, "pose": {}}]})", "cubic"},
        {R"({"format": "pose", "keyframes": [{"frame": 1, "pose": {}}]})", "handvdb-animation"},
        {R"({"keyframes": [{"frame": 1, "pose": {}}], "loop": true})", "loop"},
        {R"({"fps": -1, "keyframes": [{"frame": 1, "pose": {}}]})", "fps"},
    };
    for (const auto& [doc, expected] : cases) {
        try {
            animationFromJson(rig(), nlohmann::json::parse(doc), "bad.json");
            ADD_FAILURE() << "no error for " << doc;
        } catch (const Error& e) {
            const std::string msg = e.what();
            EXPECT_EQ(msg.rfind("bad.json", 0), 0u) << msg;
            EXPECT_NE(msg.find(expected), std::string::npos) << doc << " -> " << msg;
            EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        }
    }
}

TEST(AnimationFile, SamplesParseOnTheBuiltInHandAndStayInRange) {
    const std::string dir = test::sourceDir() + "/samples/animations";
    const std::vector<std::string> names = {"index-wave", "fist", "spread", "pinch"};
    for (const std::string& name : names) {
        const Animation a = readAnimationFile(rig(), dir + "/" + name + ".json");
        EXPECT_GE(a.frameCount(), 8) << name;
        AnimateOptions strict;
        strict.strict = true;
        const AnimationPlan plan = planAnimation(rig(), a, strict);
        EXPECT_TRUE(plan.warnings.empty()) << name;
        EXPECT_EQ(int(plan.poses.size()), a.frameCount());
        // Something moves between the first and the middle frame.
        const nlohmann::json moved = plan.poses[size_t(a.frameCount() / 2)].source;
        EXPECT_FALSE(moved.empty()) << name;
    }
    // The demo runs exactly the index wave sample.
    EXPECT_EQ(readJsonFile(dir + "/index-wave.json"), indexWaveAnimation());
}

// ---------------------------------------------------------------------------------------------
// Joint ranges

TEST(JointRanges, JointsAreClassifiedFromTheRigStructure) {
    const std::vector<std::pair<std::string, JointType>> expected = {
        {"2proxph", JointType::FingerMcp}, {"2midph", JointType::FingerPip},
        {"2distph", JointType::FingerDip}, {"5distph", JointType::FingerDip},
        {"3mc", JointType::FingerCmc},     {"1mc", JointType::ThumbCmc},
        {"thumbprox", JointType::ThumbMp}, {"thumbdist", JointType::ThumbIp}};
    for (const auto& [bone, type] : expected)
        EXPECT_EQ(jointType(rig(), boneIndex(bone)), type) << bone;
    const int wrist = rig().findJoint("wrist");
    ASSERT_GE(wrist, 0);
    EXPECT_EQ(jointType(rig(), wrist), JointType::Wrist);
    EXPECT_EQ(jointLabel(rig(), boneIndex("2proxph")), "2proxph (index MCP)");
    EXPECT_EQ(jointLabel(rig(), boneIndex("thumbprox")), "thumbprox (thumb MP)");
    EXPECT_THROW(jointType(rig(), boneIndex("ulna")), Error);
}

TEST(JointRanges, TableValuesAndAbductionDirectionPerDigit) {
    const JointRange mcpIndex = jointRange(JointType::FingerMcp, 2);
    EXPECT_EQ(mcpIndex.flex.minDeg, -45);
    EXPECT_EQ(mcpIndex.flex.maxDeg, 90);
    EXPECT_EQ(mcpIndex.abd.maxDeg, 20); // index abducts toward the thumb (abd > 0)
    EXPECT_EQ(jointRange(JointType::FingerMcp, 5).abd.minDeg, -20); // little: away from thumb
    EXPECT_EQ(jointRange(JointType::FingerPip, 3).flex.maxDeg, 100);
    EXPECT_EQ(jointRange(JointType::FingerDip, 3).flex.maxDeg, 90);
    EXPECT_EQ(jointRange(JointType::FingerPip, 3).abd.maxDeg, 0);
    EXPECT_EQ(jointRange(JointType::ThumbIp, 1).flex.minDeg, -20);
    EXPECT_EQ(jointRange(JointType::Wrist, 0).abd.minDeg, -30);
    EXPECT_EQ(jointRange(JointType::FingerCmc, 5).flex.maxDeg, 13.5);
    EXPECT_EQ(jointRange(JointType::FingerCmc, 5).source, "El-Shennawy 2001");
}

TEST(JointRanges, ClampsWithOneWarningPerJointNotPerFrame) {
    // 2proxph abducts to 40 (limit 20; exactly 20 at frames 2 and 5, linear) over frames 3-4 and
    // flexes to 120 (limit 90) at frame 4; 2midph goes to 130 (limit 100) at frame 3. Two joints:
    // two warnings, however many frames and angles.
    const Animation a = animationFromJson(rig(), nlohmann::json::parse(R"({
        "interpolation": "linear", "keyframes": [
          {"frame": 1, "pose": {}},
          {"frame": 3, "pose": {"2proxph": {"abd": 40}, "2midph": {"flex": 130}}},
          {"frame": 4, "pose": {"2proxph": {"abd": 40, "flex": 120}}},
          {"frame": 6, "pose": {}}]})"),
                                          "clamp.json");
    const AnimationPlan plan = planAnimation(rig(), a, AnimateOptions{});
    ASSERT_EQ(plan.warnings.size(), 2u);
    const std::string& index =
        plan.warnings[0].find("2proxph") != std::string::npos ? plan.warnings[0] : plan.warnings[1];
    const std::string& pip = &index == &plan.warnings[0] ? plan.warnings[1] : plan.warnings[0];
    EXPECT_NE(index.find("index MCP"), std::string::npos) << index;
    EXPECT_NE(index.find("abd reached 40"), std::string::npos) << index;
    EXPECT_NE(index.find("frames 3-4 (2 frames)"), std::string::npos) << index;
    EXPECT_NE(index.find("flex reached 120"), std::string::npos) << index;
    EXPECT_NE(index.find("AAOS"), std::string::npos) << index;
    EXPECT_NE(pip.find("2midph (index PIP)"), std::string::npos) << pip;
    EXPECT_NE(pip.find("130"), std::string::npos) << pip;
    for (const std::string& w : plan.warnings)
        EXPECT_EQ(w.find('\n'), std::string::npos);
    // The poses are clamped; frames within range are untouched.
    const size_t mcp = size_t(boneIndex("2proxph")), midph = size_t(boneIndex("2midph"));
    EXPECT_EQ(plan.poses[3].angles[mcp].abdDeg, 20);
    EXPECT_EQ(plan.poses[3].angles[mcp].flexDeg, 90);
    EXPECT_EQ(plan.poses[2].angles[midph].flexDeg, 100);
    EXPECT_DOUBLE_EQ(plan.poses[1].angles[mcp].abdDeg, 20); // 20 exactly: in range
    EXPECT_DOUBLE_EQ(plan.poses[1].angles[midph].flexDeg, 65);
    EXPECT_DOUBLE_EQ(plan.poses[3].source["2proxph"]["abd"].get<double>(), 20);
    // The same warnings whatever --frames asks for (batch splits warn alike).
    AnimateOptions subset;
    subset.frames = FrameSpan{5, 6};
    const AnimationPlan part = planAnimation(rig(), a, subset);
    EXPECT_EQ(part.warnings, plan.warnings);
    EXPECT_EQ(part.poses.size(), 2u);
    // --strict rejects, naming the first offending frame and joint.
    AnimateOptions strict;
    strict.strict = true;
    try {
        planAnimation(rig(), a, strict);
        FAIL() << "--strict accepted an angle out of range";
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("clamp.json: frame 3: joint 2proxph (index MCP) abd 40"),
                  std::string::npos)
            << msg;
        EXPECT_NE(msg.find("2proxph"), std::string::npos) << msg;
        EXPECT_NE(msg.find("--strict"), std::string::npos) << msg;
    }
}

// ---------------------------------------------------------------------------------------------
// Sequences

TEST(AnimateSequence, FrameNamesAndSpans) {
    EXPECT_EQ(sequenceFileName("hand", 1, "vdb"), "hand_0001.vdb");
    EXPECT_EQ(sequenceFileName("palmar", 42, "png"), "palmar_0042.png");
    EXPECT_EQ(sequenceFileName("hand", 12345, "vdb"), "hand_12345.vdb");
    EXPECT_EQ(parseFrameSpan("", 12).first, 1);
    EXPECT_EQ(parseFrameSpan("", 12).last, 12);
    EXPECT_EQ(parseFrameSpan("3-5", 12).count(), 3);
    EXPECT_EQ(parseFrameSpan("7", 12).first, 7);
    EXPECT_EQ(parseFrameSpan("7", 12).last, 7);
    for (const std::string bad : {"0-3", "5-2", "3-13", "a-b", "-3", "3-", "1-2-3", "13"})
        EXPECT_THROW(parseFrameSpan(bad, 12), Error) << bad;
    EXPECT_EQ(formatDuration(65), "1:05");
    EXPECT_EQ(formatDuration(3723), "1:02:03");
    EXPECT_EQ(formatDuration(-1), "--:--");
}

TEST(AnimateSequence, FramesAreByteIdenticalWhateverTheThreadCount) {
    const Animation a = animationFromJson(rig(), smallWave(), "wave.json");
    AnimateOptions options;
    options.voxelSizeMm = 2.0;
    options.frames = FrameSpan{2, 3};
    options.density = true;
    const AnimationPlan plan = planAnimation(rig(), a, options);
    std::string dirs[2];
    for (int threads : {1, 2}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        dirs[threads - 1] = test::scratchDir("animate_threads" + std::to_string(threads));
        const AnimateReport report = animate(rig(), a, plan, dirs[threads - 1], options);
        ASSERT_EQ(report.files.size(), 2u);
    }
    for (const std::string name : {"hand_0002.vdb", "hand_0003.vdb"}) {
        const std::string one = test::slurp(dirs[0] + "/" + name),
                          two = test::slurp(dirs[1] + "/" + name);
        ASSERT_GT(one.size(), 1000u) << name;
        EXPECT_TRUE(one == two) << name << " differs between 1 and 2 threads";
    }
    // Different frames do differ (the index finger moved).
    EXPECT_NE(test::slurp(dirs[0] + "/hand_0002.vdb"), test::slurp(dirs[0] + "/hand_0003.vdb"));

    // Grids: every organ as a valid level set, plus the density fog grids.
    VdbMetadata meta;
    const openvdb::GridPtrVec grids = readVdbFile(dirs[0] + "/hand_0002.vdb", &meta);
    std::set<std::string> names;
    for (const auto& g : grids)
        names.insert(g->getName());
    EXPECT_TRUE(names.count("bone") && names.count("bone_density") && names.count("density"));
    for (const auto& g : grids) {
        auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
        ASSERT_TRUE(f) << g->getName();
        const bool fog = g->getName().find("density") != std::string::npos;
        EXPECT_EQ(f->getGridClass(), fog ? openvdb::GRID_FOG_VOLUME : openvdb::GRID_LEVEL_SET);
        if (!fog) {
            EXPECT_EQ(levelSetProblems(*f, 8), "") << g->getName();
            continue;
        }
        float lo = 1e9f, hi = -1e9f;
        for (auto it = f->cbeginValueOn(); it; ++it)
            lo = std::min(lo, *it), hi = std::max(hi, *it);
        EXPECT_GE(lo, 0.0f);
        EXPECT_FLOAT_EQ(hi, 1.0f);
    }
    EXPECT_EQ(meta.numbers["frame"], 2);
    EXPECT_EQ(meta.numbers["voxel_size_mm"], 2);
    EXPECT_EQ(meta.strings["animation"], "wave.json");
    EXPECT_DOUBLE_EQ(nlohmann::json::parse(meta.strings["pose"])["2proxph"]["abd"].get<double>(),
                     12);
}

TEST(AnimateSequence, EveryOrganTheRigHasIsInEveryFrame) {
    // With the built-in anatomy the rig has more organs than bone; the sequence holds whatever
    // organFields() lists (no organ names in the animation code), each with its density grid.
    const Rig anatomyRig = prepareRig(PrepareOptions{}).rig;
    std::vector<std::string> organs;
    for (const auto& [name, field] : organFields(anatomyRig, restPose(anatomyRig)))
        organs.push_back(name);
    ASSERT_GT(organs.size(), 1u) << "the built-in anatomy adds organs to the bones";
    const Animation a = animationFromJson(anatomyRig, smallWave(), "wave.json");
    AnimateOptions options;
    options.voxelSizeMm = 2.0;
    options.frames = FrameSpan{2, 2};
    options.density = true;
    options.meshes = true;
    const std::string dir = test::scratchDir("animate_organs");
    const AnimateReport report =
        animate(anatomyRig, a, planAnimation(anatomyRig, a, options), dir, options);
    EXPECT_EQ(report.organs, organs);
    std::set<std::string> expected(organs.begin(), organs.end()), names;
    for (const std::string& o : organs)
        expected.insert(o + "_density");
    expected.insert("density");
    for (const auto& g : readVdbFile(dir + "/hand_0002.vdb"))
        names.insert(g->getName());
    EXPECT_EQ(names, expected);
    for (const std::string& o : organs)
        EXPECT_TRUE(fs::exists(dir + "/meshes/" + sequenceFileName(o, 2, "ply"))) << o;
}

TEST(AnimateCli, FramesSubsetWritesExactlyThoseFilesWithMeshesAndRenders) {
    const std::string dir = test::scratchDir("animate_cli_frames");
    const std::string anim = writeJson(dir + "/wave.json", smallWave());
    ASSERT_EQ(test::runCli("animate --rig " + test::builtinRigFile() + " --animation " + anim +
                               " --voxel 2 --out-dir " + dir +
                               "/seq --frames 2-3 --meshes --renders "
                               "palmar --width 64 --height 96 --half",
                           dir + "/out.txt", dir + "/err.txt"),
              0)
        << test::slurp(dir + "/err.txt");
    const std::set<std::string> expected = {"hand_0002.vdb",           "hand_0003.vdb",
                                            "meshes/bone_0002.ply",    "meshes/bone_0003.ply",
                                            "renders/palmar_0002.png", "renders/palmar_0003.png"};
    EXPECT_EQ(filesIn(dir + "/seq"), expected);
    EXPECT_NE(test::slurp(dir + "/out.txt").find("frames 2-3 of 4"), std::string::npos)
        << test::slurp(dir + "/out.txt");
    EXPECT_EQ(test::slurp(dir + "/err.txt"), ""); // no warnings, no progress bar off a terminal
    const PngImage image = readPng(dir + "/seq/renders/palmar_0002.png");
    EXPECT_EQ(image.width, 64);
    EXPECT_EQ(image.height, 96);
    // Half floats: the same grids, smaller file than full floats of the same frame.
    ASSERT_EQ(test::runCli("animate --rig " + test::builtinRigFile() + " --animation " + anim +
                               " --voxel 2 --out-dir " + dir + "/full --frames 2",
                           dir + "/out.txt", dir + "/err.txt"),
              0)
        << test::slurp(dir + "/err.txt");
    EXPECT_EQ(filesIn(dir + "/full"), std::set<std::string>{"hand_0002.vdb"});
    EXPECT_LT(fs::file_size(dir + "/seq/hand_0002.vdb"),
              fs::file_size(dir + "/full/hand_0002.vdb"));
    // A split run writes the same bytes as the whole sequence.
    ASSERT_EQ(test::runCli("animate --rig " + test::builtinRigFile() + " --animation " + anim +
                               " --voxel 2 --out-dir " + dir + "/all",
                           dir + "/out.txt", dir + "/err.txt"),
              0)
        << test::slurp(dir + "/err.txt");
    EXPECT_EQ(filesIn(dir + "/all").size(), 4u);
    EXPECT_TRUE(test::slurp(dir + "/all/hand_0002.vdb") ==
                test::slurp(dir + "/full/hand_0002.vdb"));
}

TEST(AnimateCli, StrictRejectsOutOfRangeAnglesAndClampingWarnsOnce) {
    const std::string dir = test::scratchDir("animate_cli_strict");
    // Linear from 0 to 150 over frames 1-4: 50, 100 (the limit itself), then 150 at frames 4-5.
    const std::string anim = writeJson(dir + "/far.json", nlohmann::json::parse(R"({
        "interpolation": "linear",
        "keyframes": [{"frame": 1, "pose": {}},
                      {"frame": 4, "pose": {"3midph": {"flex": 150}}},
                      {"frame": 5, "pose": {"3midph": {"flex": 150}}}]})"));
    EXPECT_EQ(test::runCli("animate --rig " + test::builtinRigFile() + " --animation " + anim +
                               " --voxel 2 --out-dir " + dir + "/strict --strict",
                           dir + "/out.txt", dir + "/err.txt"),
              1);
    const std::string err = test::slurp(dir + "/err.txt");
    EXPECT_EQ(test::lineCount(err), 1u) << err;
    EXPECT_NE(err.find("handvdb: error: "), std::string::npos) << err;
    EXPECT_NE(err.find("3midph (middle PIP)"), std::string::npos) << err;
    EXPECT_NE(err.find("far.json: frame 4"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(dir + "/strict")) << "--strict wrote something";

    // Without --strict: one warning line for the joint (frames 4 and 5 both exceed 100), even
    // when only frame 3 is written.
    ASSERT_EQ(test::runCli("animate --rig " + test::builtinRigFile() + " --animation " + anim +
                               " --voxel 2 --out-dir " + dir + "/clamped --frames 3",
                           dir + "/out.txt", dir + "/err.txt"),
              0)
        << test::slurp(dir + "/err.txt");
    const std::string warn = test::slurp(dir + "/err.txt");
    EXPECT_EQ(test::lineCount(warn), 1u) << warn;
    EXPECT_NE(warn.find("handvdb: warning: joint 3midph (middle PIP): flex reached 150"),
              std::string::npos)
        << warn;
    EXPECT_NE(warn.find("frames 4-5 (2 frames)"), std::string::npos) << warn;
    VdbMetadata meta;
    readVdbFile(dir + "/clamped/hand_0003.vdb", &meta);
    EXPECT_DOUBLE_EQ(nlohmann::json::parse(meta.strings["pose"])["3midph"]["flex"].get<double>(),
                     100);
}

TEST(AnimateCli, BadInputIsOneLineAndWritesNothing) {
    const std::string dir = test::scratchDir("animate_cli_errors");
    const std::string anim = writeJson(dir + "/wave.json", smallWave());
    std::ofstream(dir + "/broken.json") << "{\"keyframes\": [";
    const std::string base =
        "animate --rig " + test::builtinRigFile() + " --out-dir " + dir + "/out ";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {base + "--animation " + dir + "/nope.json --voxel 2", "nope.json"},
        {base + "--animation " + dir + "/broken.json --voxel 2", "not valid JSON"},
        {base + "--animation " + anim + " --voxel 2 --frames 3-9", "frames 1-4"},
        {base + "--animation " + anim + " --voxel 2 --frames 2-x", "--frames"},
        {base + "--animation " + anim + " --voxel 2 --renders palmar,sideways", "sideways"},
        {base + "--animation " + anim + " --voxel 0", "--voxel"},
        {base + "--animation " + anim + " --voxel 2 --skin-opacity 3", "--skin-opacity"},
        {"animate --rig " + dir + "/norig.json --animation " + anim + " --voxel 2 --out-dir " +
             dir + "/out",
         "norig.json"},
    };
    for (const auto& [args, expected] : cases) {
        EXPECT_EQ(test::runCli(args, dir + "/out.txt", dir + "/err.txt"), 1) << args;
        const std::string err = test::slurp(dir + "/err.txt");
        EXPECT_EQ(test::lineCount(err), 1u) << args << "\n" << err;
        EXPECT_NE(err.find(expected), std::string::npos) << args << "\n" << err;
    }
    EXPECT_FALSE(fs::exists(dir + "/out"));
    // A missing required option is a parse error (exit 2 from CLI11), also one line.
    EXPECT_NE(test::runCli("animate --rig " + test::builtinRigFile() + " --voxel 2",
                           dir + "/out.txt", dir + "/err.txt"),
              0);
    EXPECT_EQ(test::lineCount(test::slurp(dir + "/err.txt")), 1u) << test::slurp(dir + "/err.txt");
    EXPECT_EQ(test::runCli("animate --help", dir + "/out.txt", dir + "/err.txt"), 0);
    EXPECT_NE(test::slurp(dir + "/out.txt").find("--frames"), std::string::npos);
}

TEST(AnimateSequence, AFailingFrameLeavesNoFileOfIts) {
    // The output folder is a file: the first frame's writes fail; nothing named like a frame (or
    // a temporary of one) may be left anywhere.
    const std::string dir = test::scratchDir("animate_fail");
    std::ofstream(dir + "/blocked") << "not a folder";
    const Animation a = animationFromJson(rig(), smallWave(), "wave.json");
    AnimateOptions options;
    options.voxelSizeMm = 2.0;
    options.frames = FrameSpan{1, 1};
    const AnimationPlan plan = planAnimation(rig(), a, options);
    try {
        animate(rig(), a, plan, dir + "/blocked/seq", options);
        FAIL() << "no error writing into a file";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("frame 1"), std::string::npos) << e.what();
    }
    EXPECT_EQ(filesIn(dir), std::set<std::string>{"blocked"});
}

// ---------------------------------------------------------------------------------------------
// Contact sheet and the demo

TEST(ContactSheet, TilesShrinksAndLabels) {
    std::vector<PngImage> images(5);
    for (size_t i = 0; i < images.size(); ++i) {
        images[i].width = 40;
        images[i].height = 60;
        images[i].pixels.assign(40 * 60 * 3, uint8_t(40 * i + 10));
    }
    ContactSheetOptions o;
    o.columns = 3;
    o.shrink = 2;
    o.gapPixels = 1;
    const PngImage sheet = contactSheet(images, {"1", "2", "3", "4", "5"}, o);
    EXPECT_EQ(sheet.width, 3 * 20 + 4);
    EXPECT_EQ(sheet.height, 2 * 30 + 3);
    // Tile 4 (row 1, column 1): its bottom-right pixel keeps the image's value.
    EXPECT_EQ(sheet.at(1 + 21 + 19, 1 + 31 + 29)[0], uint8_t(40 * 4 + 10));
    // Label pixels are white somewhere in the first tile's corner.
    bool white = false;
    for (int y = 1; y < 16; ++y)
        for (int x = 1; x < 16; ++x)
            white = white || sheet.at(x, y)[0] == 255;
    EXPECT_TRUE(white);
    images[2].width = 20;
    EXPECT_THROW(contactSheet(images, {}, o), Error);
    EXPECT_THROW(contactSheet({}, {}, o), Error);
}

TEST(Demo, WritesSequenceMeshesRendersAndContactSheet) {
    const std::string dir = test::scratchDir("demo");
    DemoOptions o;
    o.voxelSizeMm = 2.0;
    o.frames = FrameSpan{3, 4};
    o.imageWidth = 48;
    o.imageHeight = 72;
    const DemoReport report = runDemo(dir, o);
    for (const std::string f :
         {"rig.json", "skeleton.obj", "index-wave.json", "hand_0003.vdb", "hand_0004.vdb",
          "meshes/bone_0004.ply", "meshes/bone_0003.ply", "renders/palmar_0003.png",
          "renders/dorsal_0004.png", "contact_sheet.png"})
        EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
    EXPECT_FALSE(fs::exists(dir + "/hand_0001.vdb"));
    const PngImage sheet = readPng(dir + "/contact_sheet.png");
    EXPECT_EQ(sheet.width, 2 * 12 + 3 * 2);  // two frames of 48/4 px and three gaps
    EXPECT_EQ(sheet.height, 2 * 18 + 3 * 2); // palmar row and dorsal row
    std::string all;
    for (const std::string& line : report.lines)
        all += line + "\n";
    EXPECT_NE(all.find(dir + "/hand_0003.vdb .. hand_0004.vdb"), std::string::npos) << all;
    EXPECT_NE(all.find("contact_sheet.png"), std::string::npos) << all;
    EXPECT_EQ(readJsonFile(dir + "/index-wave.json"), indexWaveAnimation());
}

} // namespace
} // namespace handvdb

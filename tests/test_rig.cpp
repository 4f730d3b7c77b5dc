#include "TestUtil.h"

#include "core/Error.h"
#include "io/RigFile.h"
#include "io/SkeletonObj.h"
#include "organs/BoneField.h"
#include "skeleton/Pose.h"
#include "skeleton/Rig.h"

#include <map>

using namespace handvdb;

namespace {

// One rig of the real data shared by the tests of this file (fitting takes a few seconds).
const Rig& myohandRig(const std::string& dir) {
    static Rig rig = buildRig(readSkeletonObj(dir + "/bones.obj"));
    return rig;
}

std::string parentOf(const Rig& rig, const std::string& bone) {
    const int i = rig.find(bone);
    if (i < 0) return "(missing)";
    const int p = rig.bones[i].parent;
    return p < 0 ? "" : rig.bones[p].name;
}

} // namespace

TEST(RigMyoHand, PhalangesAndMetacarpalsGetAnatomicalParents) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandRig(dir);
    ASSERT_EQ(rig.bones.size(), 29u);
    const std::map<std::string, std::string> expected = {
        {"thumbprox", "1mc"},  {"thumbdist", "thumbprox"}, {"2proxph", "2mc"},
        {"3proxph", "3mc"},    {"4proxph", "4mc"},         {"5proxph", "5mc"},
        {"2midph", "2proxph"}, {"3midph", "3proxph"},      {"4midph", "4proxph"},
        {"5midph", "5proxph"}, {"2distph", "2midph"},      {"3distph", "3midph"},
        {"4distph", "4midph"}, {"5distph", "5midph"}};
    for (const auto& [child, parent] : expected)
        EXPECT_EQ(parentOf(rig, child), parent) << child;
    // Every metacarpal sits on a carpal; anatomically 1mc on the trapezium, 3mc on the capitate.
    for (const std::string mc : {"1mc", "2mc", "3mc", "4mc", "5mc"}) {
        const RigBone& b = rig.bones[rig.find(mc)];
        EXPECT_EQ(b.kind, BoneKind::Metacarpal) << mc;
        ASSERT_GE(b.parent, 0);
        EXPECT_EQ(rig.bones[b.parent].kind, BoneKind::Carpal) << mc;
    }
    EXPECT_EQ(parentOf(rig, "1mc"), "trapezium");
    EXPECT_EQ(parentOf(rig, "3mc"), "capitate");
    EXPECT_EQ(parentOf(rig, "5mc"), "hamate");
    // Digits numbered from the thumb.
    EXPECT_EQ(rig.bones[rig.find("thumbdist")].digit, 1);
    EXPECT_EQ(rig.bones[rig.find("2distph")].digit, 2);
    EXPECT_EQ(rig.bones[rig.find("5proxph")].digit, 5);
    // The wrist: one joint for the carpal block, on the forearm.
    const int wrist = rig.findJoint("wrist");
    ASSERT_GE(wrist, 0);
    EXPECT_EQ(rig.bones[wrist].kind, BoneKind::Carpal);
    EXPECT_EQ(rig.bones[rig.bones[wrist].parent].kind, BoneKind::Forearm);
}

TEST(RigMyoHand, HandAxesMatchTheDataFrame) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandRig(dir);
    // README: fingers point -Y, the palm faces about -Z, the thumb side is +X; a right hand.
    EXPECT_EQ(rig.hand.handedness, "right");
    EXPECT_GT(rig.hand.distal.dot(Vec3(0, -1, 0)), 0.95);
    EXPECT_GT(rig.hand.palmar.dot(Vec3(0, 0, -1)), 0.9);
    EXPECT_GT(rig.hand.radial.dot(Vec3(1, 0, 0)), 0.9);
}

TEST(RigMyoHand, RotationCentresSitInTheParentsHead) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandRig(dir);
    for (const RigBone& b : rig.bones) {
        if (b.kind != BoneKind::Phalanx) continue;
        const RigBone& p = rig.bones[b.parent];
        EXPECT_EQ(b.rotationCenterMethod, "sphere-fit") << b.name;
        // Inside the parent's HRBF (its head), a few mm from the surface.
        const Vec3 q = p.worldFromBoneRest().inverse() * b.rotationCenterMm;
        EXPECT_LT(p.hrbf.value(q), 0.0) << b.name << " centre outside its parent";
        EXPECT_GT(b.sphereRadiusMm, 2.0) << b.name;
        EXPECT_LT(b.sphereRadiusMm, 8.0) << b.name;
        // The paper's three-vertex estimate lies on the parent's tip: within a head radius.
        EXPECT_LT((b.rotationCenterThreeVertexMm - b.rotationCenterMm).norm(), 10.0) << b.name;
        // The bone's x axis points from the joint toward the bone's own body.
        EXPECT_GT(b.restAxes.col(0).dot(rig.hand.distal), 0.5) << b.name;
    }
}

TEST(RigMyoHand, HrbfFitWithinTargets) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandRig(dir);
    for (const RigBone& b : rig.bones) {
        if (b.kind == BoneKind::Forearm) continue;
        EXPECT_LE(b.fit.centres, 300u) << b.name;
        EXPECT_LT(b.fit.meanErrorMm, 0.15) << b.name;
        EXPECT_LT(b.fit.p95ErrorMm, 0.5) << b.name;
    }
}

TEST(RigMyoHand, RigFileRoundTrip) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandRig(dir);
    const std::string path = test::scratchDir("rigfile") + "/rig.json";
    writeRigFile(rig, path);
    const Rig back = readRigFile(path);
    ASSERT_EQ(back.bones.size(), rig.bones.size());
    EXPECT_EQ(back.root, rig.root);
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        EXPECT_EQ(back.bones[i].name, rig.bones[i].name);
        EXPECT_EQ(back.bones[i].parent, rig.bones[i].parent);
        EXPECT_EQ(back.bones[i].joint, rig.bones[i].joint);
        const Vec3 probe = rig.bones[i].boundsBone.center() + Vec3(1, 2, 3);
        EXPECT_NEAR(back.bones[i].hrbf.value(probe), rig.bones[i].hrbf.value(probe), 1e-9);
        EXPECT_LT((back.bones[i].rotationCenterMm - rig.bones[i].rotationCenterMm).norm(), 1e-12);
    }
}

TEST(Pose, ForwardKinematicsMovesTheFingertipWhereGeometrySays) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandRig(dir);
    const int mcp = rig.find("2proxph"), tip = rig.find("2distph");
    Pose pose = restPose(rig);
    const std::vector<Rigid> rest = worldFromBone(rig, pose);
    const Vec3 tipRest = rest[tip] * Vec3(rig.bones[tip].boundsBone.hi.x(), 0, 0);
    // Flexing the MCP by 90 degrees turns the whole finger about the MCP centre and the bone's z.
    pose.angles[mcp].flexDeg = 90;
    const std::vector<Rigid> bent = worldFromBone(rig, pose);
    const Vec3 tipBent = bent[tip] * Vec3(rig.bones[tip].boundsBone.hi.x(), 0, 0);
    const Vec3 c = rig.bones[mcp].rotationCenterMm;
    const Vec3 axis = rig.bones[mcp].restAxes.col(2);
    const Vec3 expected = c + Eigen::AngleAxisd(M_PI / 2, axis) * (tipRest - c);
    EXPECT_LT((tipBent - expected).norm(), 1e-9);
    // Flexion moves the tip toward the palm, and keeps its distance to the joint.
    EXPECT_GT((tipBent - tipRest).dot(rig.hand.palmar), 20.0);
    EXPECT_NEAR((tipBent - c).norm(), (tipRest - c).norm(), 1e-9);
    // The metacarpal does not move.
    EXPECT_TRUE(bent[rig.find("2mc")].isApprox(rest[rig.find("2mc")]));
    // Abduction (positive) moves the finger toward the thumb side.
    pose = restPose(rig);
    pose.angles[mcp].abdDeg = 20;
    const Vec3 tipAbd =
        worldFromBone(rig, pose)[tip] * Vec3(rig.bones[tip].boundsBone.hi.x(), 0, 0);
    EXPECT_GT((tipAbd - tipRest).dot(rig.hand.radial), 5.0);
}

TEST(Pose, UnknownJointsAreNamed) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const Rig& rig = myohandRig(dir);
    try {
        poseFromJson(
            rig, nlohmann::json::parse(R"({"2proxph": {"flex": 10}, "6proxph": {}, "tail": {}})"),
            "pose.json");
        FAIL() << "no error";
    } catch (const Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("6proxph"), std::string::npos) << m;
        EXPECT_NE(m.find("tail"), std::string::npos) << m;
        EXPECT_NE(m.find("pose.json"), std::string::npos) << m;
    }
    EXPECT_THROW(poseFromJson(rig, nlohmann::json::parse(R"({"2proxph": {"flex": "a lot"}})"), "p"),
                 Error);
    EXPECT_THROW(poseFromJson(rig, nlohmann::json::parse(R"({"2proxph": {"bend": 3}})"), "p"),
                 Error);
    EXPECT_THROW(poseFromJson(rig, nlohmann::json::parse(R"({"capitate": {"flex": 3}})"), "p"),
                 Error);
    const Pose ok =
        poseFromJson(rig, nlohmann::json::parse(R"({"wrist": {"flex": 30, "abd": -5}})"), "p");
    EXPECT_EQ(ok.angles[rig.findJoint("wrist")].flexDeg, 30);
}

#include "skeleton/DefaultHand.h"

TEST(RigDefaultHand, ParentsAndCentresMatchTheGeneratorsTruth) {
    std::vector<NamedMesh> bones;
    std::vector<DefaultHandJoint> truth;
    buildDefaultHand(bones, truth);
    const Rig rig = buildRig(bones);
    EXPECT_EQ(rig.bones[rig.root].name, "radius");
    EXPECT_EQ(rig.hand.handedness, "right");
    EXPECT_GT(rig.hand.palmar.dot(Vec3(0, 0, -1)), 0.9);
    for (const DefaultHandJoint& j : truth) {
        const int i = rig.find(j.bone);
        ASSERT_GE(i, 0) << j.bone;
        const RigBone& b = rig.bones[i];
        if (b.kind == BoneKind::Carpal) {
            // Carpals are one rigid block: any carpal (or the radius, for the block's root) will
            // do.
            ASSERT_GE(b.parent, 0);
            EXPECT_TRUE(rig.bones[b.parent].kind == BoneKind::Carpal ||
                        rig.bones[b.parent].kind == BoneKind::Forearm)
                << j.bone;
            continue;
        }
        EXPECT_EQ(parentOf(rig, j.bone), j.parent) << j.bone;
        if (b.kind == BoneKind::Phalanx) {
            // The sphere fit finds the head's centre; the paper's estimate sits on the tip.
            EXPECT_LT((b.rotationCenterMm - j.rotationCenterMm).norm(), 1.5) << j.bone;
            std::printf("%-10s sphere fit %.2f mm, three-vertex %.2f mm from the true centre\n",
                        j.bone.c_str(), (b.rotationCenterMm - j.rotationCenterMm).norm(),
                        (b.rotationCenterThreeVertexMm - j.rotationCenterMm).norm());
        }
    }
    EXPECT_EQ(rig.bones[rig.findJoint("wrist")].name, "lunate");
}

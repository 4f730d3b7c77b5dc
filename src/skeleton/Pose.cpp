#include "skeleton/Pose.h"

#include "io/JsonUtil.h"

#include <cmath>

namespace handvdb {

Pose restPose(const Rig& rig) {
    Pose p;
    p.angles.resize(rig.bones.size());
    p.source = nlohmann::json::object();
    return p;
}

Pose poseFromJson(const Rig& rig, const nlohmann::json& doc, const std::string& file) {
    const JsonCursor top(doc, file);
    top.requireObject();
    Pose pose = restPose(rig);
    pose.source = doc;
    // Names are quoted and counted, not tested for an empty list: "" is a key JSON allows.
    std::string unknown;
    int unknownCount = 0;
    for (auto it = doc.begin(); it != doc.end(); ++it) {
        const int b = rig.findJoint(it.key());
        if (b < 0) {
            if (rig.find(it.key()) >= 0)
                top[it.key()].fail(
                    "bone '" + it.key() +
                    "' is rigid (part of the wrist block or forearm) and has no joint");
            unknown += (unknownCount++ ? ", '" : "'") + it.key() + "'";
        }
    }
    if (unknownCount > 0) {
        std::string valid;
        for (const RigBone& b : rig.bones)
            if (!b.joint.empty()) valid += (valid.empty() ? "" : " ") + b.joint;
        top.fail("unknown joint(s): " + unknown + " (joints: " + valid + ")");
    }
    for (auto it = doc.begin(); it != doc.end(); ++it) {
        const JsonCursor j = top[it.key()];
        j.allowOnly({"flex", "abd", "twist"});
        JointAngles& a = pose.angles[rig.findJoint(it.key())];
        if (j.has("flex")) a.flexDeg = j["flex"].number();
        if (j.has("abd")) a.abdDeg = j["abd"].number();
        if (j.has("twist")) a.twistDeg = j["twist"].number();
    }
    return pose;
}

Pose readPoseFile(const Rig& rig, const std::string& path) {
    return poseFromJson(rig, readJsonFile(path), path);
}

Mat3 jointRotation(const JointAngles& a, const std::string& handedness) {
    const double deg = M_PI / 180.0;
    const double abdSign = handedness == "left" ? 1.0 : -1.0;
    return (Eigen::AngleAxisd(a.flexDeg * deg, Vec3::UnitZ()) *
            Eigen::AngleAxisd(abdSign * a.abdDeg * deg, Vec3::UnitY()) *
            Eigen::AngleAxisd(a.twistDeg * deg, Vec3::UnitX()))
        .toRotationMatrix();
}

std::vector<Rigid> worldFromBone(const Rig& rig, const Pose& pose) {
    const size_t n = rig.bones.size();
    std::vector<Rigid> world(n, Rigid::Identity());
    std::vector<char> done(n, 0);
    // Parents before children: walk up until a finished ancestor, then come back down.
    for (size_t i = 0; i < n; ++i) {
        std::vector<int> chain;
        for (int b = int(i); b >= 0 && !done[b]; b = rig.bones[b].parent)
            chain.push_back(b);
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
            const RigBone& bone = rig.bones[*it];
            Rigid joint = Rigid::Identity();
            joint.linear() = jointRotation(pose.angles[*it], rig.hand.handedness);
            if (bone.parent < 0) {
                world[*it] = bone.worldFromBoneRest() * joint;
            } else {
                const RigBone& parent = rig.bones[bone.parent];
                const Rigid parentFromBone =
                    parent.worldFromBoneRest().inverse() * bone.worldFromBoneRest();
                world[*it] = world[bone.parent] * parentFromBone * joint;
            }
            done[*it] = 1;
        }
    }
    return world;
}

} // namespace handvdb

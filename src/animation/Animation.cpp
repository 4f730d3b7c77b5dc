#include "animation/Animation.h"

#include "core/Error.h"
#include "io/JsonUtil.h"

#include <cmath>

namespace handvdb {

namespace {

constexpr int kMaxFrame = 99999;

/// Fritsch-Butland slope at an interior key from the secants on either side (0 at extrema).
double pchipSlope(double hBefore, double hAfter, double secantBefore, double secantAfter) {
    if (secantBefore == 0 || secantAfter == 0 || (secantBefore > 0) != (secantAfter > 0)) return 0;
    const double w1 = 2 * hAfter + hBefore, w2 = hAfter + 2 * hBefore;
    return (w1 + w2) / (w1 / secantBefore + w2 / secantAfter);
}

double channel(const JointAngles& a, int c) {
    return c == 0 ? a.flexDeg : c == 1 ? a.abdDeg : a.twistDeg;
}

double& channel(JointAngles& a, int c) {
    return c == 0 ? a.flexDeg : c == 1 ? a.abdDeg : a.twistDeg;
}

} // namespace

const char* interpolationName(Interpolation interpolation) {
    return interpolation == Interpolation::Linear ? "linear" : "smooth";
}

Animation animationFromJson(const Rig& rig, const nlohmann::json& doc, const std::string& file) {
    const JsonCursor top(doc, file);
    top.allowOnly({"format", "version", "fps", "interpolation", "keyframes"});
    Animation animation;
    animation.source = file;
    if (top.has("format") && top["format"].string() != "handvdb-animation")
        top["format"].fail("expected \"handvdb-animation\"");
    if (top.has("version") && top["version"].number() != 1)
        top["version"].fail("only version 1 is known");
    if (top.has("fps")) {
        animation.fps = top["fps"].number();
        if (!(animation.fps > 0) || animation.fps > 1000) top["fps"].fail("must be in (0, 1000]");
    }
    if (top.has("interpolation")) {
        const std::string name = top["interpolation"].string();
        if (name == "linear")
            animation.interpolation = Interpolation::Linear;
        else if (name == "smooth")
            animation.interpolation = Interpolation::Smooth;
        else
            top["interpolation"].fail("'" + name + "' is not one of: linear, smooth");
    }
    const JsonCursor keys = top["keyframes"];
    if (keys.size() == 0) keys.fail("needs at least one keyframe");
    for (size_t i = 0; i < keys.size(); ++i) {
        const JsonCursor key = keys[i];
        key.allowOnly({"frame", "pose"});
        const double f = key["frame"].number();
        if (f != std::floor(f) || f < 1 || f > kMaxFrame)
            key["frame"].fail("must be a whole number in 1.." + std::to_string(kMaxFrame));
        Keyframe k;
        k.frame = int(f);
        if (!animation.keyframes.empty() && k.frame <= animation.keyframes.back().frame)
            key["frame"].fail("frame " + std::to_string(k.frame) +
                              " does not come after the previous keyframe's frame " +
                              std::to_string(animation.keyframes.back().frame));
        k.pose = poseFromJson(rig, key["pose"].json(), key["pose"].where());
        animation.keyframes.push_back(std::move(k));
    }
    return animation;
}

Animation readAnimationFile(const Rig& rig, const std::string& path) {
    return animationFromJson(rig, readJsonFile(path), path);
}

double interpolateKeys(const std::vector<double>& t, const std::vector<double>& v,
                       Interpolation interpolation, double frame) {
    if (t.empty() || t.size() != v.size())
        throw Error("interpolateKeys: need as many values as keys, at least one");
    const size_t n = t.size();
    if (frame <= t.front()) return v.front();
    if (frame >= t.back()) return v.back();
    size_t k = 0;
    while (frame >= t[k + 1])
        ++k; // t[k] <= frame < t[k + 1]
    const double h = t[k + 1] - t[k], s = (frame - t[k]) / h;
    if (s == 0) return v[k];
    if (interpolation == Interpolation::Linear) return v[k] + s * (v[k + 1] - v[k]);
    auto slope = [&](size_t i) {
        if (i == 0 || i + 1 == n) return 0.0;
        return pchipSlope(t[i] - t[i - 1], t[i + 1] - t[i], (v[i] - v[i - 1]) / (t[i] - t[i - 1]),
                          (v[i + 1] - v[i]) / (t[i + 1] - t[i]));
    };
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
                 h11 = s3 - s2;
    return h00 * v[k] + h10 * h * slope(k) + h01 * v[k + 1] + h11 * h * slope(k + 1);
}

Pose poseAtFrame(const Rig& rig, const Animation& animation, int frame) {
    Pose pose = restPose(rig);
    std::vector<double> keyFrames, values(animation.keyframes.size());
    for (const Keyframe& k : animation.keyframes)
        keyFrames.push_back(k.frame);
    for (size_t b = 0; b < rig.bones.size(); ++b) {
        if (rig.bones[b].joint.empty()) continue;
        for (int c = 0; c < 3; ++c) {
            bool moves = false;
            for (size_t i = 0; i < values.size(); ++i) {
                values[i] = channel(animation.keyframes[i].pose.angles[b], c);
                moves = moves || values[i] != 0;
            }
            if (moves)
                channel(pose.angles[b], c) =
                    interpolateKeys(keyFrames, values, animation.interpolation, frame);
        }
    }
    pose.source = poseToJson(rig, pose);
    return pose;
}

nlohmann::json poseToJson(const Rig& rig, const Pose& pose) {
    nlohmann::json doc = nlohmann::json::object();
    for (size_t b = 0; b < rig.bones.size() && b < pose.angles.size(); ++b) {
        const JointAngles& a = pose.angles[b];
        if (rig.bones[b].joint.empty() || (a.flexDeg == 0 && a.abdDeg == 0 && a.twistDeg == 0))
            continue;
        doc[rig.bones[b].joint] = {{"flex", a.flexDeg}, {"abd", a.abdDeg}, {"twist", a.twistDeg}};
    }
    return doc;
}

} // namespace handvdb

#include "animation/JointLimits.h"

#include "core/Error.h"

#include <cmath>
#include <cstdio>
#include <map>

namespace handvdb {

namespace {

/// How far the rig may go past a clinical zero that the tables give as an end of the range
/// (MCP and thumb CMC adduction): the skeleton's rest pose has the fingers slightly spread and the
/// thumb slightly abducted, so adduction from rest is possible (docs/animation.md).
constexpr double kAdductionFromRestDeg = 10.0;

AngleRange range(double lo, double hi) {
    return AngleRange{lo, hi};
}

std::string degrees(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", std::abs(v) < 5e-4 ? 0.0 : v);
    return buf;
}

} // namespace

const char* jointTypeName(JointType type) {
    switch (type) {
    case JointType::Wrist:
        return "wrist";
    case JointType::FingerCmc:
        return "CMC";
    case JointType::FingerMcp:
        return "MCP";
    case JointType::FingerPip:
        return "PIP";
    case JointType::FingerDip:
        return "DIP";
    case JointType::ThumbCmc:
        return "thumb CMC";
    case JointType::ThumbMp:
        return "thumb MP";
    case JointType::ThumbIp:
        return "thumb IP";
    }
    return "?";
}

const char* digitName(int digit) {
    static const char* names[] = {"", "thumb", "index", "middle", "ring", "little"};
    return digit >= 1 && digit <= 5 ? names[digit] : "";
}

const char* angleName(int channel) {
    return channel == 0 ? "flex" : channel == 1 ? "abd" : "twist";
}

JointType jointType(const Rig& rig, int b) {
    const RigBone& bone = rig.bones.at(size_t(b));
    if (bone.joint.empty()) throw Error("bone '" + bone.name + "' is rigid and has no joint");
    switch (bone.kind) {
    case BoneKind::Forearm:
    case BoneKind::Carpal:
        return JointType::Wrist;
    case BoneKind::Metacarpal:
        return bone.digit == 1 ? JointType::ThumbCmc : JointType::FingerCmc;
    case BoneKind::Phalanx:
        break;
    }
    int phalanxAncestors = 0;
    for (int p = bone.parent; p >= 0 && rig.bones[size_t(p)].kind == BoneKind::Phalanx;
         p = rig.bones[size_t(p)].parent)
        ++phalanxAncestors;
    if (bone.digit == 1) return phalanxAncestors == 0 ? JointType::ThumbMp : JointType::ThumbIp;
    return phalanxAncestors == 0   ? JointType::FingerMcp
           : phalanxAncestors == 1 ? JointType::FingerPip
                                   : JointType::FingerDip;
}

std::string jointLabel(const Rig& rig, int b) {
    const RigBone& bone = rig.bones.at(size_t(b));
    const JointType type = jointType(rig, b);
    std::string what = jointTypeName(type);
    if (type != JointType::Wrist && type != JointType::ThumbCmc && type != JointType::ThumbMp &&
        type != JointType::ThumbIp && *digitName(bone.digit))
        what = std::string(digitName(bone.digit)) + " " + what;
    return bone.joint + " (" + what + ")";
}

JointRange jointRange(JointType type, int digit) {
    const double add = kAdductionFromRestDeg;
    JointRange r;
    r.source = "AAOS";
    switch (type) {
    case JointType::Wrist:
        // flexion 80, extension 70; radial deviation 20 (abd > 0), ulnar deviation 30.
        r.flex = range(-70, 80);
        r.abd = range(-30, 20);
        break;
    case JointType::FingerCmc: {
        // Total arcs of the 2nd-5th CMC joints (El-Shennawy et al. 2001), centred on rest.
        static const double flexArc[] = {11, 7, 20, 27}, devArc[] = {2, 4, 7, 13},
                            rotArc[] = {5, 5, 27, 22};
        const int i = digit >= 2 && digit <= 5 ? digit - 2 : 1;
        r.flex = range(-flexArc[i] / 2, flexArc[i] / 2);
        r.abd = range(-devArc[i] / 2, devArc[i] / 2);
        r.twist = range(-rotArc[i] / 2, rotArc[i] / 2);
        r.source = "El-Shennawy 2001";
        break;
    }
    case JointType::FingerMcp:
        // flexion 90, extension (hyperextension) 45; abduction 20 away from the middle finger.
        r.flex = range(-45, 90);
        if (digit == 2)
            r.abd = range(-add, 20);
        else if (digit == 3)
            r.abd = range(-20, 20);
        else
            r.abd = range(-20, add);
        break;
    case JointType::FingerPip:
        r.flex = range(0, 100);
        break;
    case JointType::FingerDip:
        r.flex = range(0, 90);
        break;
    case JointType::ThumbCmc:
        // flexion 15, extension 20, abduction 70; axial rotation 10 in all (4D CT, see docs).
        r.flex = range(-20, 15);
        r.abd = range(-add, 70);
        r.twist = range(-5, 5);
        break;
    case JointType::ThumbMp:
        r.flex = range(0, 50);
        break;
    case JointType::ThumbIp:
        r.flex = range(-20, 80);
        break;
    }
    return r;
}

std::vector<JointRange> jointRanges(const Rig& rig) {
    std::vector<JointRange> ranges(rig.bones.size());
    for (size_t b = 0; b < rig.bones.size(); ++b)
        if (!rig.bones[b].joint.empty())
            ranges[b] = jointRange(jointType(rig, int(b)), rig.bones[b].digit);
    return ranges;
}

int clampToJointRanges(const Rig& rig, const std::vector<JointRange>& ranges, int frame, Pose& pose,
                       JointLimitLog& log) {
    int clamped = 0;
    for (size_t b = 0; b < rig.bones.size() && b < pose.angles.size(); ++b) {
        if (rig.bones[b].joint.empty()) continue;
        JointAngles& a = pose.angles[b];
        double* values[3] = {&a.flexDeg, &a.abdDeg, &a.twistDeg};
        for (int c = 0; c < 3; ++c) {
            const AngleRange& r = ranges[b].channel(c);
            const double v = *values[c];
            if (r.contains(v)) continue;
            const double limit = r.clamp(v);
            *values[c] = limit;
            ++clamped;
            LimitExcess* e = nullptr;
            for (LimitExcess& x : log.excesses)
                if (x.bone == int(b) && x.channel == c) e = &x;
            if (!e) {
                log.excesses.push_back(LimitExcess{int(b), c, v, limit, frame, frame, 0});
                e = &log.excesses.back();
            }
            if (std::abs(v - limit) > std::abs(e->worstDeg - e->limitDeg)) {
                e->worstDeg = v;
                e->limitDeg = limit;
            }
            e->firstFrame = std::min(e->firstFrame, frame);
            e->lastFrame = std::max(e->lastFrame, frame);
            ++e->frameCount;
        }
    }
    return clamped;
}

std::vector<std::string> limitWarnings(const Rig& rig, const std::vector<JointRange>& ranges,
                                       const JointLimitLog& log) {
    std::map<int, std::vector<const LimitExcess*>> byBone;
    for (const LimitExcess& e : log.excesses)
        byBone[e.bone].push_back(&e);
    std::vector<std::string> lines;
    for (const auto& [bone, excesses] : byBone) {
        std::string line = "joint " + jointLabel(rig, bone) + ":";
        for (size_t i = 0; i < excesses.size(); ++i) {
            const LimitExcess& e = *excesses[i];
            const AngleRange& r = ranges[size_t(bone)].channel(e.channel);
            line +=
                std::string(i ? ";" : "") + " " + angleName(e.channel) + " reached " +
                degrees(e.worstDeg) + " deg at frame" +
                (e.firstFrame == e.lastFrame
                     ? " " + std::to_string(e.firstFrame)
                     : "s " + std::to_string(e.firstFrame) + "-" + std::to_string(e.lastFrame)) +
                " (" + std::to_string(e.frameCount) + " frame" + (e.frameCount == 1 ? "" : "s") +
                "), outside " + degrees(r.minDeg) + ".." + degrees(r.maxDeg);
        }
        line += " (" + ranges[size_t(bone)].source + "); clamped";
        lines.push_back(line);
    }
    return lines;
}

} // namespace handvdb

#pragma once
/// @file JointLimits.h
/// @brief Active ranges of motion of the hand's joints from clinical tables (AAOS, with finger CMC
/// joints from El-Shennawy et al. 2001; docs/animation.md lists every value and its source), and
/// clamping of poses to them. Degrees, in the rig's angle convention (skeleton/Pose.h): flex > 0
/// toward the palm, abd > 0 toward the thumb side, twist about the bone's own axis; 0 is the
/// skeleton's rest pose.

#include "skeleton/Pose.h"

#include <string>
#include <vector>

namespace handvdb {

enum class JointType {
    Wrist,
    FingerCmc,
    FingerMcp,
    FingerPip,
    FingerDip,
    ThumbCmc,
    ThumbMp,
    ThumbIp
};

/// @brief "wrist", "CMC", "MCP", "PIP", "DIP", "thumb CMC", "thumb MP", "thumb IP".
const char* jointTypeName(JointType type);

/// @brief "thumb", "index", "middle", "ring", "little" for digits 1..5; "" otherwise.
const char* digitName(int digit);

/// @brief What joint moves rig bone `bone`, from the rig's structure alone (no name tables): the
/// wrist block's root is the wrist; a metacarpal's joint is a CMC; a phalanx whose parent is a
/// metacarpal is the MCP (thumb: MP), the next one the PIP (thumb: IP), then the DIP.
/// Throws handvdb::Error for a rigid bone (no joint).
JointType jointType(const Rig& rig, int bone);

/// @brief A joint for messages: "2proxph (index MCP)", "wrist (wrist)".
std::string jointLabel(const Rig& rig, int bone);

struct AngleRange {
    double minDeg = 0, maxDeg = 0;
    bool contains(double deg) const { return deg >= minDeg && deg <= maxDeg; }
    double clamp(double deg) const { return deg < minDeg ? minDeg : deg > maxDeg ? maxDeg : deg; }
};

struct JointRange {
    AngleRange flex, abd, twist;
    std::string source; ///< short citation, e.g. "AAOS"
    const AngleRange& channel(int c) const { return c == 0 ? flex : c == 1 ? abd : twist; }
};

/// @brief The range of a joint type on a digit (1 thumb .. 5 little; abduction's direction depends
/// on the digit: away from the middle finger). The table is in docs/animation.md.
JointRange jointRange(JointType type, int digit);

/// @brief The range of every rig bone's joint (index as in Rig::bones; rigid bones get an empty
/// range that is never used).
std::vector<JointRange> jointRanges(const Rig& rig);

/// @brief Where one angle of one joint left its range.
struct LimitExcess {
    int bone = -1;
    int channel = 0;     ///< 0 flex, 1 abd, 2 twist
    double worstDeg = 0; ///< the angle farthest outside the range
    double limitDeg = 0; ///< the bound it was clamped to (at the worst frame)
    int firstFrame = 0, lastFrame = 0, frameCount = 0;
};

/// @brief Every excess seen while clamping a sequence, one entry per joint and angle.
struct JointLimitLog {
    std::vector<LimitExcess> excesses;
    bool empty() const { return excesses.empty(); }
};

/// @brief "flex", "abd" or "twist".
const char* angleName(int channel);

/// @brief Clamps every joint angle of pose into ranges (from jointRanges) and records what was
/// outside, at this frame, in log. Returns the number of angles clamped.
int clampToJointRanges(const Rig& rig, const std::vector<JointRange>& ranges, int frame, Pose& pose,
                       JointLimitLog& log);

/// @brief One warning line per joint that left its range, in bone order: "joint 2proxph (index
/// MCP): abd reached 35 deg at frames 4-9 (6 frames), outside -10..20 (AAOS); clamped".
std::vector<std::string> limitWarnings(const Rig& rig, const std::vector<JointRange>& ranges,
                                       const JointLimitLog& log);

} // namespace handvdb

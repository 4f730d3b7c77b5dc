#pragma once
/// @file Pose.h
/// @brief Joint angles of one frame, and forward kinematics.
///
/// A pose file is a JSON object keyed by joint (the moving bone's name, or "wrist" for the wrist
/// block): {"2proxph": {"flex": 40, "abd": -10, "twist": 0}, ...}, degrees. flex > 0 curls toward
/// the palm, abd > 0 moves toward the thumb side, twist turns about the bone's own axis. Joints
/// left out stay at 0.

#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace handvdb {

struct JointAngles {
    double flexDeg = 0, abdDeg = 0, twistDeg = 0;
};

/// One JointAngles per rig bone (index as in Rig::bones); rigid bones stay zero.
struct Pose {
    std::vector<JointAngles> angles;
    nlohmann::json source; ///< the pose as given, for metadata
};

/// @brief The rest pose (all angles zero).
Pose restPose(const Rig& rig);

/// @brief Parses a pose document against the rig. Unknown joints are an error that names them all;
/// so are rigid bones, unknown keys and non-numbers.
Pose poseFromJson(const Rig& rig, const nlohmann::json& doc, const std::string& file);
Pose readPoseFile(const Rig& rig, const std::string& path);

/// @brief Rotation of a joint in its bone's rest frame (about the frame origin, the rotation
/// centre): Rz(flex) * Ry(-+abd) * Rx(twist), abduction's sign chosen by handedness.
Mat3 jointRotation(const JointAngles& angles, const std::string& handedness);

/// @brief World transform of every bone in the pose (worldFromBone, mm): composed from the root
/// down, each child turning about its rotation centre in its parent's moved frame.
std::vector<Rigid> worldFromBone(const Rig& rig, const Pose& pose);

} // namespace handvdb

#pragma once
/// @file Animation.h
/// @brief Animation files: poses (skeleton/Pose.h) keyed at frame numbers, and the pose of any
/// frame between them by linear or smooth interpolation of every joint angle. Degrees; frames are
/// 1-based integers. Format: docs/animation.md.

#include "skeleton/Pose.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace handvdb {

enum class Interpolation {
    Linear, ///< straight lines between keyframes
    /// Monotone piecewise-cubic Hermite (PCHIP: Fritsch and Carlson 1980, harmonic-mean slopes of
    /// Fritsch and Butland 1984), slope 0 at the first and last keyframe: C1, passes through every
    /// keyframe, never overshoots (each value stays between its two neighbouring keyframes).
    Smooth
};

/// @brief "linear" or "smooth".
const char* interpolationName(Interpolation interpolation);

struct Keyframe {
    int frame = 1; ///< 1-based frame number
    Pose pose;     ///< joints left out are 0
};

struct Animation {
    std::string source; ///< the file it was read from
    Interpolation interpolation = Interpolation::Smooth;
    double fps = 24.0;               ///< playback rate (metadata only)
    std::vector<Keyframe> keyframes; ///< at least one, frames increasing

    /// Frames run from 1 to the last keyframe's frame.
    int frameCount() const { return keyframes.empty() ? 0 : keyframes.back().frame; }
};

/// @brief Parses an animation document against the rig: {"format": "handvdb-animation",
/// "version": 1, "fps": 24, "interpolation": "smooth", "keyframes": [{"frame": 1, "pose": {...}},
/// ...]}; only "keyframes" is required. Keyframe frames are integers >= 1, strictly increasing;
/// poses are checked like pose files (unknown joints, rigid bones, unknown keys are errors). Every
/// problem is a one-line handvdb::Error naming the file and the key.
Animation animationFromJson(const Rig& rig, const nlohmann::json& doc, const std::string& file);
Animation readAnimationFile(const Rig& rig, const std::string& path);

/// @brief Value at frame of a curve through (keyFrames[i], values[i]) (keyFrames increasing, at
/// least one key): before the first key the first value, after the last key the last value, in
/// between linear or smooth (see Interpolation). Exactly values[i] at keyFrames[i].
double interpolateKeys(const std::vector<double>& keyFrames, const std::vector<double>& values,
                       Interpolation interpolation, double frame);

/// @brief The pose at a frame: every joint's flex, abd and twist interpolated independently
/// between the keyframes (a joint a keyframe leaves out is 0 there). Not clamped to joint ranges
/// (animation/JointLimits.h does that). Its source is the interpolated angles as a pose document
/// (joints with a non-zero angle only).
Pose poseAtFrame(const Rig& rig, const Animation& animation, int frame);

/// @brief A pose as a pose document: every joint with a non-zero angle, {"flex", "abd", "twist"}.
nlohmann::json poseToJson(const Rig& rig, const Pose& pose);

} // namespace handvdb

#pragma once
/// @file Demo.h
/// @brief The main job on the built-in hand, end to end: skeleton -> rig with the built-in
/// anatomy (pipeline/Prepare.h, tendons and muscles) -> the paper's index
/// finger swinging from side to side (samples/animations/index-wave.json) -> a .vdb sequence of
/// every organ the rig has, marching-tetrahedra meshes, palmar and dorsal renders per frame and a
/// contact sheet of them. What `handvdb demo` (and `make demo`) runs.

#include "pipeline/Animate.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace handvdb {

struct DemoOptions {
    double voxelSizeMm = 0.5;
    int imageWidth = 480, imageHeight = 720;
    FrameSpan frames{1, 0}; ///< empty: every frame of the wave
    bool progress = false;  ///< progress bar on stderr (terminal only)
};

struct DemoReport {
    std::vector<std::string> files; ///< everything written, in order
    std::vector<std::string> lines; ///< a summary to print: what was done and where it is
};

/// @brief The demo's animation: the index finger's MCP abducting toward the thumb and back past
/// rest toward the middle finger, as an animation document (the same as
/// samples/animations/index-wave.json).
nlohmann::json indexWaveAnimation();

/// @brief Runs the demo into outDir (created if missing); every file is written atomically.
DemoReport runDemo(const std::string& outDir, const DemoOptions& options = {});

} // namespace handvdb

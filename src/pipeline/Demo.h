#pragma once
/// @file Demo.h
/// @brief The main job on the built-in hand, end to end: skeleton -> rig -> sparse level sets ->
/// marching-tetrahedra meshes -> validation renders. What `handvdb demo` (and `make demo`) runs.

#include <string>
#include <vector>

namespace handvdb {

struct DemoOptions {
    double voxelSizeMm = 0.5;
    int imageWidth = 480, imageHeight = 720;
};

struct DemoReport {
    std::vector<std::string> files; ///< everything written, in order
    std::vector<std::string> lines; ///< a summary to print
};

/// @brief Runs the demo into outDir (created if missing); every file is written atomically.
DemoReport runDemo(const std::string& outDir, const DemoOptions& options = {});

} // namespace handvdb

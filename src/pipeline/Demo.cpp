#include "pipeline/Demo.h"

#include "core/Clock.h"
#include "core/Error.h"
#include "io/AtomicFile.h"
#include "io/PngIo.h"
#include "io/RigFile.h"
#include "io/SkeletonObj.h"
#include "pipeline/Prepare.h"
#include "render/ContactSheet.h"
#include "skeleton/DefaultHand.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace handvdb {

namespace {

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, fmt, a, b, c);
    return buf;
}

} // namespace

nlohmann::json indexWaveAnimation() {
    return nlohmann::json::parse(R"({
  "format": "handvdb-animation",
  "version": 1,
  "fps": 12,
  "interpolation": "smooth",
  "keyframes": [
    {"frame": 1, "pose": {}},
    {"frame": 3, "pose": {"2proxph": {"abd": 20}}},
    {"frame": 6, "pose": {"2proxph": {"abd": -10}}},
    {"frame": 8, "pose": {}}
  ]
})");
}

DemoReport runDemo(const std::string& outDir, const DemoOptions& options) {
    DemoReport report;
    auto t0 = std::chrono::steady_clock::now();
    // The built-in hand goes through exactly the steps real data does.
    const std::vector<NamedMesh> bones = buildDefaultHandSkeleton();
    const std::string skeletonPath = outDir + "/skeleton.obj";
    writeSkeletonObj(bones, skeletonPath);
    PrepareOptions prepare;
    prepare.skeleton = skeletonPath;
    prepare.anatomy = "builtin";
    prepare.skin = "builtin";
    const Rig rig = prepareRig(prepare).rig;
    const std::string rigPath = outDir + "/rig.json";
    writeRigFile(rig, rigPath);
    report.files.insert(report.files.end(), {skeletonPath, rigPath});
    report.lines.push_back(format("rigged the built-in hand (%.0f bones, %.0f tendon and muscle "
                                  "curves) in %.2f s -> ",
                                  double(rig.bones.size()), double(rig.anatomy.curves.size()),
                                  secondsSince(t0)) +
                           rigPath);

    const std::string animationPath = outDir + "/index-wave.json";
    writeTextFileAtomically(animationPath, indexWaveAnimation().dump(2) + "\n");
    report.files.push_back(animationPath);
    const Animation animation = animationFromJson(rig, indexWaveAnimation(), animationPath);

    t0 = std::chrono::steady_clock::now();
    AnimateOptions animateOptions;
    animateOptions.voxelSizeMm = options.voxelSizeMm;
    animateOptions.frames = options.frames;
    animateOptions.meshes = true;
    animateOptions.renderViews = {"palmar", "dorsal"};
    animateOptions.imageWidth = options.imageWidth;
    animateOptions.imageHeight = options.imageHeight;
    animateOptions.progress = options.progress;
    const AnimationPlan plan = planAnimation(rig, animation, animateOptions);
    for (const std::string& w : plan.warnings)
        report.lines.push_back("warning: " + w);
    const AnimateReport sequence = animate(rig, animation, plan, outDir, animateOptions);
    report.files.insert(report.files.end(), sequence.files.begin(), sequence.files.end());
    std::string organs;
    for (const std::string& o : sequence.organs)
        organs += (organs.empty() ? "" : ", ") + o;
    const int n = plan.frames.count();
    const double seconds = secondsSince(t0);
    report.lines.push_back(format("index finger wave: %.0f frames at %.2f mm in %.1f s", n,
                                  options.voxelSizeMm, seconds) +
                           format(" (%.1f s per frame)", seconds / std::max(1, n)));
    auto span = [&](const std::string& stem, const std::string& ext) {
        return sequenceFileName(stem, plan.frames.first, ext) + " .. " +
               sequenceFileName(stem, plan.frames.last, ext);
    };
    report.lines.push_back("  VDB sequence (grids " + organs + "): " + outDir + "/" +
                           span("hand", "vdb"));
    for (const std::string& organ : sequence.organs)
        report.lines.push_back("  " + organ + " meshes: " + outDir + "/meshes/" +
                               span(organ, "ply"));
    report.lines.push_back("  renders: " + outDir + "/renders/" + span("palmar", "png") + ", " +
                           span("dorsal", "png"));

    // One row of tiles per view, frames left to right.
    t0 = std::chrono::steady_clock::now();
    std::vector<PngImage> tiles;
    std::vector<std::string> labels;
    for (const std::string& view : animateOptions.renderViews)
        for (int f = plan.frames.first; f <= plan.frames.last; ++f) {
            tiles.push_back(readPng(outDir + "/renders/" + sequenceFileName(view, f, "png")));
            labels.push_back(std::to_string(f));
        }
    ContactSheetOptions sheetOptions;
    sheetOptions.columns = std::min(n, 12);
    const std::string sheetPath = outDir + "/contact_sheet.png";
    writePng(sheetPath, contactSheet(tiles, labels, sheetOptions));
    report.files.push_back(sheetPath);
    report.lines.push_back("  contact sheet (palmar row" + std::string(n > 12 ? "s" : "") +
                           ", then dorsal): " + sheetPath);
    return report;
}

} // namespace handvdb

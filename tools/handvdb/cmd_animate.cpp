// handvdb animate: an animation file in, a sequence of .vdb frames (and meshes, renders) out.
#include "Commands.h"

#include "core/Error.h"
#include "io/RigFile.h"
#include "pipeline/Animate.h"
#include "render/Camera.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace handvdb::cli {

namespace {

struct AnimateArgs {
    std::string rig, animation, outDir, frames, renders;
    double voxel = 0.5;
    bool meshes = false, half = false, density = false, strict = false;
    int width = 480, height = 720;
    double skinOpacity = 0.35;
    double skinSmoothing = 0.0;
};

void runAnimate(const AnimateArgs& a) {
    const auto t0 = std::chrono::steady_clock::now();
    if (a.width <= 0 || a.height <= 0 || a.width > 16384 || a.height > 16384)
        throw Error("animate: --width and --height must be in 1..16384");
    if (!(a.skinOpacity >= 0 && a.skinOpacity <= 1))
        throw Error("animate: --skin-opacity must be in [0, 1]");
    const Rig rig = readRigFile(a.rig);
    const Animation animation = readAnimationFile(rig, a.animation);
    AnimateOptions options;
    options.voxelSizeMm = a.voxel;
    options.skinSmoothingMm = a.skinSmoothing;
    options.frames = parseFrameSpan(a.frames, animation.frameCount());
    options.strict = a.strict;
    options.halfFloat = a.half;
    options.density = a.density;
    options.meshes = a.meshes;
    options.renderViews = splitList(a.renders);
    options.imageWidth = a.width;
    options.imageHeight = a.height;
    options.skinOpacity = a.skinOpacity;
    options.progress = true;
    const AnimationPlan plan = planAnimation(rig, animation, options);
    for (const std::string& w : plan.warnings)
        std::cerr << "handvdb: warning: " << w << "\n";
    const AnimateReport report = animate(rig, animation, plan, a.outDir, options);
    double total = 0;
    for (double s : report.frameSeconds)
        total += s;
    std::string organs;
    for (const std::string& o : report.organs)
        organs += (organs.empty() ? "" : ", ") + o;
    std::printf("wrote frames %d-%d of %d (%s%s) to %s: %zu files, %.2f s per frame\n",
                plan.frames.first, plan.frames.last, animation.frameCount(), organs.c_str(),
                a.density ? " + density" : "", a.outDir.c_str(), report.files.size(),
                report.frameSeconds.empty() ? 0.0 : total / report.frameSeconds.size());
    std::printf("first %s, last %s; done in %.1f s\n", report.files.front().c_str(),
                (std::filesystem::path(a.outDir) /
                 sequenceFileName(options.prefix, plan.frames.last, "vdb"))
                    .string()
                    .c_str(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

} // namespace

void addAnimateCommand(CLI::App& app) {
    auto args = std::make_shared<AnimateArgs>();
    auto* cmd = app.add_subcommand(
        "animate", "Animation (keyframed poses) -> one .vdb per frame (DIR/hand_0001.vdb, ...), "
                   "optionally meshes and renders");
    cmd->add_option("--rig", args->rig, "rig file from `handvdb prepare`")->required();
    cmd->add_option("--animation", args->animation, "animation JSON (docs/animation.md)")
        ->required();
    cmd->add_option("--voxel", args->voxel, "voxel size in mm")->required();
    cmd->add_option("--out-dir", args->outDir, "folder for the sequence (created if missing)")
        ->required();
    cmd->add_option("--frames", args->frames,
                    "only frames A-B (or A), 1-based inclusive, e.g. to split across machines");
    cmd->add_flag("--meshes", args->meshes,
                  "also write DIR/meshes/ORGAN_NNNN.ply per organ (marching tetrahedra)");
    std::string views;
    for (const auto& n : cameraPresetNames())
        views += (views.empty() ? "" : ", ") + n;
    cmd->add_option("--renders", args->renders,
                    "comma-separated views to render per frame to DIR/renders/VIEW_NNNN.png (" +
                        views + ")");
    cmd->add_option("--width", args->width, "render width (pixels)")->capture_default_str();
    cmd->add_option("--height", args->height, "render height (pixels)")->capture_default_str();
    cmd->add_option("--skin-opacity", args->skinOpacity, "skin opacity in renders, [0,1]")
        ->capture_default_str();
    addSkinSmoothingOption(*cmd, args->skinSmoothing);
    cmd->add_flag("--half", args->half, "store grid values as half floats");
    cmd->add_flag("--density", args->density,
                  "add fog grids ORGAN_density and density (union) for volume shaders");
    cmd->add_flag("--strict", args->strict,
                  "reject joint angles outside the clinical ranges instead of clamping them");
    cmd->callback([args] { runAnimate(*args); });
}

} // namespace handvdb::cli

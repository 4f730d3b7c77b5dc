#include "Commands.h"

#include "pipeline/Demo.h"

#include <chrono>
#include <cstdio>

namespace handvdb::cli {

void addDemoCommand(CLI::App& app) {
    struct Args {
        std::string outDir = "demo-out";
        double voxel = 0.5;
        std::string frames;
    };
    auto args = std::make_shared<Args>();
    auto* cmd = app.add_subcommand(
        "demo", "The built-in hand end to end: rig, the index finger wave as a .vdb sequence, "
                "meshes, palmar and dorsal renders per frame and a contact sheet");
    cmd->add_option("--out-dir", args->outDir, "folder for everything the demo writes")
        ->capture_default_str();
    cmd->add_option("--voxel", args->voxel, "voxel size in mm")->capture_default_str();
    cmd->add_option("--frames", args->frames, "only frames A-B of the wave (default: all)");
    cmd->callback([args] {
        const auto t0 = std::chrono::steady_clock::now();
        DemoOptions opt;
        opt.voxelSizeMm = args->voxel;
        opt.frames = parseFrameSpan(args->frames,
                                    indexWaveAnimation()["keyframes"].back()["frame"].get<int>());
        opt.progress = true;
        const DemoReport report = runDemo(args->outDir, opt);
        for (const std::string& line : report.lines)
            std::printf("%s\n", line.c_str());
        std::printf("demo finished in %.1f s: %zu files under %s\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                    report.files.size(), args->outDir.c_str());
    });
}

} // namespace handvdb::cli

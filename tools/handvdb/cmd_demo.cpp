#include "Commands.h"

#include "pipeline/Demo.h"

#include <chrono>
#include <cstdio>

namespace handvdb::cli {

void addDemoCommand(CLI::App& app) {
    struct Args {
        std::string outDir = "demo-out";
        double voxel = 0.5;
    };
    auto args = std::make_shared<Args>();
    auto* cmd = app.add_subcommand(
        "demo", "The built-in hand end to end: rig, level sets (.vdb), meshes and renders");
    cmd->add_option("--out-dir", args->outDir, "folder for everything the demo writes")
        ->capture_default_str();
    cmd->add_option("--voxel", args->voxel, "voxel size in mm")->capture_default_str();
    cmd->callback([args] {
        const auto t0 = std::chrono::steady_clock::now();
        DemoOptions opt;
        opt.voxelSizeMm = args->voxel;
        const DemoReport report = runDemo(args->outDir, opt);
        for (const std::string& line : report.lines) std::printf("%s\n", line.c_str());
        std::printf("wrote:\n");
        for (const std::string& f : report.files) std::printf("  %s\n", f.c_str());
        std::printf("demo finished in %.1f s\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    });
}

} // namespace handvdb::cli

#include "Commands.h"

#include "pipeline/Frame.h"

#include <chrono>
#include <cstdio>

namespace handvdb::cli {

void addSampleCommand(CLI::App& app) {
    struct Args {
        std::string rig, pose, out;
        double voxel = 0.5, skinSmoothing = 0.0;
        bool half = false;
    };
    auto args = std::make_shared<Args>();
    auto* cmd =
        app.add_subcommand("sample", "Sample the organs of one pose into sparse level sets (.vdb)");
    cmd->add_option("--rig", args->rig, "rig file from `handvdb prepare`")->required();
    cmd->add_option("--pose", args->pose,
                    "pose file (JSON joint angles, degrees); rest pose if absent");
    cmd->add_option("--voxel", args->voxel, "voxel size in mm")->required();
    cmd->add_option("--out", args->out, "output .vdb file")->required();
    addSkinSmoothingOption(*cmd, args->skinSmoothing);
    cmd->add_flag("--half", args->half, "store values as half floats");
    cmd->callback([args] {
        const auto t0 = std::chrono::steady_clock::now();
        const Rig rig = readRigFile(args->rig);
        const Pose pose = args->pose.empty() ? restPose(rig) : readPoseFile(rig, args->pose);
        FrameOptions opt;
        opt.voxelSizeMm = args->voxel;
        opt.skinSmoothingMm = args->skinSmoothing;
        const FrameResult frame = sampleFrame(rig, pose, opt);
        writeFrameVdb(frame, args->out, args->half);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        for (const auto& g : frame.grids)
            std::printf("%-7s %10llu active voxels\n", g->getName().c_str(),
                        (unsigned long long)g->activeVoxelCount());
        std::printf("wrote %s in %.2f s\n", args->out.c_str(), seconds);
    });
}

} // namespace handvdb::cli

#include "Commands.h"

#include "io/RigFile.h"
#include "io/SkeletonObj.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"

#include <chrono>
#include <cstdio>

namespace handvdb::cli {

void addPrepareCommand(CLI::App& app) {
    struct Args {
        std::string skeleton = "builtin", out;
    };
    auto args = std::make_shared<Args>();
    auto* cmd = app.add_subcommand(
        "prepare", "Rig a skeleton: bone parents, rotation centres, frames and HRBF shapes -> rig.json");
    cmd->add_option("--skeleton", args->skeleton,
                    "skeleton mesh: OBJ with one group per bone, a folder of per-bone STL files, or "
                    "'builtin' (the default) for the built-in hand");
    cmd->add_option("--out", args->out, "rig file to write (JSON)")->required();
    cmd->callback([args] {
        const auto t0 = std::chrono::steady_clock::now();
        const auto bones = args->skeleton == "builtin" ? buildDefaultHandSkeleton()
                                                       : readSkeleton(args->skeleton);
        Rig rig = buildRig(bones);
        rig.source = args->skeleton;
        writeRigFile(rig, args->out);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("%-11s %-11s %-10s %5s %7s %7s %7s  %s\n", "bone", "parent", "kind", "digit",
                    "centres", "mean", "p95", "rotation centre (mm, world)");
        for (const RigBone& b : rig.bones) {
            std::printf("%-11s %-11s %-10s %5d %7zu %7.3f %7.3f  %s (%.1f %.1f %.1f)\n",
                        b.name.c_str(), b.parent < 0 ? "-" : rig.bones[b.parent].name.c_str(),
                        boneKindName(b.kind), b.digit, b.fit.centres, b.fit.meanErrorMm,
                        b.fit.p95ErrorMm, b.rotationCenterMethod.c_str(), b.rotationCenterMm.x(),
                        b.rotationCenterMm.y(), b.rotationCenterMm.z());
        }
        std::printf("%s hand, %zu bones rigged in %.2f s -> %s\n", rig.hand.handedness.c_str(),
                    rig.bones.size(), seconds, args->out.c_str());
    });
}

} // namespace handvdb::cli

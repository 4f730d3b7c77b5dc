#include "Commands.h"

#include "io/AnatomyFile.h"
#include "io/RigFile.h"
#include "pipeline/Prepare.h"

#include <chrono>
#include <cstdio>

namespace handvdb::cli {

void addPrepareCommand(CLI::App& app) {
    struct Args {
        PrepareOptions prepare;
        std::string out, anatomyOut;
    };
    auto args = std::make_shared<Args>();
    auto* cmd = app.add_subcommand("prepare", "Rig a skeleton (bone parents, rotation centres, "
                                              "frames, HRBF shapes), fix its tendons and "
                                              "muscles to the bones and place the skin's "
                                              "control points -> rig.json");
    cmd->add_option(
        "--skeleton", args->prepare.skeleton,
        "skeleton mesh: OBJ with one group per bone, a folder of per-bone STL files, or "
        "'builtin' (the default) for the built-in hand");
    auto* anatomy =
        cmd->add_option("--anatomy", args->prepare.anatomy,
                        "tendons and muscles: an anatomy JSON file "
                        "(docs/anatomy-format.md), 'builtin' (the default: ours, placed "
                        "on the rig's bones) or 'none'");
    auto* myohand = cmd->add_option("--myohand-tendons", args->prepare.myohandTendons,
                                    "import MyoHand's tendons.json instead of --anatomy");
    myohand->excludes(anatomy);
    cmd->add_flag("--forearm-bellies", args->prepare.myohandForearmBellies,
                  "with --myohand-tendons: the extrinsic muscles get bellies in the forearm "
                  "(docs/anatomy-format.md, Forearm bellies; the skin over them has known "
                  "limits)")
        ->needs(myohand);
    cmd->add_option("--skin", args->prepare.skin,
                    "skin: 'builtin' (regions and control points over the bones, tendons and "
                    "muscles, docs/skin.md; see its known limits) or 'none' (the default)")
        ->check(CLI::IsMember({"builtin", "none"}));
    cmd->add_option(
        "--anatomy-out", args->anatomyOut,
        "also write the anatomy used as an anatomy JSON file (world rest pose), to edit");
    cmd->add_option("--out", args->out, "rig file to write (JSON)")->required();
    cmd->callback([args] {
        const auto t0 = std::chrono::steady_clock::now();
        const PreparedRig prepared = prepareRig(args->prepare);
        const Rig& rig = prepared.rig;
        writeRigFile(rig, args->out);
        if (!args->anatomyOut.empty()) writeAnatomyFile(prepared.anatomy, args->anatomyOut);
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
        size_t tendons = 0, muscles = 0, bellies = 0;
        for (const AnatomyCurve& c : rig.anatomy.curves) {
            ++(c.kind == CurveKind::Tendon ? tendons : muscles);
            bellies += c.hasBelly();
        }
        const std::string withBellies =
            bellies > 0 ? " (" + std::to_string(bellies) + " with a belly)" : "";
        std::printf(
            "%s hand, %zu bones, %zu tendons%s, %zu muscles, %zu wraps, %zu skin regions with "
            "%zu control points rigged in %.2f s -> %s\n",
            rig.hand.handedness.c_str(), rig.bones.size(), tendons, withBellies.c_str(), muscles,
            rig.anatomy.wraps.size(), rig.skin.regions.size(), rig.skin.points.size(), seconds,
            args->out.c_str());
        if (!args->anatomyOut.empty()) std::printf("anatomy -> %s\n", args->anatomyOut.c_str());
        for (const std::string& w : prepared.warnings)
            std::fprintf(stderr, "handvdb: warning: %s\n", w.c_str());
    });
}

} // namespace handvdb::cli

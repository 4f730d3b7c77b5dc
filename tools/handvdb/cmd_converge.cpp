// handvdb converge: every organ of a rig sampled at several voxel sizes, each iso-surface
// measured against the organ's function; table (Markdown, JSON) and plot (SVG).
#include "Commands.h"

#include "compare/Convergence.h"
#include "core/Error.h"
#include "io/AtomicFile.h"
#include "io/RigFile.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace handvdb::cli {

namespace {

struct ConvergeArgs {
    std::string rig, pose, voxels = "2,1,0.5,0.25", outDir, label;
    bool quiet = false;
};

std::vector<double> parseVoxels(const std::string& text) {
    std::vector<double> v;
    for (const std::string& item : splitList(text)) {
        size_t used = 0;
        double h = 0;
        try {
            h = std::stod(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used != item.size() || !(h > 0) || !std::isfinite(h))
            throw Error("converge: --voxels: '" + item + "' is not a positive number of mm");
        v.push_back(h);
    }
    return v;
}

void runConverge(const ConvergeArgs& a) {
    const std::vector<double> voxels = convergenceVoxelSizes(parseVoxels(a.voxels), "converge");
    for (double h : voxels)
        if (h > 20)
            throw Error("converge: voxel size " + std::to_string(h) +
                        " mm is coarser "
                        "than a finger: use at most 20 mm");
    const Rig rig = readRigFile(a.rig);
    const Pose pose = a.pose.empty() ? restPose(rig) : readPoseFile(rig, a.pose);
    auto progress = [&](const std::string& line) {
        if (!a.quiet) std::fprintf(stderr, "%s\n", line.c_str());
    };
    ConvergenceReport report = convergeRig(rig, pose, voxels, progress);
    report.source = a.label.empty() ? a.rig : a.label;
    report.pose = a.pose;

    namespace fs = std::filesystem;
    const std::string json = (fs::path(a.outDir) / "convergence.json").string();
    const std::string md = (fs::path(a.outDir) / "convergence.md").string();
    const std::string svg = (fs::path(a.outDir) / "convergence.svg").string();
    writeTextFileAtomically(json, convergenceJson(report).dump(2) + "\n");
    writeTextFileAtomically(md, convergenceMarkdown(report));
    writeTextFileAtomically(svg, convergencePlotSvg(report));

    std::printf("%-8s %8s %10s %10s %10s %10s %9s %12s %9s %9s\n", "organ", "voxel mm", "mean mm",
                "RMS mm", "p95 mm", "max mm", "order RMS", "voxels", "grid MB", "seconds");
    for (const OrganConvergence& c : report.organs)
        for (size_t i = 0; i < c.resolutions.size(); ++i) {
            const ResolutionResult& r = c.resolutions[i];
            char order[32] = "-";
            if (i > 0 && std::isfinite(c.orderRms[i - 1]))
                std::snprintf(order, sizeof(order), "%.2f", c.orderRms[i - 1]);
            std::printf("%-8s %8g %10.4g %10.4g %10.4g %10.4g %9s %12zu %9.1f %9.2f\n",
                        c.organ.c_str(), r.voxelSizeMm, r.error.meanMm, r.error.rmsMm,
                        r.error.p95Mm, r.error.maxMm, order, r.activeVoxels, r.gridBytes / 1e6,
                        r.sampleSeconds + r.meshSeconds + r.errorSeconds);
        }
    for (const OrganConvergence& c : report.organs)
        std::printf("%s: fitted order mean %.2f, RMS %.2f, max %.2f\n", c.organ.c_str(),
                    c.fittedOrderMean, c.fittedOrderRms, c.fittedOrderMax);
    std::printf("wrote %s, %s, %s in %.1f s\n", json.c_str(), md.c_str(), svg.c_str(),
                report.totalSeconds);
}

} // namespace

void addConvergeCommand(CLI::App& app) {
    auto args = std::make_shared<ConvergeArgs>();
    auto* cmd = app.add_subcommand(
        "converge", "Sample every organ of a rig at several voxel sizes and measure each "
                    "iso-surface against the organ's function (error, observed order, voxels, "
                    "memory, time): convergence.md, convergence.json, convergence.svg");
    cmd->add_option("--rig", args->rig, "rig file from `handvdb prepare`")->required();
    cmd->add_option("--pose", args->pose, "pose file (JSON joint angles); rest pose if absent");
    cmd->add_option("--voxels", args->voxels, "comma-separated voxel sizes (mm)")
        ->capture_default_str();
    cmd->add_option("--out-dir", args->outDir, "folder for the table and plot (created if missing)")
        ->required();
    cmd->add_option("--label", args->label,
                    "name of the source in the reports (default: the rig path)");
    cmd->add_flag("--quiet", args->quiet, "no progress lines on stderr");
    cmd->callback([args] { runConverge(*args); });
}

} // namespace handvdb::cli

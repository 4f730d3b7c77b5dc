// handvdb validate: each organ rendered from its marching-tetrahedra mesh and from its scalar
// function, with diff images and silhouette/depth metrics (render/Validation.h).
#include "Commands.h"

#include "core/Clock.h"
#include "core/Error.h"
#include "io/RigFile.h"
#include "pipeline/Frame.h"
#include "pipeline/HandBounds.h"
#include "pipeline/OrganFields.h"
#include "polygonize/MarchingTetrahedra.h"
#include "render/Validation.h"

#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>

namespace handvdb::cli {

namespace {

struct ValidateArgs {
    std::string rig, pose, outDir, views = "palmar,dorsal,radial", organs, frame = "hand";
    double voxel = 0.5;
    int width = 512, height = 512;
    int ao = 8;
};

void runValidate(const ValidateArgs& a) {
    if (a.width <= 0 || a.height <= 0 || a.width > 16384 || a.height > 16384)
        throw Error("validate: --width and --height must be in 1..16384");
    const std::vector<std::string> views = splitList(a.views);
    if (views.empty()) throw Error("validate: --views is empty");
    for (const auto& v : views)
        cameraPresetDirection(v); // unknown view: fail before any work

    const Rig rig = readRigFile(a.rig);
    const Pose pose = a.pose.empty() ? restPose(rig) : readPoseFile(rig, a.pose);
    const auto organs = selectOrgans(organFields(rig, pose), splitList(a.organs), "validate");
    const Aabb bounds = handViewBounds(rig, worldFromBone(rig, pose), a.frame);

    auto t0 = std::chrono::steady_clock::now();
    FrameOptions frameOptions;
    frameOptions.voxelSizeMm = a.voxel;
    const FrameResult frame = sampleFrame(rig, pose, frameOptions);
    std::fprintf(stderr, "sampled %zu grid(s) at %g mm in %.2f s\n", frame.grids.size(), a.voxel,
                 secondsSince(t0));

    std::vector<OrganField> fields;
    std::vector<TriangleMesh> meshes;
    for (const auto& [name, field] : organs) {
        openvdb::FloatGrid::ConstPtr grid;
        for (const auto& g : frame.grids)
            if (g->getName() == name) grid = openvdb::gridConstPtrCast<openvdb::FloatGrid>(g);
        if (!grid) throw Error("validate: the sampler made no '" + name + "' grid");
        t0 = std::chrono::steady_clock::now();
        meshes.push_back(marchingTetrahedra(*grid));
        std::fprintf(stderr, "meshed %s: %zu triangles in %.2f s\n", name.c_str(),
                     meshes.back().triangles.size(), secondsSince(t0));
        if (meshes.back().triangles.empty())
            throw Error("validate: the '" + name + "' grid has no surface at " +
                        std::to_string(a.voxel) + " mm");
        fields.push_back(field);
    }

    RenderOptions options;
    options.aoSamples = a.ao;
    t0 = std::chrono::steady_clock::now();
    const auto results = validateRenders(fields, meshes, views, bounds, a.width, a.height, options);
    std::fprintf(stderr, "rendered %zu image pairs in %.2f s\n", results.size(), secondsSince(t0));

    ValidationContext context;
    context.rig = a.rig;
    context.pose = a.pose;
    context.voxelSizeMm = a.voxel;
    // Black in the diff image at half a voxel: a mesh further off than that is suspicious.
    context.diffDepthScaleMm = 0.5 * a.voxel;
    writeValidation(a.outDir, results, context);

    std::printf("%-8s %-14s %12s %12s %14s %13s %12s\n", "organ", "view", "covered", "mismatch%",
                "mean depth mm", "max depth mm", "mean/voxel");
    for (const auto& v : results) {
        const ImageComparison& c = v.comparison;
        std::printf("%-8s %-14s %12zu %12.3f %14.4f %13.3f %12.3f\n", v.organ.c_str(),
                    v.view.c_str(), c.coveredBoth, c.silhouetteMismatchPercent,
                    c.meanDepthDifference, c.maxDepthDifference, c.meanDepthDifference / a.voxel);
    }
    std::printf("wrote %s/validation.json, validation.md and %zu images\n", a.outDir.c_str(),
                3 * results.size());
}

} // namespace

void addValidateCommand(CLI::App& app) {
    auto args = std::make_shared<ValidateArgs>();
    auto* cmd = app.add_subcommand(
        "validate", "Render each organ from its mesh and from its function; diff images + metrics");
    cmd->add_option("--rig", args->rig, "Rig JSON")->required();
    cmd->add_option("--pose", args->pose, "Pose JSON (default: rest pose)");
    cmd->add_option("--voxel", args->voxel, "Voxel size of the sampled grids (mm)")
        ->capture_default_str();
    cmd->add_option("--out-dir", args->outDir, "Folder for the images, validation.json and .md")
        ->required();
    cmd->add_option("--views", args->views, "Comma-separated views")->capture_default_str();
    cmd->add_option("--organs", args->organs, "Comma-separated organs (default: all the rig has)");
    cmd->add_option("--frame", args->frame,
                    "Views framed on: hand (hand bones + wrist end of the forearm) or all")
        ->capture_default_str();
    cmd->add_option("--width", args->width, "Image width (pixels)")->capture_default_str();
    cmd->add_option("--height", args->height, "Image height (pixels)")->capture_default_str();
    cmd->add_option("--ao", args->ao,
                    "Ambient-occlusion rays per point (0 = off; metrics do not "
                    "depend on it)")
        ->capture_default_str();
    cmd->callback([args] { runValidate(*args); });
}

} // namespace handvdb::cli

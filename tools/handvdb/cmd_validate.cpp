// handvdb validate: each organ rendered from its marching-tetrahedra mesh and from its scalar
// function, with diff images and silhouette/depth metrics (render/Validation.h).
#include "Commands.h"

#include "core/Error.h"

#include <memory>

namespace handvdb::cli {

namespace {
struct ValidateArgs {
    std::string rig, pose, outDir, views = "palmar,dorsal,radial", organs;
    double voxel = 0.5;
    int width = 512, height = 512;
};
} // namespace

void addValidateCommand(CLI::App& app) {
    auto args = std::make_shared<ValidateArgs>();
    auto* cmd = app.add_subcommand(
        "validate", "Render each organ from its mesh and from its function; diff images + metrics");
    cmd->add_option("--rig", args->rig, "Rig JSON")->required();
    cmd->add_option("--pose", args->pose, "Pose JSON");
    cmd->add_option("--voxel", args->voxel, "Voxel size of the sampled grids (mm)")->capture_default_str();
    cmd->add_option("--out-dir", args->outDir, "Folder for the images and validation.json")->required();
    cmd->add_option("--views", args->views, "Comma-separated views")->capture_default_str();
    cmd->add_option("--organs", args->organs, "Comma-separated organs (default: all)");
    cmd->add_option("--width", args->width, "Image width (pixels)")->capture_default_str();
    cmd->add_option("--height", args->height, "Image height (pixels)")->capture_default_str();
    // Once the rig pipeline exists: build the OrganFields, sample and mesh them, then
    // writeValidation(outDir, validateRenders(fields, meshes, views, handBounds, w, h)).
    cmd->callback([args] {
        throw Error("validate: not available yet (needs the rig pipeline, src/pipeline)");
    });
}

} // namespace handvdb::cli

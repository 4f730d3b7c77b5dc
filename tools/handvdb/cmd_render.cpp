// handvdb render: ray-traced PNG of the organs (from a .vdb file's level sets, or from a rig).
#include "Commands.h"

#include "core/Error.h"
#include "io/PngIo.h"
#include "io/RigFile.h"
#include "pipeline/HandBounds.h"
#include "pipeline/OrganFields.h"
#include "render/Renderer.h"
#include "render/VdbScene.h"

#include <iostream>
#include <memory>
#include <sstream>

namespace handvdb::cli {

namespace {

struct RenderArgs {
    std::string vdb, rig, pose, view = "palmar", out, organs, frame = "hand";
    int width = 800, height = 800;
    double skinOpacity = 1.0;
    std::vector<double> eye, target, up;
    double fov = 30.0;
    int ao = 8;
    bool noShadows = false;
    int supersampling = 1;
    double minStep = 0.05;
    bool alpha = false;
};

Vec3 vec3Of(const std::vector<double>& v) {
    return Vec3(v[0], v[1], v[2]);
}

void runRender(const RenderArgs& a) {
    if (a.vdb.empty() == a.rig.empty()) throw Error("render: give exactly one of --vdb and --rig");
    if (a.width <= 0 || a.height <= 0 || a.width > 16384 || a.height > 16384)
        throw Error("render: --width and --height must be in 1..16384");
    if (!(a.skinOpacity >= 0 && a.skinOpacity <= 1))
        throw Error("render: --skin-opacity must be in [0, 1]");
    RenderScene scene;
    Rig rig; // the rig's fields point into it: it lives until the render is done
    Aabb bounds;
    if (!a.rig.empty()) {
        rig = readRigFile(a.rig);
        const Pose pose = a.pose.empty() ? restPose(rig) : readPoseFile(rig, a.pose);
        for (auto& [name, field] :
             selectOrgans(organFields(rig, pose), splitList(a.organs), "render"))
            scene.organs.push_back(fieldOrgan(name, field, name == "skin" ? a.skinOpacity : 1.0));
        bounds = handViewBounds(rig, worldFromBone(rig, pose), a.frame);
    } else {
        scene = loadVdbScene(a.vdb, splitList(a.organs), a.skinOpacity);
        bounds = scene.bounds();
    }
    if (bounds.empty())
        throw Error("render: " + (a.vdb.empty() ? a.rig : a.vdb) + ": the organs have no surface");

    Camera camera;
    if (!a.eye.empty()) {
        const Vec3 target = a.target.empty() ? bounds.center() : vec3Of(a.target);
        const Vec3 up = a.up.empty() ? Vec3(0, -1, 0) : vec3Of(a.up);
        camera = lookAtCamera(vec3Of(a.eye), target, up, a.fov, a.width, a.height);
    } else {
        if (!a.target.empty() || !a.up.empty()) throw Error("render: --target and --up need --eye");
        camera = cameraPreset(a.view, bounds, a.width, a.height);
    }
    RenderOptions options;
    options.aoSamples = a.ao;
    options.shadows = !a.noShadows;
    options.supersampling = a.supersampling;
    options.march.minStep = a.minStep;
    options.progress = true;
    const RenderImage image = renderScene(scene, camera, options);
    writePng(a.out, toPngImage(image, a.alpha));
    size_t covered = 0;
    for (int id : image.organ)
        covered += id >= 0;
    std::cout << "wrote " << a.out << " (" << image.width << "x" << image.height << ", "
              << (a.eye.empty() ? a.view : std::string("explicit camera")) << ", "
              << scene.organs.size() << " organs, " << 100.0 * covered / image.organ.size()
              << "% covered)\n";
}

} // namespace

void addRenderCommand(CLI::App& app) {
    auto args = std::make_shared<RenderArgs>();
    auto* cmd = app.add_subcommand("render", "Ray-trace the organs to a PNG image (Embree)");
    auto* vdb =
        cmd->add_option("--vdb", args->vdb, "Organ level sets (grids bone, tendon, muscle, skin)");
    auto* rig =
        cmd->add_option("--rig", args->rig, "Rig JSON: trace the scalar functions directly");
    vdb->excludes(rig);
    cmd->add_option("--pose", args->pose, "Pose JSON for --rig")->needs(rig);
    std::string views;
    for (const auto& n : cameraPresetNames())
        views += (views.empty() ? "" : ", ") + n;
    cmd->add_option("--view", args->view, "Named view: " + views)->capture_default_str();
    cmd->add_option("--out", args->out, "Output PNG")->required();
    cmd->add_option("--width", args->width, "Image width (pixels)")->capture_default_str();
    cmd->add_option("--height", args->height, "Image height (pixels)")->capture_default_str();
    cmd->add_option(
        "--organs", args->organs,
        "Comma-separated organs to draw (default: all of bone,tendon,muscle,skin present)");
    cmd->add_option("--frame", args->frame,
                    "--rig views framed on: hand (hand bones + wrist end of the forearm) or all")
        ->capture_default_str();
    cmd->add_option("--skin-opacity", args->skinOpacity, "Skin opacity in [0,1]")
        ->capture_default_str();
    cmd->add_option("--eye", args->eye, "Explicit camera eye x,y,z (mm), overrides --view")
        ->expected(3)
        ->delimiter(',');
    cmd->add_option("--target", args->target, "Explicit camera target x,y,z (default: centre)")
        ->expected(3)
        ->delimiter(',');
    cmd->add_option("--up", args->up, "Explicit camera up x,y,z (default: 0,-1,0)")
        ->expected(3)
        ->delimiter(',');
    cmd->add_option("--fov", args->fov, "Explicit camera vertical fov (degrees)")
        ->capture_default_str();
    cmd->add_option("--ao", args->ao, "Ambient-occlusion rays per point (0 = off)")
        ->capture_default_str();
    cmd->add_flag("--no-shadows", args->noShadows, "No shadow rays");
    cmd->add_option("--supersampling", args->supersampling, "n x n colour samples per pixel (1..8)")
        ->capture_default_str();
    cmd->add_option("--min-step", args->minStep, "Minimum march step along rays for --rig (mm)")
        ->capture_default_str();
    cmd->add_flag("--alpha", args->alpha, "Write RGBA with transparent background");
    cmd->callback([args] { runRender(*args); });
}

} // namespace handvdb::cli

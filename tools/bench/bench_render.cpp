// Rays per second of the renderer on the analytic finger scene: mesh path (marching tetrahedra of
// a 0.25 mm grid) against the function path (Embree user geometry + field march), primary rays
// only (no AO, no shadows) and fully shaded.
#include "Bench.h"

#include "polygonize/MarchingTetrahedra.h"
#include "render/DemoScene.h"
#include "render/EmbreeScene.h"
#include "render/Renderer.h"

#include <algorithm>

namespace {
using namespace handvdb;

bench::Registration renderRaysReg("render_rays", [](const bench::Options& opt,
                                                    nlohmann::json& out) {
    const auto organs = fingerDemoOrgans();
    RenderScene meshScene, fieldScene;
    size_t triangles = 0, primitives = 0;
    for (const auto& o : organs) {
        TriangleMesh mesh = marchingTetrahedra(*denseLevelSet(o, 0.25));
        triangles += mesh.triangles.size();
        primitives += o.primitives().size();
        meshScene.organs.push_back(
            meshOrgan(o.name(), std::move(mesh), o.name() == "skin" ? 0.5 : 1.0));
        fieldScene.organs.push_back(fieldOrgan(o.name(), o, o.name() == "skin" ? 0.5 : 1.0));
    }
    const int size = opt.quick ? 128 : 384;
    const Camera cam = cameraPreset("three-quarter", fieldScene.bounds(), size, size);
    RenderOptions primary;
    primary.aoSamples = 0;
    primary.shadows = false;
    primary.maxLayers = 1;
    RenderOptions shaded; // defaults: AO 8, shadows, skin at 0.5 composited
    const double pixels = double(size) * size;
    out["image_pixels"] = pixels;
    out["mesh_triangles"] = triangles;
    out["field_primitives"] = primitives;
    for (auto [name, scene] : {std::pair{"mesh", &meshScene}, std::pair{"field", &fieldScene}}) {
        // renderScene builds the BVH each call: time the build alone and report ray rates net of
        // it.
        const double tBuild =
            bench::bestSeconds([&] { EmbreeScene embree(*scene, primary.march); }, 3);
        const double tPrimary = bench::bestSeconds([&] { renderScene(*scene, cam, primary); }, 3);
        const double tShaded = bench::bestSeconds([&] { renderScene(*scene, cam, shaded); }, 1);
        const std::string n = name;
        out[n + "_build_seconds"] = tBuild;
        out[n + "_primary_seconds"] = tPrimary;
        out[n + "_primary_rays_per_second"] = pixels / std::max(1e-9, tPrimary - tBuild);
        out[n + "_shaded_seconds"] = tShaded;
        out[n + "_shaded_pixels_per_second"] = pixels / std::max(1e-9, tShaded - tBuild);
    }
});
} // namespace

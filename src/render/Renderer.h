#pragma once
/// @file Renderer.h
/// @brief Ray-traced images of organs given as meshes or as scalar functions (Embree 3, TBB over
/// image tiles). World mm; depth is the distance in mm from the eye along each pixel's ray.

#include "io/PngIo.h"
#include "render/Camera.h"
#include "render/FieldRayMarch.h"
#include "render/RenderScene.h"

#include <cstdint>
#include <vector>

namespace handvdb {

struct RenderOptions {
    FieldMarchOptions march; ///< root finding for field organs (min/max step, tolerance)
    int aoSamples = 8;       ///< ambient-occlusion rays per shaded point; 0 turns AO off
    double aoRadius = 8.0;   ///< mm; occluders farther than this do not darken
    bool shadows = true;     ///< a shadow ray towards the key light
    int maxLayers = 8;       ///< surfaces composited per pixel through semi-transparent organs
    int supersampling = 1;   ///< n x n colour samples per pixel (depth and organ: pixel centre)
    Vec3 background = Vec3(0.45, 0.45, 0.46); ///< neutral grey, display RGB in [0, 1]
    bool progress = false; ///< progress bar on stderr, shown only when stderr is a terminal
};

/// Rendered colour plus, per pixel centre ray, the first front-facing surface (whatever its
/// opacity): its distance from the eye and its organ.
struct RenderImage {
    int width = 0;
    int height = 0;
    std::vector<uint8_t> rgb;  ///< 3 bytes per pixel, top row first
    std::vector<double> depth; ///< mm along the ray, +inf on miss
    std::vector<int> organ;    ///< index into RenderScene::organs, -1 on miss

    size_t index(int x, int y) const { return size_t(y) * width + x; }
    bool covered(int x, int y) const { return organ[index(x, y)] >= 0; }
};

/// @brief Renders scene through camera. Mesh organs are Embree triangle geometry; field organs
/// are Embree user geometry with one primitive per FieldPrimitive, intersected by marching the
/// primitive's function (FieldRayMarch.h) and shaded with its gradient as the normal. Only
/// surfaces entered by the ray (front faces) are drawn; semi-transparent organs are composited
/// front to back and do not cast shadows. Deterministic for any thread count.
/// Throws handvdb::Error for a bad scene (see EmbreeScene) or options.
RenderImage renderScene(const RenderScene& scene, const Camera& camera,
                        const RenderOptions& options = {});

/// @brief The colour as an 8-bit PNG image; with alpha, uncovered pixels get alpha 0.
PngImage toPngImage(const RenderImage& image, bool alpha = false);

} // namespace handvdb

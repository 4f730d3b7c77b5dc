#pragma once
/// @file Shading.h
/// @brief Local shading that shows shape: ambient (scaled by ambient occlusion) + a diffuse key
/// light (scaled by its shadow) + a small specular highlight. Colours are display RGB in [0, 1].

#include "core/Types.h"
#include "render/Camera.h"

namespace handvdb {

struct LightRig {
    Vec3 keyDirection = Vec3(0, 0, -1); ///< unit, from the surface towards the key light
    double keyIntensity = 0.75;
    double ambientIntensity = 0.35;
    double specularIntensity = 0.12;
    double shininess = 40.0;
};

/// @brief Key light above-left of and behind the camera (so the visible side is lit and shapes
/// read from their shading gradient), expressed in world space.
LightRig cameraLightRig(const Camera& camera);

/// @brief Colour of a surface point. normal: unit outward; toEye: unit direction to the eye;
/// keyVisibility and ambientVisibility in [0, 1] (1 = unshadowed / unoccluded).
Vec3 shadeSurface(const Vec3& baseColor, const Vec3& normal, const Vec3& toEye,
                  const LightRig& lights, double keyVisibility, double ambientVisibility);

} // namespace handvdb

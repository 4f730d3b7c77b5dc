#include "render/Shading.h"

#include <algorithm>
#include <cmath>

namespace handvdb {

LightRig cameraLightRig(const Camera& camera) {
    LightRig rig;
    rig.keyDirection =
        (-0.8 * camera.forward() + 0.45 * camera.imageUp() - 0.4 * camera.right()).normalized();
    return rig;
}

Vec3 shadeSurface(const Vec3& baseColor, const Vec3& normal, const Vec3& toEye,
                  const LightRig& lights, double keyVisibility, double ambientVisibility) {
    // Interpolated mesh normals can face slightly away at silhouettes: shade the visible side.
    const Vec3 n = normal.dot(toEye) < 0.0 ? Vec3(-normal) : normal;
    const double diffuse = std::max(0.0, n.dot(lights.keyDirection)) * keyVisibility;
    const Vec3 h = (lights.keyDirection + toEye).normalized();
    const double spec = diffuse > 0.0 ? std::pow(std::max(0.0, n.dot(h)), lights.shininess) : 0.0;
    // A little wrap of the ambient term with the normal keeps unlit sides from going flat.
    const double ambient =
        lights.ambientIntensity * ambientVisibility * (0.75 + 0.25 * std::max(0.0, n.dot(toEye)));
    Vec3 c = baseColor * (ambient + lights.keyIntensity * diffuse) +
             Vec3::Constant(lights.specularIntensity * spec * keyVisibility);
    return c.cwiseMax(0.0).cwiseMin(1.0);
}

} // namespace handvdb

#pragma once
/// @file Camera.h
/// @brief Pinhole cameras for the renderer: an explicit look-at camera and named views framed on
/// a box. World frame mm (the skeleton's: fingers -Y, palm faces -Z, thumb side +X). Pixel (0,0)
/// is the top-left corner of the image, x grows to the right and y downward; pixel centres are at
/// integer + 0.5.

#include "core/Types.h"

#include <string>
#include <vector>

namespace handvdb {

struct Camera {
    Vec3 eye = Vec3(0, 0, -100); ///< mm
    Vec3 target = Vec3::Zero();  ///< mm, seen at the image centre
    Vec3 up = Vec3(0, -1, 0);    ///< world direction shown as "up" in the image
    double fovYDegrees = 30.0;   ///< full vertical field of view
    int width = 512;             ///< pixels
    int height = 512;            ///< pixels

    /// Unit viewing direction (eye towards target).
    Vec3 forward() const;
    /// Unit world direction of the image's +x (right), forward x up.
    Vec3 right() const;
    /// Unit world direction of the image's up (-y), orthogonal to forward.
    Vec3 imageUp() const;
    /// Unit direction of the ray through continuous pixel coordinates (px, py).
    Vec3 rayDirection(double px, double py) const;
    /// Continuous pixel coordinates of a world point; false when it is not in front of the eye.
    bool project(const Vec3& pWorld, double& px, double& py) const;
};

/// @brief Explicit camera; throws handvdb::Error when eye == target, up is parallel to the view
/// direction, the fov is outside (0, 180) degrees or the size is not positive.
Camera lookAtCamera(const Vec3& eye, const Vec3& target, const Vec3& up, double fovYDegrees,
                    int width, int height);

/// @brief Names accepted by cameraPreset: palmar, dorsal, radial, ulnar, three-quarter.
std::vector<std::string> cameraPresetNames();

/// @brief World direction from the hand towards the eye of a named view (unit). "palmar" looks
/// from -Z toward +Z, "dorsal" from +Z, "radial" from +X, "ulnar" from -X, "three-quarter" from the
/// palmar-radial side, a little from the wrist. Throws handvdb::Error listing the valid names.
Vec3 cameraPresetDirection(const std::string& name);

/// @brief Named view framed on bounds (mm): looks at the box centre along the preset's direction,
/// image up = -Y (fingers up), 30 degree vertical fov, at the smallest distance at which all 8
/// corners of the box project inside the image with a 5% margin. Unknown name -> handvdb::Error
/// listing the valid names; an empty box -> handvdb::Error.
Camera cameraPreset(const std::string& name, const Aabb& bounds, int width, int height);

/// @brief Moves camera.eye along the view direction to the smallest distance at which all 8
/// corners of bounds project inside the image with the given margin (fraction of the half size).
Camera framedCamera(const Camera& camera, const Aabb& bounds, double margin = 0.05);

} // namespace handvdb

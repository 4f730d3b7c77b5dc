#include "render/Camera.h"

#include "core/Error.h"

#include <cmath>

namespace handvdb {

namespace {
double tanHalfFovY(const Camera& c) {
    return std::tan(0.5 * c.fovYDegrees * kPi / 180.0);
}
} // namespace

Vec3 Camera::forward() const {
    return (target - eye).normalized();
}
Vec3 Camera::right() const {
    return forward().cross(up).normalized();
}
Vec3 Camera::imageUp() const {
    return right().cross(forward()).normalized();
}

Vec3 Camera::rayDirection(double px, double py) const {
    const double th = tanHalfFovY(*this);
    const double aspect = double(width) / double(height);
    const double sx = (2.0 * px / width - 1.0) * th * aspect;
    const double sy = (1.0 - 2.0 * py / height) * th;
    return (forward() + sx * right() + sy * imageUp()).normalized();
}

bool Camera::project(const Vec3& p, double& px, double& py) const {
    const Vec3 d = p - eye;
    const double z = d.dot(forward());
    if (z <= 0.0) return false;
    const double th = tanHalfFovY(*this);
    const double aspect = double(width) / double(height);
    const double sx = d.dot(right()) / z / (th * aspect);
    const double sy = d.dot(imageUp()) / z / th;
    px = 0.5 * (sx + 1.0) * width;
    py = 0.5 * (1.0 - sy) * height;
    return true;
}

Camera lookAtCamera(const Vec3& eye, const Vec3& target, const Vec3& up, double fovYDegrees,
                    int width, int height) {
    if (width <= 0 || height <= 0)
        throw Error("camera: image size must be positive, got " + std::to_string(width) + "x" +
                    std::to_string(height));
    if (!(fovYDegrees > 0.0 && fovYDegrees < 180.0))
        throw Error("camera: fov must be in (0, 180) degrees, got " + std::to_string(fovYDegrees));
    const Vec3 f = target - eye;
    if (!(f.norm() > 1e-9)) throw Error("camera: eye and target coincide");
    if (!(up.norm() > 1e-12) || f.normalized().cross(up.normalized()).norm() < 1e-6)
        throw Error("camera: up vector is zero or parallel to the viewing direction");
    Camera c;
    c.eye = eye;
    c.target = target;
    c.up = up.normalized();
    c.fovYDegrees = fovYDegrees;
    c.width = width;
    c.height = height;
    return c;
}

std::vector<std::string> cameraPresetNames() {
    return {"palmar", "dorsal", "radial", "ulnar", "three-quarter"};
}

Vec3 cameraPresetDirection(const std::string& name) {
    if (name == "palmar") return Vec3(0, 0, -1);
    if (name == "dorsal") return Vec3(0, 0, 1);
    if (name == "radial") return Vec3(1, 0, 0);
    if (name == "ulnar") return Vec3(-1, 0, 0);
    if (name == "three-quarter") return Vec3(0.6, 0.25, -0.75).normalized();
    std::string names;
    for (const auto& n : cameraPresetNames())
        names += (names.empty() ? "" : ", ") + n;
    throw Error("unknown view '" + name + "' (valid: " + names + ")");
}

Camera framedCamera(const Camera& camera, const Aabb& bounds, double margin) {
    if (bounds.empty()) throw Error("camera: cannot frame an empty box");
    Camera c = camera;
    const Vec3 f = c.forward();
    const Vec3 r = c.right();
    const Vec3 u = c.imageUp();
    const double ty = tanHalfFovY(c) * (1.0 - margin);
    const double tx = ty * double(c.width) / double(c.height);
    // Corner at offset q from the target, seen from eye = target - d*f: depth d + q.f must satisfy
    // |q.r| <= tx * depth and |q.u| <= ty * depth.
    double d = 1e-3;
    for (int i = 0; i < 8; ++i) {
        const Vec3 q = bounds.corner(i) - c.target;
        const double z = q.dot(f);
        d = std::max(d, std::abs(q.dot(r)) / tx - z);
        d = std::max(d, std::abs(q.dot(u)) / ty - z);
        d = std::max(d, 1e-3 - z); // keep every corner in front of the eye
    }
    c.eye = c.target - d * f;
    return c;
}

Camera cameraPreset(const std::string& name, const Aabb& bounds, int width, int height) {
    const Vec3 toEye = cameraPresetDirection(name);
    if (bounds.empty()) throw Error("camera: cannot frame view '" + name + "' on an empty box");
    const Vec3 target = bounds.center();
    Camera c = lookAtCamera(target + toEye * (bounds.extent().norm() + 1.0), target, Vec3(0, -1, 0),
                            30.0, width, height);
    return framedCamera(c, bounds, 0.05);
}

} // namespace handvdb

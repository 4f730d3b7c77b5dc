#pragma once
/// @file Types.h
/// @brief Basic geometric types. All lengths are millimetres; world space is the skeleton
/// input's frame (for MyoHand and the built-in hand: fingers -Y, palm facing -Z, thumb side +X).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <limits>

namespace handvdb {

using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3d;
/// Rigid transform (rotation + translation), mm.
using Rigid = Eigen::Isometry3d;

constexpr double kPi = 3.14159265358979323846;

/// @brief 0 for x <= 0, 1 for x >= 1, and 3x^2 - 2x^3 between: a step with zero slope at both
/// ends, for weights and fades that must not make a crease.
inline double smoothStep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

/// Largest coordinate (mm) the readers accept: beyond 1 km it is not a hand, and it would
/// overflow grids and hashes; refused before it reaches them.
constexpr double kMaxCoordinateMm = 1e6;

/// @brief Axis-aligned bounding box in mm. Empty when lo > hi on any axis.
struct Aabb {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());

    bool empty() const { return (lo.array() > hi.array()).any(); }
    void expand(const Vec3& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    void expand(const Aabb& b) {
        if (b.empty()) return;
        lo = lo.cwiseMin(b.lo);
        hi = hi.cwiseMax(b.hi);
    }
    Aabb dilated(double r) const {
        Aabb b = *this;
        if (!b.empty()) {
            b.lo.array() -= r;
            b.hi.array() += r;
        }
        return b;
    }
    bool contains(const Vec3& p) const {
        return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
    }
    bool overlaps(const Aabb& b) const {
        return !empty() && !b.empty() && (lo.array() <= b.hi.array()).all() &&
               (b.lo.array() <= hi.array()).all();
    }
    Vec3 center() const { return 0.5 * (lo + hi); }
    Vec3 extent() const { return hi - lo; }
    /// Squared Euclidean distance from p to the box (0 inside).
    double squaredDistance(const Vec3& p) const {
        return (lo - p).cwiseMax(p - hi).cwiseMax(0.0).squaredNorm();
    }
    /// Corner i (0..7): bit 0 picks hi.x over lo.x, bit 1 hi.y, bit 2 hi.z.
    Vec3 corner(int i) const {
        return Vec3((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                    (i & 4) ? hi.z() : lo.z());
    }
    /// Bounds of this box after a rigid transform (the box of the 8 moved corners).
    Aabb transformed(const Rigid& t) const {
        Aabb b;
        if (empty()) return b;
        for (int i = 0; i < 8; ++i)
            b.expand(t * corner(i));
        return b;
    }
};

} // namespace handvdb

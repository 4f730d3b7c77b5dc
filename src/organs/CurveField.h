#pragma once
/// @file CurveField.h
/// @brief The function of a thick curve (paper 3.2): distance to the nearest straight piece of the
/// sampled curve minus the radius there. One primitive per piece, so that the organ's spatial
/// index hands each point only the pieces near it. World mm, negative inside.

#include "field/Field.h"
#include "organs/CurvePath.h"

#include <string>
#include <vector>

namespace handvdb {

/// @brief A tapered capsule: value(p) = |p - q(p)| - r(s), q the nearest point of segment a-b,
/// s its parameter, r linear from ra to rb. Exact for constant radius; for a taper it is a
/// distance to first order in (rb - ra) / |b - a|. Bounds: the segment's box grown by the larger
/// radius plus marginMm.
class TaperedCapsulePrimitive : public FieldPrimitive {
  public:
    TaperedCapsulePrimitive(const Vec3& a, const Vec3& b, double ra, double rb, double marginMm);
    Aabb bounds() const override { return bounds_; }
    double value(const Vec3& pWorld) const override;
    Vec3 gradient(const Vec3& pWorld) const override;
    Aabb surfaceBounds() const override { return surfaceBounds_; }
    /// The value is the distance to the ball of radius r(s) around the axis point a(s), and that
    /// ball lies in surfaceBounds(): outside them it is at least their distance.
    bool isDistanceBound() const override { return true; }
    uint64_t fingerprint() const override;

  private:
    Vec3 a_, ab_;
    double ra_, rb_, invLen2_;
    Aabb bounds_, surfaceBounds_;
};

/// @brief The organ `name` made of curves: one TaperedCapsulePrimitive per piece of each curve;
/// surface points one per piece (a point on its surface) for the sampler's flood. blendRadiusMm:
/// the organ's smooth-minimum radius (see OrganField), which rounds the thin gaps where two curves
/// touch.
OrganField curveOrgan(const std::string& name, const std::vector<PosedCurve>& curves,
                      double marginMm = 4.0, double blendRadiusMm = 0.0);

} // namespace handvdb

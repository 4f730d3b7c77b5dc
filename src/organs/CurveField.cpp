#include "organs/CurveField.h"

#include "core/Fingerprint.h"

namespace handvdb {

TaperedCapsulePrimitive::TaperedCapsulePrimitive(const Vec3& a, const Vec3& b, double ra, double rb,
                                                 double marginMm)
    : a_(a), ab_(b - a), ra_(ra), rb_(rb), invLen2_(1.0 / std::max((b - a).squaredNorm(), 1e-18)) {
    surfaceBounds_.expand(a);
    surfaceBounds_.expand(b);
    surfaceBounds_ = surfaceBounds_.dilated(std::max(ra, rb));
    bounds_ = surfaceBounds_.dilated(marginMm);
}

uint64_t TaperedCapsulePrimitive::fingerprint() const {
    return Fingerprint()
        .add(a_)
        .add(ab_)
        .add(ra_)
        .add(rb_)
        .add(bounds_)
        .add(surfaceBounds_)
        .value();
}

double TaperedCapsulePrimitive::value(const Vec3& p) const {
    const double s = std::clamp((p - a_).dot(ab_) * invLen2_, 0.0, 1.0);
    return (p - a_ - s * ab_).norm() - (ra_ + s * (rb_ - ra_));
}

Vec3 TaperedCapsulePrimitive::gradient(const Vec3& p) const {
    const double sRaw = (p - a_).dot(ab_) * invLen2_;
    const double s = std::clamp(sRaw, 0.0, 1.0);
    const Vec3 away = p - a_ - s * ab_;
    const double d = away.norm();
    Vec3 g = d > 1e-12 ? Vec3(away / d) : Vec3(ab_.unitOrthogonal());
    if (sRaw > 0 && sRaw < 1) g -= (rb_ - ra_) * invLen2_ * ab_; // the taper's slope
    return g;
}

OrganField curveOrgan(const std::string& name, const std::vector<PosedCurve>& curves,
                      double marginMm, double blendRadiusMm) {
    std::vector<FieldPrimitivePtr> prims;
    std::vector<Vec3> seeds;
    std::vector<uint32_t> groups; // one group per curve: its own pieces never blend
    for (const PosedCurve& c : curves) {
        for (size_t i = 0; i + 1 < c.points.size(); ++i) {
            const Vec3 &a = c.points[i], &b = c.points[i + 1];
            if ((b - a).norm() < 1e-9) continue;
            prims.push_back(std::make_shared<TaperedCapsulePrimitive>(a, b, c.radii[i],
                                                                      c.radii[i + 1], marginMm));
            seeds.push_back(a + c.radii[i] * (b - a).unitOrthogonal());
            groups.push_back(uint32_t(&c - curves.data()));
        }
    }
    OrganField organ(name, std::move(prims), blendRadiusMm, std::move(groups));
    organ.setSurfacePoints(std::move(seeds));
    return organ;
}

} // namespace handvdb

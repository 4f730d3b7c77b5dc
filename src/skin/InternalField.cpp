#include "skin/InternalField.h"

namespace handvdb {

InternalField::InternalField(std::vector<OrganField> organs) : organs_(std::move(organs)) {
    for (const OrganField& o : organs_)
        bounds_.expand(o.bounds());
}

double InternalField::value(const Vec3& p) const {
    double v = OrganField::kFarOutside;
    for (const OrganField& o : organs_)
        v = std::min(v, o.valueBelow(p, v));
    return v;
}

double InternalField::valueAndGradient(const Vec3& p, Vec3& gradientOut) const {
    double best = OrganField::kFarOutside;
    const OrganField* bestOrgan = nullptr;
    for (const OrganField& o : organs_) {
        const double v = o.value(p);
        if (v < best) {
            best = v;
            bestOrgan = &o;
        }
    }
    gradientOut = bestOrgan ? bestOrgan->gradient(p) : Vec3::Zero();
    return best;
}

std::vector<Vec3> InternalField::surfacePoints() const {
    std::vector<Vec3> points;
    for (const OrganField& o : organs_)
        points.insert(points.end(), o.surfacePoints().begin(), o.surfacePoints().end());
    return points;
}

InternalFieldPrimitive::InternalFieldPrimitive(std::shared_ptr<const InternalField> internal,
                                               double offsetMm, double marginMm)
    : internal_(std::move(internal)), offsetMm_(offsetMm),
      bounds_(internal_->bounds().dilated(std::max(0.0, offsetMm) + marginMm)) {}

double InternalFieldPrimitive::value(const Vec3& p) const {
    return internal_->value(p) - offsetMm_;
}

Vec3 InternalFieldPrimitive::gradient(const Vec3& p) const {
    Vec3 g;
    internal_->valueAndGradient(p, g);
    return g;
}

} // namespace handvdb

#include "field/Field.h"

namespace handvdb {

Vec3 FieldPrimitive::gradient(const Vec3& p) const {
    const double h = 1e-4;
    Vec3 g;
    for (int a = 0; a < 3; ++a) {
        Vec3 dp = Vec3::Zero();
        dp[a] = h;
        g[a] = (value(p + dp) - value(p - dp)) / (2.0 * h);
    }
    return g;
}

OrganField::OrganField(std::string name, std::vector<FieldPrimitivePtr> primitives)
    : name_(std::move(name)), primitives_(std::move(primitives)) {
    for (const auto& prim : primitives_) bounds_.expand(prim->bounds());
}

double OrganField::value(const Vec3& p) const {
    double best = kFarOutside;
    for (const auto& prim : primitives_)
        if (prim->bounds().contains(p)) best = std::min(best, prim->value(p));
    return best;
}

Vec3 OrganField::gradient(const Vec3& p) const {
    double best = kFarOutside;
    const FieldPrimitive* arg = nullptr;
    for (const auto& prim : primitives_) {
        if (!prim->bounds().contains(p)) continue;
        const double v = prim->value(p);
        if (v < best) {
            best = v;
            arg = prim.get();
        }
    }
    return arg ? arg->gradient(p) : Vec3(Vec3::Zero());
}

} // namespace handvdb

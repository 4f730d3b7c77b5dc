#include "organs/BoneField.h"

#include "core/Fingerprint.h"

namespace handvdb {

HrbfBonePrimitive::HrbfBonePrimitive(const Hrbf* hrbf, const Aabb& boundsBone,
                                     const Rigid& worldFromBone, double marginMm)
    : hrbf_(hrbf), hrbfBounds_(boundsBone.dilated(kHrbfTrustMarginMm)),
      worldBounds_(boundsBone.dilated(marginMm).transformed(worldFromBone)),
      worldFromBone_(worldFromBone), boneFromWorld_(worldFromBone.inverse()) {}

uint64_t HrbfBonePrimitive::fingerprint() const {
    return Fingerprint().add(hrbf_).add(hrbfBounds_).add(worldBounds_).add(worldFromBone_).value();
}

double HrbfBonePrimitive::valueAndGradient(const Vec3& pWorld, Vec3& gradientOut) const {
    const Vec3 q = boneFromWorld_ * pWorld;
    if (!hrbfBounds_.contains(q)) {
        // Away from its centres the HRBF may have zero sets of its own (a MyoHand bone's read
        // -3 mm on another bone's surface, 10 mm from its own): ignore them, and stay
        // continuous across the box with its value at the nearest point of the box plus the
        // distance to it (the skin reads the bones up to 19 mm away; a jump there made steps
        // in its surface).
        const Vec3 nearest = q.cwiseMax(hrbfBounds_.lo).cwiseMin(hrbfBounds_.hi);
        const Vec3 away = q - nearest;
        const double d = away.norm();
        gradientOut = worldFromBone_.linear() * (d > 0 ? Vec3(away / d) : Vec3(Vec3::UnitX()));
        Vec3 g;
        const double f = hrbf_->valueAndGradient(nearest, g);
        return std::max(f / std::max(g.norm(), 1e-3), 0.0) + d;
    }
    Vec3 g;
    const double f = hrbf_->valueAndGradient(q, g);
    const double len = std::max(g.norm(), 1e-3);
    gradientOut = worldFromBone_.linear() * (g / len);
    return f / len;
}

double HrbfBonePrimitive::value(const Vec3& pWorld) const {
    Vec3 g;
    return valueAndGradient(pWorld, g);
}

Vec3 HrbfBonePrimitive::gradient(const Vec3& pWorld) const {
    Vec3 g;
    valueAndGradient(pWorld, g);
    return g;
}

OrganField boneField(const Rig& rig, const std::vector<Rigid>& worldFromBone, double marginMm) {
    std::vector<FieldPrimitivePtr> prims;
    for (size_t i = 0; i < rig.bones.size(); ++i)
        prims.push_back(std::make_shared<HrbfBonePrimitive>(
            &rig.bones[i].hrbf, rig.bones[i].boundsBone, worldFromBone[i], marginMm));
    OrganField organ("bone", std::move(prims));
    organ.setSurfacePoints(boneSurfacePoints(rig, worldFromBone));
    return organ;
}

std::vector<Vec3> boneSurfacePoints(const Rig& rig, const std::vector<Rigid>& worldFromBone) {
    std::vector<Vec3> pts;
    for (size_t i = 0; i < rig.bones.size(); ++i)
        for (const Vec3& c : rig.bones[i].hrbf.centres())
            pts.push_back(worldFromBone[i] * c);
    return pts;
}

} // namespace handvdb

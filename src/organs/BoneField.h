#pragma once
/// @file BoneField.h
/// @brief The skeleton's scalar function (paper 3.1, per frame): one primitive per bone, its HRBF
/// evaluated in the bone's own frame, the union (minimum) over bones. World mm, negative inside.

#include "field/Field.h"
#include "skeleton/Rig.h"

#include <vector>

namespace handvdb {

/// @brief One bone: value(p) = f(q) / |grad f(q)| with q = boneFromWorld * p, a first-order
/// signed distance (mm) to the HRBF surface, within kHrbfTrustMarginMm of the bone's vertex
/// bounds (in its frame); beyond, that value at the nearest point of the box (at least 0) plus
/// the distance to the box: continuous, and blind to zero sets the HRBF may have far from its
/// centres. Bounds: the vertex bounds dilated by marginMm. The value does not depend on
/// marginMm, which only says how far the primitive reaches.
class HrbfBonePrimitive : public FieldPrimitive {
  public:
    /// The HRBF is trusted this far (mm) from the bone's vertex bounds.
    static constexpr double kHrbfTrustMarginMm = 4.0;
    HrbfBonePrimitive(const Hrbf* hrbf, const Aabb& boundsBone, const Rigid& worldFromBone,
                      double marginMm);
    Aabb bounds() const override { return worldBounds_; }
    double value(const Vec3& pWorld) const override;
    Vec3 gradient(const Vec3& pWorld) const override;
    /// Value and world gradient in one pass.
    double valueAndGradient(const Vec3& pWorld, Vec3& gradientOut) const;
    const Rigid& worldFromBone() const { return worldFromBone_; }
    /// The HRBF (by address: the rig's), its trust box, the pose and the margin.
    uint64_t fingerprint() const override;

  private:
    const Hrbf* hrbf_; // owned by the rig, which outlives the field
    Aabb hrbfBounds_;  // bone frame: where the HRBF is evaluated
    Aabb worldBounds_;
    Rigid worldFromBone_, boneFromWorld_;
};

/// @brief The bone organ for a pose: one HrbfBonePrimitive per rig bone, with the HRBF centres as
/// its surface points. The rig must outlive it.
OrganField boneField(const Rig& rig, const std::vector<Rigid>& worldFromBone,
                     double marginMm = 4.0);

/// @brief Points on the posed bone surfaces (the HRBF centres, world mm): seeds for sampling.
std::vector<Vec3> boneSurfacePoints(const Rig& rig, const std::vector<Rigid>& worldFromBone);

} // namespace handvdb

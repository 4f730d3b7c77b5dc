#pragma once
/// @file InternalField.h
/// @brief The internal structure the skin is laid over (paper 3.3): the union (minimum) of the
/// bone, tendon and muscle functions of one pose. World mm, negative inside, close to a signed
/// distance near the organs' surfaces.

#include "field/Field.h"

#include <memory>
#include <vector>

namespace handvdb {

class InternalField {
  public:
    explicit InternalField(std::vector<OrganField> organs);

    /// Minimum over the organs; OrganField::kFarOutside where none reaches.
    double value(const Vec3& pWorld) const;
    /// Value, and the gradient of the organ that attains it (zero where none reaches).
    double valueAndGradient(const Vec3& pWorld, Vec3& gradientOut) const;
    /// Union of the organs' bounds (the primitives' bounds, dilated by their margin).
    const Aabb& bounds() const { return bounds_; }
    /// The organs' surface points (seeds for sampling the union).
    std::vector<Vec3> surfacePoints() const;
    const std::vector<OrganField>& organs() const { return organs_; }

  private:
    std::vector<OrganField> organs_;
    Aabb bounds_;
};

/// @brief The internal structure as one primitive, moved out by offsetMm:
/// value(p) = internal.value(p) - offsetMm. Sampling it (offset 0) gives the internal union's
/// level set, on which SkinBinding finds the skin's control points.
class InternalFieldPrimitive : public FieldPrimitive {
  public:
    InternalFieldPrimitive(std::shared_ptr<const InternalField> internal, double offsetMm,
                           double marginMm);
    Aabb bounds() const override { return bounds_; }
    double value(const Vec3& pWorld) const override;
    Vec3 gradient(const Vec3& pWorld) const override;

  private:
    std::shared_ptr<const InternalField> internal_;
    double offsetMm_;
    Aabb bounds_;
};

} // namespace handvdb

#pragma once
/// @file DemoScene.h
/// @brief Analytic test scenes for the renderer's tests, benchmark and the CLI's self-check:
/// exact-distance spheres and capsules, and a finger made of them (bones, tendons, muscle, skin).
/// World mm, negative inside; the finger points -Y with its palmar side facing -Z.

#include "field/Field.h"

#include <openvdb/openvdb.h>

#include <vector>

namespace handvdb {

/// @brief Exact signed distance to a sphere; bounds are the sphere's box dilated by margin mm.
class SpherePrimitive : public FieldPrimitive {
  public:
    SpherePrimitive(const Vec3& center, double radius, double margin = 1.0);
    Aabb bounds() const override;
    double value(const Vec3& p) const override;
    Vec3 gradient(const Vec3& p) const override;

  private:
    Vec3 center_;
    double radius_, margin_;
};

/// @brief Exact signed distance to a capsule (segment a-b swept by a ball of radius r).
class CapsulePrimitive : public FieldPrimitive {
  public:
    CapsulePrimitive(const Vec3& a, const Vec3& b, double radius, double margin = 1.0);
    Aabb bounds() const override;
    double value(const Vec3& p) const override;
    Vec3 gradient(const Vec3& p) const override;

  private:
    Vec3 a_, b_;
    double radius_, margin_;
};

/// @brief Finger-like organs: "bone" (3 phalanx capsules), "tendon" (a palmar and a dorsal thin
/// capsule chain, radius 0.8 mm), "muscle" (a bulge near the base) and "skin" (capsules around
/// everything). About 80 mm long along -Y from the origin.
std::vector<OrganField> fingerDemoOrgans();

/// @brief Level set of a field sampled densely over its bounds (voxel size mm, values clamped to
/// +/- halfWidthVoxels voxels and only that band kept active). For tests and demos of small
/// scenes; the hand's grids are built by the volume module.
openvdb::FloatGrid::Ptr denseLevelSet(const OrganField& field, double voxelSize,
                                      double halfWidthVoxels = 3.0);

} // namespace handvdb

#pragma once
/// @file EmbreeScene.h
/// @brief The Embree 3 scene behind renderScene(): one triangle geometry per mesh organ and one
/// user geometry per field organ with one Embree primitive per FieldPrimitive (its bounds() are
/// the primitive's box, its intersection callback marches the primitive's function inside it).
/// World mm; rays are given in double precision and the field callbacks use those doubles.

#include "render/FieldRayMarch.h"
#include "render/RenderScene.h"

#include <memory>

namespace handvdb {

struct SurfaceHit {
    double t = 0.0;                 ///< mm along the unit ray direction
    int organ = -1;                 ///< index into RenderScene::organs, -1 on miss
    Vec3 normal = Vec3::Zero();     ///< unit shading normal, outward
    Vec3 faceNormal = Vec3::Zero(); ///< unit geometric normal, outward
    bool frontFacing = true;        ///< the ray enters the organ here
    explicit operator bool() const { return organ >= 0; }
};

class EmbreeScene {
  public:
    /// Ray mask bits of the geometries: opaque organs carry both, semi-transparent ones only
    /// kPrimaryMask, so shadow and occlusion rays (kShadowMask) pass through them.
    static constexpr unsigned kPrimaryMask = 1u;
    static constexpr unsigned kShadowMask = 2u;

    /// Builds the BVH. The scene's meshes and fields must outlive this object. Throws
    /// handvdb::Error on an organ with neither or both of mesh and field, or on an Embree error.
    EmbreeScene(const RenderScene& scene, const FieldMarchOptions& march);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    /// Nearest surface along origin + t * dir, t in (tNear, tFar); dir must be unit length.
    SurfaceHit intersect(const Vec3& origin, const Vec3& dir, double tNear, double tFar,
                         unsigned mask = 0xFFFFFFFFu) const;
    /// Whether any surface with a geometry mask sharing a bit with mask lies in (tNear, tFar).
    bool occluded(const Vec3& origin, const Vec3& dir, double tNear, double tFar,
                  unsigned mask) const;

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

} // namespace handvdb

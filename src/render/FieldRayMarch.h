#pragma once
/// @file FieldRayMarch.h
/// @brief First surface crossing of a scalar function along a ray, without any voxel grid.
/// World mm; the function is negative inside. Values are close to signed distances near the
/// surface only, so the march never trusts them as exact: it steps a fraction of |value|, never
/// less than a minimum step (so that parts thinner than about twice that step are not skipped)
/// and never more than a maximum step, then brackets the sign change and refines it.

#include "core/Types.h"
#include "field/Field.h"

#include <optional>

namespace handvdb {

struct FieldMarchOptions {
    double minStep = 0.05;     ///< mm; a tendon of radius r is never skipped while r >> minStep
    double maxStep = 2.0;      ///< mm
    double stepFraction = 0.5; ///< step = clamp(stepFraction * |value|, minStep, maxStep)
    double tolerance = 1e-4;   ///< mm, width of the final bracket around the root
    /// A root of one primitive counts only where the organ's union is not deeper than this inside
    /// another primitive (mm), so overlapping primitives show no inner surfaces.
    double unionTolerance = 1e-3;
};

/// @brief Entry/exit parameters of the ray origin + t * dir (dir need not be unit) in a box;
/// false when it misses. t0 may be negative when the origin is inside.
bool clipRayToBox(const Aabb& box, const Vec3& origin, const Vec3& dir, double& t0, double& t1);

/// @brief Smallest t in [tMin, tMax] where prim.value(origin + t * dir) goes from positive to
/// non-positive (entering the primitive), within options.tolerance; std::nullopt when there is
/// none. dir must be unit length (steps are in mm). The search is limited to prim.bounds().
/// When unionField is given, a crossing inside another primitive of that organ (union value
/// below -options.unionTolerance) is not a surface and the march goes on; if that organ blends
/// its primitives (OrganField::blendRadiusMm > 0), the union itself is marched in prim's box.
std::optional<double> firstFieldCrossing(const FieldPrimitive& prim, const Vec3& origin,
                                         const Vec3& dir, double tMin, double tMax,
                                         const FieldMarchOptions& options,
                                         const OrganField* unionField = nullptr);

/// @brief Same along a whole organ field (each primitive in turn, the nearest crossing wins).
/// A brute-force reference for tests; the renderer lets Embree's BVH pick the primitives.
std::optional<double> firstFieldCrossing(const OrganField& field, const Vec3& origin,
                                         const Vec3& dir, double tMin, double tMax,
                                         const FieldMarchOptions& options);

} // namespace handvdb

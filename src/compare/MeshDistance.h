#pragma once
/// @file MeshDistance.h
/// @brief Closest points on a triangle mesh: Embree 3 point queries (rtcPointQuery) walk
/// Embree's BVH over the triangles; the point-to-triangle distance in the callback is ours, in
/// double precision. World mm, unsigned distances. The same BVH answers ray queries (for
/// heat-map images).

#include "core/TriangleMesh.h"

#include <cstdint>
#include <memory>

namespace handvdb {

/// @brief The point of a triangle (a, b, c) nearest to p (mm), and its barycentric
/// coordinates (weights of a, b, c, summing to 1). Degenerate triangles fall back to their edges.
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            Vec3* barycentricOut = nullptr);

/// @brief Result of a closest-point query.
struct ClosestPoint {
    Vec3 point = Vec3::Zero();       ///< nearest point on the mesh, world mm
    double distance = 0;             ///< |query - point|, mm; +inf for an empty mesh
    uint32_t triangle = UINT32_MAX;  ///< index into TriangleMesh::triangles
    Vec3 barycentric = Vec3::Zero(); ///< weights of the triangle's three vertices
};

/// @brief Result of a ray query: the first triangle along the ray.
struct MeshRayHit {
    double t = 0;                    ///< mm along the unit direction; +inf on a miss
    uint32_t triangle = UINT32_MAX;  ///< index into TriangleMesh::triangles
    Vec3 barycentric = Vec3::Zero(); ///< weights of the triangle's three vertices
    explicit operator bool() const { return triangle != UINT32_MAX; }
};

/// @brief Closest-point and ray queries on one mesh. Builds the BVH once (Embree, float boxes);
/// queries are thread-safe. The mesh must outlive the object. Distances are exact up to float
/// rounding of the BVH boxes (about 1e-6 of the coordinates, far below a micrometre for a hand).
class MeshDistanceQuery {
  public:
    /// Throws handvdb::Error when Embree fails or an index is out of range.
    explicit MeshDistanceQuery(const TriangleMesh& mesh);
    ~MeshDistanceQuery();
    MeshDistanceQuery(const MeshDistanceQuery&) = delete;
    MeshDistanceQuery& operator=(const MeshDistanceQuery&) = delete;

    /// Nearest point of the mesh to p (world mm).
    ClosestPoint closest(const Vec3& p) const;
    /// First triangle hit by origin + t * dir, t in (tNear, tFar), dir unit (Embree, float rays).
    MeshRayHit intersect(const Vec3& origin, const Vec3& dir, double tNear, double tFar) const;
    const TriangleMesh& mesh() const { return *mesh_; }

    struct Impl;

  private:
    const TriangleMesh* mesh_;
    std::unique_ptr<Impl> impl_;
};

} // namespace handvdb

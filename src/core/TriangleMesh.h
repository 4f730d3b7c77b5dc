#pragma once
/// @file TriangleMesh.h
/// @brief Indexed triangle mesh in mm, counter-clockwise triangles seen from outside (so the
/// right-hand normal points outward). Normals are per vertex and optional (empty when absent).

#include "core/Types.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace handvdb {

struct TriangleMesh {
    std::vector<Vec3> vertices;
    std::vector<Vec3> normals; ///< per vertex, unit length, outward; empty or vertices.size()
    std::vector<std::array<uint32_t, 3>> triangles;

    Aabb bounds() const {
        Aabb b;
        for (const Vec3& v : vertices)
            b.expand(v);
        return b;
    }
};

/// @brief A named mesh: one bone of a skeleton, or one organ's surface.
struct NamedMesh {
    std::string name;
    TriangleMesh mesh;
};

/// @brief Total surface area in mm^2.
double meshArea(const TriangleMesh& mesh);

/// @brief Enclosed volume in mm^3 by the divergence theorem (positive for outward-oriented closed
/// meshes; meaningless for open ones).
double meshVolume(const TriangleMesh& mesh);

/// @brief Area-weighted vertex normals (unit length). Orientation follows the triangle winding;
/// flips all of them when the mesh's signed volume is negative so that they point outward.
std::vector<Vec3> areaWeightedNormals(const TriangleMesh& mesh);

/// @brief Topology summary: boundary edges (used by one triangle), non-manifold edges (used by more
/// than two), inconsistently oriented edges (two triangles traversing it the same way), Euler
/// characteristic V - E + F counting only referenced vertices.
struct MeshTopology {
    size_t boundaryEdges = 0;
    size_t nonManifoldEdges = 0;
    size_t misorientedEdges = 0;
    size_t degenerateTriangles = 0; ///< zero area (repeated index or collinear)
    long long eulerCharacteristic = 0;
    size_t components = 0; ///< connected components over shared vertices
};
MeshTopology meshTopology(const TriangleMesh& mesh);

} // namespace handvdb

#pragma once
/// @file BoneGeometry.h
/// @brief Shape descriptors of one bone mesh used to rig it: principal axes and extents (mm, in
/// the mesh's frame), and contacts between bones (closest vertex pairs).

#include "core/TriangleMesh.h"

#include <vector>

namespace handvdb {

/// @brief Principal axes of a bone's vertices: axes[0] is the longest direction. Extents are the
/// full lengths of the vertices' projections on each axis (mm).
struct PrincipalAxes {
    Vec3 centroid = Vec3::Zero();
    Mat3 axes = Mat3::Identity(); ///< columns: unit axes, longest first, right-handed
    Vec3 extents = Vec3::Zero();  ///< lengths along axes (mm), descending
    /// Longest extent over the mean of the other two: ~1 for a block, > 2 for a long bone.
    double elongation() const {
        return extents[0] / std::max(0.5 * (extents[1] + extents[2]), 1e-9);
    }
};

/// @brief PCA of the vertex positions.
PrincipalAxes principalAxes(const std::vector<Vec3>& points);

/// @brief Closest approach of two bones (vertex to vertex), mm.
struct BoneContact {
    size_t a = 0, b = 0;         ///< bone indices, a < b
    double distanceMm = 0;       ///< minimum vertex-vertex distance
    Vec3 pointMm = Vec3::Zero(); ///< midpoint of the closest pair
};

/// @brief All pairs of bones that come within maxDistanceMm of each other, sorted by (a, b).
std::vector<BoneContact> findBoneContacts(const std::vector<NamedMesh>& bones,
                                          double maxDistanceMm);

} // namespace handvdb

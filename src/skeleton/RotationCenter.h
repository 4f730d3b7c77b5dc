#pragma once
/// @file RotationCenter.h
/// @brief Rotation centre of a joint between a parent bone and its child (world mm).

#include "core/Types.h"

#include <vector>

namespace handvdb {

/// @brief The paper's estimate: three vertices at the parent's tip toward the child. The tip is the
/// set of parent vertices within tipDepthMm of the extreme along `towardChild`; three of them are
/// picked far apart, and their centroid is returned.
Vec3 threeVertexRotationCenter(const std::vector<Vec3>& parentVertices, const Vec3& towardChild,
                               double tipDepthMm = 2.0);

/// @brief Least-squares sphere through points (algebraic fit). Returns false when fewer than 4
/// points or the points are degenerate.
bool fitSphere(const std::vector<Vec3>& points, Vec3& centerOut, double& radiusOut);

} // namespace handvdb

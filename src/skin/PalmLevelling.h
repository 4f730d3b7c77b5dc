#pragma once
/// @file PalmLevelling.h
/// @brief The palm's palmar skin is level: its fat pad and the palmar aponeurosis bridge the
/// flexor tendons and the muscles under them, so the skin there does not follow their relief.
/// At rest, the palm's palmar control points are raised (never lowered) onto the plane that
/// fits their neighbours, and their normals turned to that plane's (docs/skin.md, Thickness).

#include "core/Types.h"
#include "skeleton/Rig.h"
#include "skin/InternalField.h"

#include <vector>

namespace handvdb {

struct LevellingOptions {
    double radiusMm = 12.0;    ///< neighbours within this distance fit each point's plane
    int iterations = 4;        ///< raised this many times (each step fits the raised points)
    double maxFillMm = 3.0;    ///< no point is raised by more than this in all
    double normalCosine = 0.5; ///< neighbours whose normals are within this cosine of its own
};

/// @brief Levels points (world mm) with outward unit normals: each point of weight w > 0 is
/// raised along its normal by w times the height (mm, when positive) at which the plane fitted by
/// weighted least squares to its neighbours (weights (1 - d^2 / R^2)^2, the point itself
/// included; at least 6 of them) lies above it, options.iterations times, by at most w times
/// options.maxFillMm in all, and less at the border of its neighbourhood (their centroid 0.15-0.25
/// R from it), where a convex surface's plane would lie above it; its normal then turns by w
/// towards that plane's normal. Points of weight 0 stay where they are and only serve as
/// neighbours. A point on a convex or flat patch is not raised; one in a groove narrower than
/// about R is. Outputs: fillMm (>= 0, one per point, the distance each moved along its normal)
/// and levelledNormals (unit). Throws handvdb::Error when the inputs' lengths differ.
void levelPoints(const std::vector<Vec3>& positionsMm, const std::vector<Vec3>& normals,
                 const std::vector<double>& weights, const LevellingOptions& options,
                 std::vector<double>& fillMm, std::vector<Vec3>& levelledNormals);

/// @brief Levels the palm's palmar skin of rig at rest and fixes the result to the bones: the
/// rest pose's kept control points of the palm's blend group (skinBlendGroup 0: the metacarpals
/// of digits 2-5, the hypothenar and the wrist; the thumb's metacarpal and the thenar, clipped at
/// the index, are not) are levelled (levelPoints, default options), each weighted by how palmar
/// it is
/// (skinPalmarShare against its region bone's palmar axis; dorsal points only serve as
/// neighbours), and each point's fill and levelled normal (in its bone's frame) are stored in
/// rig.skin.points (levelFillMm, levelledNormalBone; zero for the others). Every frame then
/// places the point out by its thickness plus that fill, with that normal (placeSkinPoint), so
/// a region whose bone moved rigidly keeps its fit. restInternal: the rest pose's internal
/// structure (world mm; its first organ the bones).
void levelPalmarSkin(const InternalField& restInternal, Rig& rig);

} // namespace handvdb

#pragma once
/// @file SkinLevelling.h
/// @brief The skin does not follow every relief of the structure under it: in the palm its fat
/// pad and the palmar aponeurosis bridge the flexor tendons and the muscles under them; around
/// the fingers the subcutaneous tissue rounds over the tendons, their bands and the joints'
/// condyles. At rest, the palm's control points are raised (never lowered) onto the plane that
/// fits their neighbours (on the back of the hand half way), each digit's points onto the
/// quadric that fits theirs, and their normals turned to that fit's (docs/skin.md, Thickness,
/// "The skin is levelled").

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
    /// Fit a quadric height (curvature kept: a finger's round section) instead of a plane.
    bool quadric = false;
};

/// @brief Levels points (world mm) with outward unit normals: each point of weight w > 0 is
/// raised along its normal by w times the height (mm, when positive) at which the plane (or with
/// options.quadric the quadric) fitted by weighted least squares to its neighbours (weights
/// (1 - d^2 / R^2)^2, the point itself included; at least 5 for the plane, 12 for the quadric)
/// lies above it, options.iterations times, by at most w times options.maxFillMm in all,
/// and less at the border of its neighbourhood (their skinOneSidedness 0.15-0.25), where a
/// convex surface's fit would lie above it; its normal then turns by w towards the fit's normal.
/// Points of weight 0 stay where they are and only serve as neighbours. A point on a flat patch
/// (with the quadric, on a sphere) is not raised; one in a groove narrower than about R is. The
/// quadric raises a cylinder's points by a little: 0.36 mm at radius 8 mm and R = 16 mm, 0.20
/// at 6 mm (its section's quartic term). Outputs: fillMm (>= 0, one per point, the distance each
/// moved along its normal) and levelledNormals (unit). Throws handvdb::Error when the inputs'
/// lengths differ.
void levelPoints(const std::vector<Vec3>& positionsMm, const std::vector<Vec3>& normals,
                 const std::vector<double>& weights, const LevellingOptions& options,
                 std::vector<double>& fillMm, std::vector<Vec3>& levelledNormals);

/// @brief The options levelSkin uses for the palm's palmar points: a plane within 12 mm, fill
/// at most 3 mm (the defaults).
LevellingOptions palmLevellingOptions();
/// @brief The options levelSkin uses for each digit's points: a quadric within 16 mm (a
/// finger's round section is kept, its grooves and beads bridged), fill at most 2 mm.
LevellingOptions digitLevellingOptions();

/// @brief Levels the skin of rig at rest and fixes the result to the bones. Of the rest pose's
/// kept control points (world mm):
/// - the palm's blend group (skinBlendGroup 0: the metacarpals of digits 2-5, the hypothenar and
///   the wrist) is levelled with palmLevellingOptions, each point weighted by how palmar it is:
///   s + 0.5 (1 - s) with s its skinPalmarShare against its region bone's palmar axis (the back
///   of the hand by half: its extensor tendons still show);
/// - each digit's group (1-5: its phalanges; the thumb's with its metacarpal and the thenar) is
///   levelled on its own with digitLevellingOptions, every point weighted 1.
/// Each levelled point's fill and normal (in its bone's frame) are stored in rig.skin.points
/// (levelFillMm, levelledNormalBone; zero for the others). Every frame then places the point out
/// by its thickness plus that fill (no farther than the mid-surface to another digit), with
/// that normal (placeSkinPoint), so a region whose bone moved rigidly keeps its fit.
/// restInternal: the rest pose's internal structure (world mm; its first organ the bones).
void levelSkin(const InternalField& restInternal, Rig& rig);

/// @brief Undoes levelSkin: every control point of rig without fill and with the internal
/// structure's normal (as a rig from before session 32 loads).
void clearSkinLevelling(Rig& rig);

} // namespace handvdb

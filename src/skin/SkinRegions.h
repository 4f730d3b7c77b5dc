#pragma once
/// @file SkinRegions.h
/// @brief How the skin is divided into regions (paper 3.3: "regions based on the bones") and how
/// thick the soft tissue is over each (docs/skin.md has the values and their sources).

#include "skeleton/Rig.h"

#include <vector>

namespace handvdb {

/// @brief The regions of a rig's skin, without control points: one per phalanx, one per
/// metacarpal of digits 2-4, the 1st and 5th metacarpals each split into a dorsal region and
/// the thenar / hypothenar eminence on their palmar side, and one wrist region over the carpals
/// and the forearm. Regions of phalanges carry their digit as `chain` (contact between digits).
std::vector<SkinRegion> skinRegions(const Rig& rig);

/// @brief Region of a point on the internal structure's surface whose nearest bone is `bone`,
/// with outward normal normalWorld (world, rest pose): the bone's region, or for the 1st and 5th
/// metacarpals the eminence when the normal faces the palm (rig.hand.palmar).
uint32_t skinRegionOf(const Rig& rig, const std::vector<SkinRegion>& regions, int bone,
                      const Vec3& normalWorld);

/// @brief How palmar (0 dorsal .. 1 palmar) a point is whose outward normal makes cosine
/// palmarCosine with its bone's palmar axis (+1 palmar, -1 dorsal): a smooth step across the
/// sides of the bone (cosine -0.35 .. 0.35).
double skinPalmarShare(double palmarCosine);

/// @brief Soft tissue thickness (mm) requested at a control point, palmar and dorsal.
struct SkinThickness {
    double palmarMm = 0, dorsalMm = 0;
};

/// @brief Requested skin thickness (mm) for a point whose outward normal makes cosine
/// palmarCosine with its region bone's palmar axis: the dorsal value stepping to the palmar one
/// by skinPalmarShare.
double skinThicknessMm(const SkinThickness& thickness, double palmarCosine);
/// @brief The same with the region's own values (SkinRegion::palmarThicknessMm, dorsal...).
double skinThicknessMm(const SkinRegion& region, double palmarCosine);

/// @brief Radius (mm) over which the control points' thicknesses are averaged
/// (skinPointThicknesses).
double skinThicknessBlendRadiusMm();

/// @brief Each control point's thickness (one per rig.skin.points): its region's values averaged
/// with those of the points within skinThicknessBlendRadiusMm of it in the rest pose (points on
/// the internal structure, world mm; weights (1 - d^2 / R^2)^3), the palm's (metacarpals,
/// eminences, wrist) among themselves and the phalanges' among themselves. A region's value
/// holds inside it; where regions meet, the thickness steps across about twice the radius
/// instead of at the border (palmar 5.5 mm on the palm beside 3.0 mm on the thenar: the points
/// made a 2.5 mm step that the blend turned into a wall with pits along the border). Between
/// the palm and the fingers the step stays: blended there, the fingers' bases took the palm's
/// thickness and the webs' palmar profiles got sharper (docs/skin.md, Thickness).
std::vector<SkinThickness> skinPointThicknesses(const Rig& rig);

/// @brief Whether two regions share a border (their HRBFs then interpolate each other's control
/// points near it): one's bone is the other's parent, or both lie in the palm or the wrist.
bool skinRegionsAdjacent(const Rig& rig, const SkinRegion& a, const SkinRegion& b);

/// @brief The skin's blend group of the region (SkinField): its digit for the regions of a finger
/// or of the thumb, the thumb's metacarpal included (it moves with the thumb); 0 for the palm and
/// the wrist. Regions blend by a partition of unity inside a group, and groups by a union (a
/// smooth one between two digits, SkinPrimitive).
int skinBlendGroup(const Rig& rig, const SkinRegion& region);

/// @brief Spacing (mm) of the region's control points: closer on the fingers, whose surface bends
/// more, than on the palm.
double skinPointSpacingMm(SkinRegionKind kind);

/// @brief Radius (mm) over which a region's fit normals are averaged with their neighbours': the
/// internal structure's normals turn sharply where a tendon meets a bone, the skin's do not.
/// 5 mm; 12 mm on the wrist and forearm, the widest and smoothest part (with 5 mm, MyoHand's
/// forearm skin wrapped the flexor muscles leaving the bones at the elbow and the bones
/// separately, joined at both ends: a handle; 12-20 mm remove it, 8 and 10 mm do not).
double skinNormalSmoothingMm(SkinRegionKind kind);

/// @brief Cap (mm^3) on the smoothing of the region's fit (Hrbf::fit's maxSmoothingMm3): the
/// skin's smoothing is given in the solver's normalised units, which act as that value times the
/// cube of the region's size, so the wrist region (built-in 39 mm RMS radius, MyoHand's forearm
/// 99 mm) was smoothed 60-1000 times more than a fingertip and missed half its points by more than
/// half a millimetre. 10 mm^3 (a fingertip's) on the phalanges and the palm, whose proximal
/// phalanges and metacarpals were smoothed 4-25 times more and missed 8-12 % of their points;
/// 50 mm^3 on the wrist (interpolating the wrist's points too gave MyoHand a handle more at rest,
/// 1 mm). With less
/// smoothing the index and middle fingers' skins touch at rest; the digits' smooth union
/// (SkinPrimitive) keeps that from making a handle.
double skinMaxFitSmoothingMm3(SkinRegionKind kind);

/// @brief The skin bridges grooves of the internal structure narrower than about twice this
/// (mm): soft tissue fills the gaps between tendons, muscles and bones, widest in the palm.
double skinBridgeRadiusMm(SkinRegionKind kind);

/// @brief How far from its joint (mm, along the bone) a finger's proximal phalanx lies in the
/// web between the fingers: there the skin bridges to the next finger instead of following the
/// phalanx's side (SkinPoints). 0 for every other region, and for the thumb, whose web is the
/// palm's.
double skinWebLengthMm(const Rig& rig, const SkinRegion& region);

/// @brief Radius (mm) of the smooth maximum that clips a digit-group region at the mid-surface to
/// the other digits (SkinRegionField's contactBlendMm). 0.5 mm for the phalanges, whose clip is
/// the flat face where two digits press together: a plain maximum creased the webs where a
/// finger's round base meets that face (the built-in middle-ring web's back, 96 degrees within
/// 0.5 mm; Skin.WebBottomsWithoutCrevices); 1 mm rounded the face's rim so much that it left
/// slits between touching fingertips (session 26, before thin tunnels were closed: the built-in
/// index wave's frame 6, two more handles). 1 mm for the thumb's metacarpal and thenar regions,
/// which meet that mid-surface at an angle across the first web space and the thenar's ulnar
/// side: a plain maximum cut ridges there (the normal turned by up to 120 degrees within 0.5 mm
/// on the built-in hand at rest, 93 on MyoHand; Skin.NoRidgeWhereTheThumbIsClipped).
double skinContactBlendMm(const SkinRegion& region);

/// @brief Radius (mm) of a control point's weight in its region's blend (SkinField): about two
/// spacings on the fingers, about three on the palm, where the points bridging the grooves between
/// tendons are sparse. A region also fits its neighbours' points within this radius.
double skinWeightRadiusMm(SkinRegionKind kind);

} // namespace handvdb

#pragma once
/// @file SkinPoints.h
/// @brief Per frame, where the skin's control points go (paper 3.3): each follows its bone, is
/// put back on the internal structure's surface, and is moved out along the internal function's
/// gradient by the skin thickness there. World mm.
///
/// Contact between digits: a point of a finger or the thumb moves out by its thickness or only as
/// far as the mid-surface between its own digit's bones and the other digits' bones, whichever is
/// less. Two fingers pressed together so meet at that mid-surface (their soft tissue is
/// compressed), and neither's skin passes into the other's (SkinField clips them there too).

#include "field/Field.h"
#include "skeleton/Rig.h"
#include "skin/InternalField.h"
#include "skin/SkinRegions.h"

#include <array>
#include <vector>

namespace handvdb {

/// @brief For each digit c = 1..5: the bones of digit c (metacarpal and phalanges) and the
/// bones of the other digits, as organ functions (the bone primitives of one pose). Index 0 is
/// unused (the palm and the wrist do not take part in contact).
struct DigitBoneFields {
    std::array<OrganField, 6> own, others;
};

/// @brief Splits the pose's bone organ (one primitive per rig bone, as boneField makes it).
DigitBoneFields digitBoneFields(const Rig& rig, const OrganField& bones);

/// @brief Signed distance (mm) to the mid-surface between digit c's bones and the other digits'
/// bones: (own - others) / 2, negative on digit c's side; -kFarOutside where no other digit is
/// near.
double digitContactValue(const DigitBoneFields& digits, int c, const Vec3& pWorld);

struct PlacedSkinPoint {
    Vec3 surfaceMm = Vec3::Zero();  ///< on the internal structure's surface
    Vec3 positionMm = Vec3::Zero(); ///< moved out by thicknessMm: what the region HRBF fits
    Vec3 normal = Vec3::Zero();     ///< outward unit normal there
    double thicknessMm = 0;         ///< the thickness used (shortened at contact, levelled)
    bool contact = false;           ///< thickness shortened by another digit
    /// Exposed: the moved point is (within tolerance) thicknessMm from the whole internal
    /// structure. Points in folds (a flexed joint's palmar crease, between tendons) are not, and
    /// are left out of this frame's fits.
    bool kept = false;
};

/// @brief Places every control point of rig.skin for the pose given by worldFromBone, each with
/// its skinPointThicknesses and its levelling (SkinControlPoint::levelFillMm; a digit's fill
/// stops at the mid-surface to the other digits).
std::vector<PlacedSkinPoint> placeSkinPoints(const Rig& rig,
                                             const std::vector<Rigid>& worldFromBone,
                                             const InternalField& internal,
                                             const DigitBoneFields& digits);

/// @brief The same for one point (its bone, position and levelling; owned by `region`), with the
/// thickness `thickness` (skinPointThicknesses); webLengthMm is skinWebLengthMm(rig, region).
PlacedSkinPoint placeSkinPoint(const SkinRegion& region, const SkinThickness& thickness,
                               const SkinControlPoint& point, double webLengthMm,
                               const std::vector<Rigid>& worldFromBone,
                               const InternalField& internal, const DigitBoneFields& digits);

} // namespace handvdb

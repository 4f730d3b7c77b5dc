#pragma once
/// @file SkinLayout.h
/// @brief The skin's regions and control points as fixed at initialisation (paper 3.3): plain
/// data held by the rig and stored in rig.json. src/skin/ builds it (SkinBinding) and turns it
/// into the per-frame skin function (SkinField).

#include "core/Types.h"

#include <cstdint>
#include <string>
#include <vector>

namespace handvdb {

/// What a skin region covers; it decides the region's thickness (docs/skin.md).
enum class SkinRegionKind {
    DistalPhalanx,
    MiddlePhalanx,
    ProximalPhalanx,
    Metacarpal,
    Thenar,
    Hypothenar,
    Wrist
};
const char* skinRegionKindName(SkinRegionKind kind);

/// @brief One region of the skin: one HRBF fitted every frame in the frame of `bone`.
struct SkinRegion {
    std::string name;
    SkinRegionKind kind = SkinRegionKind::ProximalPhalanx;
    int bone = -1; ///< rig bone whose frame the region's HRBF lives in
    int chain = 0; ///< digit 1-5 for regions of a finger or thumb (they meet other digits at
                   ///< contact), 0 for the palm and the wrist
    double palmarThicknessMm = 0, dorsalThicknessMm = 0;
    /// Control points of neighbouring regions (indices into SkinLayout::points) that this
    /// region's HRBF also interpolates, so that neighbours agree where they overlap.
    std::vector<uint32_t> overlapPoints;
};

/// @brief A control point: fixed to `bone` at posBoneMm (the bone's frame, on the rest pose's
/// internal structure surface), owned by `region`.
struct SkinControlPoint {
    uint32_t region = 0;
    int bone = -1;
    Vec3 posBoneMm = Vec3::Zero();
    /// The levelling (skin/SkinLevelling, fixed at rest): how far (mm) the point moves out
    /// beyond its thickness, and its normal in the bone's frame (zero: the internal structure's
    /// normal). Both zero where nothing is levelled (the palm's back, the webs' palmar side,
    /// points not kept at rest).
    double levelFillMm = 0;
    Vec3 levelledNormalBone = Vec3::Zero();
};

struct SkinLayout {
    std::vector<SkinRegion> regions;
    std::vector<SkinControlPoint> points;
    /// Least soft tissue over any internal organ: the skin never comes closer to them.
    double minThicknessMm = 1.0;
    bool empty() const { return points.empty(); }
};

} // namespace handvdb

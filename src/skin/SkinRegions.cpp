#include "skin/SkinRegions.h"

#include "core/Error.h"
#include "skeleton/Pose.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>

namespace handvdb {

const char* skinRegionKindName(SkinRegionKind kind) {
    switch (kind) {
    case SkinRegionKind::DistalPhalanx:
        return "distal-phalanx";
    case SkinRegionKind::MiddlePhalanx:
        return "middle-phalanx";
    case SkinRegionKind::ProximalPhalanx:
        return "proximal-phalanx";
    case SkinRegionKind::Metacarpal:
        return "metacarpal";
    case SkinRegionKind::Thenar:
        return "thenar";
    case SkinRegionKind::Hypothenar:
        return "hypothenar";
    case SkinRegionKind::Wrist:
        return "wrist";
    }
    return "?";
}

namespace {

// Per kind of region: skin plus subcutaneous tissue over the internal structure (bones and the
// tendons and muscles on them), palmar and dorsal, mm; control point spacing; bridge radius;
// weight radius; normal smoothing radius (mm); cap on the fit's smoothing (mm^3: 10, about a
// fingertip's 0.01 s^3, everywhere but the wrist; more moved the skin off its points by more
// than half a voxel at 8-12 % of them, docs/skin.md).
// Palmar pulp is much thicker than the dorsal skin (Murai 1997: fingertip palmar soft tissue
// ~56 % of its volume, dorsal ~26 %, bone 18 %), and the totals put the finger and palm
// thicknesses near MyoHand's contact capsules (docs/skin.md). Points are closer on the fingers,
// whose surface bends more; the palm bridges wider grooves and its sparser points weigh farther.
struct KindParameters {
    double palmarMm, dorsalMm, spacingMm, bridgeMm, weightMm, normalSmoothingMm;
    double maxFitSmoothingMm3 = std::numeric_limits<double>::infinity();
};
KindParameters parametersOf(SkinRegionKind kind) {
    switch (kind) {
    case SkinRegionKind::DistalPhalanx:
        return {4.5, 2.0, 3.5, 8.0, 8.0, 5.0, 10.0};
    case SkinRegionKind::MiddlePhalanx:
        return {3.5, 1.8, 4.0, 8.0, 8.0, 5.0, 10.0};
    case SkinRegionKind::ProximalPhalanx:
        return {3.5, 2.0, 4.0, 8.0, 8.0, 5.0, 10.0};
    case SkinRegionKind::Metacarpal:
        return {5.5, 2.5, 5.0, 16.0, 14.0, 5.0, 10.0};
    case SkinRegionKind::Thenar:
        return {3.0, 2.5, 5.0, 16.0, 14.0, 5.0, 10.0};
    case SkinRegionKind::Hypothenar:
        return {3.0, 2.5, 5.0, 16.0, 14.0, 5.0, 10.0};
    case SkinRegionKind::Wrist:
        return {3.5, 2.5, 5.0, 16.0, 14.0, 12.0, 50.0};
    }
    return {3.0, 2.0, 5.0, 16.0, 14.0, 5.0, 10.0};
}

// The webs between the fingers reach about this fraction of the proximal phalanx from the
// knuckle: the palmar webs reach about the middle of the phalanx. Chosen on renders of both
// hands (0.35 left a pit between MyoHand's index and middle fingers, docs/skin.md).
constexpr double kWebFraction = 0.5;

// Control points' thicknesses are averaged over this radius (skinPointThicknesses): two spacings
// of the palm's points.
constexpr double kThicknessBlendRadiusMm = 10.0;

bool inPalm(SkinRegionKind kind) {
    return kind == SkinRegionKind::Metacarpal || kind == SkinRegionKind::Thenar ||
           kind == SkinRegionKind::Hypothenar || kind == SkinRegionKind::Wrist;
}

// Position of a phalanx in its digit: 1 proximal, 2 middle, 3 distal (the last one is distal).
SkinRegionKind phalanxKind(const Rig& rig, int bone) {
    int depth = 0;
    for (int a = bone; a >= 0 && rig.bones[size_t(a)].kind == BoneKind::Phalanx;
         a = rig.bones[size_t(a)].parent)
        ++depth;
    bool hasChild = false;
    for (const RigBone& b : rig.bones)
        hasChild = hasChild || b.parent == bone;
    if (!hasChild) return SkinRegionKind::DistalPhalanx;
    return depth == 1 ? SkinRegionKind::ProximalPhalanx : SkinRegionKind::MiddlePhalanx;
}

SkinRegion makeRegion(const std::string& name, SkinRegionKind kind, int bone, int chain) {
    SkinRegion r;
    r.name = name;
    r.kind = kind;
    r.bone = bone;
    r.chain = chain;
    const KindParameters k = parametersOf(kind);
    r.palmarThicknessMm = k.palmarMm;
    r.dorsalThicknessMm = k.dorsalMm;
    return r;
}

} // namespace

std::vector<SkinRegion> skinRegions(const Rig& rig) {
    std::vector<SkinRegion> regions;
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        const RigBone& b = rig.bones[i];
        if (b.kind == BoneKind::Phalanx) {
            regions.push_back(makeRegion(b.name, phalanxKind(rig, int(i)), int(i), b.digit));
        } else if (b.kind == BoneKind::Metacarpal) {
            regions.push_back(makeRegion(b.name, SkinRegionKind::Metacarpal, int(i), 0));
            if (b.digit == 1)
                regions.push_back(makeRegion("thenar", SkinRegionKind::Thenar, int(i), 0));
            if (b.digit == 5)
                regions.push_back(makeRegion("hypothenar", SkinRegionKind::Hypothenar, int(i), 0));
        }
    }
    // The wrist region lives in the frame of the first carpal (the wrist block moves as one).
    int wristBone = -1;
    for (size_t i = 0; i < rig.bones.size() && wristBone < 0; ++i)
        if (rig.bones[i].kind == BoneKind::Carpal) wristBone = int(i);
    regions.push_back(
        makeRegion("wrist", SkinRegionKind::Wrist, wristBone >= 0 ? wristBone : rig.root, 0));
    return regions;
}

uint32_t skinRegionOf(const Rig& rig, const std::vector<SkinRegion>& regions, int bone,
                      const Vec3& normalWorld) {
    const RigBone& b = rig.bones.at(size_t(bone));
    const bool palmar = normalWorld.dot(rig.hand.palmar) > 0.0;
    for (uint32_t r = 0; r < regions.size(); ++r) {
        const SkinRegion& region = regions[r];
        if (b.kind == BoneKind::Carpal || b.kind == BoneKind::Forearm) {
            if (region.kind == SkinRegionKind::Wrist) return r;
            continue;
        }
        if (region.bone != bone) continue;
        const bool eminence =
            region.kind == SkinRegionKind::Thenar || region.kind == SkinRegionKind::Hypothenar;
        const bool wantsEminence =
            b.kind == BoneKind::Metacarpal && (b.digit == 1 || b.digit == 5) && palmar;
        if (eminence == wantsEminence) return r;
    }
    throw Error("skin: no region for bone '" + b.name + "'");
}

double skinPalmarShare(double palmarCosine) {
    return smoothStep((palmarCosine + 0.35) / 0.7);
}

double skinThicknessMm(const SkinThickness& thickness, double palmarCosine) {
    const double w = skinPalmarShare(palmarCosine);
    return thickness.dorsalMm + w * (thickness.palmarMm - thickness.dorsalMm);
}

double skinThicknessMm(const SkinRegion& region, double palmarCosine) {
    return skinThicknessMm(SkinThickness{region.palmarThicknessMm, region.dorsalThicknessMm},
                           palmarCosine);
}

double skinThicknessBlendRadiusMm() {
    return kThicknessBlendRadiusMm;
}

std::vector<SkinThickness> skinPointThicknesses(const Rig& rig) {
    const std::vector<SkinControlPoint>& points = rig.skin.points;
    const std::vector<Rigid> world = worldFromBone(rig, restPose(rig));
    std::vector<Vec3> rest(points.size());
    for (size_t i = 0; i < points.size(); ++i)
        rest[i] = world.at(size_t(points[i].bone)) * points[i].posBoneMm;
    const double r2 = kThicknessBlendRadiusMm * kThicknessBlendRadiusMm;
    std::vector<SkinThickness> out(points.size());
    tbb::parallel_for(size_t(0), points.size(), [&](size_t i) {
        double sw = 0, palmar = 0, dorsal = 0;
        const bool palm = inPalm(rig.skin.regions.at(points[i].region).kind);
        for (size_t j = 0; j < points.size(); ++j) {
            const double d2 = (rest[j] - rest[i]).squaredNorm();
            if (d2 >= r2) continue;
            const SkinRegion& region = rig.skin.regions.at(points[j].region);
            if (inPalm(region.kind) != palm) continue;
            const double t = 1.0 - d2 / r2, w = t * t * t;
            sw += w;
            palmar += w * region.palmarThicknessMm;
            dorsal += w * region.dorsalThicknessMm;
        }
        out[i] = {palmar / sw, dorsal / sw}; // sw >= 1: the point itself
    });
    return out;
}

bool skinRegionsAdjacent(const Rig& rig, const SkinRegion& a, const SkinRegion& b) {
    if (&a == &b) return false;
    if (inPalm(a.kind) && inPalm(b.kind)) return true;
    const int pa = rig.bones[size_t(a.bone)].parent, pb = rig.bones[size_t(b.bone)].parent;
    return a.bone == b.bone || pa == b.bone || pb == a.bone;
}

double skinPointSpacingMm(SkinRegionKind kind) {
    return parametersOf(kind).spacingMm;
}

int skinBlendGroup(const Rig& rig, const SkinRegion& region) {
    if (region.chain > 0) return region.chain;
    // Blended with the index metacarpal, the thumb metacarpal's two disagreeing fits made a thin
    // film with holes across the first web space (a handle in the skin, on both hands).
    const RigBone& b = rig.bones.at(size_t(region.bone));
    return b.kind == BoneKind::Metacarpal && b.digit == 1 ? 1 : 0;
}

double skinNormalSmoothingMm(SkinRegionKind kind) {
    return parametersOf(kind).normalSmoothingMm;
}

double skinMaxFitSmoothingMm3(SkinRegionKind kind) {
    return parametersOf(kind).maxFitSmoothingMm3;
}

double skinBridgeRadiusMm(SkinRegionKind kind) {
    return parametersOf(kind).bridgeMm;
}

double skinWebLengthMm(const Rig& rig, const SkinRegion& region) {
    if (region.kind != SkinRegionKind::ProximalPhalanx || region.chain < 2) return 0.0;
    return kWebFraction * rig.bones.at(size_t(region.bone)).lengthMm;
}

double skinContactBlendMm(const SkinRegion& region) {
    return region.chain > 0 ? 0.5 : 1.0;
}

double skinWeightRadiusMm(SkinRegionKind kind) {
    return parametersOf(kind).weightMm;
}

} // namespace handvdb

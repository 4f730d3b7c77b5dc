#include "skin/SkinPoints.h"

#include "skin/SkinRegions.h"

#include <tbb/parallel_for.h>

#include <cmath>

namespace handvdb {

namespace {
// Newton steps back onto the internal surface, and the largest step each may take (mm): a point
// is never more than a few mm off the surface it was fixed to.
constexpr int kProjectionSteps = 3;
constexpr double kMaxProjectionStepMm = 3.0;
// A moved point is exposed when the internal function there is at least this fraction of its
// thickness: the bones' function is a distance only to first order and reads ~10-15 % short a
// few mm from a convex bone end, while a fold (another organ closer) reads far less.
constexpr double kExposureFraction = 0.8;
// A point is kept when a ball of the region's bridge radius (skinBridgeRadiusMm) touching it from
// outside meets no other part of the structure (of its own digit, for a finger) deeper than this
// (mm): the skin bridges the grooves.
constexpr double kBridgeIntrusionMm = 2.0;

// Shortens lengthMm so that from + lengthMm n stays on digit `chain`'s side of the mid-surface to
// the other digits (bisection on the way out); true when it was shortened.
bool clipAtContact(const DigitBoneFields& digits, int chain, const Vec3& from, const Vec3& n,
                   double& lengthMm) {
    if (digitContactValue(digits, chain, from + lengthMm * n) <= 0) return false;
    double lo = 0, hi = lengthMm;
    for (int it = 0; it < 20; ++it) {
        const double mid = 0.5 * (lo + hi);
        (digitContactValue(digits, chain, from + mid * n) > 0 ? hi : lo) = mid;
    }
    lengthMm = lo;
    return true;
}
} // namespace

DigitBoneFields digitBoneFields(const Rig& rig, const OrganField& bones) {
    DigitBoneFields out;
    for (int c = 1; c <= 5; ++c) {
        std::vector<FieldPrimitivePtr> own, others;
        for (size_t i = 0; i < rig.bones.size() && i < bones.primitives().size(); ++i) {
            const RigBone& b = rig.bones[i];
            if (b.digit == c)
                own.push_back(bones.primitives()[i]);
            else if (b.digit > 0)
                others.push_back(bones.primitives()[i]);
        }
        out.own[size_t(c)] = OrganField("own", own);
        out.others[size_t(c)] = OrganField("others", others);
    }
    return out;
}

double digitContactValue(const DigitBoneFields& digits, int c, const Vec3& p) {
    if (c < 1 || c > 5) return -OrganField::kFarOutside;
    const double other = digits.others[size_t(c)].value(p);
    if (other >= OrganField::kFarOutside) return -OrganField::kFarOutside;
    return 0.5 * (digits.own[size_t(c)].value(p) - other);
}

PlacedSkinPoint placeSkinPoint(const SkinRegion& region, const SkinThickness& thickness,
                               const SkinControlPoint& point, double webLengthMm,
                               const std::vector<Rigid>& worldFromBone,
                               const InternalField& internal, const DigitBoneFields& digits) {
    PlacedSkinPoint out;
    const int bone = point.bone;
    const Vec3& posBoneMm = point.posBoneMm;
    Vec3 q = worldFromBone[size_t(bone)] * posBoneMm, g;
    // Tendons slide over the bones, so the point fixed to the bone is put back on the surface.
    for (int step = 0; step < kProjectionSteps; ++step) {
        const double v = internal.valueAndGradient(q, g);
        const double g2 = g.squaredNorm();
        if (v >= OrganField::kFarOutside || g2 < 1e-12) break;
        Vec3 move = -v * g / g2;
        if (move.norm() > kMaxProjectionStepMm) move *= kMaxProjectionStepMm / move.norm();
        q += move;
        if (std::abs(v) < 1e-4) break;
    }
    internal.valueAndGradient(q, g);
    if (g.squaredNorm() < 1e-12) return out; // nowhere near the internal structure
    const Vec3 n = g.normalized();
    const Vec3 palmar = worldFromBone[size_t(region.bone)].linear() * Vec3::UnitY();
    double s = skinThicknessMm(thickness, n.dot(palmar));
    // Contact: stop at the mid-surface to the other digits.
    if (region.chain > 0 && clipAtContact(digits, region.chain, q, n, s)) out.contact = true;
    out.surfaceMm = q;
    out.positionMm = q + s * n;
    out.normal = n;
    out.thicknessMm = s;
    const double reach = internal.value(out.positionMm);
    out.kept = reach >= kExposureFraction * s;
    const double bridge = skinBridgeRadiusMm(region.kind);
    const Vec3 ball = q + bridge * n;
    // A finger's side facing another digit keeps its points (the skins meet at contact), except
    // in the web between the fingers' bases, which the skin bridges like any groove.
    const bool inWeb = webLengthMm > 0 && bone == region.bone && posBoneMm.x() < webLengthMm;
    const bool otherDigit =
        region.chain > 0 && !inWeb && digitContactValue(digits, region.chain, ball) > 0;
    if (!otherDigit) out.kept = out.kept && internal.value(ball) >= bridge - kBridgeIntrusionMm;
    // The levelling, fixed at rest (SkinLevelling): past the exposure test, which is the
    // structure's, and for a digit no farther than the mid-surface to the others.
    double fill = point.levelFillMm;
    if (fill > 0 && region.chain > 0 &&
        clipAtContact(digits, region.chain, out.positionMm, n, fill))
        out.contact = true;
    out.positionMm += fill * n;
    out.thicknessMm += fill;
    if (point.levelledNormalBone.squaredNorm() > 0)
        out.normal = worldFromBone[size_t(bone)].linear() * point.levelledNormalBone;
    return out;
}

std::vector<PlacedSkinPoint> placeSkinPoints(const Rig& rig,
                                             const std::vector<Rigid>& worldFromBone,
                                             const InternalField& internal,
                                             const DigitBoneFields& digits) {
    const std::vector<SkinControlPoint>& points = rig.skin.points;
    const std::vector<SkinThickness> thickness = skinPointThicknesses(rig);
    std::vector<PlacedSkinPoint> placed(points.size());
    tbb::parallel_for(size_t(0), points.size(), [&](size_t i) {
        const SkinControlPoint& cp = points[i];
        const SkinRegion& region = rig.skin.regions[cp.region];
        placed[i] = placeSkinPoint(region, thickness[i], cp, skinWebLengthMm(rig, region),
                                   worldFromBone, internal, digits);
    });
    return placed;
}

} // namespace handvdb

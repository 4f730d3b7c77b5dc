#include "skin/SkinField.h"

#include "core/Error.h"
#include "core/Fingerprint.h"
#include "skin/SkinRegions.h"

#include <tbb/parallel_for.h>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace handvdb {

namespace {

// A control point's weight reaches this many times its radius into the hand (SkinRegionField).
constexpr double kInwardReach = 3.0;
// ... where the internal structure I lies less than kInwardGateMm below (none beyond
// kInwardGateMm + 2, smoothly between). Where the skin spans a wide groove (MyoHand's forearm
// beside the ulna, the back of its hand between diverging extensor tendons, its first web space)
// the organs lie 7-10 mm under its surface: gated at 6 mm, the weight fell to the fallback's
// there and the fallback (the organs moved out by the minimum thickness) cut slits and steps
// 2-3 mm deep into the skin. Not gated at all, far-side points' supports weigh the outside
// beyond 13 mm, where their fits are flatter than a distance, and sampling MyoHand's skin at
// 1 mm evaluated twice as many voxels (docs/skin.md, "Slits over wide grooves"). The
// through-depth fade below keeps the reach from passing through the hand.
constexpr double kInwardGateMm = 11.0;
// A point's support reaches at most this far (mm) past the internal structure's far side below
// it (skinThroughDepthMm), fading over the last kThroughFadeMm: a palm region's palmar points
// reached through the hand (3 R = 42 mm) and lifted the skin on the back of it, by up to 3 mm,
// in patches that the inward gate (then at 6 mm) cut into wedge-shaped dents with terraced walls
// (MyoHand, over the index metacarpal). With 5 mm the skin misses 50 of the built-in hand's 1,305
// points instead of 60, and 72 of MyoHand's 1,733 instead of 76; with 1 or 3 mm fewer still (44 /
// 48 and 69 / 71), but the webs between the fingers deepen (built-in mean groove 2.15 -> 2.63
// / 2.31 mm) and at 3 MyoHand's spread pose gets a handle (docs/skin.md).
constexpr double kThroughMarginMm = 5.0;
constexpr double kThroughFadeMm = 2.0;
// Doubles per block of four own points in SkinRegionField::ownPacked_.
constexpr size_t kPackedPerBlock = 32;

// The skin is never farther than this from the internal structure (mm): more than the largest
// thickness, so it only cuts surface a region's field makes away from the hand.
constexpr double kMaxReachMm = 14.0;
// Past the reach the value is at least I - kMaxReachMm (I the internal structure's value), and
// farther than this (mm) past it that bound is returned without reading the regions. Not
// nearer: there the bound is below the sampler's band (3 voxels), and where the skin lies
// within a band of the reach (MyoHand's forearm, 10-11 mm over the gap between radius and ulna)
// the flood ran out along the whole shell I = 14-17 mm around the hand (1.81 M evaluations and
// 617 waves instead of 0.95 M and 37; a frame 6.4 s instead of 5.1).
constexpr double kReachShellMm = 8.0;
// Two digits' skins are joined by a smooth union of this radius (mm): where fingers touch (at
// rest, the built-in index and middle fingers beside the knuckles, MyoHand's ring and little
// fingers), a hard union leaves a cleft narrower than a voxel between the contact and the web,
// and the sampled surface gets a handle through it. The blend fills clefts narrower than about
// 1 mm and moves the surface out by at most 0.5 mm, only where two digits' skins come within
// 2 mm of each other. Not toward the palm: a finger's points near its knuckle lie on the palm's
// surface, and the blend would bury them (the thickness test).
constexpr double kDigitUnionBlendMm = 2.0;
// A digit's skin is clipped at the mid-surface to the other digits' bones (digitContactValue)
// only where those bones are nearer than this (mm); the clip fades out over the next
// kContactFadeMm (the value blends from clipped to unclipped). Beyond, the bones' primitives
// may end (their bounds reach skinInternalMarginMm >= 21 mm past a bone): the clip ended there,
// a jump in the value of up to 1.4 mm where the thenar region, 27-31 mm from the thumb's and the
// index's bones, met the index's bounds (built-in hand, near the wrist). Touching fingers meet
// within 10 mm of their bones; the thumb's metacarpal and the thenar meet the index's within
// about 15 mm across the first web space.
constexpr double kContactReachMm = 16.0;
constexpr double kContactFadeMm = 4.0;
// Each group's skin meets the minimum thickness (I - minThicknessMm) by a smooth minimum of this
// radius (mm), scaled by the group's share of its own weight. With the plain minimum the skin
// had a crease wherever the fit passed under a tendon's ridge with no point on it and the
// minimum took over: a flat-topped ridge with sharp edges, beads along the fingers' backs (built-in
// middle finger, dorsal close-up at 0.5 mm). The blend moves the skin out by at most 0.375 mm,
// only where the fit lies within 1.5 mm of the minimum. Scaled by the share, a group whose weight
// fades (its value tends to its fallback, which is the minimum itself) lifts nothing, so the
// skin stays continuous where a group's support begins. 2 mm gave MyoHand a handle at rest once
// smoothed, and buried 18 of its 1,732 points (docs/skin.md, The function).
constexpr double kMinThicknessBlendMm = 1.5;
// The minimum layer the groups meet is the internal structure moved out by minThicknessMm, with
// its organs (the bones' minimum, then the tendons, then the muscles) joined by a smooth union of
// this radius (mm): soft tissue that fills the valley where a tendon meets a bone or a muscle,
// which the plain minimum leaves as a sharp-edged groove in the layer, and so in the skin wherever
// the layer forms it or the fits meet it (beside the extensor tendons, at the knuckles, in the
// webs). The layer lies at most 0.375 mm per join outside the plain one; the skin's last clamp is
// still the plain minimum thickness. 2 mm buried more points (docs/skin.md, The function).
constexpr double kSoftTissueBlendMm = 1.5;
// Where two digits' skins and the palm's meet (the bottom of a web between two fingers), the
// palm's group joins the two digits' smooth union by a smooth union of this radius (mm), scaled
// by that pair's lift over its largest (kDigitUnionBlendMm / 4): full where the two digits' skins
// cross, none where they are 2 mm apart, so not along a single finger's knuckle, where the
// finger's points lie on the palm's surface too and any blend would lift the skin off them.
// With the plain union the palm's surface crossed zero just before the digits' union did and
// left a crevice (MyoHand's index-middle palmar fold, 172 degrees within 0.5 mm; a slit at the
// bottom of the built-in middle-ring web's back). 1 and 2 mm made new creases where the lift
// ends (docs/skin.md, The function).
constexpr double kWebUnionBlendMm = 0.5;
// The thumb's regions are clipped at the mid-surface to the other digits' bones, among them the
// index metacarpal, whose skin is the palm's group (never clipped). In a fist the thumb lies
// against the side of the index metacarpal and its clipped face ends on the palm's skin,
// standing out of it by up to 0.65 mm (built-in): with the plain union, a slit along the side of
// the fist. There the palm and the thumb are joined by a smooth union of kThumbPalmBlendMm, only
// where the clip raises the thumb's value (in full from kThumbPalmClipGateMm) and the thumb
// without its clip stands outside the palm's skin (by kThumbPalmGateMm .. 2 x kThumbPalmGateMm):
// elsewhere the thumb's group often lies just under the palm's, nearly parallel (MyoHand's fist),
// and a smooth union there lifted the skin by about 0.4 mm and left a step where the two part.
// The clip's gate: in full from 0.25 mm the union ended within 1 mm where the clip fades across
// MyoHand's dorsal first web at rest (a ridge of 67 degrees), from 1 mm a nick of 37 degrees was
// left there, from 2 mm the fist's slit partly came back.
constexpr int kThumbGroup = 1;
constexpr double kThumbPalmBlendMm = 2.0;
constexpr double kThumbPalmClipGateMm = 1.5;
constexpr double kThumbPalmGateMm = 0.25;
// In the palmar web between two fingers' bases the skin is one sheet, not two faces meeting at
// the mid-surface: there a finger's proximal phalanx may pass the mid-surface to the next digit
// by up to this much (mm). Clipped at the mid-surface, each finger's skin ended in a flat face
// whose edge met the palm's web surface in a V-shaped crease along the finger's side (built-in
// ring-little web). More than about 2 mm, the fingers' unclipped fits (steep there, far from
// their points) lay within a voxel of the palm's surface and the sampled web got dimples.
// The overlap is full palmar of the bone's axis within the web's length from the knuckle
// (skinWebLengthMm) and fades to none over the next 0.6 of it and toward the dorsal side, where
// the fingers' released surfaces stood as lumps over the knuckles. Measured in docs/skin.md.
constexpr double kWebOverlapMm = 1.5;
constexpr double kWebOverlapFadeFraction = 0.6;
// ... and only beside the finger: from this far (mm) off the bone's axis sideways (the bone
// frame's z) the overlap fades to none over kWebLateralFadeMm. The webs lie within about 10 mm
// of each finger's axis; farther out a finger's palmar points still weigh the skin (their inward
// reach) across the next finger's palmar side, where every bone lies dorsal and the bones'
// mid-surface, 16-18 mm from both, does not separate the two fingers. There, in MyoHand's spread,
// the ring finger's fit let 1.5 mm past that mid-surface came up 20 mm to the side of its axis,
// on the middle finger's radial side: a sheet within 0.05 mm of zero that the grid sampled as a
// torn patch (91.9 degrees within 0.5 mm). From 14 mm the rest pose's index-middle palmar fold
// turned by 54 degrees (39 before), from 17 mm a notch was left in the spread's.
constexpr double kWebLateralMm = 15.0;
constexpr double kWebLateralFadeMm = 4.0;
// Each blend group is moved onto its control points by a correction of this support radius
// (SkinPassThrough; mm, about twice the points' spacing). Pulled in, by at most
// kPassThroughMaxMm: the points the blend lies outside of by more sit in grooves it bridges
// (between MyoHand's extensor tendons at the knuckles), and pulling the skin down to them in
// full made pits, one a handle. Pushed out, by at most kPassThroughMaxOutwardMm: that makes no
// pit, and puts MyoHand's palmar points over the 4th metacarpal (missed by 0.8-1.1 mm) on the
// skin. Points within kPassThroughDigitClearanceMm of the mid-surface to another digit are pushed
// out by at most kPassThroughBesideDigitOutwardMm: moved out in full, two fingers' skins met in a
// bar across the cleft between them (a handle on MyoHand at rest); held where the blend put
// them, a MyoHand point beside the index lay 0.58 mm outside the skin. Measured in docs/skin.md.
constexpr double kPassThroughRadiusMm = 8.0;
constexpr double kPassThroughMaxMm = 0.75;
constexpr double kPassThroughMaxOutwardMm = 1.5;
constexpr double kPassThroughDigitClearanceMm = 2.0;
constexpr double kPassThroughBesideDigitOutwardMm = 0.3;
// A group that reaches over another group's points buries them: the palm's over the digits'
// bases near the knuckles (by 0.3-1.8 mm), a finger over its neighbour's in the web, where
// the two may overlap (kWebOverlapMm). Each group is also corrected, in full, at every other
// group's point it covers by less than this (mm), so that its surface dips under the point and
// the point's own group shows. Deeper than this a point lies under the other group proper (a
// fingertip on the palm in a fist).
constexpr double kCoverMaxMm = 2.0;
// After the union: where the groups pass through a point but their smooth unions lift the skin
// over it, the joined value is corrected at every point it buries by more than this (mm), by at
// most kPassThroughMaxMm, and held at the other points within the correction's radius: a dimple
// over those points alone. At the proximal phalanges' palmar webs the palm's group and two
// digits' are one surface and the digits' union lifted the skin by its full 0.5 mm; beside a
// neighbouring finger 0.5-0.8 mm away by 0.2-0.3 mm (33 built-in and 36 MyoHand points at rest
// buried by more than this). Shallower lifts are left: there the union fills the cleft between
// two fingers whose skins nearly touch (docs/skin.md, The function, "Through the points after
// the union").
constexpr double kUnionPassThroughMinMm = 0.2;
// ... but only where the groups the union joins there are one surface: their gradients within
// acos 0.9 of each other (fading to none at acos 0.5; skinJoinedGroupsCosine). Where they cross
// at an angle, the union's lift is the fillet of a concave corner (the notch between MyoHand's
// index and middle knuckles, a web's bottom), and taking it back onto a point in the corner
// deepened the notch into a pit and creased MyoHand's index-middle palmar web (64 degrees).
constexpr double kUnionParallelCosLo = 0.5;
constexpr double kUnionParallelCosHi = 0.9;
// A digit's group ends over the palm by fading onto the palm's surface (SkinPrimitive::value).
// Without it the group kept its own surface until its weight met eps, then fell to the fallback
// within about 0.7 mm: where a finger's skin stood proud of the palm's it ended in a cliff (the
// extensor ridge over MyoHand's middle metacarpal, ~1 mm; the built-in thenar at the wrist).
// The weight alone does not tell an edge from a gap between points (fading by it dented
// MyoHand's ring knuckle), so the fade also needs the points to be one-sided: the tangential
// offset of their centroid from p, within and over kEdgeNeighbourScale R (skinOneSidedness), is
// 0 among them and in gaps, about 0.3 on their edge and above 0.65 where the weight ends; the
// fade runs from kEdgeFadeLo to kEdgeFadeHi of it, and from weight kEdgeFadeWeight down to 0.
// (Gathered within R, the irregular edge of the ring finger's points at MyoHand's knuckle showed
// as a dimple.) Only where the palm lies inside the digit by less than kEdgeFadeFullMm (in full)
// to + kEdgeFadeSpanMm (none): deeper, the digit borders a cleft between fingers, and pulling it
// in there opened the cleft. Measured in docs/skin.md ("Where a digit's points end over the palm").
constexpr double kEdgeNeighbourScale = 1.5;
constexpr double kEdgeFadeLo = 0.35;
constexpr double kEdgeFadeHi = 0.65;
constexpr double kEdgeFadeWeight = 0.5;
constexpr double kEdgeFadeFullMm = 1.0;
constexpr double kEdgeFadeSpanMm = 1.5;
// Regions with fewer exposed fit points than this are left to their neighbours this frame.
constexpr size_t kMinFitPoints = 12;
// The skin approximates its points rather than interpolating them (Hrbf::fit's smoothing, in
// the solver's normalised units): the internal structure's ridges (a tendon on a bone) would
// otherwise show through as bumps the skin does not have. In mm this is 0.01 x size^3, so it is
// capped per region kind (skinMaxFitSmoothingMm3): the wrist is 4-10 times a fingertip's size,
// and a proximal phalanx's fit points spread over its metacarpal's too.
constexpr double kFitSmoothing = 0.01;
// Fit points closer than this are merged by the HRBF solver (mm).
constexpr double kDuplicateMm = 0.2;

std::vector<Vec3> smoothedNormals(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                  double radiusMm) {
    std::vector<Vec3> out(normals.size());
    const double inv2 = 1.0 / (radiusMm * radiusMm);
    for (size_t i = 0; i < points.size(); ++i) {
        Vec3 sum = Vec3::Zero();
        for (size_t j = 0; j < points.size(); ++j) {
            const double x = 1.0 - (points[j] - points[i]).squaredNorm() * inv2;
            if (x > 0) sum += x * x * normals[j];
        }
        out[i] = sum.norm() > 1e-9 ? Vec3(sum.normalized()) : normals[i];
    }
    return out;
}

double quantised(double x, double step) {
    return std::round(x / step) * step;
}
Vec3 quantised(const Vec3& v, double step) {
    return Vec3(quantised(v.x(), step), quantised(v.y(), step), quantised(v.z(), step));
}

// The union of a and b lowered by `share` of the smooth minimum's lift (radiusMm): 0 gives the
// plain minimum, 1 the smooth one.
double partlySmoothMinimum(double a, double b, double radiusMm, double share) {
    const double plain = std::min(a, b);
    return plain - share * (plain - smoothMinimum(a, b, radiusMm));
}
} // namespace

SkinRegionField::SkinRegionField(std::shared_ptr<const Hrbf> hrbf,
                                 std::vector<Vec3> ownPointsRegion,
                                 std::vector<Vec3> ownNormalsRegion, const Rigid& worldFromRegion,
                                 double weightRadiusMm, int group, std::vector<double> ownThroughMm,
                                 double webLengthMm, double contactBlendMm)
    : hrbf_(std::move(hrbf)), own_(std::move(ownPointsRegion)),
      ownNormals_(std::move(ownNormalsRegion)), ownThrough_(std::move(ownThroughMm)),
      regionFromWorld_(worldFromRegion.inverse()), radiusMm_(weightRadiusMm),
      webLengthMm_(webLengthMm), contactBlendMm_(contactBlendMm), group_(group) {
    if (ownThrough_.empty())
        ownThrough_.assign(own_.size(), std::numeric_limits<double>::infinity());
    if (ownThrough_.size() != own_.size())
        throw Error("SkinRegionField: " + std::to_string(own_.size()) + " points but " +
                    std::to_string(ownThrough_.size()) + " through depths");
    for (const Vec3& p : own_)
        ownBox_.expand(p);
    worldBounds_ = ownBox_.dilated(kInwardReach * radiusMm_).transformed(worldFromRegion);
    const size_t blocks = (own_.size() + 3) / 4;
    ownPacked_.assign(blocks * kPackedPerBlock, 0.0);
    for (size_t k = 0; k < blocks * 4; ++k) {
        double* block = &ownPacked_[(k / 4) * kPackedPerBlock + k % 4];
        const Vec3 p = k < own_.size() ? own_[k] : Vec3::Constant(1e30);
        const Vec3 n = k < own_.size() ? ownNormals_[k] : Vec3::Zero();
        for (int a = 0; a < 3; ++a) {
            block[4 * a] = p[a];
            block[4 * (3 + a)] = n[a];
        }
        block[24] = k < own_.size() ? std::min(ownThrough_[k], 1e30) : 1e30;
        block[28] = k < own_.size() ? inwardGrowth(ownNormals_[k]) : 0.0;
    }
}

uint64_t SkinRegionField::fingerprint() const {
    Fingerprint f;
    f.add(hrbf_.get()).add(regionFromWorld_).add(radiusMm_).add(webLengthMm_).add(ownBox_);
    f.add(contactBlendMm_);
    f.add(worldBounds_);
    f.add(uint64_t(group_)).add(uint64_t(own_.size()));
    for (size_t k = 0; k < own_.size(); ++k)
        f.add(own_[k]).add(ownNormals_[k]).add(ownThrough_[k]);
    return f.value();
}

double skinSupportRadiusMm(const Vec3& d, const Vec3& normal, double radiusMm, double inward) {
    return radiusMm * (1.0 + (inward - 1.0) * smoothStep(-d.dot(normal) / radiusMm));
}

double skinMaxInwardReach() {
    return kInwardReach;
}

double skinThroughDepthMm(const InternalField& internal, const Vec3& pointWorld,
                          const Vec3& normalWorld, double minDepthMm, double maxDepthMm) {
    // March inward, by the internal function's magnitude (a distance near the organs), at least
    // 0.25 mm and at most 2 mm a step, and keep the depth of the last exit from an organ.
    double depth = 0, lastExit = -1;
    bool inside = false;
    while (depth < maxDepthMm) {
        const double v = internal.value(pointWorld - depth * normalWorld);
        if (inside && v > 0) lastExit = depth;
        inside = v <= 0;
        depth += std::clamp(0.8 * std::abs(v), 0.25, 2.0);
    }
    if (inside || lastExit < 0) return std::numeric_limits<double>::infinity();
    return std::max(lastExit + kThroughMarginMm, minDepthMm);
}

double SkinRegionField::inwardGrowth(const Vec3& normalRegion) const {
    // A finger's dorsal points do not reach inward: the back of the hand proximal of a knuckle
    // lies below the knuckle's distal-facing tangent planes at the skin's own depth, and the
    // finger's surface reached over it, standing up to 1 mm proud of the palm's with a crease
    // along its side (docs/skin.md). Palmar points keep the full reach, which joins the finger's
    // palmar base into the palm; the palm's and the thumb's points all keep it. The step is the
    // thickness's from dorsal to palmar (the bone frame's +y is palmar).
    return group_ < 2 ? 1.0 : skinPalmarShare(normalRegion.y());
}

double SkinRegionField::ownBoxDistance2(const Vec3& q) const {
    return (ownBox_.lo - q).cwiseMax(q - ownBox_.hi).cwiseMax(0.0).squaredNorm();
}

double SkinRegionField::weight(const Vec3& pWorld, double inward) const {
    const Vec3 q = regionFromWorld_ * pWorld;
    // No point's support reaches farther than inward R.
    const double maxRadius2 = inward * inward * radiusMm_ * radiusMm_;
    if (ownBoxDistance2(q) >= maxRadius2) return 0.0;
#if defined(__AVX2__) && defined(__FMA__)
    // Each point's support reaches R outward and up to kInwardReach R inward, growing smoothly
    // with depth below its tangent plane (skinSupportRadiusMm), so the hand's inside keeps weight.
    // skinSupportRadiusMm and the Wendland-like (1 - d^2/radius^2)^3, four points at a time.
    const __m256d qx = _mm256_set1_pd(q.x()), qy = _mm256_set1_pd(q.y()),
                  qz = _mm256_set1_pd(q.z());
    const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0),
                  three = _mm256_set1_pd(3.0);
    const __m256d negInvR = _mm256_set1_pd(-1.0 / radiusMm_), R = _mm256_set1_pd(radiusMm_),
                  inwardMinusOne = _mm256_set1_pd(inward - 1.0), maxR2 = _mm256_set1_pd(maxRadius2);
    const __m256d invFade = _mm256_set1_pd(1.0 / kThroughFadeMm);
    __m256d sum = zero;
    for (size_t b = 0; b < ownPacked_.size(); b += kPackedPerBlock) {
        const double* block = &ownPacked_[b];
        const __m256d dx = _mm256_sub_pd(qx, _mm256_loadu_pd(block));
        const __m256d dy = _mm256_sub_pd(qy, _mm256_loadu_pd(block + 4));
        const __m256d dz = _mm256_sub_pd(qz, _mm256_loadu_pd(block + 8));
        const __m256d d2 = _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx)));
        const __m256d near = _mm256_cmp_pd(d2, maxR2, _CMP_LT_OQ);
        if (_mm256_movemask_pd(near) == 0) continue;
        const __m256d dn =
            _mm256_fmadd_pd(dz, _mm256_loadu_pd(block + 20),
                            _mm256_fmadd_pd(dy, _mm256_loadu_pd(block + 16),
                                            _mm256_mul_pd(dx, _mm256_loadu_pd(block + 12))));
        const __m256d depth = _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(dn, negInvR), zero), one);
        const __m256d smooth =
            _mm256_mul_pd(_mm256_mul_pd(depth, depth), _mm256_fnmadd_pd(two, depth, three));
        const __m256d growth = _mm256_mul_pd(inwardMinusOne, _mm256_loadu_pd(block + 28));
        const __m256d radius = _mm256_mul_pd(R, _mm256_fmadd_pd(growth, smooth, one));
        const __m256d x = _mm256_sub_pd(one, _mm256_div_pd(d2, _mm256_mul_pd(radius, radius)));
        const __m256d counts = _mm256_and_pd(near, _mm256_cmp_pd(x, zero, _CMP_GT_OQ));
        // Fade before the through depth: t = clamp((through - depth) / fade, 0, 1), smoothed.
        const __m256d t = _mm256_min_pd(
            _mm256_max_pd(_mm256_mul_pd(_mm256_add_pd(_mm256_loadu_pd(block + 24), dn), invFade),
                          zero),
            one);
        const __m256d fade = _mm256_mul_pd(_mm256_mul_pd(t, t), _mm256_fnmadd_pd(two, t, three));
        sum = _mm256_add_pd(
            sum, _mm256_and_pd(counts, _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(x, x), x), fade)));
    }
    alignas(32) double lanes[4];
    _mm256_store_pd(lanes, sum);
    return (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
#else
    double w = 0;
    for (size_t k = 0; k < own_.size(); ++k) {
        const Vec3 d = q - own_[k];
        const double d2 = d.squaredNorm();
        if (d2 >= maxRadius2) continue;
        const double radius = skinSupportRadiusMm(
            d, ownNormals_[k], radiusMm_, 1.0 + (inward - 1.0) * inwardGrowth(ownNormals_[k]));
        const double x = 1.0 - d2 / (radius * radius);
        const double fade = smoothStep((ownThrough_[k] + d.dot(ownNormals_[k])) / kThroughFadeMm);
        if (x > 0) w += x * x * x * fade;
    }
    return w;
#endif
}

void SkinRegionField::addNeighbourMoments(const Vec3& pWorld, NeighbourMoments& moments) const {
    const Vec3 q = regionFromWorld_ * pWorld;
    const double r2 = neighbourRadiusMm() * neighbourRadiusMm();
    if (ownBoxDistance2(q) >= r2) return;
    Vec3 offset = Vec3::Zero(), normal = Vec3::Zero();
    double sum = 0;
    for (size_t k = 0; k < own_.size(); ++k) {
        const Vec3 d = own_[k] - q;
        const double x = 1.0 - d.squaredNorm() / r2;
        if (x <= 0) continue;
        const double w = x * x * x;
        sum += w;
        offset += w * d;
        normal += w * ownNormals_[k];
    }
    const Eigen::Matrix3d worldFromRegion = regionFromWorld_.linear().transpose();
    moments.weight += sum;
    moments.offset += worldFromRegion * offset;
    moments.normal += worldFromRegion * normal;
}

std::vector<Vec3> SkinRegionField::ownPointsWorld() const {
    const Rigid worldFromRegion = regionFromWorld_.inverse();
    std::vector<Vec3> out;
    out.reserve(own_.size());
    for (const Vec3& p : own_)
        out.push_back(worldFromRegion * p);
    return out;
}

double SkinRegionField::neighbourRadiusMm() const {
    return kEdgeNeighbourScale * radiusMm_;
}

double SkinRegionField::webOverlapMm(const Vec3& pRegion) const {
    if (webLengthMm_ <= 0) return 0.0;
    const double pastWeb =
        smoothStep((pRegion.x() - webLengthMm_) / (kWebOverlapFadeFraction * webLengthMm_));
    const double palmar = smoothStep((pRegion.y() + 1.0) / 4.0); // bone frame: +y palmar
    const double beside =
        1.0 - smoothStep((std::abs(pRegion.z()) - kWebLateralMm) / kWebLateralFadeMm);
    return kWebOverlapMm * (1.0 - pastWeb) * palmar * beside;
}

double SkinRegionField::value(const Vec3& pWorld, double contactMm, double clipShare,
                              double* clipRaiseMm) const {
    const Vec3 q = regionFromWorld_ * pWorld;
    Vec3 g;
    const double f = hrbf_->valueAndGradient(q, g);
    const double gn = g.norm();
    const double v = gn > 1e-3 ? f / gn : f;
    if (group_ == 0 || clipShare <= 0) return v;
    const double clip = contactMm - webOverlapMm(q);
    const double clipped =
        contactBlendMm_ > 0 ? -smoothMinimum(-v, -clip, contactBlendMm_) : std::max(v, clip);
    const double out = clipShare >= 1 ? clipped : v + clipShare * (clipped - v);
    if (clipRaiseMm) *clipRaiseMm = out - v;
    return out;
}

SkinPrimitive::SkinPrimitive(std::vector<SkinRegionField> regions,
                             std::shared_ptr<const InternalField> internal,
                             std::vector<int> boneDigits, double minThicknessMm, double maxReachMm,
                             double marginMm)
    : regions_(std::move(regions)), internal_(std::move(internal)),
      boneDigits_(std::move(boneDigits)), minThicknessMm_(minThicknessMm), maxReachMm_(maxReachMm) {
    const OrganField& bones = internal_->organs().at(0);
    const bool digitsValid =
        std::all_of(boneDigits_.begin(), boneDigits_.end(), [](int d) { return d >= 0 && d <= 5; });
    if (boneDigits_.size() != bones.primitives().size() || bones.blendRadiusMm() != 0 ||
        !digitsValid)
        throw Error("SkinPrimitive: the internal structure's first organ must be the bones, one "
                    "primitive per rig bone, without blending");
    bounds_ = internal_->bounds().dilated(maxReachMm_ + marginMm);
}

double skinOneSidedness(const SkinRegionField::NeighbourMoments& moments, double radiusMm) {
    if (!(moments.weight > 0)) return 1.0;
    const Vec3 offset = moments.offset / moments.weight;
    const double nn = moments.normal.norm();
    const Vec3 n = nn > 1e-12 ? Vec3(moments.normal / nn) : Vec3::Zero();
    return (offset - offset.dot(n) * n).norm() / radiusMm;
}

double SkinPrimitive::edgeFade(int group, const Vec3& p) const {
    SkinRegionField::NeighbourMoments m;
    double radius = 0;
    for (const SkinRegionField& region : regions_)
        if (region.group() == group && region.bounds().contains(p)) {
            region.addNeighbourMoments(p, m);
            radius = std::max(radius, region.neighbourRadiusMm());
        }
    // No point within reach (skinOneSidedness 1): past the points' edge, where the offset tends
    // to the radius, or inside the hand.
    const double oneSided = skinOneSidedness(m, radius);
    return 1.0 - smoothStep((oneSided - kEdgeFadeLo) / (kEdgeFadeHi - kEdgeFadeLo));
}

SkinPrimitive::Blend SkinPrimitive::blend(const Vec3& p) const {
    // One pass over the bones gives their minimum per digit: the bone organ's value and, for the
    // digits' groups, the contact values (digitContactValue), without evaluating a bone twice.
    const std::vector<OrganField>& organs = internal_->organs();
    double digitBone[6];
    std::fill(std::begin(digitBone), std::end(digitBone), OrganField::kFarOutside);
    organs[0].forEachPrimitiveValue(p, [&](uint32_t i, double v) {
        double& d = digitBone[boneDigits_[i]];
        d = std::min(d, v);
    });
    Blend b;
    const double bonesValue = *std::min_element(std::begin(digitBone), std::end(digitBone));
    b.inner = bonesValue;
    double softInner = bonesValue;
    for (size_t o = 1; o < organs.size(); ++o) {
        // Exact below the bones' value + the radius: no organ farther can change either union.
        const double v = organs[o].valueBelow(p, bonesValue + kSoftTissueBlendMm);
        b.inner = std::min(b.inner, v);
        softInner = smoothMinimum(softInner, v, kSoftTissueBlendMm);
    }
    b.minLayer = softInner - minThicknessMm_;
    // Far from every organ: outside, whatever the regions say.
    if (b.inner - maxReachMm_ > kReachShellMm) return b;
    // digitContactValue for digit c: half the difference to the nearest other digit's bones, and
    // how much of the clip applies: all of it up to kContactReachMm from those bones, none from
    // kContactFadeMm farther, before their primitives' bounds end (where their minimum jumps).
    double contactMm[kGroups] = {0, 0, 0, 0, 0, 0}, clipShare[kGroups] = {0, 0, 0, 0, 0, 0};
    for (int c = 1; c < kGroups; ++c) {
        double other = OrganField::kFarOutside;
        for (int d = 1; d <= 5; ++d)
            if (d != c) other = std::min(other, digitBone[d]);
        contactMm[c] = 0.5 * (digitBone[c] - other);
        clipShare[c] = 1.0 - smoothStep((other - kContactReachMm) / kContactFadeMm);
    }
    const double fallback = b.inner - minThicknessMm_;
    const double inward =
        1.0 + (kInwardReach - 1.0) * smoothStep((kInwardGateMm + 2.0 - b.inner) / 2.0);
    constexpr double kFallbackWeight = 1e-3;
    // Weighted sums per blend group (digits 1-5, palm 0), regions in order.
    double sw[kGroups] = {0, 0, 0, 0, 0, 0}, swf[kGroups] = {0, 0, 0, 0, 0, 0},
           swr[kGroups] = {0, 0, 0, 0, 0, 0};
    for (const SkinRegionField& region : regions_) {
        if (!region.bounds().contains(p)) continue;
        const double w = region.weight(p, inward);
        if (w <= 0) continue;
        const int g = region.group();
        sw[g] += w;
        double raise = 0;
        swf[g] += w * region.value(p, contactMm[g], clipShare[g], &raise);
        swr[g] += w * raise;
    }
    for (int g = 0; g < kGroups; ++g) {
        b.weight[g] = sw[g];
        b.group[g] = (swf[g] + kFallbackWeight * fallback) / (sw[g] + kFallbackWeight);
        // The group's share against the fallback: its correction, the palm's pull in the edge
        // fade and the digits' union lift fade with it as the blend does toward the fallback,
        // so that the value stays continuous where the group's weight ends.
        b.weightShare[g] = sw[g] / (sw[g] + kFallbackWeight);
        b.clipRaise[g] = swr[g] / (sw[g] + kFallbackWeight);
    }
    return b;
}

double SkinPrimitive::Blend::meetMinimumThickness(int g, double value) const {
    return partlySmoothMinimum(value, minLayer, kMinThicknessBlendMm, weightShare[g]);
}

std::array<double, SkinPrimitive::kGroups> SkinPrimitive::groupValues(const Vec3& p) const {
    const Blend b = blend(p);
    std::array<double, kGroups> values;
    for (int g = 0; g < kGroups; ++g) {
        values[size_t(g)] = OrganField::kFarOutside;
        if (!b.weighted(g)) continue;
        const double own = b.group[g] - b.weightShare[g] * passThrough_[size_t(g)].value(p);
        values[size_t(g)] = b.meetMinimumThickness(g, own);
    }
    return values;
}

double SkinPrimitive::value(const Vec3& p) const {
    Blend b = blend(p);
    if (b.inner - maxReachMm_ > kReachShellMm) return b.inner - maxReachMm_;
    for (int g = 0; g < kGroups; ++g)
        if (b.weighted(g)) b.group[g] -= b.weightShare[g] * passThrough_[size_t(g)].value(p);
    // Where a digit's points end over the palm, its skin fades onto the palm's lying up to
    // 2.5 mm inside it; only where the digit's weight is small (below kEdgeFadeWeight) and its
    // points one-sided (edgeFade). Never outward: the digit is only pulled in toward the palm.
    if (b.weighted(0))
        for (int g = 1; g < kGroups; ++g) {
            const double above = b.group[0] - b.group[g];
            if (!b.weighted(g) || b.weight[g] >= kEdgeFadeWeight || above <= 0 ||
                above >= kEdgeFadeFullMm + kEdgeFadeSpanMm)
                continue;
            const double pull = b.weightShare[0] *
                                (1.0 - smoothStep(b.weight[g] / kEdgeFadeWeight)) *
                                (1.0 - edgeFade(g, p));
            b.group[g] +=
                pull * above * (1.0 - smoothStep((above - kEdgeFadeFullMm) / kEdgeFadeSpanMm));
        }
    // Each group meets the minimum layer smoothly (kMinThicknessBlendMm, kSoftTissueBlendMm).
    for (int g = 0; g < kGroups; ++g)
        if (b.weighted(g)) b.group[g] = b.meetMinimumThickness(g, b.group[g]);
    // The digits' groups are joined by a smooth union, the palm by a plain one. The smooth
    // union is the plain minimum lowered by each pair's smooth-minimum lift, scaled by both
    // groups' shares of their own weight (w / (w + eps)): a group whose weight has nearly faded
    // is its fallback, I - minThicknessMm, and lifted the skin in patches that ended where its
    // weight reached zero (a jump in the value: beads and seams along the fingers' backs).
    double digitsValue = OrganField::kFarOutside, webValue = OrganField::kFarOutside;
    for (int g = 1; g < kGroups; ++g)
        if (b.weighted(g)) digitsValue = std::min(digitsValue, b.group[g]);
    for (int g = 1; g < kGroups; ++g) {
        if (!b.weighted(g)) continue;
        for (int h = g + 1; h < kGroups; ++h) {
            if (!b.weighted(h)) continue;
            const double share = b.weightShare[g] * b.weightShare[h];
            const double plain = std::min(b.group[g], b.group[h]);
            const double lift = plain - smoothMinimum(b.group[g], b.group[h], kDigitUnionBlendMm);
            const double pair = plain - share * lift;
            digitsValue = std::min(digitsValue, pair);
            // Where two digits and the palm meet (a web's bottom), the palm joins the pair's
            // union smoothly, in proportion to the pair's lift (none along a single knuckle).
            if (b.weighted(0) && lift > 0) {
                const double webShare =
                    b.weightShare[0] * share * lift / (0.25 * kDigitUnionBlendMm);
                webValue = std::min(
                    webValue, partlySmoothMinimum(b.group[0], pair, kWebUnionBlendMm, webShare));
            }
        }
    }
    double v = b.weighted(0) ? std::min({b.group[0], digitsValue, webValue}) : digitsValue;
    // Where the thumb's contact face ends on the palm's skin, the two meet at a concave corner:
    // joined smoothly there (kThumbPalmBlendMm), only there.
    if (b.weighted(0) && b.weighted(kThumbGroup) && b.clipRaise[kThumbGroup] > 0) {
        const double thumb = b.group[kThumbGroup], palm = b.group[0];
        const double unclipped = thumb - b.clipRaise[kThumbGroup];
        const double share = b.weightShare[0] * b.weightShare[kThumbGroup] *
                             smoothStep(b.clipRaise[kThumbGroup] / kThumbPalmClipGateMm) *
                             smoothStep((palm - unclipped - kThumbPalmGateMm) / kThumbPalmGateMm);
        v = std::min(v, partlySmoothMinimum(palm, thumb, kThumbPalmBlendMm, share));
    }
    if (v >= OrganField::kFarOutside)
        v = b.minLayer;
    else
        v -= unionPassThrough_.value(p);
    v = std::max(v, b.inner - maxReachMm_);
    return std::min(v, b.inner - minThicknessMm_);
}

bool SkinPrimitive::appendChangedBounds(const FieldPrimitive& earlierPrimitive,
                                        std::vector<Aabb>& out) const {
    const auto* earlier = dynamic_cast<const SkinPrimitive*>(&earlierPrimitive);
    if (!earlier || earlier->boneDigits_ != boneDigits_ ||
        earlier->minThicknessMm_ != minThicknessMm_ || earlier->maxReachMm_ != maxReachMm_ ||
        earlier->internal_->organs().size() != internal_->organs().size())
        return false;
    // value(p) reads the internal organs at p (each within its primitives' bounds) and the
    // regions whose bounds hold p, summed in the regions' order, which is the rig's: a region
    // the other frame lacks changes only its own bounds.
    for (size_t o = 0; o < internal_->organs().size(); ++o) {
        const std::vector<Aabb> changed =
            changedBounds(internal_->organs()[o], earlier->internal_->organs()[o]);
        out.insert(out.end(), changed.begin(), changed.end());
    }
    auto fingerprintsOf = [](const SkinPrimitive& skin) {
        std::vector<uint64_t> prints;
        for (const SkinRegionField& r : skin.regions_)
            prints.push_back(r.fingerprint());
        return prints;
    };
    const std::vector<uint64_t> nowPrints = fingerprintsOf(*this),
                                earlierPrints = fingerprintsOf(*earlier);
    auto unmatchedRegions = [&](const SkinPrimitive& a, const std::vector<uint64_t>& aPrints,
                                std::vector<uint64_t> bPrints) {
        std::sort(bPrints.begin(), bPrints.end());
        for (size_t r = 0; r < a.regions_.size(); ++r)
            if (!std::binary_search(bPrints.begin(), bPrints.end(), aPrints[r]))
                out.push_back(a.regions_[r].bounds());
    };
    unmatchedRegions(*this, nowPrints, earlierPrints);
    unmatchedRegions(*earlier, earlierPrints, nowPrints);
    for (int g = 0; g < kGroups; ++g)
        passThrough_[size_t(g)].appendChangedBounds(earlier->passThrough_[size_t(g)], out);
    unionPassThrough_.appendChangedBounds(earlier->unionPassThrough_, out);
    // Outside its bounds the primitive is not read at all.
    appendBoxDifference(bounds_, earlier->bounds_, out);
    appendBoxDifference(earlier->bounds_, bounds_, out);
    return true;
}

double skinInternalMarginMm(double bandMarginMm) {
    // The bridge test and the reach cut look this far out, plus the band.
    return std::max(kMaxReachMm, skinBridgeRadiusMm(SkinRegionKind::Wrist)) + bandMarginMm + 1.0;
}

const SkinFitCache::Entry* SkinFitCache::find(size_t region) const {
    auto it = entries_.find(region);
    return it == entries_.end() ? nullptr : &it->second;
}

void SkinFitCache::store(size_t region, Entry entry) {
    entries_[region] = std::move(entry);
}

double skinJoinedGroupsCosine(const SkinPrimitive& skin, const Vec3& p) {
    constexpr double h = 0.05;
    const std::array<double, SkinPrimitive::kGroups> atP = skin.groupValues(p);
    std::array<Vec3, SkinPrimitive::kGroups> gradients;
    std::array<bool, SkinPrimitive::kGroups> near;
    for (int g = 0; g < SkinPrimitive::kGroups; ++g)
        near[size_t(g)] = std::abs(atP[size_t(g)]) < kDigitUnionBlendMm;
    for (int a = 0; a < 3; ++a) {
        Vec3 d = Vec3::Zero();
        d[a] = h;
        const std::array<double, SkinPrimitive::kGroups> plus = skin.groupValues(p + d),
                                                         minus = skin.groupValues(p - d);
        for (int g = 0; g < SkinPrimitive::kGroups; ++g) {
            // a group whose weight ends within h has no gradient here
            near[size_t(g)] = near[size_t(g)] && plus[size_t(g)] < OrganField::kFarOutside &&
                              minus[size_t(g)] < OrganField::kFarOutside;
            gradients[size_t(g)][a] = (plus[size_t(g)] - minus[size_t(g)]) / (2 * h);
        }
    }
    std::vector<Vec3> joined;
    for (int g = 0; g < SkinPrimitive::kGroups; ++g)
        if (near[size_t(g)] && gradients[size_t(g)].squaredNorm() > 1e-12)
            joined.push_back(gradients[size_t(g)].normalized());
    double cosine = 1.0;
    for (size_t a = 0; a < joined.size(); ++a)
        for (size_t b = a + 1; b < joined.size(); ++b)
            cosine = std::min(cosine, joined[a].dot(joined[b]));
    return cosine;
}

namespace {

// The correction after the union (kUnionPassThroughMinMm): misses at the kept points the joined
// skin buries by more than kUnionPassThroughMinMm (not at contact, where the skin stops at the
// mid-surface), zero at the kept points within radiusMm of one of them; empty where none is.
SkinPassThrough unionPassThrough(const SkinPrimitive& skin,
                                 const std::vector<PlacedSkinPoint>& placed,
                                 const std::vector<uint32_t>& kept, double radiusMm) {
    // Each point's value, and where it is buried the share of its miss the correction takes.
    std::vector<double> values(kept.size()), shares(kept.size(), 0.0);
    tbb::parallel_for(size_t(0), kept.size(), [&](size_t k) {
        const PlacedSkinPoint& p = placed[kept[k]];
        values[k] = skin.value(p.positionMm);
        if (p.contact || values[k] >= -kUnionPassThroughMinMm) return;
        shares[k] = smoothStep((skinJoinedGroupsCosine(skin, p.positionMm) - kUnionParallelCosLo) /
                               (kUnionParallelCosHi - kUnionParallelCosLo));
    });
    auto isBuried = [&](size_t k) { return shares[k] > 0.0; };
    std::vector<Vec3> buried;
    for (size_t k = 0; k < kept.size(); ++k)
        if (isBuried(k)) buried.push_back(placed[kept[k]].positionMm);
    if (buried.empty()) return SkinPassThrough();
    std::vector<Vec3> positions;
    std::vector<double> misses;
    std::vector<uint32_t> ids;
    for (size_t k = 0; k < kept.size(); ++k) {
        const Vec3& x = placed[kept[k]].positionMm;
        const bool near = std::any_of(buried.begin(), buried.end(), [&](const Vec3& b) {
            return (b - x).squaredNorm() < radiusMm * radiusMm;
        });
        if (!near) continue; // a buried point is near itself
        positions.push_back(x);
        misses.push_back(shares[k] * std::max(values[k], -kPassThroughMaxMm));
        ids.push_back(kept[k]);
    }
    return SkinPassThrough(std::move(positions), misses, std::move(ids), radiusMm);
}

} // namespace

OrganField skinField(const Rig& rig, const std::vector<Rigid>& worldFromBone,
                     std::shared_ptr<const InternalField> internal, const OrganField& bones,
                     double marginMm, SkinFitCache* cache, SkinFrameStats* statsOut) {
    using Clock = std::chrono::steady_clock;
    const SkinLayout& skin = rig.skin;
    SkinFrameStats stats;
    stats.points = skin.points.size();
    const auto t0 = Clock::now();
    auto digits = std::make_shared<const DigitBoneFields>(digitBoneFields(rig, bones));
    const std::vector<PlacedSkinPoint> placed =
        placeSkinPoints(rig, worldFromBone, *internal, *digits);
    for (const PlacedSkinPoint& p : placed) {
        stats.keptPoints += p.kept;
        stats.contactPoints += p.contact && p.kept;
    }
    const auto t1 = Clock::now();

    // Each region's fit points (own and overlap, exposed), in the region bone's frame.
    const size_t nRegions = skin.regions.size();
    std::vector<std::vector<uint32_t>> members(nRegions);
    for (uint32_t i = 0; i < skin.points.size(); ++i)
        members[skin.points[i].region].push_back(i);
    std::vector<SkinFitCache::Entry> fits(nRegions);
    std::vector<char> solved(nRegions, 0); // 1: a new LU, 2: the last one updated
    tbb::parallel_for(size_t(0), nRegions, [&](size_t r) {
        const SkinRegion& region = skin.regions[r];
        const Rigid regionFromWorld = worldFromBone[size_t(region.bone)].inverse();
        SkinFitCache::Entry& e = fits[r];
        auto add = [&](uint32_t i) {
            if (!placed[i].kept) return;
            e.points.push_back(quantised(regionFromWorld * placed[i].positionMm, 1e-5));
            e.normals.push_back(quantised(regionFromWorld.linear() * placed[i].normal, 1e-7));
        };
        for (uint32_t i : members[r])
            add(i);
        e.ownCount = e.points.size();
        for (uint32_t i : region.overlapPoints)
            add(i);
        if (e.points.size() < kMinFitPoints) return;
        e.normals = smoothedNormals(e.points, e.normals, skinNormalSmoothingMm(region.kind));
        std::shared_ptr<const HrbfFactorization> lastFactorization;
        if (cache) {
            const SkinFitCache::Entry* old = cache->find(r);
            if (old && old->ownCount == e.ownCount && old->points == e.points &&
                old->normals == e.normals) {
                e.hrbf = old->hrbf;
                return;
            }
            if (old) lastFactorization = old->factorization; // updated for the moved points
        }
        // Own points are approximated, the neighbours' interpolated: where two regions overlap
        // both surfaces then pass through the points of each, and neither buries the other's.
        std::vector<double> smoothingFactors(e.points.size(), 0.0);
        std::fill(smoothingFactors.begin(), smoothingFactors.begin() + long(e.ownCount), 1.0);
        try {
            HrbfSolveStats solve;
            e.hrbf = std::make_shared<const Hrbf>(
                Hrbf::fit(e.points, e.normals, kDuplicateMm, kFitSmoothing,
                          skinMaxFitSmoothingMm3(region.kind), smoothingFactors, lastFactorization,
                          cache ? &e.factorization : nullptr, &solve));
            solved[r] = solve.factorized ? 1 : 2;
        } catch (const Error&) {
            e.hrbf.reset(); // singular: the neighbours and the minimum layer cover it
        }
    });
    const auto t2 = Clock::now();

    // Each own point's through depth: its support stops past the internal structure's far side.
    std::vector<std::vector<double>> through(nRegions);
    tbb::parallel_for(size_t(0), nRegions, [&](size_t r) {
        if (!fits[r].hrbf) return;
        const SkinRegion& region = skin.regions[r];
        const Rigid& worldFromRegion = worldFromBone[size_t(region.bone)];
        const double radius = skinWeightRadiusMm(region.kind);
        for (size_t k = 0; k < fits[r].ownCount; ++k)
            through[r].push_back(skinThroughDepthMm(*internal, worldFromRegion * fits[r].points[k],
                                                    worldFromRegion.linear() * fits[r].normals[k],
                                                    radius, kInwardReach * radius));
    });
    std::vector<SkinRegionField> regions;
    std::vector<Vec3> seeds;
    for (size_t r = 0; r < nRegions; ++r) {
        if (!fits[r].hrbf) continue;
        const SkinRegion& region = skin.regions[r];
        ++stats.regions;
        if (solved[r]) stats.refittedRegions.push_back(uint32_t(r));
        stats.updatedRegions += solved[r] == 2;
        const long own = long(fits[r].ownCount);
        regions.emplace_back(
            fits[r].hrbf, std::vector<Vec3>(fits[r].points.begin(), fits[r].points.begin() + own),
            std::vector<Vec3>(fits[r].normals.begin(), fits[r].normals.begin() + own),
            worldFromBone[size_t(region.bone)], skinWeightRadiusMm(region.kind),
            skinBlendGroup(rig, region), std::move(through[r]), skinWebLengthMm(rig, region),
            skinContactBlendMm(region));
        if (cache && solved[r]) cache->store(r, fits[r]);
    }
    for (const PlacedSkinPoint& p : placed)
        if (p.kept) seeds.push_back(p.positionMm);
    // Organs the regions miss are wrapped by the minimum layer alone, 1 mm out: the flood
    // reaches it from their surfaces (within the band at voxels of 0.35 mm and more).
    for (const Vec3& p : internal->surfacePoints())
        seeds.push_back(p);
    std::vector<int> boneDigits;
    for (const RigBone& b : rig.bones)
        boneDigits.push_back(b.digit);
    auto primitive =
        std::make_shared<SkinPrimitive>(std::move(regions), internal, std::move(boneDigits),
                                        skin.minThicknessMm, kMaxReachMm, marginMm);
    // Each group's blend misses some of its points (the partition of unity, the smoothing): a
    // local correction per group moves it onto them (SkinPassThrough).
    std::vector<int> groupOfRegion(nRegions);
    for (size_t r = 0; r < nRegions; ++r)
        groupOfRegion[r] = skinBlendGroup(rig, skin.regions[r]);
    std::vector<uint32_t> kept;
    for (uint32_t i = 0; i < placed.size(); ++i)
        if (placed[i].kept) kept.push_back(i);
    // misses[k][h]: what group h's correction moves it by at kept point k: for the point's own
    // group its clamped miss, for a group covering another's point its value there
    std::vector<std::array<double, SkinPrimitive::kGroups>> misses(kept.size());
    tbb::parallel_for(size_t(0), kept.size(), [&](size_t k) {
        const uint32_t i = kept[k];
        const int g = groupOfRegion[skin.points[i].region];
        const std::array<double, SkinPrimitive::kGroups> values =
            primitive->groupValues(placed[i].positionMm);
        double miss = values[size_t(g)];
        if (std::abs(miss) >= OrganField::kFarOutside) {
            miss = OrganField::kFarOutside; // the group does not reach it: not a constraint
        } else if (g > 0 && digitContactValue(*digits, g, placed[i].positionMm) >
                                -kPassThroughDigitClearanceMm) {
            // beside another digit: pushed out only a little, or the skins meet across the cleft
            miss = std::clamp(miss, -kPassThroughMaxMm, kPassThroughBesideDigitOutwardMm);
        } else {
            miss = std::clamp(miss, -kPassThroughMaxMm, kPassThroughMaxOutwardMm);
        }
        misses[k].fill(OrganField::kFarOutside);
        misses[k][size_t(g)] = miss;
        for (int h = 0; h < SkinPrimitive::kGroups; ++h) {
            const double covered = values[size_t(h)];
            if (h != g && covered < 0.0 && covered > -kCoverMaxMm) misses[k][size_t(h)] = covered;
        }
    });
    for (int g = 0; g < SkinPrimitive::kGroups; ++g) {
        std::vector<Vec3> positions;
        std::vector<double> groupMisses;
        std::vector<uint32_t> ids;
        for (size_t k = 0; k < kept.size(); ++k) {
            const uint32_t i = kept[k];
            const double m = misses[k][size_t(g)];
            if (m >= OrganField::kFarOutside) continue;
            positions.push_back(placed[i].positionMm);
            groupMisses.push_back(m);
            ids.push_back(i);
        }
        primitive->setPassThrough(g, SkinPassThrough(std::move(positions), groupMisses,
                                                     std::move(ids), kPassThroughRadiusMm));
    }
    primitive->setUnionPassThrough(
        unionPassThrough(*primitive, placed, kept, kPassThroughRadiusMm));
    OrganField field("skin", {primitive});
    field.setSurfacePoints(std::move(seeds));
    // One closed skin per hand: specks the blend makes beside it, and cavities where no region
    // reaches between organs inside it, are dropped from the level set; a piece wrapping an organ
    // the regions miss (a forearm muscle's belly) stays.
    field.setOnePiece(internal->surfacePoints());
    stats.placeSeconds = std::chrono::duration<double>(t1 - t0).count();
    stats.fitSeconds = std::chrono::duration<double>(t2 - t1).count();
    if (statsOut) *statsOut = stats;
    return field;
}

} // namespace handvdb

#pragma once
/// @file SkinField.h
/// @brief The skin's function for one pose (paper 3.3): per region, an HRBF fitted to the
/// region's moved control points (and its neighbours' near the border) in the region bone's
/// frame; the regions joined by a union; and the internal structure moved out by the minimum
/// thickness, so that no organ ever pokes through. World mm, negative inside.

#include "field/Field.h"
#include "field/Hrbf.h"
#include "skin/InternalField.h"
#include "skin/SkinPassThrough.h"
#include "skin/SkinPoints.h"

#include <array>
#include <map>
#include <memory>
#include <vector>

namespace handvdb {

/// @brief How far (mm) a control point's weight reaches toward offset d from it (any frame, mm),
/// given its outward unit normal: radiusMm outward and along its tangent plane, growing smoothly
/// to inward x radiusMm with depth below that plane (inward: 1 up to skinMaxInwardReach()).
double skinSupportRadiusMm(const Vec3& d, const Vec3& normal, double radiusMm, double inward);

/// @brief The largest `inward` of skinSupportRadiusMm: the reach at the organs' surface.
double skinMaxInwardReach();

/// @brief How deep (mm, along -normalWorld from pointWorld, a control point on the skin; world
/// frame) the point's weight may reach: 5 mm past the last exit from the internal structure
/// within maxDepthMm, at least minDepthMm; infinity when the line ends inside an organ or meets
/// none.
double skinThroughDepthMm(const InternalField& internal, const Vec3& pointWorld,
                          const Vec3& normalWorld, double minDepthMm, double maxDepthMm);

/// @brief One region's fitted HRBF, placed in the world by its bone, with the weight by which it
/// takes part in the skin: w(p) = sum over the region's own control points c of
/// (1 - |p - c|^2 / R_c(p)^2)^3 (zero beyond R_c), smooth, large near the region's own points and
/// zero far from them outside the hand. R_c is R outward and grows smoothly to 3 R with depth
/// below c's tangent plane, so that the middle of the palm still has weight (and the region's
/// HRBF, negative there, says "inside"). The HRBF also interpolates its neighbours' points (and
/// the thumb's, across the first web space) wherever R_c reaches, up to 2 R inward between two
/// of the palm's regions (SkinBinding), so that the union does not bury them and the blend does
/// not move off them. value(p) = f(q)/|grad f(q)|
/// with q = regionFromWorld p; for a digit's regions (group 1-5: the phalanges, and the thumb's
/// metacarpal with the thenar eminence) at least the digit's contact value (see
/// digitContactValue), so that their skin stops at the mid-surface to the other digits.
class SkinRegionField {
  public:
    /// ownThroughMm (optional, one per own point): how deep below the point (along -normal)
    /// its support may reach, the far side of the internal structure (skinThroughDepthMm); the
    /// weight fades over the last 2 mm before it, so that a point does not weigh the skin on the
    /// hand's other side. Empty: no limit; otherwise one per own point (an Error if not).
    /// webLengthMm (skinWebLengthMm): on a finger's proximal phalanx, how far from the knuckle
    /// the palmar web reaches; there the region may pass the mid-surface to the next digit by
    /// up to 1.5 mm (webOverlapMm). 0: nowhere.
    /// contactBlendMm: 0 clips a digit's value at the contact value by a plain maximum (the flat
    /// contact face of two pressed phalanges); > 0 by a smooth one of that radius, which rounds
    /// the ridge the clip cuts where the region's surface meets the mid-surface at an angle (the
    /// thumb's metacarpal and thenar regions across the first web space, skinContactBlendMm).
    SkinRegionField(std::shared_ptr<const Hrbf> hrbf, std::vector<Vec3> ownPointsRegion,
                    std::vector<Vec3> ownNormalsRegion, const Rigid& worldFromRegion,
                    double weightRadiusMm, int group, std::vector<double> ownThroughMm = {},
                    double webLengthMm = 0.0, double contactBlendMm = 0.0);
    /// World bounds of the weight's support.
    const Aabb& bounds() const { return worldBounds_; }
    /// Weight at p (world mm); `inward` (1..3) scales how far the support reaches into the hand
    /// (on a finger's dorsal side not at all: inwardGrowth).
    double weight(const Vec3& pWorld, double inward) const;
    /// Value at p (world mm); contactMm: digitContactValue of the region's group (its digit) at p
    /// (ignored for the palm's group, 0). A digit's value is at least contactMm -
    /// webOverlapMm(p in the region's frame), or with clipShare < 1 that share of the way from
    /// its unclipped value to that (0: unclipped). clipRaiseMm (optional): how much the clip
    /// raised the value there (mm, >= 0).
    double value(const Vec3& pWorld, double contactMm, double clipShare = 1.0,
                 double* clipRaiseMm = nullptr) const;
    /// How far (mm) the region's skin may pass the mid-surface to the next digit at p (region
    /// frame: x along the bone from its proximal joint, +y palmar): kWebOverlapMm palmar of the
    /// bone's axis within the web's length, fading to 0 over the next 0.6 of that length, from
    /// 3 mm palmar to 1 mm dorsal of the axis and from 15 to 19 mm off it sideways (the frame's
    /// z); 0 without a web.
    double webOverlapMm(const Vec3& pRegion) const;
    /// Sums over the own points c within r = neighbourRadiusMm() of p (world mm) of
    /// w_c = (1 - |c - p|^2 / r^2)^3, w_c (c - p) and w_c n_c (world frame), added to `moments`:
    /// the input of skinOneSidedness (SkinPrimitive's edge fade).
    struct NeighbourMoments {
        double weight = 0;
        Vec3 offset = Vec3::Zero(), normal = Vec3::Zero();
    };
    void addNeighbourMoments(const Vec3& pWorld, NeighbourMoments& moments) const;
    /// 1.5 x the weight radius (mm): wide enough that the irregular edge of a group's points does
    /// not show as dimples in its fade.
    double neighbourRadiusMm() const;
    /// The region's own control points in the world (mm).
    std::vector<Vec3> ownPointsWorld() const;
    /// The blend group (skinBlendGroup): the digit, the thumb's metacarpal included; 0 for the
    /// palm and wrist.
    int group() const { return group_; }
    /// Everything weight() and value() depend on (the HRBF by address).
    uint64_t fingerprint() const;

  private:
    // 0..1: how much of `inward` an own point with this normal (region frame) gets.
    double inwardGrowth(const Vec3& normalRegion) const;
    // Squared distance (mm^2) from q (region frame) to the own points' box; 0 inside it.
    double ownBoxDistance2(const Vec3& q) const;
    std::shared_ptr<const Hrbf> hrbf_;
    std::vector<Vec3> own_, ownNormals_; // region frame
    std::vector<double> ownThrough_;     // mm, one per own point
    Aabb ownBox_;                        // of own_, region frame
    // own_, ownNormals_, ownThrough_ and inwardGrowth as x[4] y[4] z[4] nx[4] ny[4] nz[4]
    // through[4] growth[4] blocks for the AVX2 weight loop; padding points lie far away (no
    // weight).
    std::vector<double> ownPacked_;
    Rigid regionFromWorld_;
    double radiusMm_;
    double webLengthMm_;    // mm from the proximal joint; 0: no web
    double contactBlendMm_; // the contact clip's smooth-maximum radius; 0: a plain maximum
    Aabb worldBounds_;
    int group_;
};

/// @brief How one-sided control points are around a point, from their NeighbourMoments there
/// (summed over a blend group's regions) and the radius they were gathered over (mm): the part of
/// their weighted centroid's offset tangential to their weighted mean normal, over the radius.
/// About 0 among evenly spread points and at the middle of a gap between them, about 0.3 on a
/// straight edge of them, tending to 1 past it; 1 with no point.
double skinOneSidedness(const SkinRegionField::NeighbourMoments& moments, double radiusMm);

/// @brief The whole skin as one primitive. Regions are joined in blend groups (skinBlendGroup:
/// each digit's phalanges, the thumb's with its metacarpal; the palm: metacarpals 2-5, the
/// hypothenar and the wrist) by a partition of unity, and the groups by a union, smooth between
/// two digits (smoothMinimum, radius 2 mm: touching fingers leave no sub-voxel cleft):
///
///     group_g(p) = (W_g f_g + eps F) / (W_g + eps) - W_g / (W_g + eps) c_g(p)
///     digit g:   group_g += e_g s(a) a,  a = group_0 - group_g > 0
///     every g:   group_g  = min(group_g, S) - u_g (min(group_g, S) - smoothMinimum(group_g, S,
///                           1.5 mm)): the minimum thickness met without a crease, S the minimum
///                           layer: the organs joined by smooth unions (1.5 mm; bones, then
///                           tendons, then muscles: soft tissue in their valleys) - minThicknessMm
///     digits(p)  = min( min_g group_g,  min_{g<h} min(group_g, group_h) - u_g u_h L_gh )
///                  over the digit groups whose weight reaches p, with the pair's lift L_gh =
///                  min(group_g, group_h) - smoothMinimum(group_g, group_h, 2 mm) >= 0 and
///                  u_g = W_g / (W_g + eps): a group whose weight fades lifts nothing
///     web(p)     = min_{g<h} m - u_0 (u_g u_h L_gh / 0.5 mm) (m - smoothMinimum(group_0, d_gh,
///                  0.5 mm)), d_gh the pair's union, m = min(group_0, d_gh): the palm joins two
///                  digits smoothly only where they meet (a web's bottom), not along a knuckle
///     thumb(p)   = m - u_0 u_1 s(r_1 / 1.5 mm) s((group_0 - (group_1 - r_1)) / 0.25 mm - 1)
///                  (m - smoothMinimum(group_0, group_1, 2 mm)), m = min(group_0, group_1),
///                  r_1 the thumb's raise by its contact clip: the thumb's contact face joined
///                  to the palm's skin where it ends on it (a fist; at rest the dorsal first
///                  web), not where the thumb's group lies under the palm's
///     value(p)   = min( max( min(group_0, digits, web, thumb) - c_u(p), I - maxReachMm ), F )
///
/// with W_g f_g = sum over the group's regions r of w_r f_r, W_g = sum of w_r, F = I(p) -
/// minThicknessMm, and c_g the group's SkinPassThrough, which moves the group's blend onto the
/// group's control points (faded with the weight, so that the value stays continuous), and
/// under the other groups' points it covers by less than 2 mm (skinField); c_u the correction
/// after the union (setUnionPassThrough), which takes the unions' lift back off the points
/// where the groups it joins are one surface (skinJoinedGroupsCosine). Where a digit's
/// points end over the palm (e_g = palm's share x (1 - smoothStep(W_g / 0.5)) x (1 -
/// edgeFade)), the digit is pulled onto the palm's surface when that lies inside it by less than
/// 2.5 mm (s(a) = 1 up to 1 mm, 0 from 2.5 mm), so that it ends without a cliff.
/// I is the internal structure's function, evaluated once per point together with the bones'
/// minimum per digit, from which the digit groups' contact values follow. Inside a group the
/// regions blend without creases; where every weight fades, the group falls back to the internal
/// structure moved out by the minimum thickness (no cut surfaces); the reach keeps every surface
/// near the hand (no blobs far from it) and the minimum thickness encloses every organ.
class SkinPrimitive : public FieldPrimitive {
  public:
    /// internal's first organ is the bones, one primitive per rig bone; boneDigits[i] is bone i's
    /// digit (RigBone::digit: 1-5, 0 for carpals and forearm).
    SkinPrimitive(std::vector<SkinRegionField> regions,
                  std::shared_ptr<const InternalField> internal, std::vector<int> boneDigits,
                  double minThicknessMm, double maxReachMm, double marginMm);
    Aabb bounds() const override { return bounds_; }
    double value(const Vec3& pWorld) const override;
    /// Where the internal organs' primitives or the regions differ from earlier's (a
    /// SkinPrimitive), and where the bounds differ.
    bool appendChangedBounds(const FieldPrimitive& earlier, std::vector<Aabb>& out) const override;
    /// Blend groups: 0 the palm, 1-5 the digits.
    static constexpr int kGroups = 6;
    /// Every group's blended value at p (world mm), its correction subtracted and the minimum
    /// layer met, before the digits' edge fade (which is 1 at their own points) and the union;
    /// kFarOutside for a group none of whose regions weighs p.
    std::array<double, kGroups> groupValues(const Vec3& pWorld) const;
    /// The correction subtracted from group `group`'s blend before the union (SkinPassThrough):
    /// made from groupValues at the group's control points, so set it after construction.
    void setPassThrough(int group, SkinPassThrough passThrough) {
        passThrough_.at(size_t(group)) = std::move(passThrough);
    }

    /// The correction subtracted from the joined value (after the union, before the reach and
    /// the minimum thickness): where the groups' smooth unions lift the skin over points the
    /// groups themselves pass through. Made from value() at the points, so set it after the
    /// groups' (setPassThrough).
    void setUnionPassThrough(SkinPassThrough passThrough) {
        unionPassThrough_ = std::move(passThrough);
    }

    /// The regions, in the rig's order.
    const std::vector<SkinRegionField>& regions() const { return regions_; }
    /// 1 among a digit group's points (1-5) and in gaps between them, fading to 0 where they
    /// end (p world mm): by skinOneSidedness of the group's points within neighbourRadiusMm,
    /// from 0.35 (1) to 0.65 (0); 0 with no point within reach.
    double edgeFade(int group, const Vec3& pWorld) const;

  private:
    struct Blend {
        double inner = 0; ///< the internal structure's value
        /// The minimum layer: the organs joined smoothly (kSoftTissueBlendMm), moved out by
        /// minThicknessMm; <= inner - minThicknessMm.
        double minLayer = 0;
        double group[kGroups] = {};  ///< each group's blend, uncorrected
        double weight[kGroups] = {}; ///< each group's weight sum
        bool weighted(int g) const { return weight[g] > 0; }
        double weightShare[kGroups] = {}; ///< w / (w + eps): the share against the fallback
        double clipRaise[kGroups] = {};   ///< each group's raise by its contact clip, blended
        /// Group g's value meeting minLayer by a smooth minimum scaled by the group's share.
        double meetMinimumThickness(int g, double value) const;
    };
    Blend blend(const Vec3& pWorld) const;

    std::vector<SkinRegionField> regions_;
    std::array<SkinPassThrough, kGroups> passThrough_;
    SkinPassThrough unionPassThrough_; // after the union
    std::shared_ptr<const InternalField> internal_;
    std::vector<int> boneDigits_;
    double minThicknessMm_, maxReachMm_;
    Aabb bounds_;
};

/// @brief Whether the blend groups that the union joins at p (world mm) are one surface there:
/// the smallest cosine between the gradients (central differences, 0.05 mm) of the groups
/// (SkinPrimitive::groupValues) whose value at p is within the digits' union radius (2 mm) of
/// zero. 1 where they are parallel, less where they cross at an angle (a concave corner, which
/// the union's lift rounds); 1 with fewer than two such groups.
double skinJoinedGroupsCosine(const SkinPrimitive& skin, const Vec3& pWorld);

/// @brief Fitted region HRBFs kept between frames. A region whose fit points and normals, in its
/// own bone's frame, are the same as when it was last fitted (after rounding to 1e-5 mm and 1e-7)
/// reuses that fit: it moved rigidly, and the kernel is invariant under rigid motion; that result
/// is the same as a fresh fit bit for bit. A region some of whose points moved otherwise, or were
/// kept or dropped (exposure), is solved with its last factorisation updated for them
/// (Hrbf::fit's `reuse`; regions of 2,000 unknowns and more), the same as a
/// fresh fit up to rounding (1e-10 of the system's residual), so frames do not depend on which
/// frames came before but for that rounding.
class SkinFitCache {
  public:
    struct Entry {
        std::vector<Vec3> points, normals; ///< fitted: own and overlap, region frame
        size_t ownCount = 0;               ///< the first ownCount points are the region's own
        std::shared_ptr<const Hrbf> hrbf;
        std::shared_ptr<const HrbfFactorization> factorization; ///< for the next refit
    };
    const Entry* find(size_t region) const;
    void store(size_t region, Entry entry);

  private:
    std::map<size_t, Entry> entries_;
};

struct SkinFrameStats {
    size_t regions = 0; ///< regions with a fit this frame
    /// Of those, the ones solved this frame (the rest came from the cache): indices into
    /// rig.skin.regions.
    std::vector<uint32_t> refittedRegions;
    /// Of those, the ones solved with their last factorisation updated (no new LU).
    size_t updatedRegions = 0;
    size_t points = 0;        ///< control points
    size_t keptPoints = 0;    ///< exposed this frame
    size_t contactPoints = 0; ///< thickness shortened by another digit
    double placeSeconds = 0;  ///< placing the points
    double fitSeconds = 0;    ///< solving the HRBFs
};

/// @brief How far (mm) the internal organs' primitive bounds must reach past their surfaces for
/// the skin (bandMarginMm: the sampler's margin): the skin and its tests look that far out.
double skinInternalMarginMm(double bandMarginMm);

/// @brief The skin organ of rig for the pose: internal is the pose's union of bone, tendon and
/// muscle, built with skinInternalMarginMm(marginMm); bones the pose's bone organ. marginMm: how
/// far the primitives' bounds reach past the surface (the sampler's band). The rig, `internal` and
/// `cache` (optional) must outlive the field.
OrganField skinField(const Rig& rig, const std::vector<Rigid>& worldFromBone,
                     std::shared_ptr<const InternalField> internal, const OrganField& bones,
                     double marginMm, SkinFitCache* cache = nullptr,
                     SkinFrameStats* statsOut = nullptr);

} // namespace handvdb

#pragma once
/// @file Field.h
/// @brief Scalar functions of the organs. World space, mm; negative inside, positive outside, and
/// close to a signed distance near the surface (|gradient| ~ 1 within a few voxels of it).
///
/// An organ's function is the union (minimum) of many small bounded primitives: one per bone, per
/// curve segment, per skin region. The sampler, the renderer and the skin all work primitive by
/// primitive, so each only looks at the primitives whose bounds reach the point or ray.

#include "core/Types.h"

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace handvdb {

/// The default gradient's central-difference step (mm). Not smaller: the skin's regions run their
/// HRBFs in single precision away from their own zero sets (Hrbf::pack, within 0.01 mm of
/// double), which leaves the skin's value noisy by 1e-4 to 1e-3 mm. Over steps of 1e-4 mm that
/// noise turned 11% of the built-in rest skin's normals by more than 30 degrees (speckles in
/// `render --rig`), over 0.01 mm up to 18 degrees on MyoHand's; over 0.05 mm they lie within 5
/// degrees of a difference over 0.25 mm at all but 4 of 6,218 points (tests/test_skin.cpp,
/// Skin.GradientIsTheSlopeOnTheSurface). The skin has no feature that small.
constexpr double kGradientStepMm = 0.05;

/// @brief One bounded piece of an organ's function.
class FieldPrimitive {
  public:
    virtual ~FieldPrimitive() = default;
    /// World bounds (mm) that contain the primitive's whole zero set; value() is only meaningful
    /// inside them, and positive on and near their faces.
    virtual Aabb bounds() const = 0;
    /// Signed approximate distance (mm), negative inside.
    virtual double value(const Vec3& pWorld) const = 0;
    /// Gradient of value(); the default uses central differences of kGradientStepMm.
    virtual Vec3 gradient(const Vec3& pWorld) const;
    /// Bounds of the zero set alone (bounds() without the margin around it).
    virtual Aabb surfaceBounds() const { return bounds(); }
    /// True when, outside surfaceBounds(), value(p) is never less than the distance from p to them
    /// (an exact or conservative distance, such as a capsule's): OrganField then skips the
    /// primitive wherever a nearer one already decides the minimum.
    virtual bool isDistanceBound() const { return false; }
    /// Everything value() depends on (core/Fingerprint.h), for reusing samples between frames:
    /// two primitives with the same fingerprint have the same value everywhere. 0 (the default):
    /// unknown, equal to nothing.
    virtual uint64_t fingerprint() const { return 0; }
    /// For a primitive without a fingerprint that knows its parts (the skin): appends world boxes
    /// (mm) outside which value() equals earlier.value() bit for bit, and returns true; false when
    /// it cannot tell (then its bounds and earlier's count as changed).
    virtual bool appendChangedBounds(const FieldPrimitive& earlier, std::vector<Aabb>& out) const {
        (void)earlier;
        (void)out;
        return false;
    }
};

using FieldPrimitivePtr = std::shared_ptr<const FieldPrimitive>;

/// @brief Polynomial (quadratic) smooth minimum of two signed values a and b (mm, negative
/// inside) with blend radius k > 0 (mm): min(a, b) where they differ by k or more, and up to k / 4
/// below it where they are equal, so the union's surface moves out only where the two surfaces
/// come within about k of each other and fills gaps narrower than about k / 2.
/// weightOfLargerOut (optional) gets the larger value's share of the gradient, 0 .. 1/2.
double smoothMinimum(double a, double b, double k, double* weightOfLargerOut = nullptr);

/// @brief An organ's function: the union (minimum) of its primitives.
class OrganField {
  public:
    OrganField() = default;
    /// blendRadiusMm > 0 joins the two nearest groups of primitives with a polynomial smooth
    /// minimum of that radius (it fills gaps narrower than about the radius and rounds the creases
    /// where they meet; the surface moves out by at most blendRadiusMm / 4, only there). Within a
    /// group the union is a plain minimum: groups[i] is primitive i's group (the pieces of one
    /// curve form one group); empty groups: every primitive is a group of its own.
    OrganField(std::string name, std::vector<FieldPrimitivePtr> primitives,
               double blendRadiusMm = 0.0, std::vector<uint32_t> groups = {});

    const std::string& name() const { return name_; }
    const std::vector<FieldPrimitivePtr>& primitives() const { return primitives_; }
    bool empty() const { return primitives_.empty(); }
    /// Union of the primitives' bounds.
    const Aabb& bounds() const { return bounds_; }

    /// Points on the zero set (world mm), at least one per connected piece: where the sampler's
    /// flood starts. Set by whoever builds the organ.
    const std::vector<Vec3>& surfacePoints() const { return surfacePoints_; }
    void setSurfacePoints(std::vector<Vec3> points) { surfacePoints_ = std::move(points); }
    /// Whether the organ is one closed surface (the skin): its level set keeps only the largest
    /// piece of inside and the pieces holding one of keepInsideMm (world mm: the organs it
    /// encloses), without cavities (sampleNarrowBand, keepLargestPiece).
    bool onePiece() const { return onePiece_; }
    const std::vector<Vec3>& onePieceKeepPoints() const { return keepInside_; }
    void setOnePiece(std::vector<Vec3> keepInsideMm) {
        onePiece_ = true;
        keepInside_ = std::move(keepInsideMm);
    }

    /// Minimum (or smooth minimum) over the primitives whose bounds contain p; kFarOutside when
    /// none does. A uniform grid of cells over the bounds lists the primitives each cell
    /// overlaps, so a point only tests the primitives near it.
    double value(const Vec3& pWorld) const;
    /// value(p) where that is below `belowMm`; elsewhere some value >= belowMm. A union of organs
    /// passes the minimum of the organs already evaluated, and this organ skips the primitives
    /// that cannot beat it.
    double valueBelow(const Vec3& pWorld, double belowMm) const;
    /// Gradient of value(): of the primitive that attains the minimum, blended with the second
    /// nearest inside the smooth-minimum zone (zero vector when no primitive contains p).
    Vec3 gradient(const Vec3& pWorld) const;
    double blendRadiusMm() const { return blendRadiusMm_; }
    /// Primitive i's group for the smooth minimum.
    uint32_t groupOf(size_t i) const { return groups_[i]; }

    /// Calls visit(i, v) for every primitive i whose bounds contain p, with v its value at p:
    /// the terms of value()'s minimum, for callers that need them per primitive (the skin splits
    /// the bones by digit).
    template <class Visit> void forEachPrimitiveValue(const Vec3& p, Visit visit) const {
        forEachCandidate(p, [&](uint32_t i) { visit(i, primitives_[i]->value(p)); });
    }

    /// Returned by value() where no primitive reaches: "far outside".
    static constexpr double kFarOutside = 1.0e6;

  private:
    std::string name_;
    std::vector<FieldPrimitivePtr> primitives_;
    std::vector<Vec3> surfacePoints_;
    bool onePiece_ = false;
    std::vector<Vec3> keepInside_;
    Aabb bounds_;
    double blendRadiusMm_ = 0.0;
    std::vector<uint32_t> groups_;

    // Spatial index: cells of cellMm_ from indexLo_, cellStart_[c]..cellStart_[c+1] into
    // cellPrimitives_.
    void buildIndex();
    // Calls visit(i) for every primitive i whose bounds contain p.
    template <class Visit> void forEachCandidate(const Vec3& p, Visit visit) const {
        if (cellStart_.empty()) return;
        int cell[3];
        for (int a = 0; a < 3; ++a) {
            const double u = std::floor((p[a] - indexLo_[a]) / cellMm_);
            if (!(u >= 0 && u < dims_[a])) return; // outside every primitive's box (or NaN)
            cell[a] = int(u);
        }
        const size_t c = (size_t(cell[2]) * dims_[1] + cell[1]) * dims_[0] + cell[0];
        for (uint32_t k = cellStart_[c]; k < cellStart_[c + 1]; ++k) {
            const uint32_t i = cellPrimitives_[k];
            if (primitives_[i]->bounds().contains(p)) visit(i);
        }
    }
    // The smallest value and the smallest of the other groups, with their primitives.
    struct Nearest {
        double best = kFarOutside, second = kFarOutside;
        const FieldPrimitive *bestPrim = nullptr, *secondPrim = nullptr;
    };
    Nearest nearest(const Vec3& p) const;
    // Folds primitive i's value at p into n (bestGroup: the group of n.bestPrim).
    void consider(const Vec3& p, uint32_t i, Nearest& n, uint32_t& bestGroup) const;

    // Organs whose primitives are all distance bounds (tendons, muscles: thousands of capsules)
    // also get a bounding volume hierarchy over the surface bounds, searched nearest first:
    // nearest() then evaluates only the primitives that can still attain the minimum (or enter
    // the smooth minimum), with the same result as evaluating all of them.
    struct BvhNode {
        Aabb surface;       // union of the primitives' surfaceBounds()
        Aabb reach;         // union of their bounds(): no primitive below counts outside it
        uint32_t first = 0; // leaf: its primitives are bvhOrder_[first, first + count)
        uint32_t count = 0; // 0 for an inner node: its left child follows it, right is `right`
        uint32_t right = 0;
    };
    void buildBvh();
    Nearest nearestByBvh(const Vec3& p, double belowMm) const;
    std::vector<BvhNode> bvh_;
    std::vector<uint32_t> bvhOrder_;
    std::vector<Aabb> bvhReach_; // bounds() of the primitives in bvhOrder_'s order, for the leaves
    Vec3 indexLo_ = Vec3::Zero();
    double cellMm_ = 1.0;
    int dims_[3] = {0, 0, 0};
    std::vector<uint32_t> cellStart_, cellPrimitives_;
};

/// @brief World boxes (mm) outside which now.value(p) equals earlier.value(p) bit for bit, for
/// copying an earlier frame's samples instead of evaluating them again (NarrowBandReuse): the
/// bounds of every primitive (with its group) that the other organ does not have, by
/// fingerprint; for primitives without one, what appendChangedBounds says, else their bounds.
/// Both organs (and whatever their primitives point to) must be alive. Different blend radii:
/// one infinite box (everything changed).
std::vector<Aabb> changedBounds(const OrganField& now, const OrganField& earlier);

/// @brief Appends boxes covering a \ b (at most 6; a itself when they do not overlap).
void appendBoxDifference(const Aabb& a, const Aabb& b, std::vector<Aabb>& out);

} // namespace handvdb

#include "field/Field.h"

#include "core/Fingerprint.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace handvdb {

Vec3 FieldPrimitive::gradient(const Vec3& p) const {
    const double h = kGradientStepMm;
    Vec3 g;
    for (int a = 0; a < 3; ++a) {
        Vec3 dp = Vec3::Zero();
        dp[a] = h;
        g[a] = (value(p + dp) - value(p - dp)) / (2.0 * h);
    }
    return g;
}

OrganField::OrganField(std::string name, std::vector<FieldPrimitivePtr> primitives,
                       double blendRadiusMm, std::vector<uint32_t> groups)
    : name_(std::move(name)), primitives_(std::move(primitives)),
      blendRadiusMm_(std::max(0.0, blendRadiusMm)), groups_(std::move(groups)) {
    if (groups_.size() != primitives_.size()) {
        groups_.resize(primitives_.size());
        for (uint32_t i = 0; i < groups_.size(); ++i)
            groups_[i] = i;
    }
    for (const auto& prim : primitives_)
        bounds_.expand(prim->bounds());
    buildIndex();
    buildBvh();
}

void OrganField::buildBvh() {
    constexpr size_t kMinPrimitives = 32; // below this the cell index alone is as fast
    constexpr uint32_t kLeafSize = 4;
    if (primitives_.size() < kMinPrimitives) return;
    for (const auto& prim : primitives_)
        if (!prim->isDistanceBound()) return;
    bvhOrder_.resize(primitives_.size());
    std::vector<Vec3> centres(primitives_.size());
    for (uint32_t i = 0; i < primitives_.size(); ++i) {
        bvhOrder_[i] = i;
        centres[i] = primitives_[i]->surfaceBounds().center();
    }
    // Median split along the longest axis of the centres, depth first: a node's left child is
    // the next node in bvh_.
    auto build = [&](auto& self, uint32_t first, uint32_t count) -> uint32_t {
        const uint32_t index = uint32_t(bvh_.size());
        bvh_.emplace_back();
        BvhNode node;
        Aabb centreBox;
        for (uint32_t k = first; k < first + count; ++k) {
            const FieldPrimitive& prim = *primitives_[bvhOrder_[k]];
            node.surface.expand(prim.surfaceBounds());
            node.reach.expand(prim.bounds());
            centreBox.expand(centres[bvhOrder_[k]]);
        }
        if (count <= kLeafSize) {
            node.first = first;
            node.count = count;
        } else {
            int axis = 0;
            centreBox.extent().maxCoeff(&axis);
            const uint32_t half = count / 2;
            auto begin = bvhOrder_.begin() + first;
            std::nth_element(begin, begin + half, begin + count, [&](uint32_t a, uint32_t b) {
                return centres[a][axis] < centres[b][axis] ||
                       (centres[a][axis] == centres[b][axis] && a < b);
            });
            self(self, first, half);
            node.right = self(self, first + half, count - half);
        }
        bvh_[index] = node;
        return index;
    };
    build(build, 0, uint32_t(primitives_.size()));
    bvhReach_.resize(primitives_.size());
    for (size_t k = 0; k < bvhOrder_.size(); ++k)
        bvhReach_[k] = primitives_[bvhOrder_[k]]->bounds();
}

void OrganField::buildIndex() {
    if (primitives_.empty() || bounds_.empty()) return;
    // Cells about the size of a typical primitive box: each point then tests a handful.
    std::vector<double> sizes;
    for (const auto& prim : primitives_)
        sizes.push_back(prim->bounds().extent().maxCoeff());
    std::nth_element(sizes.begin(), sizes.begin() + sizes.size() / 2, sizes.end());
    cellMm_ = std::max(sizes[sizes.size() / 2], 1.0);
    const Vec3 extent = bounds_.extent();
    auto cellsFor = [&](double cell) {
        double n = 1;
        for (int a = 0; a < 3; ++a)
            n *= std::floor(extent[a] / cell) + 1;
        return n;
    };
    while (cellsFor(cellMm_) > 4.0e6)
        cellMm_ *= 1.5; // bounded memory for huge, sparse organs
    indexLo_ = bounds_.lo;
    for (int a = 0; a < 3; ++a)
        dims_[a] = int(std::floor(extent[a] / cellMm_)) + 1;
    const size_t cells = size_t(dims_[0]) * dims_[1] * dims_[2];
    auto cellRange = [&](const Aabb& b, int lo[3], int hi[3]) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::clamp(int(std::floor((b.lo[a] - indexLo_[a]) / cellMm_)), 0, dims_[a] - 1);
            hi[a] = std::clamp(int(std::floor((b.hi[a] - indexLo_[a]) / cellMm_)), 0, dims_[a] - 1);
        }
    };
    // Two passes (count, fill) into one flat array: primitives stay in their original order per
    // cell, so results never depend on how the index was built.
    cellStart_.assign(cells + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
        std::vector<uint32_t> fill;
        if (pass == 1) {
            for (size_t c = 0; c < cells; ++c)
                cellStart_[c + 1] += cellStart_[c];
            cellPrimitives_.resize(cellStart_[cells]);
            fill.assign(cellStart_.begin(), cellStart_.end() - 1);
        }
        for (uint32_t i = 0; i < primitives_.size(); ++i) {
            int lo[3], hi[3];
            cellRange(primitives_[i]->bounds(), lo, hi);
            for (int z = lo[2]; z <= hi[2]; ++z)
                for (int y = lo[1]; y <= hi[1]; ++y)
                    for (int x = lo[0]; x <= hi[0]; ++x) {
                        const size_t c = (size_t(z) * dims_[1] + y) * dims_[0] + x;
                        if (pass == 0)
                            ++cellStart_[c + 1];
                        else
                            cellPrimitives_[fill[c]++] = i;
                    }
        }
    }
}

double smoothMinimum(double a, double b, double k, double* weightOfLargerOut) {
    const double h = std::max(k - std::abs(b - a), 0.0) / k;
    if (weightOfLargerOut) *weightOfLargerOut = 0.5 * h;
    return std::min(a, b) - 0.25 * k * h * h;
}

void OrganField::consider(const Vec3& p, uint32_t i, Nearest& n, uint32_t& bestGroup) const {
    const FieldPrimitive& prim = *primitives_[i];
    const uint32_t group = groups_[i];
    const double v = prim.value(p);
    if (v < n.best) {
        if (!n.bestPrim || group != bestGroup) {
            n.second = n.best;
            n.secondPrim = n.bestPrim;
        }
        n.best = v;
        n.bestPrim = &prim;
        bestGroup = group;
    } else if (v < n.second && group != bestGroup) {
        n.second = v;
        n.secondPrim = &prim;
    }
}

OrganField::Nearest OrganField::nearest(const Vec3& p) const {
    if (!bvh_.empty()) return nearestByBvh(p, kFarOutside);
    Nearest n;
    uint32_t bestGroup = 0;
    forEachCandidate(p, [&](uint32_t i) { consider(p, i, n, bestGroup); });
    return n;
}

OrganField::Nearest OrganField::nearestByBvh(const Vec3& p, double belowMm) const {
    Nearest n;
    uint32_t bestGroup = 0;
    // A primitive at least this much above the best can neither attain the minimum nor enter the
    // smooth minimum (whose weight is zero beyond the blend radius); outside its surface box its
    // value is at least the box's distance (inside, it can be anything down to minus its radius).
    // Against the caller's bound twice the radius: then whenever the result is below the bound
    // every primitive that shapes it was visited, and otherwise the result stays above it.
    const double slack = blendRadiusMm_;
    const double cap = belowMm + 2.0 * slack;
    // Squared distances, compared with the squared bound where the bound is positive (a
    // non-positive bound prunes every box that p is outside of).
    auto prunable = [&](double squaredSurfaceDistance) {
        if (squaredSurfaceDistance <= 0) return false;
        const double bound = std::min(n.best + slack, cap);
        return bound <= 0 || squaredSurfaceDistance >= bound * bound;
    };
    // Nodes to visit with their surface boxes' distances, computed once when pushed: the test
    // is repeated at the pop, when the best may have dropped.
    struct Pending {
        uint32_t index;
        double squaredSurfaceDistance;
    };
    Pending stack[64];
    int top = 0;
    if (bvh_[0].reach.contains(p)) stack[top++] = {0, bvh_[0].surface.squaredDistance(p)};
    while (top > 0) {
        const Pending pending = stack[--top];
        if (prunable(pending.squaredSurfaceDistance)) continue;
        const BvhNode& node = bvh_[pending.index];
        if (node.count > 0) {
            for (uint32_t k = node.first; k < node.first + node.count; ++k)
                if (bvhReach_[k].contains(p)) consider(p, bvhOrder_[k], n, bestGroup);
            continue;
        }
        // Nearer child first (pushed last), so that the best drops early and prunes more.
        Pending left{pending.index + 1, 0.0}, right{node.right, 0.0};
        const bool hasLeft = bvh_[left.index].reach.contains(p),
                   hasRight = bvh_[right.index].reach.contains(p);
        if (hasLeft) left.squaredSurfaceDistance = bvh_[left.index].surface.squaredDistance(p);
        if (hasRight) right.squaredSurfaceDistance = bvh_[right.index].surface.squaredDistance(p);
        if (hasLeft && hasRight) {
            const bool leftFirst = left.squaredSurfaceDistance <= right.squaredSurfaceDistance;
            stack[top++] = leftFirst ? right : left;
            stack[top++] = leftFirst ? left : right;
        } else if (hasLeft) {
            stack[top++] = left;
        } else if (hasRight) {
            stack[top++] = right;
        }
    }
    return n;
}

double OrganField::valueBelow(const Vec3& p, double belowMm) const {
    if (bvh_.empty()) return value(p);
    const Nearest n = nearestByBvh(p, belowMm);
    if (blendRadiusMm_ > 0 && n.secondPrim)
        return smoothMinimum(n.best, n.second, blendRadiusMm_, nullptr);
    return n.best;
}

double OrganField::value(const Vec3& p) const {
    const Nearest n = nearest(p);
    if (blendRadiusMm_ > 0 && n.secondPrim)
        return smoothMinimum(n.best, n.second, blendRadiusMm_, nullptr);
    return n.best;
}

Vec3 OrganField::gradient(const Vec3& p) const {
    const Nearest n = nearest(p);
    if (!n.bestPrim) return Vec3::Zero();
    const Vec3 g = n.bestPrim->gradient(p);
    if (blendRadiusMm_ > 0 && n.secondPrim) {
        double w = 0;
        smoothMinimum(n.best, n.second, blendRadiusMm_, &w);
        if (w > 0) return (1.0 - w) * g + w * n.secondPrim->gradient(p);
    }
    return g;
}

void appendBoxDifference(const Aabb& a, const Aabb& b, std::vector<Aabb>& out) {
    if (a.empty()) return;
    Aabb rest = a; // what is left of a after cutting off the slabs outside b, axis by axis
    for (int axis = 0; axis < 3; ++axis) {
        if (b.hi[axis] < rest.lo[axis] || b.lo[axis] > rest.hi[axis]) {
            out.push_back(rest); // no overlap left: the rest of a is outside b
            return;
        }
        if (rest.lo[axis] < b.lo[axis]) {
            Aabb slab = rest;
            slab.hi[axis] = b.lo[axis];
            out.push_back(slab);
            rest.lo[axis] = b.lo[axis];
        }
        if (rest.hi[axis] > b.hi[axis]) {
            Aabb slab = rest;
            slab.lo[axis] = b.hi[axis];
            out.push_back(slab);
            rest.hi[axis] = b.hi[axis];
        }
    }
}

std::vector<Aabb> changedBounds(const OrganField& now, const OrganField& earlier) {
    std::vector<Aabb> out;
    if (now.blendRadiusMm() != earlier.blendRadiusMm()) {
        const double inf = std::numeric_limits<double>::infinity();
        out.push_back(Aabb{Vec3::Constant(-inf), Vec3::Constant(inf)});
        return out;
    }
    // A primitive counts with its group: the smooth minimum treats groups differently; 0: it has
    // no fingerprint.
    auto keysOf = [](const OrganField& organ) {
        std::vector<uint64_t> keys(organ.primitives().size());
        for (size_t i = 0; i < keys.size(); ++i) {
            const uint64_t fp = organ.primitives()[i]->fingerprint();
            keys[i] = fp == 0 ? 0 : Fingerprint().add(fp).add(uint64_t(organ.groupOf(i))).value();
        }
        return keys;
    };
    const std::vector<uint64_t> nowKeys = keysOf(now), earlierKeys = keysOf(earlier);
    // Primitives of `a` that `b` lacks (as many times as a has them more often than b).
    auto unmatched = [&](const OrganField& a, const std::vector<uint64_t>& aKeys,
                         const std::vector<uint64_t>& bKeys) {
        std::unordered_map<uint64_t, size_t> count;
        for (uint64_t k : bKeys)
            if (k) ++count[k];
        for (size_t i = 0; i < aKeys.size(); ++i) {
            if (aKeys[i] == 0) continue;
            auto it = count.find(aKeys[i]);
            if (it != count.end() && it->second > 0)
                --it->second;
            else
                out.push_back(a.primitives()[i]->bounds());
        }
    };
    unmatched(now, nowKeys, earlierKeys);
    unmatched(earlier, earlierKeys, nowKeys);
    // Primitives without a fingerprint, paired by index.
    for (size_t i = 0; i < std::max(nowKeys.size(), earlierKeys.size()); ++i) {
        const bool inNow = i < nowKeys.size() && nowKeys[i] == 0;
        const bool inEarlier = i < earlierKeys.size() && earlierKeys[i] == 0;
        if (inNow && i < earlierKeys.size() &&
            now.primitives()[i]->appendChangedBounds(*earlier.primitives()[i], out))
            continue;
        if (inNow) out.push_back(now.primitives()[i]->bounds());
        if (inEarlier) out.push_back(earlier.primitives()[i]->bounds());
    }
    return out;
}

} // namespace handvdb

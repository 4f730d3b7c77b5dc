#pragma once
/// @file SkinPassThrough.h
/// @brief A small local correction that makes the blended skin pass through its control points.
/// The regions' partition of unity, the union of the blend groups and each region's smoothing
/// move the skin off some of the points it was fitted to (by up to a few mm, most by less than
/// 0.5 mm). The correction is a compactly supported interpolant of those misses:
///
///     c(p) = sum_j a_j psi(|p - x_j| / rho),   psi(t) = (1 - t)^4 (4 t + 1) for t < 1, else 0
///
/// (Wendland's C2 function), with the a_j solved so that c(x_i) = r_i, the blended function's
/// value at point x_i; the skin is then blend - c, zero at every point. It is zero farther than
/// rho from every point, so it makes no surface away from the hand.

#include "core/Types.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace handvdb {

class SkinPassThrough {
  public:
    SkinPassThrough() = default;
    /// pointsMm: the control points (world mm), residualsMm: the function's value at each, ids:
    /// a stable name per point (its index in the rig's skin layout) for appendChangedBounds;
    /// radiusMm: rho. The system is solved with a small ridge (relative 1e-2), so that points
    /// closer than the radius' hundredth do not make the coefficients oscillate: c(x_i) matches
    /// r_i to about 1 %. Throws handvdb::Error on mismatched lengths or a radius <= 0.
    SkinPassThrough(std::vector<Vec3> pointsMm, const std::vector<double>& residualsMm,
                    std::vector<uint32_t> ids, double radiusMm);
    /// c(p), mm, p in world mm.
    double value(const Vec3& pWorld) const;
    bool empty() const { return points_.empty(); }
    /// Boxes (world mm) where value() differs from earlier's: around every point whose position
    /// or coefficient differs, in either.
    void appendChangedBounds(const SkinPassThrough& earlier, std::vector<Aabb>& out) const;

  private:
    // p's cell along axis a, unclamped (cubes of the radius from origin_).
    int cellCoordinate(const Vec3& p, int a) const {
        return int(std::floor((p[a] - origin_[a]) / radiusMm_));
    }
    size_t cellIndex(int x, int y, int z) const {
        return (size_t(z) * cells_[1] + y) * cells_[0] + x;
    }
    // Calls visit(j) for every point j in the 27 cells around p (a superset of those within the
    // radius).
    template <class Visit> void forEachPointNear(const Vec3& p, Visit visit) const {
        int c[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = cellCoordinate(p, a);
            if (c[a] < -1 || c[a] > cells_[a]) return; // farther than the radius from every point
        }
        for (int z = std::max(c[2] - 1, 0); z <= std::min(c[2] + 1, cells_[2] - 1); ++z)
            for (int y = std::max(c[1] - 1, 0); y <= std::min(c[1] + 1, cells_[1] - 1); ++y)
                for (int x = std::max(c[0] - 1, 0); x <= std::min(c[0] + 1, cells_[0] - 1); ++x) {
                    const size_t cell = cellIndex(x, y, z);
                    for (uint32_t k = cellStart_[cell]; k < cellStart_[cell + 1]; ++k)
                        visit(cellPoints_[k]);
                }
    }

    std::vector<Vec3> points_;
    std::vector<double> coefficients_;
    std::vector<uint32_t> ids_; // ascending
    double radiusMm_ = 1;
    // Points bucketed in cubes of the radius: value() reads the 27 around p.
    Vec3 origin_ = Vec3::Zero();
    int cells_[3] = {0, 0, 0};
    std::vector<uint32_t> cellStart_, cellPoints_;
};

} // namespace handvdb

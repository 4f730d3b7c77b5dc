#include "skin/SkinPassThrough.h"

#include "core/Error.h"

#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace handvdb {

namespace {

// Wendland's C2 function of t = distance / radius: positive definite in 3-D, zero from t = 1.
double wendland(double t) {
    if (t >= 1.0) return 0.0;
    const double s = 1.0 - t;
    const double s2 = s * s;
    return s2 * s2 * (4.0 * t + 1.0);
}

// Relative ridge on the diagonal: two points a hundredth of the radius apart with different
// residuals would otherwise get huge coefficients of opposite signs.
constexpr double kRidge = 1e-2;

} // namespace

SkinPassThrough::SkinPassThrough(std::vector<Vec3> pointsMm, const std::vector<double>& residualsMm,
                                 std::vector<uint32_t> ids, double radiusMm)
    : points_(std::move(pointsMm)), ids_(std::move(ids)), radiusMm_(radiusMm) {
    if (residualsMm.size() != points_.size() || ids_.size() != points_.size())
        throw Error("SkinPassThrough: " + std::to_string(points_.size()) + " points, " +
                    std::to_string(residualsMm.size()) + " residuals and " +
                    std::to_string(ids_.size()) + " ids");
    if (!(radiusMm_ > 0)) throw Error("SkinPassThrough: the radius must be positive");
    if (!std::is_sorted(ids_.begin(), ids_.end()))
        throw Error("SkinPassThrough: ids must be ascending");
    if (points_.empty()) return;

    Aabb box;
    for (const Vec3& p : points_)
        box.expand(p);
    origin_ = box.lo;
    for (int a = 0; a < 3; ++a)
        cells_[a] = int(std::floor((box.hi[a] - box.lo[a]) / radiusMm_)) + 1;
    auto cellOf = [&](const Vec3& p, int a) {
        return std::clamp(cellCoordinate(p, a), 0, cells_[a] - 1);
    };
    const size_t cellCount = size_t(cells_[0]) * cells_[1] * cells_[2];
    cellStart_.assign(cellCount + 1, 0);
    std::vector<size_t> cellOfPoint(points_.size());
    for (size_t i = 0; i < points_.size(); ++i) {
        cellOfPoint[i] =
            cellIndex(cellOf(points_[i], 0), cellOf(points_[i], 1), cellOf(points_[i], 2));
        ++cellStart_[cellOfPoint[i] + 1];
    }
    std::partial_sum(cellStart_.begin(), cellStart_.end(), cellStart_.begin());
    cellPoints_.resize(points_.size());
    std::vector<uint32_t> fill(cellStart_.begin(), cellStart_.end() - 1);
    for (size_t i = 0; i < points_.size(); ++i)
        cellPoints_[fill[cellOfPoint[i]]++] = uint32_t(i);

    // The interpolation matrix: psi between every pair of points within the radius.
    std::vector<Eigen::Triplet<double>> entries;
    for (size_t i = 0; i < points_.size(); ++i)
        forEachPointNear(points_[i], [&](uint32_t j) {
            const double psi = wendland((points_[i] - points_[j]).norm() / radiusMm_);
            if (psi > 0) entries.emplace_back(int(i), int(j), i == j ? psi + kRidge : psi);
        });
    const int n = int(points_.size());
    Eigen::SparseMatrix<double> matrix(n, n);
    matrix.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(matrix);
    if (solver.info() != Eigen::Success)
        throw Error("SkinPassThrough: the interpolation matrix is not positive definite");
    const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(residualsMm.data(), n);
    const Eigen::VectorXd a = solver.solve(r);
    coefficients_.assign(a.data(), a.data() + n);
}

double SkinPassThrough::value(const Vec3& p) const {
    if (points_.empty()) return 0.0;
    const double r2 = radiusMm_ * radiusMm_;
    double sum = 0;
    forEachPointNear(p, [&](uint32_t j) {
        const double d2 = (p - points_[j]).squaredNorm();
        if (d2 < r2) sum += coefficients_[j] * wendland(std::sqrt(d2) / radiusMm_);
    });
    return sum;
}

void SkinPassThrough::appendChangedBounds(const SkinPassThrough& earlier,
                                          std::vector<Aabb>& out) const {
    auto around = [&](const Vec3& p, double radius) {
        Aabb box;
        box.expand(p);
        out.push_back(box.dilated(radius));
    };
    // Both lists are ascending by id: merge them.
    size_t i = 0, j = 0;
    while (i < ids_.size() || j < earlier.ids_.size()) {
        if (j == earlier.ids_.size() || (i < ids_.size() && ids_[i] < earlier.ids_[j])) {
            around(points_[i], radiusMm_);
            ++i;
        } else if (i == ids_.size() || earlier.ids_[j] < ids_[i]) {
            around(earlier.points_[j], earlier.radiusMm_);
            ++j;
        } else {
            if (points_[i] != earlier.points_[j] || coefficients_[i] != earlier.coefficients_[j] ||
                radiusMm_ != earlier.radiusMm_) {
                around(points_[i], radiusMm_);
                around(earlier.points_[j], earlier.radiusMm_);
            }
            ++i;
            ++j;
        }
    }
}

} // namespace handvdb

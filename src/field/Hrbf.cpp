#include "field/Hrbf.h"

#include "core/Error.h"

#include <Eigen/LU>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define HANDVDB_HRBF_AVX2 1
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <optional>
#include <utility>

namespace handvdb {

namespace {

// Merges points closer than tol to an earlier kept point; normals of merged points are averaged.
// keptFrom (optional): for each kept point, the index of the input point it was first.
void mergeDuplicates(const std::vector<Vec3>& points, const std::vector<Vec3>& normals, double tol,
                     std::vector<Vec3>& keptPoints, std::vector<Vec3>& keptNormals,
                     std::vector<size_t>* keptFrom = nullptr) {
    keptPoints.clear();
    keptNormals.clear();
    if (keptFrom) keptFrom->clear();
    const double tol2 = tol * tol;
    for (size_t i = 0; i < points.size(); ++i) {
        size_t k = 0;
        for (; k < keptPoints.size(); ++k)
            if ((keptPoints[k] - points[i]).squaredNorm() <= tol2) break;
        if (k == keptPoints.size()) {
            keptPoints.push_back(points[i]);
            keptNormals.push_back(normals[i]);
            if (keptFrom) keptFrom->push_back(i);
        } else {
            keptNormals[k] += normals[i];
        }
    }
    for (Vec3& n : keptNormals) {
        const double len = n.norm();
        n = len > 1e-12 ? Vec3(n / len) : Vec3(Vec3::UnitZ());
    }
}

// Centre i's four rows of the fit's symmetric system (its value and gradient) for normalised
// centres, written into rows row..row+3 of out (4n + 4 columns): the kernel's blocks against every
// centre, the polynomial's columns, and the point's smoothing of the value and of the gradient on
// the diagonal.
void writeCentreRows(const std::vector<Vec3>& centres, const std::vector<double>& valueSmoothing,
                     const std::vector<double>& gradientSmoothing, size_t i, Eigen::MatrixXd& out,
                     Eigen::Index row) {
    const size_t n = centres.size();
    for (size_t k = 0; k < n; ++k) {
        const Eigen::Index ck = Eigen::Index(4 * k);
        const Vec3 d = centres[i] - centres[k];
        const double r = d.norm();
        const Vec3 gradPhi = 3.0 * r * d;
        Mat3 hess = Mat3::Zero();
        if (r > 0) hess = 3.0 * (r * Mat3::Identity() + d * d.transpose() / r);
        out(row, ck) = r * r * r;
        out.block<1, 3>(row, ck + 1) = -gradPhi.transpose();
        out.block<3, 1>(row + 1, ck) = gradPhi;
        out.block<3, 3>(row + 1, ck + 1) = -hess;
    }
    const Eigen::Index cp = Eigen::Index(4 * n);
    out.block<1, 3>(row, cp) = centres[i].transpose();
    out(row, cp + 3) = 1.0;
    out.block<3, 3>(row + 1, cp) = Mat3::Identity();
    // Regularisation (Carr et al. 2001): the surface may pass near, not through, noisy points
    // and normals, which keeps it free of wrinkles between centres.
    const Eigen::Index ri = Eigen::Index(4 * i);
    out(row, ri) += valueSmoothing[i];
    for (int a = 1; a <= 3; ++a)
        out(row + a, ri + a) -= gradientSmoothing[i];
}

// The fit's symmetric system and its right-hand side. Rows 4i..4i+3 are centre i's value and
// gradient (writeCentreRows), the last four the coefficients' orthogonality to the polynomials.
struct FitSystem {
    Eigen::MatrixXd A;
    Eigen::VectorXd rhs;
};
FitSystem fitSystem(const std::vector<Vec3>& centres, const std::vector<Vec3>& normals,
                    const std::vector<double>& valueSmoothing,
                    const std::vector<double>& gradientSmoothing) {
    const size_t n = centres.size();
    const Eigen::Index dim = Eigen::Index(4 * n + 4);
    FitSystem sys{Eigen::MatrixXd::Zero(dim, dim), Eigen::VectorXd::Zero(dim)};
    Eigen::MatrixXd& A = sys.A;
    const Eigen::Index cp = Eigen::Index(4 * n);
    for (size_t i = 0; i < n; ++i) {
        const Eigen::Index ri = Eigen::Index(4 * i);
        writeCentreRows(centres, valueSmoothing, gradientSmoothing, i, A, ri);
        // Symmetric counterpart: orthogonality of the coefficients to the polynomial space.
        A.block<3, 1>(cp, ri) = centres[i];
        A.block<3, 3>(cp, ri + 1) = Mat3::Identity();
        A(cp + 3, ri) = 1.0;
        sys.rhs.segment<3>(ri + 1) = normals[i];
    }
    return sys;
}

// Solves A x = b where A differs from a reference matrix Aref, whose solve is given, only in the
// rows and columns `moved` (matrix indices, centres' rows only): A - Aref = U V^T with U = [E, C],
// V^T = [R; E^T], R the changed rows (changedRows = A - Aref there), C the changed columns without
// those rows (R^T: both systems are symmetric), E the moved indices' unit columns (Woodbury
// identity). Costs 2 |moved| reference solves and a small dense solve instead of an O(N^3)
// factorisation.
class LowRankUpdateSolver {
  public:
    using ReferenceSolve = std::function<Eigen::MatrixXd(const Eigen::MatrixXd&)>;
    LowRankUpdateSolver(ReferenceSolve solveRef, Eigen::MatrixXd changedRows,
                        const std::vector<Eigen::Index>& moved)
        : solveRef_(std::move(solveRef)), moved_(moved), rows_(std::move(changedRows)) {
        const Eigen::Index dim = rows_.cols(), m = Eigen::Index(moved.size());
        Eigen::MatrixXd U = Eigen::MatrixXd::Zero(dim, 2 * m);
        for (Eigen::Index j = 0; j < m; ++j) {
            U(moved[size_t(j)], j) = 1.0;
            U.col(m + j) = rows_.row(j).transpose();
        }
        for (Eigen::Index j = 0; j < m; ++j)
            U.block(moved[size_t(j)], m, 1, m).setZero(); // those rows are in rows_
        Z_ = solveRef_(U);
        capacitance_.compute(Eigen::MatrixXd::Identity(2 * m, 2 * m) + applyVt(Z_));
    }
    Eigen::VectorXd solve(const Eigen::VectorXd& b) const {
        const Eigen::VectorXd y = solveRef_(b);
        return y - Z_ * capacitance_.solve(applyVt(y));
    }

  private:
    // V^T X = [R X; X(moved, :)].
    Eigen::MatrixXd applyVt(const Eigen::MatrixXd& X) const {
        const Eigen::Index m = Eigen::Index(moved_.size());
        Eigen::MatrixXd out(2 * m, X.cols());
        out.topRows(m) = rows_ * X;
        for (Eigen::Index j = 0; j < m; ++j)
            out.row(m + j) = X.row(moved_[size_t(j)]);
        return out;
    }
    ReferenceSolve solveRef_;
    std::vector<Eigen::Index> moved_;
    Eigen::MatrixXd rows_, Z_;
    Eigen::PartialPivLU<Eigen::MatrixXd> capacitance_;
};

// Where a fit's points go in the system of a reused factorisation (its "slots", one per centre it
// was made for). A point equal to a slot's centre (with the same smoothing) takes that slot; the
// other points take the remaining slots in order (moved points), and those left over are added
// after the slots (before the polynomial). Slots left without a point are dropped: their rows
// and columns become the identity's, so their coefficients are zero.
struct SlotAssignment {
    std::vector<size_t> blockOfPoint; ///< per point: its slot, or slots + j for the j-th added
    std::vector<bool> dropped;        ///< per slot
    std::vector<size_t> changed;      ///< blocks whose rows differ from the reference's, ascending
    size_t added = 0;
};
SlotAssignment assignSlots(const std::vector<Vec3>& slotCentres,
                           const std::vector<double>& slotSmoothing,
                           const std::vector<Vec3>& centres, const std::vector<double>& smoothing) {
    using Key = std::array<double, 4>;
    std::map<Key, size_t> slotOf;
    for (size_t s = 0; s < slotCentres.size(); ++s)
        slotOf.emplace(
            Key{slotCentres[s].x(), slotCentres[s].y(), slotCentres[s].z(), slotSmoothing[s]}, s);
    const size_t slots = slotCentres.size(), none = std::numeric_limits<size_t>::max();
    SlotAssignment a;
    a.blockOfPoint.assign(centres.size(), none);
    std::vector<bool> taken(slots, false);
    for (size_t i = 0; i < centres.size(); ++i) {
        const auto it =
            slotOf.find(Key{centres[i].x(), centres[i].y(), centres[i].z(), smoothing[i]});
        if (it != slotOf.end() && !taken[it->second]) {
            a.blockOfPoint[i] = it->second;
            taken[it->second] = true;
        }
    }
    size_t nextFree = 0;
    for (size_t i = 0; i < centres.size(); ++i) {
        if (a.blockOfPoint[i] != none) continue;
        while (nextFree < slots && taken[nextFree])
            ++nextFree;
        if (nextFree < slots) {
            a.blockOfPoint[i] = nextFree;
            taken[nextFree] = true;
        } else {
            a.blockOfPoint[i] = slots + a.added++;
        }
        a.changed.push_back(a.blockOfPoint[i]);
    }
    a.dropped.assign(slots, false);
    for (size_t s = 0; s < slots; ++s)
        if (!taken[s]) {
            a.dropped[s] = true;
            a.changed.push_back(s);
        }
    std::sort(a.changed.begin(), a.changed.end());
    return a;
}

// A reused factorisation is worth it while the points that moved since it was made give an update
// of rank (8 per point) below this fraction of the system, and on systems of at least this many
// unknowns. Below, a new LU takes under 0.1 s, and keeping one costs more than updating it
// saves: with 1,000 the built-in hand's five regions of 1,000-1,530 unknowns kept theirs, and
// its fits over the index wave's 8 frames took 1.20-1.52 s instead of 1.02-1.27 s with 2,000
// (5 updates fewer), over the fist's 16 frames 1.55-1.82 s instead of 1.32-1.60 (docs/skin.md).
constexpr double kMaxUpdateRankFraction = 0.1;
constexpr double kMinUpdateUnknowns = 2000;
// The solution is accepted below this relative residual (a fresh LU leaves 1e-15..1e-13 on the
// skin's systems), after at most this many refinement steps with the update solver (which leaves
// out the gradient smoothing's change at the points that did not move, a relative 1e-5).
constexpr double kMaxUpdateResidual = 1e-10;
constexpr int kMaxUpdateRefinements = 6;

} // namespace

class HrbfFactorization {
  public:
    Vec3 shift = Vec3::Zero();
    double scale = 1.0;
    std::vector<Vec3> centres;                             ///< normalised, as factorised
    std::vector<double> valueSmoothing, gradientSmoothing; ///< per centre, normalised units
    Eigen::PartialPivLU<Eigen::MatrixXd> lu;
};

Hrbf Hrbf::fit(const std::vector<Vec3>& inCentres, const std::vector<Vec3>& inNormals,
               double duplicateToleranceMm, double smoothing, double maxSmoothingMm3,
               const std::vector<double>& smoothingFactors,
               const std::shared_ptr<const HrbfFactorization>& reuse,
               std::shared_ptr<const HrbfFactorization>* factorizationOut,
               HrbfSolveStats* statsOut) {
    if (inCentres.size() != inNormals.size())
        throw Error("HRBF fit: " + std::to_string(inCentres.size()) + " points but " +
                    std::to_string(inNormals.size()) + " normals");
    if (!smoothingFactors.empty() && smoothingFactors.size() != inCentres.size())
        throw Error("HRBF fit: " + std::to_string(inCentres.size()) + " points but " +
                    std::to_string(smoothingFactors.size()) + " smoothing factors");
    std::vector<Vec3> pts, nrm;
    std::vector<size_t> keptFrom;
    mergeDuplicates(inCentres, inNormals, duplicateToleranceMm, pts, nrm, &keptFrom);
    const size_t n = pts.size();
    if (n < 4) throw Error("HRBF fit: needs at least 4 distinct points, got " + std::to_string(n));

    // Normalise: centre on the centroid, scale by the RMS radius, so kernel values are O(1).
    Vec3 centroid = Vec3::Zero();
    for (const Vec3& p : pts)
        centroid += p;
    centroid /= double(n);
    double rms = 0.0;
    for (const Vec3& p : pts)
        rms += (p - centroid).squaredNorm();
    rms = std::sqrt(rms / double(n));
    const double ownScale = rms > 0 ? rms : 1.0;
    // In mm the fit's value at centre i is -smoothing x scale^3 x alpha_i (alpha in mm^-2). The
    // fit is defined in its own normalisation (scale ownScale): solved in another one (scale s),
    // the value's smoothing is the same in mm^3 (/ s^3) and the gradient's in mm^3 / ownScale^2
    // (/ s), and the function is the same (the kernel |x|^3 is homogeneous).
    const double smoothingMm3 =
        std::min(smoothing * ownScale * ownScale * ownScale, maxSmoothingMm3);

    Hrbf h;
    HrbfSolveStats stats;
    std::vector<double> valueSmoothing(n), gradientSmoothing(n);
    auto normalise = [&](const Vec3& shift, double scale) {
        h.shift_ = shift;
        h.scale_ = scale;
        h.centres_.resize(n);
        const double value = smoothingMm3 / (scale * scale * scale);
        const double gradient = smoothingMm3 / (ownScale * ownScale * scale);
        for (size_t i = 0; i < n; ++i) {
            h.centres_[i] = (pts[i] - shift) / scale;
            const double factor = smoothingFactors.empty() ? 1.0 : smoothingFactors[keptFrom[i]];
            valueSmoothing[i] = value * factor;
            gradientSmoothing[i] = gradient * factor;
        }
    };
    Eigen::VectorXd x;
    // Point i's coefficients are x's block blockOf[i] (4 unknowns), the polynomial's at polyAt.
    std::vector<size_t> blockOf(n);
    std::iota(blockOf.begin(), blockOf.end(), size_t(0));
    Eigen::Index polyAt = Eigen::Index(4 * n);
    std::shared_ptr<const HrbfFactorization> factorization;
    // Nearly the same points as a reused factorisation: solve in its normalisation and in its
    // slots' order, where the system differs from the factorised one only in the rows and columns
    // of the points that moved, were dropped or were added.
    if (reuse) {
        normalise(reuse->shift, reuse->scale);
        const size_t slots = reuse->centres.size();
        const SlotAssignment assigned =
            assignSlots(reuse->centres, reuse->valueSmoothing, h.centres_, valueSmoothing);
        const size_t blocks = slots + assigned.added;
        const Eigen::Index refDim = Eigen::Index(4 * slots + 4), dim = Eigen::Index(4 * blocks + 4);
        std::vector<Eigen::Index> moved;
        for (size_t b : assigned.changed)
            for (int a = 0; a < 4; ++a)
                moved.push_back(Eigen::Index(4 * b + size_t(a)));
        if (double(refDim) >= kMinUpdateUnknowns &&
            2.0 * double(moved.size()) <= kMaxUpdateRankFraction * double(dim)) {
            // The system in block order: a dropped slot keeps its old centre in the kernel's
            // rows, then its rows and columns are replaced by the identity's.
            std::vector<Vec3> blockCentres(blocks), blockNormals(blocks, Vec3::Zero());
            std::vector<double> blockValueSmoothing(blocks), blockGradientSmoothing(blocks);
            for (size_t s = 0; s < slots; ++s) {
                blockCentres[s] = reuse->centres[s];
                blockValueSmoothing[s] = reuse->valueSmoothing[s];
                blockGradientSmoothing[s] = reuse->gradientSmoothing[s];
            }
            for (size_t i = 0; i < n; ++i) {
                const size_t b = assigned.blockOfPoint[i];
                blockCentres[b] = h.centres_[i];
                blockNormals[b] = nrm[i];
                blockValueSmoothing[b] = valueSmoothing[i];
                blockGradientSmoothing[b] = gradientSmoothing[i];
            }
            FitSystem sys =
                fitSystem(blockCentres, blockNormals, blockValueSmoothing, blockGradientSmoothing);
            for (size_t s = 0; s < slots; ++s)
                if (assigned.dropped[s]) {
                    const Eigen::Index r = Eigen::Index(4 * s);
                    sys.A.middleRows(r, 4).setZero();
                    sys.A.middleCols(r, 4).setZero();
                    sys.A.block<4, 4>(r, r).setIdentity();
                }
            // The reference, extended to the added blocks by the identity: the reused LU on the
            // slots and the polynomial.
            auto solveReference = [&reuse, slots, refDim](const Eigen::MatrixXd& b) {
                const Eigen::Index s4 = Eigen::Index(4 * slots);
                Eigen::MatrixXd onSlots(refDim, b.cols());
                onSlots.topRows(s4) = b.topRows(s4);
                onSlots.bottomRows(4) = b.bottomRows(4);
                onSlots = reuse->lu.solve(onSlots);
                Eigen::MatrixXd out = b;
                out.topRows(s4) = onSlots.topRows(s4);
                out.bottomRows(4) = onSlots.bottomRows(4);
                return out;
            };
            const double rhsNorm = std::max(1.0, sys.rhs.norm());
            std::optional<LowRankUpdateSolver> update;
            if (!moved.empty()) {
                // The changed blocks' rows: the new system's minus the (extended) reference's.
                Eigen::MatrixXd changed = Eigen::MatrixXd::Zero(Eigen::Index(moved.size()), dim);
                Eigen::MatrixXd refRows(4, refDim);
                for (size_t j = 0; j < assigned.changed.size(); ++j) {
                    const size_t b = assigned.changed[j];
                    const Eigen::Index row = Eigen::Index(4 * j), col = Eigen::Index(4 * b);
                    if (b < slots) {
                        refRows.setZero();
                        writeCentreRows(reuse->centres, reuse->valueSmoothing,
                                        reuse->gradientSmoothing, b, refRows, 0);
                        changed.block(row, 0, 4, refDim - 4) = -refRows.leftCols(refDim - 4);
                        changed.block(row, dim - 4, 4, 4) = -refRows.rightCols(4);
                    } else {
                        changed.block<4, 4>(row, col) = -Eigen::Matrix4d::Identity();
                    }
                    changed.middleRows(row, 4) += sys.A.middleRows(col, 4);
                }
                update.emplace(solveReference, std::move(changed), moved);
            }
            // Only the normals changed (no update): the same matrix, the reference's solve alone.
            auto solveUpdate = [&](const Eigen::VectorXd& b) -> Eigen::VectorXd {
                if (update) return update->solve(b);
                return solveReference(b);
            };
            x = solveUpdate(sys.rhs);
            Eigen::VectorXd residual = sys.rhs - sys.A * x;
            for (int it = 0;
                 it < kMaxUpdateRefinements && residual.norm() / rhsNorm >= kMaxUpdateResidual;
                 ++it) {
                x += solveUpdate(residual);
                residual = sys.rhs - sys.A * x;
                ++stats.refinements;
            }
            if (x.allFinite() && residual.norm() / rhsNorm < kMaxUpdateResidual) {
                factorization = reuse;
                blockOf = assigned.blockOfPoint;
                polyAt = dim - 4;
                stats.droppedSlots =
                    size_t(std::count(assigned.dropped.begin(), assigned.dropped.end(), true));
                stats.addedPoints = assigned.added;
            }
        }
    }
    if (!factorization) {
        // A fresh fit: its own normalisation and a new LU.
        normalise(centroid, ownScale);
        const FitSystem sys = fitSystem(h.centres_, nrm, valueSmoothing, gradientSmoothing);
        auto fresh = std::make_shared<HrbfFactorization>();
        fresh->lu.compute(sys.A);
        x = fresh->lu.solve(sys.rhs);
        stats.factorized = true;
        const double residual = (sys.A * x - sys.rhs).norm() / std::max(1.0, sys.rhs.norm());
        if (!x.allFinite() || residual > 1e-6)
            throw Error("HRBF fit: the system is singular (residual " + std::to_string(residual) +
                        "); points may be degenerate (coplanar with opposing normals?)");
        fresh->shift = h.shift_;
        fresh->scale = h.scale_;
        fresh->centres = h.centres_;
        fresh->valueSmoothing = valueSmoothing;
        fresh->gradientSmoothing = gradientSmoothing;
        factorization = std::move(fresh);
    }
    if (statsOut) *statsOut = stats;
    // Kept only where it can be reused: small systems' LUs would hold memory for nothing.
    if (factorizationOut)
        *factorizationOut = double(4 * n + 4) >= kMinUpdateUnknowns ? factorization : nullptr;
    h.alpha_.resize(n);
    h.beta_.resize(n);
    for (size_t k = 0; k < n; ++k) {
        h.alpha_[k] = x(Eigen::Index(4 * blockOf[k]));
        h.beta_[k] = x.segment<3>(Eigen::Index(4 * blockOf[k] + 1));
    }
    h.a_ = x.segment<3>(polyAt);
    h.b_ = x(polyAt + 3);
    h.pack();
    return h;
}

Hrbf Hrbf::fromCoefficients(std::vector<Vec3> centres, std::vector<double> alpha,
                            std::vector<Vec3> beta, const Vec3& a, double b, const Vec3& shift,
                            double scale) {
    if (centres.size() != alpha.size() || centres.size() != beta.size())
        throw Error("HRBF: centres, alpha and beta differ in length");
    if (!(scale > 0) || !std::isfinite(scale)) throw Error("HRBF: scale must be positive");
    Hrbf h;
    h.centres_ = std::move(centres);
    h.alpha_ = std::move(alpha);
    h.beta_ = std::move(beta);
    h.a_ = a;
    h.b_ = b;
    h.shift_ = shift;
    h.scale_ = scale;
    h.pack();
    return h;
}

namespace {
constexpr size_t kBlock = 8; // centres per SIMD block
// x y z alpha 3alpha -3beta(x y z): the factors of 3 in the kernel are stored, not multiplied.
constexpr size_t kBlockFloats = 8 * kBlock;
constexpr size_t kBlockDouble = 4; // centres per SIMD block in double precision
constexpr size_t kBlockDoubles = 7 * kBlockDouble;
// Single precision must agree with double within this (mm) at the probes: below the fits' own
// error (0.05-0.2 mm) and 1/50 of a 0.5 mm voxel.
constexpr double kSinglePrecisionToleranceMm = 0.01;
// Where single precision reads less than this (mm), the value is computed again in double: the
// zero set, and everything within 0.04 mm of it, is the double-precision HRBF's (root finding,
// shadow rays and the fits' interpolation see no rounding noise).
constexpr double kDoublePrecisionBandMm = 0.05;

#ifdef HANDVDB_HRBF_AVX2
// The lanes of four accumulators summed in double, in registers: (sum f, sum x, sum y, sum z).
// A store and a scalar loop over the 32 lanes cost about as much as 25 centres' work.
__m256d sumLanes(__m256d f, __m256d x, __m256d y, __m256d z) {
    const __m256d fx = _mm256_hadd_pd(f, x); // f0+f1 x0+x1 f2+f3 x2+x3
    const __m256d yz = _mm256_hadd_pd(y, z);
    return _mm256_add_pd(_mm256_permute2f128_pd(fx, yz, 0x20),
                         _mm256_permute2f128_pd(fx, yz, 0x31));
}

__m256d widenedSum(__m256 v) {
    return _mm256_add_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(v)),
                         _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1)));
}

__m256d sumLanes(__m256 f, __m256 x, __m256 y, __m256 z) {
    return sumLanes(widenedSum(f), widenedSum(x), widenedSum(y), widenedSum(z));
}
#endif
} // namespace

void Hrbf::pack() {
    packed_.clear();
    packedDouble_.clear();
#ifdef HANDVDB_HRBF_AVX2
    const size_t n = centres_.size();
    if (n == 0) return;
    auto coefficient = [&](size_t k, int a) {
        switch (a) {
        case 0:
        case 1:
        case 2:
            return centres_[k][a];
        case 3:
            return alpha_[k];
        default:
            return beta_[k][a - 4];
        }
    };
    std::vector<double> packedDouble(((n + kBlockDouble - 1) / kBlockDouble) * kBlockDoubles, 0.0);
    std::vector<float> packed(((n + kBlock - 1) / kBlock) * kBlockFloats, 0.0f);
    for (size_t k = 0; k < n; ++k) {
        for (int a = 0; a < 7; ++a)
            packedDouble[(k / kBlockDouble) * kBlockDoubles + a * kBlockDouble + k % kBlockDouble] =
                coefficient(k, a);
        float* block = &packed[(k / kBlock) * kBlockFloats + k % kBlock];
        for (int a = 0; a < 4; ++a)
            block[a * kBlock] = float(coefficient(k, a));
        block[4 * kBlock] = float(3.0 * alpha_[k]);
        for (int a = 0; a < 3; ++a)
            block[(5 + a) * kBlock] = float(-3.0 * beta_[k][a]);
    }
    packedDouble_.swap(packedDouble);
    packed_.swap(packed);
    // Probe both precisions near the surface and out to 16 mm along the normals (where the
    // skin still reads the bones); large coefficients cancel badly in float.
    const size_t stride = std::max<size_t>(1, n / 64); // about 64 centres, spread over all
    for (size_t k = 0; k < n; k += stride) {
        const Vec3 c = centres_[k] * scale_ + shift_;
        Vec3 n0;
        valueAndGradientDouble(c, n0);
        const Vec3 normal = n0.norm() > 1e-9 ? Vec3(n0.normalized()) : Vec3(Vec3::UnitX());
        for (double offsetMm : {-1.0, 0.5, 4.0, 16.0}) {
            const Vec3 p = c + offsetMm * normal;
            Vec3 gd, gs;
            const double fd = valueAndGradientDouble(p, gd);
            const double fs = valueAndGradientSingle(p, gs);
            if (!(std::abs(fs - fd) <= kSinglePrecisionToleranceMm &&
                  (gs - gd).norm() <= kSinglePrecisionToleranceMm * std::max(1.0, gd.norm()))) {
                packed_.clear();
                return;
            }
        }
    }
#endif
}

double Hrbf::valueAndGradientSingle(const Vec3& p, Vec3& gradientOut) const {
#ifdef HANDVDB_HRBF_AVX2
    const Vec3 q = (p - shift_) / scale_;
    const __m256 qx = _mm256_set1_ps(float(q.x())), qy = _mm256_set1_ps(float(q.y())),
                 qz = _mm256_set1_ps(float(q.z()));
    // r = r2 / sqrt(r2) from the hardware estimate and one Newton step; r2 is kept off zero so
    // that the estimate is finite (at a centre d = 0, so every term is zero anyway).
    const __m256 tiny = _mm256_set1_ps(1e-30f), half = _mm256_set1_ps(0.5f),
                 threeHalves = _mm256_set1_ps(1.5f);
    __m256 f = _mm256_setzero_ps(), gx = f, gy = f, gz = f;
    for (size_t b = 0; b < packed_.size(); b += kBlockFloats) {
        const float* block = &packed_[b];
        const __m256 dx = _mm256_sub_ps(qx, _mm256_loadu_ps(block));
        const __m256 dy = _mm256_sub_ps(qy, _mm256_loadu_ps(block + kBlock));
        const __m256 dz = _mm256_sub_ps(qz, _mm256_loadu_ps(block + 2 * kBlock));
        const __m256 alpha = _mm256_loadu_ps(block + 3 * kBlock);
        const __m256 alpha3 = _mm256_loadu_ps(block + 4 * kBlock);
        const __m256 bx = _mm256_loadu_ps(block + 5 * kBlock); // -3 beta
        const __m256 by = _mm256_loadu_ps(block + 6 * kBlock);
        const __m256 bz = _mm256_loadu_ps(block + 7 * kBlock);
        const __m256 r2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
        const __m256 r2c = _mm256_max_ps(r2, tiny);
        __m256 invR = _mm256_rsqrt_ps(r2c);
        invR = _mm256_mul_ps(invR, _mm256_fnmadd_ps(_mm256_mul_ps(half, r2c),
                                                    _mm256_mul_ps(invR, invR), threeHalves));
        const __m256 r = _mm256_mul_ps(r2, invR);
        // bd = -3 (beta . d)
        const __m256 bd = _mm256_fmadd_ps(bz, dz, _mm256_fmadd_ps(by, dy, _mm256_mul_ps(bx, dx)));
        // f += alpha r^3 - 3 r (beta . d)
        f = _mm256_fmadd_ps(r, _mm256_fmadd_ps(alpha, r2, bd), f);
        // grad += (3 alpha r - 3 (beta . d) / r) d - 3 r beta
        const __m256 s = _mm256_fmadd_ps(alpha3, r, _mm256_mul_ps(bd, invR));
        gx = _mm256_fmadd_ps(s, dx, _mm256_fmadd_ps(r, bx, gx));
        gy = _mm256_fmadd_ps(s, dy, _mm256_fmadd_ps(r, by, gy));
        gz = _mm256_fmadd_ps(s, dz, _mm256_fmadd_ps(r, bz, gz));
    }
    alignas(32) double sums[4];
    _mm256_store_pd(sums, sumLanes(f, gx, gy, gz));
    gradientOut = a_ + Vec3(sums[1], sums[2], sums[3]);
    return (a_.dot(q) + b_ + sums[0]) * scale_;
#else
    return valueAndGradientDouble(p, gradientOut);
#endif
}

double Hrbf::valueAndGradient(const Vec3& p, Vec3& gradientOut) const {
    if (!packed_.empty()) {
        const double f = valueAndGradientSingle(p, gradientOut);
        if (std::abs(f) >= kDoublePrecisionBandMm) return f;
    }
    return valueAndGradientDouble(p, gradientOut);
}

double Hrbf::valueAndGradientDouble(const Vec3& p, Vec3& gradientOut) const {
#ifdef HANDVDB_HRBF_AVX2
    if (!packedDouble_.empty()) {
        // The float kernel's loop in double, four centres at a time; r from an exact square
        // root (a hardware estimate would need three Newton steps to reach double precision).
        const Vec3 q = (p - shift_) / scale_;
        const __m256d qx = _mm256_set1_pd(q.x()), qy = _mm256_set1_pd(q.y()),
                      qz = _mm256_set1_pd(q.z());
        const __m256d tiny = _mm256_set1_pd(1e-300), one = _mm256_set1_pd(1.0),
                      three = _mm256_set1_pd(3.0);
        __m256d f = _mm256_setzero_pd(), gx = f, gy = f, gz = f;
        for (size_t b = 0; b < packedDouble_.size(); b += kBlockDoubles) {
            const double* block = &packedDouble_[b];
            const __m256d dx = _mm256_sub_pd(qx, _mm256_loadu_pd(block));
            const __m256d dy = _mm256_sub_pd(qy, _mm256_loadu_pd(block + kBlockDouble));
            const __m256d dz = _mm256_sub_pd(qz, _mm256_loadu_pd(block + 2 * kBlockDouble));
            const __m256d alpha = _mm256_loadu_pd(block + 3 * kBlockDouble);
            const __m256d bx = _mm256_loadu_pd(block + 4 * kBlockDouble);
            const __m256d by = _mm256_loadu_pd(block + 5 * kBlockDouble);
            const __m256d bz = _mm256_loadu_pd(block + 6 * kBlockDouble);
            const __m256d r2 =
                _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx)));
            // At a centre d = 0, so every term is zero; r2 is kept off zero so 1/r is finite.
            const __m256d r = _mm256_sqrt_pd(_mm256_max_pd(r2, tiny));
            const __m256d invR = _mm256_div_pd(one, r);
            const __m256d bd =
                _mm256_fmadd_pd(bz, dz, _mm256_fmadd_pd(by, dy, _mm256_mul_pd(bx, dx)));
            f = _mm256_fmadd_pd(r, _mm256_fmsub_pd(alpha, r2, _mm256_mul_pd(three, bd)), f);
            const __m256d s = _mm256_fmsub_pd(alpha, r, _mm256_mul_pd(bd, invR));
            gx = _mm256_fmadd_pd(s, dx, _mm256_fnmadd_pd(r, bx, gx));
            gy = _mm256_fmadd_pd(s, dy, _mm256_fnmadd_pd(r, by, gy));
            gz = _mm256_fmadd_pd(s, dz, _mm256_fnmadd_pd(r, bz, gz));
        }
        alignas(32) double sums[4];
        _mm256_store_pd(sums, sumLanes(f, gx, gy, gz));
        gradientOut = a_ + 3.0 * Vec3(sums[1], sums[2], sums[3]);
        return (a_.dot(q) + b_ + sums[0]) * scale_;
    }
#endif
    return valueAndGradientReference(p, gradientOut);
}

double Hrbf::valueAndGradientReference(const Vec3& p, Vec3& gradientOut) const {
    const Vec3 q = (p - shift_) / scale_;
    double f = a_.dot(q) + b_;
    Vec3 g = a_;
    for (size_t k = 0; k < centres_.size(); ++k) {
        const Vec3 d = q - centres_[k];
        const double r = d.norm();
        const double bd = beta_[k].dot(d);
        f += alpha_[k] * r * r * r - 3.0 * r * bd;
        g += 3.0 * alpha_[k] * r * d - 3.0 * r * beta_[k];
        if (r > 0) g -= (3.0 * bd / r) * d;
    }
    // f was computed in normalised units: scale back to mm; the gradient is scale-free.
    gradientOut = g;
    return f * scale_;
}

double Hrbf::value(const Vec3& p) const {
    if (!packed_.empty()) {
        Vec3 g;
        const double f = valueAndGradientSingle(p, g); // the gradient costs little more
        if (std::abs(f) >= kDoublePrecisionBandMm) return f;
    }
    if (!packedDouble_.empty()) {
        Vec3 g;
        return valueAndGradientDouble(p, g);
    }
    const Vec3 q = (p - shift_) / scale_;
    double f = a_.dot(q) + b_;
    for (size_t k = 0; k < centres_.size(); ++k) {
        const Vec3 d = q - centres_[k];
        const double r = d.norm();
        f += alpha_[k] * r * r * r - 3.0 * r * beta_[k].dot(d);
    }
    return f * scale_;
}

Vec3 Hrbf::gradient(const Vec3& p) const {
    Vec3 g;
    valueAndGradient(p, g);
    return g;
}

std::vector<Vec3> Hrbf::centres() const {
    std::vector<Vec3> out(centres_.size());
    for (size_t k = 0; k < centres_.size(); ++k)
        out[k] = centres_[k] * scale_ + shift_;
    return out;
}

std::vector<double> hrbfSurfaceDistances(const Hrbf& hrbf, const std::vector<Vec3>& points) {
    std::vector<double> dist(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
        Vec3 p = points[i];
        for (int it = 0; it < 10; ++it) {
            Vec3 g;
            const double f = hrbf.valueAndGradient(p, g);
            const double g2 = g.squaredNorm();
            if (g2 < 1e-12) break;
            Vec3 step = f * g / g2;
            // Newton may overshoot where the field is far from linear; keep steps short.
            const double len = step.norm();
            if (len > 2.0) step *= 2.0 / len;
            p -= step;
            if (len < 1e-7) break;
        }
        dist[i] = (p - points[i]).norm();
    }
    return dist;
}

std::vector<size_t> farthestPointSubset(const std::vector<Vec3>& points, size_t count) {
    std::vector<size_t> chosen;
    if (points.empty() || count == 0) return chosen;
    count = std::min(count, points.size());
    Vec3 centroid = Vec3::Zero();
    for (const Vec3& p : points)
        centroid += p;
    centroid /= double(points.size());
    std::vector<double> d2(points.size());
    size_t first = 0;
    for (size_t i = 0; i < points.size(); ++i)
        if ((points[i] - centroid).squaredNorm() > (points[first] - centroid).squaredNorm())
            first = i;
    chosen.push_back(first);
    for (size_t i = 0; i < points.size(); ++i)
        d2[i] = (points[i] - points[first]).squaredNorm();
    while (chosen.size() < count) {
        const size_t next = size_t(std::max_element(d2.begin(), d2.end()) - d2.begin());
        if (d2[next] <= 0) break;
        chosen.push_back(next);
        for (size_t i = 0; i < points.size(); ++i)
            d2[i] = std::min(d2[i], (points[i] - points[next]).squaredNorm());
    }
    return chosen;
}

namespace {

HrbfFitStats statsFromDistances(std::vector<double> d, size_t centres) {
    HrbfFitStats s;
    s.centres = centres;
    s.vertices = d.size();
    if (d.empty()) return s;
    s.meanErrorMm = std::accumulate(d.begin(), d.end(), 0.0) / double(d.size());
    std::sort(d.begin(), d.end());
    s.p95ErrorMm = d[std::min(d.size() - 1, size_t(0.95 * double(d.size())))];
    s.maxErrorMm = d.back();
    return s;
}

} // namespace

Hrbf fitHrbfToSurface(const std::vector<Vec3>& vertices, const std::vector<Vec3>& normals,
                      const HrbfSurfaceFitOptions& options, HrbfFitStats* statsOut) {
    std::vector<Vec3> pts, nrm;
    mergeDuplicates(vertices, normals, options.duplicateToleranceMm, pts, nrm);
    if (pts.size() < 4)
        throw Error("HRBF fit: a bone needs at least 4 distinct vertices, got " +
                    std::to_string(pts.size()));
    Aabb box;
    for (const Vec3& p : pts)
        box.expand(p);
    // Centres added in one round keep apart so that one bad region does not take the whole round.
    const double roundSpacing = box.extent().norm() / 40.0;

    std::vector<size_t> selected = farthestPointSubset(pts, options.initialCentres);
    std::vector<char> isSelected(pts.size(), 0);
    for (size_t i : selected)
        isSelected[i] = 1;
    Hrbf hrbf;
    while (true) {
        std::vector<Vec3> c, n;
        for (size_t i : selected) {
            c.push_back(pts[i]);
            n.push_back(nrm[i]);
        }
        hrbf = Hrbf::fit(c, n, options.duplicateToleranceMm, options.smoothing);
        // First-order distance |f| / |grad f| is enough to rank vertices.
        std::vector<double> err(pts.size());
        for (size_t i = 0; i < pts.size(); ++i) {
            Vec3 g;
            const double f = hrbf.valueAndGradient(pts[i], g);
            err[i] = std::abs(f) / std::max(g.norm(), 1e-6);
        }
        const HrbfFitStats approx = statsFromDistances(err, selected.size());
        if ((approx.meanErrorMm <= options.targetMeanErrorMm &&
             approx.p95ErrorMm <= options.targetP95ErrorMm) ||
            selected.size() >= std::min(options.maxCentres, pts.size()))
            break;
        std::vector<size_t> order(pts.size());
        std::iota(order.begin(), order.end(), size_t(0));
        std::stable_sort(order.begin(), order.end(),
                         [&](size_t a, size_t b) { return err[a] > err[b]; });
        std::vector<size_t> added;
        const size_t room = std::min(options.centresPerRound, options.maxCentres - selected.size());
        for (size_t i : order) {
            if (added.size() >= room) break;
            if (isSelected[i]) continue;
            bool tooClose = false;
            for (size_t j : added)
                if ((pts[i] - pts[j]).norm() < roundSpacing) tooClose = true;
            if (tooClose) continue;
            added.push_back(i);
        }
        if (added.empty()) break;
        for (size_t i : added) {
            isSelected[i] = 1;
            selected.push_back(i);
        }
    }
    if (statsOut) *statsOut = statsFromDistances(hrbfSurfaceDistances(hrbf, pts), hrbf.size());
    return hrbf;
}

} // namespace handvdb

#pragma once
/// @file Hrbf.h
/// @brief Hermite radial basis function (Vaillant et al. 2013; Macedo et al. 2011) with the kernel
/// phi(x) = |x|^3 and a linear polynomial:
///
///     f(p) = sum_k ( alpha_k phi(p - c_k) - beta_k . grad phi(p - c_k) ) + a . p + b
///
/// fitted so that f(c_k) = 0 and grad f(c_k) = n_k (unit outward normals). Hence f < 0 inside,
/// f > 0 outside, |grad f| = 1 on the centres, so f is close to a signed distance (in the units of
/// the points, mm here) near the surface. The 4N+4 system is symmetric indefinite and solved by
/// LU with partial pivoting. Points are centred and scaled internally for conditioning.
///
/// Evaluation runs in single precision, eight centres at a time (AVX2), when that is accurate
/// (within 0.01 mm; within 0.05 mm of the surface it switches to double, so the zero set is exact):
/// after a fit (or loading coefficients) both precisions are compared at probe points around the
/// centres, and an HRBF whose coefficients are too large for float (ill-conditioned fits, e.g.
/// an open-ended forearm bone, or skin regions that interpolate many points) evaluates in double
/// precision, four centres at a time (AVX2). Without AVX2 both are a scalar double loop.

#include "core/Types.h"

#include <limits>
#include <memory>
#include <vector>

namespace handvdb {

/// @brief One fit's LU factorisation, with the normalised centres and smoothing it was made for:
/// a later fit of nearly the same points (a few moved, added or dropped) is solved with it by a
/// low-rank update (Hrbf::fit's `reuse`) instead of a new factorisation.
class HrbfFactorization;

/// What Hrbf::fit did with its system.
struct HrbfSolveStats {
    bool factorized = false; ///< a new LU (false: solved with the reused factorisation)
    int refinements = 0;     ///< refinement steps after the update solve
    size_t droppedSlots = 0; ///< the reused factorisation's centres this fit no longer has
    size_t addedPoints = 0;  ///< points the reused factorisation did not have
};

class Hrbf {
  public:
    Hrbf() = default;

    /// @brief Fits centres (mm) with outward unit normals. Points closer than
    /// duplicateToleranceMm to an earlier point are merged (their normals averaged) so the system
    /// stays regular. Throws handvdb::Error when fewer than 4 distinct points remain or the system
    /// is singular. `smoothing` >= 0 (in units of the normalised system, ~1e-4..1e-2) lets the
    /// surface approximate instead of interpolate (values and normals), for noisy scans.
    /// The system is normalised by the points' RMS radius s, so `smoothing` acts on the fit in
    /// millimetres as smoothing x s^3 mm^3 (the kernel |x|^3): the same value smooths a point set
    /// 100 mm across a thousand times more than one 10 mm across. maxSmoothingMm3 caps that.
    /// smoothingFactors (empty, or one per centre) scales the smoothing point by point: 0
    /// interpolates that point exactly, 1 smooths it fully; a merged point keeps the first's.
    ///
    /// reuse (optional): an earlier fit's factorisation (factorizationOut). This fit is then solved
    /// in that fit's normalisation and in its points' order ("slots"): a point equal to one of
    /// them (with the same smoothing) takes its slot, the other points take the free slots in
    /// order or are added after them, and slots left free are dropped (identity rows, zero
    /// coefficients). The system then differs from the factorised one only in the rows and
    /// columns of the points that moved, were added or dropped (or changed smoothing); on systems
    /// of 2,000 unknowns and more, while their rank (8 per point) is below a tenth of the system,
    /// it is solved by the Woodbury identity on the reused LU (O(N^2 k) instead of O(N^3)),
    /// accepted when the relative residual is below 1e-10 (six refinement steps at most),
    /// otherwise by a new LU as without it. The fitted function is the same either way up to
    /// rounding: the kernel is homogeneous, so the normalisation does not change it.
    /// factorizationOut (optional): the factorisation to reuse next time (the reused one, or the
    /// new LU; none below 2,000 unknowns, where a new LU is as cheap).
    static Hrbf fit(const std::vector<Vec3>& centres, const std::vector<Vec3>& normals,
                    double duplicateToleranceMm = 1e-6, double smoothing = 0.0,
                    double maxSmoothingMm3 = std::numeric_limits<double>::infinity(),
                    const std::vector<double>& smoothingFactors = {},
                    const std::shared_ptr<const HrbfFactorization>& reuse = {},
                    std::shared_ptr<const HrbfFactorization>* factorizationOut = nullptr,
                    HrbfSolveStats* statsOut = nullptr);

    /// Builds an HRBF from stored coefficients (as written by the rig file).
    static Hrbf fromCoefficients(std::vector<Vec3> centres, std::vector<double> alpha,
                                 std::vector<Vec3> beta, const Vec3& a, double b, const Vec3& shift,
                                 double scale);

    double value(const Vec3& p) const;
    Vec3 gradient(const Vec3& p) const;
    /// Value and gradient together (one pass over the centres).
    double valueAndGradient(const Vec3& p, Vec3& gradientOut) const;

    /// True when value() and valueAndGradient() use the single-precision kernel.
    bool singlePrecision() const { return !packed_.empty(); }
    /// Double precision whatever singlePrecision() says (the fits, the zero set, and HRBFs whose
    /// coefficients are too large for float). AVX2, four centres at a time, when built for it.
    double valueAndGradientDouble(const Vec3& p, Vec3& gradientOut) const;
    /// The plain scalar double-precision loop, one centre at a time: the reference the vector
    /// kernels are tested and benchmarked against.
    double valueAndGradientReference(const Vec3& p, Vec3& gradientOut) const;

    size_t size() const { return centres_.size(); }
    bool empty() const { return centres_.empty(); }

    /// Centres in the caller's coordinates (mm).
    std::vector<Vec3> centres() const;

    // Coefficients in normalised coordinates q = (p - shift) / scale, for storage.
    const std::vector<Vec3>& normalisedCentres() const { return centres_; }
    const std::vector<double>& alpha() const { return alpha_; }
    const std::vector<Vec3>& beta() const { return beta_; }
    const Vec3& linear() const { return a_; }
    double constant() const { return b_; }
    const Vec3& shift() const { return shift_; }
    double scale() const { return scale_; }

  private:
    std::vector<Vec3> centres_; // normalised
    std::vector<double> alpha_;
    std::vector<Vec3> beta_;
    Vec3 a_ = Vec3::Zero();
    double b_ = 0.0;
    Vec3 shift_ = Vec3::Zero();
    double scale_ = 1.0;

    // The coefficients in blocks of 8 (float) or 4 (double) centres, structure of arrays:
    // double x[] y[] z[] alpha[] beta x[] y[] z[]; float x[] y[] z[] alpha[] 3 alpha[] and -3 beta
    // x[] y[] z[] (the kernel's factors stored, not multiplied). Padding centres are all zero.
    // packed_ empty: float is not accurate enough for this HRBF, evaluate in double.
    std::vector<float> packed_;
    std::vector<double> packedDouble_;
    void pack();
    double valueAndGradientSingle(const Vec3& p, Vec3& gradientOut) const;
};

/// @brief Options for fitting an HRBF to a dense surface by greedy centre selection (Carr et al.
/// 2001): start from a farthest-point (Poisson-disk-like) subset, then repeatedly add the worst
/// fitting vertices until the targets hold or maxCentres is reached.
struct HrbfSurfaceFitOptions {
    size_t initialCentres = 80;
    size_t maxCentres = 300;
    size_t centresPerRound = 44;
    double targetMeanErrorMm = 0.05;
    double targetP95ErrorMm = 0.2;
    double duplicateToleranceMm = 1e-3;
    double smoothing = 0.0; ///< see Hrbf::fit
};

/// @brief How well an HRBF surface matches the input vertices: distance (mm) from each vertex to
/// the zero set, found by Newton projection along the gradient.
struct HrbfFitStats {
    size_t centres = 0;
    size_t vertices = 0;
    double meanErrorMm = 0, p95ErrorMm = 0, maxErrorMm = 0;
};

/// @brief Distance from each point to the HRBF's zero set (mm), by Newton steps along the gradient.
std::vector<double> hrbfSurfaceDistances(const Hrbf& hrbf, const std::vector<Vec3>& points);

/// @brief Fits an HRBF to a surface given as vertices with outward normals (mm, any frame: the
/// HRBF lives in the same frame). Duplicate vertices are merged first.
Hrbf fitHrbfToSurface(const std::vector<Vec3>& vertices, const std::vector<Vec3>& normals,
                      const HrbfSurfaceFitOptions& options, HrbfFitStats* statsOut = nullptr);

/// @brief Indices of a farthest-point subset of `points` of the given size (deterministic: starts
/// at the point farthest from the centroid). A Poisson-disk-like, evenly spread selection.
std::vector<size_t> farthestPointSubset(const std::vector<Vec3>& points, size_t count);

} // namespace handvdb

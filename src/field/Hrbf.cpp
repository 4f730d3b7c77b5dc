#include "field/Hrbf.h"

#include "core/Error.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace handvdb {

namespace {

// Merges points closer than tol to an earlier kept point; normals of merged points are averaged.
void mergeDuplicates(const std::vector<Vec3>& points, const std::vector<Vec3>& normals, double tol,
                     std::vector<Vec3>& keptPoints, std::vector<Vec3>& keptNormals) {
    keptPoints.clear();
    keptNormals.clear();
    const double tol2 = tol * tol;
    for (size_t i = 0; i < points.size(); ++i) {
        size_t k = 0;
        for (; k < keptPoints.size(); ++k)
            if ((keptPoints[k] - points[i]).squaredNorm() <= tol2) break;
        if (k == keptPoints.size()) {
            keptPoints.push_back(points[i]);
            keptNormals.push_back(normals[i]);
        } else {
            keptNormals[k] += normals[i];
        }
    }
    for (Vec3& n : keptNormals) {
        const double len = n.norm();
        n = len > 1e-12 ? Vec3(n / len) : Vec3(Vec3::UnitZ());
    }
}

} // namespace

Hrbf Hrbf::fit(const std::vector<Vec3>& inCentres, const std::vector<Vec3>& inNormals,
               double duplicateToleranceMm, double smoothing) {
    if (inCentres.size() != inNormals.size())
        throw Error("HRBF fit: " + std::to_string(inCentres.size()) + " points but " +
                    std::to_string(inNormals.size()) + " normals");
    std::vector<Vec3> pts, nrm;
    mergeDuplicates(inCentres, inNormals, duplicateToleranceMm, pts, nrm);
    const size_t n = pts.size();
    if (n < 4)
        throw Error("HRBF fit: needs at least 4 distinct points, got " + std::to_string(n));

    Hrbf h;
    // Normalise: centre on the centroid, scale by the RMS radius, so kernel values are O(1).
    Vec3 centroid = Vec3::Zero();
    for (const Vec3& p : pts) centroid += p;
    centroid /= double(n);
    double rms = 0.0;
    for (const Vec3& p : pts) rms += (p - centroid).squaredNorm();
    rms = std::sqrt(rms / double(n));
    h.shift_ = centroid;
    h.scale_ = rms > 0 ? rms : 1.0;
    h.centres_.resize(n);
    for (size_t i = 0; i < n; ++i) h.centres_[i] = (pts[i] - centroid) / h.scale_;

    const Eigen::Index dim = Eigen::Index(4 * n + 4);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(dim);
    for (size_t i = 0; i < n; ++i) {
        const Eigen::Index ri = Eigen::Index(4 * i);
        for (size_t k = 0; k < n; ++k) {
            const Eigen::Index ck = Eigen::Index(4 * k);
            const Vec3 d = h.centres_[i] - h.centres_[k];
            const double r = d.norm();
            const Vec3 gradPhi = 3.0 * r * d;
            Mat3 hess = Mat3::Zero();
            if (r > 0) hess = 3.0 * (r * Mat3::Identity() + d * d.transpose() / r);
            A(ri, ck) = r * r * r;
            A.block<1, 3>(ri, ck + 1) = -gradPhi.transpose();
            A.block<3, 1>(ri + 1, ck) = gradPhi;
            A.block<3, 3>(ri + 1, ck + 1) = -hess;
        }
        const Eigen::Index cp = Eigen::Index(4 * n);
        A.block<1, 3>(ri, cp) = h.centres_[i].transpose();
        A(ri, cp + 3) = 1.0;
        A.block<3, 3>(ri + 1, cp) = Mat3::Identity();
        // Symmetric counterpart: orthogonality of the coefficients to the polynomial space.
        A.block<3, 1>(cp, ri) = h.centres_[i];
        A.block<3, 3>(cp, ri + 1) = Mat3::Identity();
        A(cp + 3, ri) = 1.0;
        rhs.segment<3>(ri + 1) = nrm[i];
        // Regularisation (Carr et al. 2001): the surface may pass near, not through, noisy
        // points and normals, which keeps it free of wrinkles between centres.
        A(ri, ri) += smoothing;
        for (int a = 1; a <= 3; ++a) A(ri + a, ri + a) -= smoothing;
    }
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
    const Eigen::VectorXd x = lu.solve(rhs);
    const double residual = (A * x - rhs).norm() / std::max(1.0, rhs.norm());
    if (!x.allFinite() || residual > 1e-6)
        throw Error("HRBF fit: the system is singular (residual " + std::to_string(residual) +
                    "); points may be degenerate (coplanar with opposing normals?)");
    h.alpha_.resize(n);
    h.beta_.resize(n);
    for (size_t k = 0; k < n; ++k) {
        h.alpha_[k] = x(Eigen::Index(4 * k));
        h.beta_[k] = x.segment<3>(Eigen::Index(4 * k + 1));
    }
    h.a_ = x.segment<3>(Eigen::Index(4 * n));
    h.b_ = x(Eigen::Index(4 * n + 3));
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
    return h;
}

double Hrbf::valueAndGradient(const Vec3& p, Vec3& gradientOut) const {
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
    for (size_t k = 0; k < centres_.size(); ++k) out[k] = centres_[k] * scale_ + shift_;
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
    for (const Vec3& p : points) centroid += p;
    centroid /= double(points.size());
    std::vector<double> d2(points.size());
    size_t first = 0;
    for (size_t i = 0; i < points.size(); ++i)
        if ((points[i] - centroid).squaredNorm() > (points[first] - centroid).squaredNorm())
            first = i;
    chosen.push_back(first);
    for (size_t i = 0; i < points.size(); ++i) d2[i] = (points[i] - points[first]).squaredNorm();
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
    for (const Vec3& p : pts) box.expand(p);
    // Centres added in one round keep apart so that one bad region does not take the whole round.
    const double roundSpacing = box.extent().norm() / 40.0;

    std::vector<size_t> selected = farthestPointSubset(pts, options.initialCentres);
    std::vector<char> isSelected(pts.size(), 0);
    for (size_t i : selected) isSelected[i] = 1;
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

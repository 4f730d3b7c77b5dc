#include "render/FieldRayMarch.h"

#include <cmath>
#include <limits>

namespace handvdb {

bool clipRayToBox(const Aabb& box, const Vec3& origin, const Vec3& dir, double& t0, double& t1) {
    if (box.empty()) return false;
    t0 = -std::numeric_limits<double>::infinity();
    t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        if (dir[a] == 0.0) {
            if (origin[a] < box.lo[a] || origin[a] > box.hi[a]) return false;
            continue;
        }
        const double inv = 1.0 / dir[a];
        double ta = (box.lo[a] - origin[a]) * inv;
        double tb = (box.hi[a] - origin[a]) * inv;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 <= t1;
}

namespace {

/// Root of f in [a, b] with f(a) > 0 >= f(b): regula falsi with the Illinois fix, every third
/// step a bisection so that the bracket always shrinks geometrically.
template <class F>
double refineRoot(const F& f, double a, double fa, double b, double fb, double tolerance) {
    int side = 0;
    for (int iter = 0; iter < 100 && (b - a) > tolerance; ++iter) {
        double x;
        if (iter % 3 == 2 || !(fa - fb > 0.0)) {
            x = 0.5 * (a + b);
        } else {
            x = b - fb * (b - a) / (fb - fa);
            const double w = b - a;
            // Keep the trial strictly inside; a trial near an end is nudged by the tolerance so
            // that the bracket closes from that side.
            x = std::min(std::max(x, a + std::min(0.5 * tolerance, 0.25 * w)),
                         b - std::min(0.5 * tolerance, 0.25 * w));
        }
        const double fx = f(x);
        if (fx > 0.0) {
            a = x;
            fa = fx;
            if (side == -1) fb *= 0.5;
            side = -1;
        } else {
            b = x;
            fb = fx;
            if (side == 1) fa *= 0.5;
            side = 1;
        }
    }
    return 0.5 * (a + b);
}

} // namespace

std::optional<double> firstFieldCrossing(const FieldPrimitive& prim, const Vec3& origin,
                                         const Vec3& dir, double tMin, double tMax,
                                         const FieldMarchOptions& options,
                                         const OrganField* unionField) {
    double b0, b1;
    if (!clipRayToBox(prim.bounds(), origin, dir, b0, b1)) return std::nullopt;
    double t = std::max(tMin, b0);
    const double tEnd = std::min(tMax, b1);
    if (!(t <= tEnd)) return std::nullopt;
    // A blended organ's surface is the smooth union's, which no single primitive has. Near this
    // primitive (within the blend radius k) march the union; farther away the primitive's own
    // value less k/4 (the most the blend can add) keeps the steps long.
    const bool blended = unionField && unionField->blendRadiusMm() > 0;
    const double k = blended ? unionField->blendRadiusMm() : 0.0;
    const auto f = [&](double s) {
        const Vec3 x = origin + s * dir;
        const double own = prim.value(x);
        if (!blended) return own;
        return own > k ? own - 0.25 * k : unionField->value(x);
    };
    double ft = f(t);
    while (t < tEnd) {
        const double step = std::min(std::max(options.stepFraction * std::abs(ft), options.minStep),
                                     options.maxStep);
        const double tn = std::min(t + step, tEnd);
        const double fn = f(tn);
        if (ft > 0.0 && fn <= 0.0) {
            const double root = refineRoot(f, t, ft, tn, fn, options.tolerance);
            // Not inside another primitive (with blending: really on the union's surface, not at
            // the edge of this primitive's zone). An organ of one primitive (the skin) has no
            // other: there the check would only read the function's noise and small steps at the
            // root (the skin's regions switch between single and double precision, Hrbf), which
            // rejected roots and left holes all over the skin's image.
            const bool alone = unionField && unionField->primitives().size() == 1 &&
                               unionField->primitives().front().get() == &prim;
            if (!unionField || alone ||
                unionField->value(origin + root * dir) >=
                    -options.unionTolerance * (blended ? 10 : 1))
                return root;
        }
        t = tn;
        ft = fn;
    }
    return std::nullopt;
}

std::optional<double> firstFieldCrossing(const OrganField& field, const Vec3& origin,
                                         const Vec3& dir, double tMin, double tMax,
                                         const FieldMarchOptions& options) {
    std::optional<double> best;
    for (const auto& prim : field.primitives()) {
        const double limit = best ? *best : tMax;
        if (auto t = firstFieldCrossing(*prim, origin, dir, tMin, limit, options, &field))
            if (!best || *t < *best) best = t;
    }
    return best;
}

} // namespace handvdb

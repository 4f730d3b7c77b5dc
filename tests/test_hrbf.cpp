#include "TestUtil.h"

#include "core/Error.h"
#include "field/Hrbf.h"
#include "io/SkeletonObj.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

using namespace handvdb;

namespace {

// Fibonacci points on an ellipsoid with semi-axes (ax, ay, az) and their outward unit normals.
void ellipsoidPoints(const Vec3& axes, int count, std::vector<Vec3>& p, std::vector<Vec3>& n) {
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < count; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / count;
        const double r = std::sqrt(1.0 - z * z);
        const Vec3 u(r * std::cos(golden * i), r * std::sin(golden * i), z);
        p.push_back(u.cwiseProduct(axes));
        n.push_back(u.cwiseQuotient(axes).normalized());
    }
}

} // namespace

TEST(Hrbf, InterpolatesValuesAndNormalsAtCentres) {
    std::vector<Vec3> p, n;
    ellipsoidPoints(Vec3(20, 10, 6), 120, p, n);
    const Hrbf h = Hrbf::fit(p, n);
    ASSERT_EQ(h.size(), 120u);
    for (size_t i = 0; i < p.size(); ++i) {
        Vec3 g;
        EXPECT_NEAR(h.valueAndGradient(p[i], g), 0.0, 1e-7);
        EXPECT_NEAR((g - n[i]).norm(), 0.0, 1e-6);
    }
}

// Smoothing is given in the solver's normalised units, so in mm it grows with the cube of the
// point set's size; maxSmoothingMm3 caps it (the skin's wrist region, docs/skin.md).
TEST(Hrbf, SmoothingCapBoundsTheSmoothingOfLargePointSets) {
    // The same noisy sphere at two sizes: radial noise of 3 % of the radius.
    auto meanMissMm = [](double radius, double maxSmoothingMm3) {
        std::vector<Vec3> p, n;
        ellipsoidPoints(Vec3::Constant(radius), 300, p, n);
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> noise(-0.03, 0.03);
        for (Vec3& x : p)
            x *= 1.0 + noise(rng);
        const Hrbf h = Hrbf::fit(p, n, 1e-6, 0.01, maxSmoothingMm3);
        double sum = 0;
        for (const double d : hrbfSurfaceDistances(h, p))
            sum += d;
        return sum / double(p.size());
    };
    const double inf = std::numeric_limits<double>::infinity();
    // Uncapped, the miss scales with the size: the normalised problems are the same.
    const double small = meanMissMm(8.0, inf), large = meanMissMm(80.0, inf);
    EXPECT_GT(small, 0.0);
    EXPECT_NEAR(large / small, 10.0, 0.5);
    // A cap above the small sphere's 0.01 x 8^3 ~ 5 mm^3 leaves it alone ...
    EXPECT_DOUBLE_EQ(meanMissMm(8.0, 50.0), small);
    // ... and brings the large one's miss down to a fraction of the uncapped one's.
    const double capped = meanMissMm(80.0, 50.0);
    EXPECT_LT(capped, 0.5 * large) << "uncapped " << large << " mm, capped " << capped << " mm";
}

// Per-point smoothing factors: a point with factor 0 is interpolated exactly while the others
// are approximated (the skin interpolates its neighbours' points, docs/skin.md).
TEST(Hrbf, SmoothingFactorZeroInterpolatesThatPoint) {
    std::vector<Vec3> p, n;
    ellipsoidPoints(Vec3(20, 10, 6), 150, p, n);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> noise(-0.5, 0.5);
    for (Vec3& x : p)
        x += Vec3(noise(rng), noise(rng), noise(rng));
    std::vector<double> factors(p.size(), 1.0);
    for (size_t i = 0; i < p.size(); i += 3)
        factors[i] = 0.0;
    const Hrbf smoothed = Hrbf::fit(p, n, 1e-6, 0.01);
    const Hrbf mixed =
        Hrbf::fit(p, n, 1e-6, 0.01, std::numeric_limits<double>::infinity(), factors);
    double missSmoothed = 0, missFree = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        if (factors[i] == 0.0) {
            EXPECT_NEAR(mixed.value(p[i]), 0.0, 1e-6) << "point " << i;
            missSmoothed += std::abs(smoothed.value(p[i]));
        } else {
            missFree += std::abs(mixed.value(p[i]));
        }
    }
    // The smoothing did move the surface off these points, and still moves it off the others.
    EXPECT_GT(missSmoothed / 50.0, 0.05);
    EXPECT_GT(missFree / 100.0, 0.05);
    EXPECT_THROW(Hrbf::fit(p, n, 1e-6, 0.01, 1.0, {1.0, 0.0}), Error);
}

TEST(Hrbf, ReproducesSphere) {
    std::vector<Vec3> p, n;
    const double radius = 10.0;
    ellipsoidPoints(Vec3::Constant(radius), 200, p, n);
    const Hrbf h = Hrbf::fit(p, n);
    // Away from the centres, the zero set stays on the sphere and the sign is right.
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    for (int i = 0; i < 200; ++i) {
        const Vec3 u = Vec3(g(rng), g(rng), g(rng)).normalized();
        const double d = hrbfSurfaceDistances(h, {u * radius})[0];
        EXPECT_LT(d, 0.01) << "sphere point off the surface";
        EXPECT_LT(h.value(u * (radius - 1.0)), 0.0);
        EXPECT_GT(h.value(u * (radius + 1.0)), 0.0);
        // Near the surface the value is close to the signed distance.
        EXPECT_NEAR(h.value(u * (radius + 0.5)), 0.5, 0.05);
    }
    EXPECT_LT(h.value(Vec3::Zero()), 0.0);
}

TEST(Hrbf, ReproducesEllipsoid) {
    const Vec3 axes(25, 9, 6);
    std::vector<Vec3> p, n;
    ellipsoidPoints(axes, 400, p, n);
    HrbfFitStats stats;
    HrbfSurfaceFitOptions opt;
    opt.maxCentres = 200;
    opt.targetMeanErrorMm = 0.002;
    opt.targetP95ErrorMm = 0.005;
    const Hrbf h = fitHrbfToSurface(p, n, opt, &stats);
    EXPECT_LE(h.size(), 200u);
    // Test points of the analytic ellipsoid not used as centres.
    std::vector<Vec3> q, qn;
    ellipsoidPoints(axes, 997, q, qn);
    const std::vector<double> d = hrbfSurfaceDistances(h, q);
    double maxErr = 0;
    for (size_t i = 0; i < q.size(); ++i) {
        maxErr = std::max(maxErr, d[i]);
        // Sign agrees with the analytic implicit 0.5 mm off the surface.
        EXPECT_LT(h.value(q[i] - 0.5 * qn[i]), 0.0);
        EXPECT_GT(h.value(q[i] + 0.5 * qn[i]), 0.0);
    }
    EXPECT_LT(maxErr, 0.05) << "ellipsoid reproduced within 0.05 mm";
}

TEST(Hrbf, StaysSolvableWithDuplicateAndNearDuplicatePoints) {
    std::vector<Vec3> p, n;
    ellipsoidPoints(Vec3(10, 8, 6), 60, p, n);
    // Exact duplicates and points 1e-9 mm apart would make the matrix singular.
    for (int i = 0; i < 10; ++i) {
        p.push_back(p[i]);
        n.push_back(n[i]);
        p.push_back(p[i] + Vec3(1e-9, 0, 0));
        n.push_back(n[i]);
    }
    Hrbf h;
    ASSERT_NO_THROW(h = Hrbf::fit(p, n));
    EXPECT_EQ(h.size(), 60u);
    for (int i = 0; i < 60; ++i)
        EXPECT_NEAR(h.value(p[i]), 0.0, 1e-7);
}

TEST(Hrbf, RefusesTooFewPoints) {
    EXPECT_THROW(Hrbf::fit({Vec3(0, 0, 0), Vec3(1, 0, 0)}, {Vec3(1, 0, 0), Vec3(1, 0, 0)}), Error);
    EXPECT_THROW(Hrbf::fit({Vec3(0, 0, 0)}, {}), Error);
}

TEST(Hrbf, CoefficientRoundTrip) {
    std::vector<Vec3> p, n;
    ellipsoidPoints(Vec3(7, 8, 9), 50, p, n);
    const Hrbf h = Hrbf::fit(p, n);
    const Hrbf r = Hrbf::fromCoefficients(h.normalisedCentres(), h.alpha(), h.beta(), h.linear(),
                                          h.constant(), h.shift(), h.scale());
    for (const Vec3& x : {Vec3(1, 2, 3), Vec3(-8, 0, 2), Vec3(20, 20, 20)})
        EXPECT_DOUBLE_EQ(h.value(x), r.value(x));
}

TEST(Hrbf, FarthestPointSubsetIsSpread) {
    std::vector<Vec3> p, n;
    ellipsoidPoints(Vec3::Constant(10), 1000, p, n);
    const auto idx = farthestPointSubset(p, 50);
    ASSERT_EQ(idx.size(), 50u);
    double minGap = 1e9;
    for (size_t a = 0; a < idx.size(); ++a)
        for (size_t b = a + 1; b < idx.size(); ++b)
            minGap = std::min(minGap, (p[idx[a]] - p[idx[b]]).norm());
    // 50 evenly spread points on a sphere of radius 10 are ~5 mm apart.
    EXPECT_GT(minGap, 3.0);
}

TEST(HrbfMyoHand, EveryHandBoneWithinTargets) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    const auto bones = readSkeletonObj(dir + "/bones.obj");
    ASSERT_EQ(bones.size(), 29u);
    for (const NamedMesh& bone : bones) {
        if (bone.name == "radius" || bone.name == "ulna") continue; // coarse forearm meshes
        HrbfFitStats s;
        fitHrbfToSurface(bone.mesh.vertices, bone.mesh.normals, HrbfSurfaceFitOptions{}, &s);
        EXPECT_LE(s.centres, 300u) << bone.name;
        EXPECT_LT(s.meanErrorMm, 0.15) << bone.name;
        EXPECT_LT(s.p95ErrorMm, 0.5) << bone.name;
        std::printf("%-10s vertices %5zu centres %3zu mean %.3f p95 %.3f max %.3f mm\n",
                    bone.name.c_str(), s.vertices, s.centres, s.meanErrorMm, s.p95ErrorMm,
                    s.maxErrorMm);
    }
}

TEST(Hrbf, SinglePrecisionAgreesWithDoubleAndIsExactNearTheSurface) {
    std::vector<Vec3> p, n;
    ellipsoidPoints(Vec3(20, 8, 6), 200, p, n);
    const Hrbf h = Hrbf::fit(p, n);
#if defined(__AVX2__) && defined(__FMA__)
    EXPECT_TRUE(h.singlePrecision()); // a well-conditioned fit: float is accurate enough
#endif
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    size_t nearSurface = 0;
    for (int i = 0; i < 20000; ++i) {
        // Points up to 20 mm from the ellipsoid, through its inside.
        const Vec3 x(u(rng) * 40, u(rng) * 28, u(rng) * 26);
        Vec3 g, gd;
        const double f = h.valueAndGradient(x, g);
        const double fd = h.valueAndGradientDouble(x, gd);
        ASSERT_NEAR(f, fd, 0.01) << x.transpose();
        ASSERT_NEAR((g - gd).norm(), 0.0, 0.01 * std::max(1.0, gd.norm()));
        EXPECT_EQ(h.value(x), f);
        if (std::abs(fd) < 0.04) {
            ++nearSurface;
            EXPECT_EQ(f, fd); // the zero set and its surroundings are the double-precision HRBF's
            EXPECT_EQ(g, gd);
        }
    }
    EXPECT_GT(nearSurface, 0u);
}

TEST(Hrbf, VectorDoubleKernelMatchesTheScalarLoop) {
    // Both are double precision and differ only in the order of the sums: they must agree to
    // rounding, on a well-conditioned fit and on one with large, cancelling coefficients, at
    // centres (r = 0), near them, and far away. Sizes not a multiple of 4 exercise the padding.
    std::vector<Vec3> p, n;
    ellipsoidPoints(Vec3(20, 8, 6), 203, p, n);
    std::vector<Vec3> pi, ni;
    for (int i = 0; i < 11; ++i)
        for (int j = 0; j < 11; ++j) {
            pi.emplace_back(i * 5.0, j * 5.0, 1e-3 * ((i + j) % 2));
            ni.push_back(Vec3(0.02 * ((i % 3) - 1), 0.02 * ((j % 3) - 1), 1.0).normalized());
        }
    for (const Hrbf& h : {Hrbf::fit(p, n), Hrbf::fit(pi, ni)}) {
        std::vector<Vec3> queries = h.centres();
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> u(-60.0, 60.0);
        for (int i = 0; i < 2000; ++i)
            queries.emplace_back(u(rng), u(rng), u(rng));
        for (const Vec3& x : queries) {
            Vec3 gv, gr;
            const double fv = h.valueAndGradientDouble(x, gv);
            const double fr = h.valueAndGradientReference(x, gr);
            // Rounding only (measured: below 1e-11 mm at values up to 60 mm).
            const double tolerance = 1e-9 * (1.0 + std::abs(fr));
            ASSERT_NEAR(fv, fr, tolerance) << x.transpose();
            ASSERT_NEAR((gv - gr).norm(), 0.0, tolerance) << x.transpose();
            EXPECT_NEAR(h.value(x), h.valueAndGradient(x, gv), 1e-12 + 1e-9 * std::abs(fr));
        }
    }
}

TEST(Hrbf, IllConditionedFitKeepsDoublePrecision) {
    // Large coefficients (points almost on a plane with alternating normals tilts) cancel badly
    // in float: whatever the kernel chosen, values must match the double loop within 0.01 mm.
    std::vector<Vec3> p, n;
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < 12; ++j) {
            p.emplace_back(i * 5.0, j * 5.0, 1e-3 * ((i + j) % 2));
            n.push_back(Vec3(0.02 * ((i % 3) - 1), 0.02 * ((j % 3) - 1), 1.0).normalized());
        }
    const Hrbf h = Hrbf::fit(p, n);
    for (int i = 0; i < 500; ++i) {
        const Vec3 x(0.13 * i, 0.11 * i, 0.03 * (i % 40) - 0.6);
        Vec3 g, gd;
        EXPECT_NEAR(h.valueAndGradient(x, g), h.valueAndGradientDouble(x, gd), 0.01);
    }
}

// A refit with a reused factorisation (the skin's regions between frames) is the fit a fresh
// solve gives: a few points moved, dropped or added anywhere in the list, solved by the low-rank
// update in the old normalisation, the same function within 1e-8 mm (in double precision); many
// moved or dropped, a new LU. Smoothed (capped, as the skin's regions are) and not.
TEST(Hrbf, ReusedFactorizationGivesTheFreshFit) {
    // 540 ellipsoid points; the first fit leaves out every 27th (520 points, 2,084 unknowns: the
    // update's range), so that later fits can add some of them back.
    std::vector<Vec3> all, allNormals;
    ellipsoidPoints(Vec3(25, 15, 9), 540, all, allNormals);
    // As the skin's regions: most points approximated (factor 1), some interpolated (0).
    auto subset = [&](auto keep, std::vector<Vec3>& q, std::vector<Vec3>& qn,
                      std::vector<double>& factors) {
        q.clear();
        qn.clear();
        factors.clear();
        for (size_t i = 0; i < all.size(); ++i)
            if (keep(i)) {
                q.push_back(all[i]);
                qn.push_back(allNormals[i]);
                factors.push_back(i % 5 == 0 ? 0.0 : 1.0);
            }
    };
    std::vector<Vec3> p, n;
    std::vector<double> pf;
    subset([](size_t i) { return i % 27 != 13; }, p, n, pf);
    ASSERT_EQ(p.size(), 520u);
    for (const double cap : {std::numeric_limits<double>::infinity(), 10.0}) {
        const double smoothing = std::isinf(cap) ? 0.0 : 0.01;
        std::shared_ptr<const HrbfFactorization> first;
        HrbfSolveStats stats;
        Hrbf::fit(p, n, 1e-6, smoothing, cap, pf, {}, &first, &stats);
        EXPECT_TRUE(stats.factorized);
        ASSERT_TRUE(first);
        auto compare = [&](const char* what, const std::vector<Vec3>& q,
                           const std::vector<Vec3>& normals, const std::vector<double>& factors,
                           bool expectUpdate, size_t dropped = 0, size_t added = 0) {
            SCOPED_TRACE(std::string(what) + ", cap " + std::to_string(cap));
            std::shared_ptr<const HrbfFactorization> next;
            const Hrbf reused =
                Hrbf::fit(q, normals, 1e-6, smoothing, cap, factors, first, &next, &stats);
            const Hrbf fresh = Hrbf::fit(q, normals, 1e-6, smoothing, cap, factors);
            EXPECT_EQ(!stats.factorized, expectUpdate);
            EXPECT_EQ(next == first, expectUpdate);
            if (expectUpdate) {
                EXPECT_EQ(stats.droppedSlots, dropped);
                EXPECT_EQ(stats.addedPoints, added);
            }
            double worst = 0;
            for (size_t i = 0; i < q.size(); ++i)
                for (const double t : {-3.0, 0.0, 3.0}) {
                    Vec3 g1, g2;
                    const Vec3 x = q[i] + t * normals[i];
                    worst = std::max(worst, std::abs(reused.valueAndGradientDouble(x, g1) -
                                                     fresh.valueAndGradientDouble(x, g2)));
                }
            EXPECT_LT(worst, 1e-8);
        };
        std::vector<Vec3> fewMoved = p;
        for (size_t i = 0; i < 5; ++i)
            fewMoved[i * 37] += Vec3(0.4, -0.3, 0.5);
        compare("five moved", fewMoved, n, pf, true);
        std::vector<Vec3> allMoved = p;
        for (Vec3& x : allMoved)
            x *= 1.01;
        compare("all moved", allMoved, n, pf, false);
        // The same points with other normals: the same matrix, solved with the old LU alone.
        std::vector<Vec3> turned = n;
        for (size_t i = 0; i < 5; ++i)
            turned[i * 41] = (turned[i * 41] + Vec3(0.1, 0.0, 0.0)).normalized();
        compare("turned normals", p, turned, pf, true);
        // Points dropped and added in the middle of the list (the later ones shift): the
        // unchanged points keep their slots.
        std::vector<Vec3> q, qn;
        std::vector<double> qf;
        subset([](size_t i) { return i % 27 != 13 && i != 100 && i != 301; }, q, qn, qf);
        compare("two dropped", q, qn, qf, true, 2, 0);
        subset([](size_t i) { return i % 27 != 13 || i == 40 || i == 229 || i == 499; }, q, qn, qf);
        compare("three added", q, qn, qf, true, 0, 3);
        subset([](size_t i) { return (i % 27 != 13 && i != 77) || i == 310; }, q, qn, qf);
        for (size_t i = 0; i < 3; ++i)
            q[50 + 90 * i] += Vec3(-0.2, 0.3, 0.1);
        compare("moved, dropped and added", q, qn, qf, true, 0, 0); // the added one takes a slot
        subset([](size_t i) { return i % 27 != 13 && i % 7 != 3; }, q, qn, qf);
        compare("a seventh dropped", q, qn, qf, false); // rank 8 x 74, above a tenth of the system
    }
    // Below 2,000 unknowns no factorisation is kept: a new LU is cheaper than keeping one.
    std::vector<Vec3> small, smallNormals;
    ellipsoidPoints(Vec3(25, 15, 9), 300, small, smallNormals); // 1,204 unknowns
    std::shared_ptr<const HrbfFactorization> kept;
    Hrbf::fit(small, smallNormals, 1e-6, 0.0, std::numeric_limits<double>::infinity(), {}, {},
              &kept);
    EXPECT_FALSE(kept);
}

// SkinPassThrough: the compactly supported correction that moves the skin's blend onto its
// control points (docs/skin.md, "The function").
#include "core/Error.h"
#include "skin/SkinPassThrough.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

namespace {
using namespace handvdb;

// Points about 3 mm apart on a sphere of radius 30 mm (a Fibonacci lattice), with smooth misses.
struct SphereCase {
    std::vector<Vec3> points;
    std::vector<double> misses;
    std::vector<uint32_t> ids;
};
SphereCase sphereCase(size_t n = 400) {
    SphereCase c;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (size_t i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (double(i) + 0.5) / double(n);
        const double r = std::sqrt(1.0 - z * z);
        const Vec3 p =
            30.0 * Vec3(r * std::cos(golden * double(i)), r * std::sin(golden * double(i)), z);
        c.points.push_back(p);
        c.misses.push_back(0.5 * std::sin(p.x() / 7.0) + 0.2 * std::cos(p.z() / 5.0));
        c.ids.push_back(uint32_t(3 * i)); // ascending, not contiguous
    }
    return c;
}

TEST(SkinPassThrough, InterpolatesTheMissesAtThePoints) {
    const SphereCase c = sphereCase();
    const SkinPassThrough pass(c.points, c.misses, c.ids, 8.0);
    double worst = 0;
    for (size_t i = 0; i < c.points.size(); ++i)
        worst = std::max(worst, std::abs(pass.value(c.points[i]) - c.misses[i]));
    // The ridge (1e-2) leaves about a hundredth of each miss.
    EXPECT_LT(worst, 0.02) << "largest |c(x_i) - r_i|, mm";
    EXPECT_GT(worst, 0.0); // a ridge is there: the fit is not exact to the last bit
}

TEST(SkinPassThrough, IsZeroFartherThanTheRadiusFromEveryPoint) {
    const SphereCase c = sphereCase();
    const double radius = 8.0;
    const SkinPassThrough pass(c.points, c.misses, c.ids, radius);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-60.0, 60.0);
    size_t far = 0, nearNonZero = 0;
    for (int k = 0; k < 20000; ++k) {
        const Vec3 p(u(rng), u(rng), u(rng));
        double nearest = 1e30;
        for (const Vec3& x : c.points)
            nearest = std::min(nearest, (p - x).norm());
        const double v = pass.value(p);
        if (nearest >= radius) {
            ++far;
            EXPECT_EQ(v, 0.0) << "at " << p.transpose() << ", " << nearest << " mm from the points";
        } else if (nearest < 0.5 * radius) {
            nearNonZero += v != 0.0;
        }
    }
    EXPECT_GT(far, 1000u);
    EXPECT_GT(nearNonZero, 100u);
    EXPECT_EQ(SkinPassThrough().value(Vec3::Zero()), 0.0);
    EXPECT_TRUE(SkinPassThrough().empty());
}

TEST(SkinPassThrough, IsSmallAndSmoothForSmallMisses) {
    // A miss of 0.1 mm everywhere, points about 5.3 mm apart: between them the correction dips
    // to about 70 % of the miss (the supports overlap little at twice the spacing), never
    // overshoots, and its gradient is small, so it moves a surface without tilting it.
    SphereCase c = sphereCase();
    std::fill(c.misses.begin(), c.misses.end(), 0.1);
    const SkinPassThrough pass(c.points, c.misses, c.ids, 8.0);
    double lo = 1e30, hi = -1e30, steepest = 0;
    for (int k = 0; k < 2000; ++k) {
        const double theta = 0.3 + 2.5 * k / 2000.0, phi = 0.7 * k;
        const Vec3 p = 30.0 * Vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                   std::cos(theta));
        const double v = pass.value(p);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        const double h = 1e-3;
        const Vec3 g((pass.value(p + Vec3(h, 0, 0)) - pass.value(p - Vec3(h, 0, 0))) / (2 * h),
                     (pass.value(p + Vec3(0, h, 0)) - pass.value(p - Vec3(0, h, 0))) / (2 * h),
                     (pass.value(p + Vec3(0, 0, h)) - pass.value(p - Vec3(0, 0, h))) / (2 * h));
        steepest = std::max(steepest, g.norm());
    }
    std::cout << "constant miss 0.1 mm: correction between the points " << lo << " .. " << hi
              << " mm, steepest " << steepest << " mm/mm\n";
    EXPECT_GT(lo, 0.065);
    EXPECT_LT(hi, 0.102);
    EXPECT_LT(steepest, 0.02) << "mm per mm";
}

TEST(SkinPassThrough, ChangedBoundsHoldEveryDifference) {
    const SphereCase c = sphereCase();
    const SkinPassThrough before(c.points, c.misses, c.ids, 8.0);
    std::vector<Aabb> none;
    SkinPassThrough(c.points, c.misses, c.ids, 8.0).appendChangedBounds(before, none);
    EXPECT_TRUE(none.empty()) << "the same inputs give the same correction";

    // One miss changed, one point dropped: through the solve every coefficient may change a
    // little; wherever the value changed, a box must hold the point.
    SphereCase d = c;
    d.misses[10] += 0.3;
    d.points.erase(d.points.begin() + 200);
    d.misses.erase(d.misses.begin() + 200);
    d.ids.erase(d.ids.begin() + 200);
    const SkinPassThrough after(d.points, d.misses, d.ids, 8.0);
    std::vector<Aabb> boxes;
    after.appendChangedBounds(before, boxes);
    ASSERT_FALSE(boxes.empty());
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-40.0, 40.0);
    size_t changed = 0;
    for (int k = 0; k < 20000; ++k) {
        const Vec3 p(u(rng), u(rng), u(rng));
        if (after.value(p) == before.value(p)) continue;
        ++changed;
        const bool covered =
            std::any_of(boxes.begin(), boxes.end(), [&](const Aabb& b) { return b.contains(p); });
        EXPECT_TRUE(covered) << "changed at " << p.transpose() << " outside every box";
    }
    EXPECT_GT(changed, 10u);
}

TEST(SkinPassThrough, RefusesBadInput) {
    const SphereCase c = sphereCase(20);
    EXPECT_THROW(SkinPassThrough(c.points, {1.0}, c.ids, 8.0), Error);
    EXPECT_THROW(SkinPassThrough(c.points, c.misses, {1, 2}, 8.0), Error);
    EXPECT_THROW(SkinPassThrough(c.points, c.misses, c.ids, 0.0), Error);
    std::vector<uint32_t> unsorted = c.ids;
    std::swap(unsorted[0], unsorted[1]);
    EXPECT_THROW(SkinPassThrough(c.points, c.misses, unsorted, 8.0), Error);
}

} // namespace

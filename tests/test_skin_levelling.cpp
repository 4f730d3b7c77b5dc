// The skin's levelling (skin/SkinLevelling): analytic patches (flat, convex, grooved, tilted
// normals; a cylinder for the digits' quadric), its caps and weights, and on both hands the
// palm's palmar relief and the fingers' with and without it.
#include "TestUtil.h"

#include "core/Error.h"
#include "pipeline/OrganFields.h"
#include "pipeline/Prepare.h"
#include "skeleton/Pose.h"
#include "skin/SkinLevelling.h"
#include "skin/SkinRegions.h"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

using namespace handvdb;

namespace {

// A square grid of points (spacing mm, half-width mm) on the plane z = height(x, y), normals +z.
struct Patch {
    std::vector<Vec3> positions, normals;
    std::vector<double> weights;
};
template <class Height> Patch gridPatch(double spacingMm, double halfWidthMm, Height height) {
    Patch p;
    for (double y = -halfWidthMm; y <= halfWidthMm + 1e-9; y += spacingMm)
        for (double x = -halfWidthMm; x <= halfWidthMm + 1e-9; x += spacingMm) {
            p.positions.emplace_back(x, y, height(x, y));
            p.normals.push_back(Vec3::UnitZ());
            p.weights.push_back(1.0);
        }
    return p;
}

// Points at least marginMm from the patch's border (their neighbourhoods are whole).
bool interior(const Vec3& p, double halfWidthMm, double marginMm) {
    return std::abs(p.x()) <= halfWidthMm - marginMm && std::abs(p.y()) <= halfWidthMm - marginMm;
}

double angleDegrees(const Vec3& a, const Vec3& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

} // namespace

TEST(SkinLevelling, FlatPatchIsUntouched) {
    const Patch p = gridPatch(4.0, 24.0, [](double, double) { return 0.0; });
    std::vector<double> fill;
    std::vector<Vec3> normals;
    levelPoints(p.positions, p.normals, p.weights, LevellingOptions(), fill, normals);
    ASSERT_EQ(fill.size(), p.positions.size());
    for (size_t i = 0; i < fill.size(); ++i) {
        EXPECT_LT(fill[i], 1e-9) << i;
        EXPECT_LT(angleDegrees(normals[i], Vec3::UnitZ()), 1e-6) << i;
    }
}

TEST(SkinLevelling, ConvexPatchIsNotRaised) {
    // A cap of a sphere of 40 mm (about the palm's curvature across the knuckles), radial normals.
    const double radius = 40.0;
    Patch p;
    for (double y = -24; y <= 24; y += 3.0)
        for (double x = -24; x <= 24; x += 3.0) {
            const Vec3 n = Vec3(x, y, std::sqrt(radius * radius - x * x - y * y)).normalized();
            p.positions.push_back(radius * n);
            p.normals.push_back(n);
            p.weights.push_back(1.0);
        }
    std::vector<double> fill;
    std::vector<Vec3> normals;
    levelPoints(p.positions, p.normals, p.weights, LevellingOptions(), fill, normals);
    for (size_t i = 0; i < fill.size(); ++i) {
        EXPECT_EQ(fill[i], 0.0) << i; // the plane through its neighbours lies below it, or they
                                      // lie to one side (the patch's border)
        if (interior(p.positions[i], 24.0, 12.0)) { // symmetric neighbourhoods: the normal holds
            EXPECT_LT(angleDegrees(normals[i], p.normals[i]), 0.5) << i;
        }
    }
}

TEST(SkinLevelling, AGrooveIsFilledAndNothingIsLowered) {
    // One point 1 mm below a flat patch: raised back onto it; its neighbours see a plane below
    // them and stay.
    Patch p = gridPatch(4.0, 24.0, [](double, double) { return 0.0; });
    size_t centre = 0;
    for (size_t i = 0; i < p.positions.size(); ++i)
        if (p.positions[i].norm() < 1e-9) centre = i;
    p.positions[centre].z() = -1.0;
    std::vector<double> fill;
    std::vector<Vec3> normals;
    levelPoints(p.positions, p.normals, p.weights, LevellingOptions(), fill, normals);
    EXPECT_GT(fill[centre], 0.8);
    EXPECT_LE(fill[centre], 1.0 + 1e-9);
    for (size_t i = 0; i < fill.size(); ++i)
        if (i != centre) {
            EXPECT_EQ(fill[i], 0.0) << i;
        }

    // Parallel ridges 8 mm apart, 3 mm from crest to groove (flexor tendons under the palm):
    // the grooves fill, the crests stay, the relief more than halves.
    const double halfWidth = 30.0;
    const Patch ridges = gridPatch(
        2.0, halfWidth, [](double x, double) { return 1.5 * std::cos(2.0 * M_PI * x / 8.0); });
    levelPoints(ridges.positions, ridges.normals, ridges.weights, LevellingOptions(), fill,
                normals);
    double lowBefore = 1e9, highBefore = -1e9, lowAfter = 1e9, highAfter = -1e9;
    for (size_t i = 0; i < fill.size(); ++i) {
        EXPECT_GE(fill[i], 0.0);
        EXPECT_LE(fill[i], LevellingOptions().maxFillMm + 1e-9);
        if (!interior(ridges.positions[i], halfWidth, 12.0)) continue;
        const double before = ridges.positions[i].z(), after = before + fill[i];
        lowBefore = std::min(lowBefore, before), highBefore = std::max(highBefore, before);
        lowAfter = std::min(lowAfter, after), highAfter = std::max(highAfter, after);
    }
    std::cout << "ridges: relief " << highBefore - lowBefore << " -> " << highAfter - lowAfter
              << " mm\n";
    EXPECT_NEAR(highAfter, highBefore, 1e-9); // the crests are not raised
    EXPECT_LT(highAfter - lowAfter, 0.5 * (highBefore - lowBefore));
}

TEST(SkinLevelling, ASparsePointIsLevelledByFourNeighboursNotThree) {
    // The forearm's sparse points (the 16 mm bridge leaves few): a point 1 mm below four
    // neighbours 6 mm away is raised onto their plane; with three, too few to trust a plane
    // (kMinPlaneNeighbours counts the point itself), it stays.
    for (int neighbours : {4, 3}) {
        Patch p;
        p.positions.emplace_back(0.0, 0.0, -1.0);
        for (int k = 0; k < neighbours; ++k) {
            const double a = 2.0 * M_PI * k / neighbours;
            p.positions.emplace_back(6.0 * std::cos(a), 6.0 * std::sin(a), 0.0);
        }
        p.normals.assign(p.positions.size(), Vec3::UnitZ());
        p.weights.assign(p.positions.size(), 1.0);
        std::vector<double> fill;
        std::vector<Vec3> normals;
        levelPoints(p.positions, p.normals, p.weights, LevellingOptions(), fill, normals);
        if (neighbours == 4) {
            EXPECT_GT(fill[0], 0.8);
            EXPECT_LE(fill[0], 1.0 + 1e-9);
        } else {
            EXPECT_EQ(fill[0], 0.0);
        }
        for (size_t i = 1; i < fill.size(); ++i)
            EXPECT_EQ(fill[i], 0.0) << neighbours << " neighbours, point " << i;
    }
}

TEST(SkinLevelling, NormalsTurnToTheNeighboursPlane) {
    // A flat patch whose normals lean by up to 25 degrees (a tendon's sides): each interior
    // point's normal becomes the plane's.
    Patch p = gridPatch(3.0, 24.0, [](double, double) { return 0.0; });
    std::mt19937 random(7);
    std::uniform_real_distribution<double> lean(-0.45, 0.45);
    for (Vec3& n : p.normals)
        n = Vec3(lean(random), lean(random), 1.0).normalized();
    std::vector<double> fill;
    std::vector<Vec3> normals;
    levelPoints(p.positions, p.normals, p.weights, LevellingOptions(), fill, normals);
    for (size_t i = 0; i < normals.size(); ++i) {
        EXPECT_NEAR(normals[i].norm(), 1.0, 1e-12);
        if (interior(p.positions[i], 24.0, 12.0)) {
            EXPECT_LT(angleDegrees(normals[i], Vec3::UnitZ()), 1.0) << i;
        }
    }
}

TEST(SkinLevelling, WeightsAndTheCap) {
    // A point 5 mm down a flat patch is raised by the cap, 3 mm; with weight 0.5 by half of it and
    // its normal turns halfway; with weight 0 it stays, and only serves as a neighbour.
    for (double weight : {1.0, 0.5, 0.0}) {
        Patch p = gridPatch(4.0, 24.0, [](double, double) { return 0.0; });
        size_t centre = 0;
        for (size_t i = 0; i < p.positions.size(); ++i)
            if (p.positions[i].norm() < 1e-9) centre = i;
        p.positions[centre].z() = -5.0;
        p.normals[centre] = Vec3(0.5, 0, 1).normalized();
        p.weights[centre] = weight;
        std::vector<double> fill;
        std::vector<Vec3> normals;
        levelPoints(p.positions, p.normals, p.weights, LevellingOptions(), fill, normals);
        EXPECT_NEAR(fill[centre], weight * LevellingOptions().maxFillMm, 1e-9) << weight;
        const double lean = angleDegrees(p.normals[centre], Vec3::UnitZ());
        const double left = angleDegrees(normals[centre], Vec3::UnitZ());
        if (weight == 1.0) {
            EXPECT_LT(left, 2.0);
        } else if (weight == 0.5) {
            EXPECT_NEAR(left, 0.5 * lean, 2.0);
        } else {
            EXPECT_NEAR(left, lean, 1e-9);
        }
    }
    std::vector<double> fill;
    std::vector<Vec3> normals;
    EXPECT_THROW(levelPoints({Vec3::Zero()}, {}, {1.0}, LevellingOptions(), fill, normals), Error);
}

TEST(SkinLevelling, TheQuadricKeepsARoundSectionAndFillsItsGroove) {
    // A cylinder of radius 8 mm (a finger), points every 2.5 mm, radial normals; optionally a
    // groove along it at angle 0, `depthMm` deep and 1.5 mm wide (Gaussian): a tendon's side.
    const double radius = 8.0, spacing = 2.5;
    const int around = int(2.0 * M_PI * radius / spacing);
    auto cylinder = [&](double depthMm) {
        Patch p;
        for (double z = -30.0; z <= 30.0 + 1e-9; z += spacing)
            for (int j = 0; j < around; ++j) {
                const double angle = 2.0 * M_PI * j / around;
                const double arc = radius * std::remainder(angle, 2.0 * M_PI);
                const Vec3 n(std::cos(angle), std::sin(angle), 0.0);
                const double r = radius - depthMm * std::exp(-arc * arc / (2.0 * 1.5 * 1.5));
                p.positions.push_back(r * n + Vec3(0, 0, z));
                p.normals.push_back(n);
                p.weights.push_back(1.0);
            }
        return p;
    };
    const LevellingOptions options = digitLevellingOptions();
    ASSERT_TRUE(options.quadric);
    std::vector<double> fill, plainFill;
    std::vector<Vec3> normals;
    const Patch plain = cylinder(0.0);
    levelPoints(plain.positions, plain.normals, plain.weights, options, plainFill, normals);
    // The plain cylinder: every point raised alike (the quadric's bias on a round section,
    // documented as 0.36 mm: its quartic term), its normals radial; a plane, lying below
    // convex neighbours, raises none.
    double lowest = 1e9, highest = -1e9;
    for (size_t i = 0; i < plainFill.size(); ++i) {
        if (std::abs(plain.positions[i].z()) > 10.0) continue; // whole neighbourhoods
        lowest = std::min(lowest, plainFill[i]), highest = std::max(highest, plainFill[i]);
        EXPECT_LT(angleDegrees(normals[i], plain.normals[i]), 0.5) << i;
    }
    std::cout << "cylinder of 8 mm: raised by " << lowest << "-" << highest << " mm\n";
    EXPECT_LT(highest - lowest, 0.01);
    EXPECT_GT(lowest, 0.3);
    EXPECT_LT(highest, 0.4);
    LevellingOptions plane = options;
    plane.quadric = false;
    std::vector<double> planeFill;
    levelPoints(plain.positions, plain.normals, plain.weights, plane, planeFill, normals);
    size_t middle = 0;
    for (size_t i = 0; i < plain.positions.size(); ++i)
        if (std::abs(plain.positions[i].z()) < 1e-9) middle = i;
    EXPECT_EQ(planeFill[middle], 0.0);
    // The groove, 0.8 mm deep: its floor is raised by at least 0.3 mm more than the plain
    // section's points, its rims by less than 0.1 mm more.
    const Patch grooved = cylinder(0.8);
    levelPoints(grooved.positions, grooved.normals, grooved.weights, options, fill, normals);
    for (size_t i = 0; i < fill.size(); ++i) {
        if (std::abs(grooved.positions[i].z()) > 10.0) continue;
        const double angle = std::atan2(grooved.normals[i].y(), grooved.normals[i].x());
        if (std::abs(angle) < 1e-9) {
            EXPECT_GT(fill[i] - plainFill[i], 0.3) << i;
        } else if (std::abs(angle) > 1.0) {
            EXPECT_LT(fill[i] - plainFill[i], 0.1) << i;
        }
    }
}

namespace {

// The skin among organs (null without one).
const OrganField* skinOf(const std::vector<std::pair<std::string, OrganField>>& organs) {
    for (const auto& [name, field] : organs)
        if (name == "skin") return &field;
    return nullptr;
}

// Distance (mm) from `from` along unit `dir` to the skin's first crossing from inside to outside
// past startMm: marched in 0.5 mm steps up to endMm, then bisected 14 times; NAN when the skin is
// not inside at startMm or no crossing comes before endMm.
double firstCrossingMm(const OrganField& skin, const Vec3& from, const Vec3& dir, double startMm,
                       double endMm) {
    const double stepMm = 0.5;
    if (skin.value(from + startMm * dir) >= 0) return NAN;
    for (double h = startMm + stepMm; h < endMm; h += stepMm) {
        if (skin.value(from + h * dir) < 0) continue;
        double lo = h - stepMm, hi = h; // inside at lo, outside at hi
        for (int k = 0; k < 14; ++k) {
            const double mid = 0.5 * (lo + hi);
            (skin.value(from + mid * dir) < 0 ? lo : hi) = mid;
        }
        return 0.5 * (lo + hi);
    }
    return NAN;
}

// A rows x cols grid of samples (row-major, NAN where missing; rowStepMm / colStepMm apart),
// each against the plane fitted by Gaussian weights (sigma mm) to the samples within
// rowReach / colReach cells of it (a plane, not a mean, so that a border, seen from one side,
// reads no slope); the columns wrap around with wrapCols. Adds each sample's squared residual
// and its value to sum2 and sum, and counts them.
struct Residuals {
    double sum2 = 0, sum = 0;
    size_t count = 0;
};
void addLocalPlaneResiduals(const std::vector<double>& grid, int rows, int cols, double rowStepMm,
                            double colStepMm, double sigmaMm, int rowReach, int colReach,
                            bool wrapCols, Residuals& out) {
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const double value = grid[size_t(r) * cols + c];
            if (std::isnan(value)) continue;
            Eigen::Matrix3d lhs = Eigen::Matrix3d::Zero();
            Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
            for (int a = std::max(-rowReach, -r); a <= std::min(rowReach, rows - 1 - r); ++a)
                for (int b = -colReach; b <= colReach; ++b) {
                    int col = c + b;
                    if (wrapCols)
                        col = (col + cols) % cols;
                    else if (col < 0 || col >= cols)
                        continue;
                    const double neighbour = grid[size_t(r + a) * cols + col];
                    if (std::isnan(neighbour)) continue;
                    const double x = a * rowStepMm, y = b * colStepMm;
                    const double w = std::exp(-(x * x + y * y) / (2 * sigmaMm * sigmaMm));
                    const Eigen::Vector3d row(1.0, x, y);
                    lhs += w * row * row.transpose();
                    rhs += w * neighbour * row;
                }
            const double residual = value - lhs.ldlt().solve(rhs)[0];
            out.sum2 += residual * residual;
            out.sum += value;
            ++out.count;
        }
}

// Roughness of the palm's skin on one side (mm): the RMS of the skin's height along that side's
// axis (palmar, or with dorsal the back's) minus a plane fitted to it with Gaussian weights
// (sigma 4 mm), over the quadrilateral of two metacarpals (digits `from` and 5) between
// fractions s0 and s1 of their length, sampled every mm from `skin`, rig's rest-pose skin.
double palmSideRoughnessMm(const Rig& rig, const OrganField& skin, bool dorsal, int from, double s0,
                           double s1) {
    // A metacarpal's base and head: its rotation centre and its proximal phalanx's.
    auto ends = [&](int digit, Vec3& base, Vec3& head) {
        for (size_t b = 0; b < rig.bones.size(); ++b) {
            const RigBone& bone = rig.bones[b];
            if (bone.digit != digit) continue;
            if (bone.kind == BoneKind::Metacarpal) base = bone.rotationCenterMm;
            if (bone.kind == BoneKind::Phalanx &&
                rig.bones[size_t(bone.parent)].kind == BoneKind::Metacarpal)
                head = bone.rotationCenterMm;
        }
    };
    Vec3 baseA = Vec3::Zero(), headA = Vec3::Zero(), base5 = Vec3::Zero(), head5 = Vec3::Zero();
    ends(from, baseA, headA);
    ends(5, base5, head5);
    const Vec3 out = (dorsal ? -1.0 : 1.0) * rig.hand.palmar.normalized();
    const double stepMm = 1.0, sigmaMm = 4.0;
    const int nu = int((headA - baseA).norm() * (s1 - s0) / stepMm),
              nv = int((baseA - base5).norm() / stepMm);
    std::vector<double> height(size_t(nu) * nv, NAN);
    tbb::parallel_for(0, nv, [&](int j) {
        for (int i = 0; i < nu; ++i) {
            const double s = s0 + (s1 - s0) * i / (nu - 1.0), t = j / (nv - 1.0);
            const Vec3 on =
                (1 - t) * (base5 + s * (head5 - base5)) + t * (baseA + s * (headA - baseA));
            // Out from the metacarpals' plane (inside the hand) to the first outside sample:
            // the palm's own surface, not a thumb lying over it.
            height[size_t(j) * nu + i] = firstCrossingMm(skin, on, out, 0.0, 60.0);
        }
    });
    const int reach = int(2.0 * sigmaMm / stepMm);
    Residuals residuals;
    addLocalPlaneResiduals(height, nv, nu, stepMm, stepMm, sigmaMm, reach, reach, false, residuals);
    EXPECT_GT(residuals.count, 300u);
    return std::sqrt(residuals.sum2 / double(residuals.count));
}

// The palm's palmar side between the 3rd and 5th metacarpals, 25-85 % of their length: the
// thenar eminence, which is not levelled, lies over the 2nd's proximal half on MyoHand (the
// valley between them reads as roughness).
double palmRoughnessMm(const Rig& rig, const OrganField& skin) {
    return palmSideRoughnessMm(rig, skin, false, 3, 0.25, 0.85);
}

// The back of the hand between the 2nd and 5th metacarpals, 10-90 % of their length.
double backRoughnessMm(const Rig& rig, const OrganField& skin) {
    return palmSideRoughnessMm(rig, skin, true, 2, 0.1, 0.9);
}

// The skin of the fingers' proximal and middle phalanges (digits 2-5) around each bone's axis
// (rest pose, from its rotation centre to its child's), sampled from `skin` (rig's rest-pose
// skin) every mm along 20-80 % of the bone and every 5 degrees around it: the RMS of each
// radius (mm) minus the plane fitted to the samples around it with Gaussian weights (sigma
// 3 mm, along the axis and the arc), and the radii's mean.
struct FingerRelief {
    double roughnessMm = NAN, meanRadiusMm = NAN;
};
FingerRelief fingerRelief(const Rig& rig, const OrganField& skin) {
    const double sigmaMm = 3.0;
    const int around = 72;
    Residuals residuals;
    for (size_t b = 0; b < rig.bones.size(); ++b) {
        const RigBone& bone = rig.bones[b];
        if (bone.kind != BoneKind::Phalanx || bone.digit < 2) continue;
        const auto child = std::find_if(rig.bones.begin(), rig.bones.end(),
                                        [&](const RigBone& c) { return c.parent == int(b); });
        if (child == rig.bones.end()) continue; // the distal phalanx
        const Vec3 base = bone.rotationCenterMm;
        const double length = (child->rotationCenterMm - base).norm();
        const Vec3 axis = (child->rotationCenterMm - base) / length;
        const Vec3 u = axis.unitOrthogonal(), v = axis.cross(u);
        const int along = int(0.6 * length);
        std::vector<double> radius(size_t(along) * around, NAN);
        tbb::parallel_for(0, along, [&](int i) {
            const Vec3 centre = base + (0.2 + 0.6 * i / (along - 1.0)) * length * axis;
            if (skin.value(centre) >= 0) return;
            for (int j = 0; j < around; ++j) {
                const double angle = 2.0 * M_PI * j / around;
                const Vec3 d = std::cos(angle) * u + std::sin(angle) * v;
                // The first crossing outward past 4 mm (a phalanx's shaft is narrower).
                radius[size_t(i) * around + j] = firstCrossingMm(skin, centre, d, 4.0, 20.0);
            }
        });
        double mean = 0;
        size_t n = 0;
        for (double r : radius)
            if (!std::isnan(r)) mean += r, ++n;
        if (n == 0) continue;
        mean /= double(n);
        const double arcMm = 2.0 * M_PI * mean / around;
        addLocalPlaneResiduals(radius, along, around, 1.0, arcMm, sigmaMm, int(2.5 * sigmaMm),
                               int(2.5 * sigmaMm / arcMm), true, residuals);
    }
    EXPECT_GT(residuals.count, 5000u);
    return {std::sqrt(residuals.sum2 / double(residuals.count)),
            residuals.sum / double(residuals.count)};
}

// rig with the levelling of blend group 0 (the palm) or of the digits (1-5) undone.
Rig unlevelled(const Rig& rig, bool palm) {
    Rig out = rig;
    for (SkinControlPoint& cp : out.skin.points)
        if ((skinBlendGroup(out, out.skin.regions[cp.region]) == 0) == palm) {
            cp.levelFillMm = 0;
            cp.levelledNormalBone = Vec3::Zero();
        }
    return out;
}

void expectLevelSkin(const Rig& rig, const char* what) {
    // Where the levelling applies: the palm's group (its back by half), the digits all round.
    size_t palm = 0, back = 0, digits = 0;
    const std::vector<Rigid> rest = worldFromBone(rig, restPose(rig));
    for (const SkinControlPoint& cp : rig.skin.points) {
        if (cp.levelledNormalBone.squaredNorm() == 0) {
            EXPECT_EQ(cp.levelFillMm, 0.0);
            continue;
        }
        const SkinRegion& region = rig.skin.regions[cp.region];
        const bool inPalm = skinBlendGroup(rig, region) == 0;
        ++(inPalm ? palm : digits);
        EXPECT_NEAR(cp.levelledNormalBone.norm(), 1.0, 1e-9);
        EXPECT_GE(cp.levelFillMm, 0.0);
        EXPECT_LE(cp.levelFillMm,
                  (inPalm ? palmLevellingOptions() : digitLevellingOptions()).maxFillMm + 1e-9);
        const Vec3 palmar = rest[size_t(region.bone)].linear() * Vec3::UnitY();
        back +=
            inPalm && (rest[size_t(cp.bone)].linear() * cp.levelledNormalBone).dot(palmar) < -0.35;
    }
    EXPECT_GT(palm, 50u) << what;
    EXPECT_GT(back, 50u) << what;
    EXPECT_GT(digits, 300u) << what;
    // The rest skin levelled, with the palm's levelling undone and with the digits' undone
    // (each rig outlives its organs).
    const Rig palmUndone = unlevelled(rig, true), digitsUndone = unlevelled(rig, false);
    const auto organs = organFields(rig, restPose(rig)),
               palmUndoneOrgans = organFields(palmUndone, restPose(palmUndone)),
               digitsUndoneOrgans = organFields(digitsUndone, restPose(digitsUndone));
    const OrganField *skin = skinOf(organs), *palmUndoneSkin = skinOf(palmUndoneOrgans),
                     *digitsUndoneSkin = skinOf(digitsUndoneOrgans);
    ASSERT_TRUE(skin && palmUndoneSkin && digitsUndoneSkin) << what;
    const double with = palmRoughnessMm(rig, *skin),
                 without = palmRoughnessMm(rig, *palmUndoneSkin);
    std::cout << what << ": " << palm << " palm points levelled; the palm's palmar roughness "
              << without << " mm without levelling, " << with << " with it\n";
    EXPECT_LT(with, 0.7 * without) << what;
    // The back by half: its roughness falls by 40 % built-in, 15 % MyoHand (whose extensor
    // tendons stand higher); in full by 58 % and 26 %.
    const double backWith = backRoughnessMm(rig, *skin),
                 backWithout = backRoughnessMm(rig, *palmUndoneSkin);
    std::cout << what << ": " << back << " of them on the back; its roughness " << backWithout
              << " mm without levelling, " << backWith << " with it\n";
    EXPECT_LT(backWith, 0.9 * backWithout) << what;
    const FingerRelief round = fingerRelief(rig, *skin),
                       plain = fingerRelief(rig, *digitsUndoneSkin);
    std::cout << what << ": " << digits << " digit points levelled; the fingers' roughness "
              << plain.roughnessMm << " mm without levelling, " << round.roughnessMm
              << " with it; their mean radius " << plain.meanRadiusMm << " -> "
              << round.meanRadiusMm << " mm\n";
    EXPECT_LT(round.roughnessMm, 0.9 * plain.roughnessMm) << what;
    // Filled, not inflated: the quadric's bias on a round section is 0.2-0.45 mm.
    EXPECT_GT(round.meanRadiusMm, plain.meanRadiusMm) << what;
    EXPECT_LT(round.meanRadiusMm, plain.meanRadiusMm + 0.6) << what;
}

} // namespace

TEST(SkinLevelling, ThePalmIsLevelAndTheFingersRoundBuiltinHand) {
    PrepareOptions options;
    options.skin = "builtin";
    expectLevelSkin(prepareRig(options).rig, "built-in");
}

TEST(SkinLevelling, ThePalmIsLevelAndTheFingersRoundMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    PrepareOptions options;
    options.skeleton = dir + "/bones.obj";
    options.myohandTendons = dir + "/tendons.json";
    options.skin = "builtin";
    expectLevelSkin(prepareRig(options).rig, "MyoHand");
}

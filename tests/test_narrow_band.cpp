#include "TestUtil.h"

#include "core/Fingerprint.h"
#include "field/Hrbf.h"
#include "io/SkeletonObj.h"
#include "organs/BoneField.h"
#include "polygonize/MarchingTetrahedra.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"
#include "volume/LevelSetPieces.h"
#include "volume/NarrowBandSampler.h"

#include <openvdb/tools/Composite.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <tbb/global_control.h>

#include <cmath>

using namespace handvdb;

namespace {

class SpherePrimitive : public FieldPrimitive {
  public:
    SpherePrimitive(Vec3 c, double r) : c_(c), r_(r) {}
    Aabb bounds() const override {
        Aabb b;
        b.expand(c_);
        return b.dilated(r_ + 5);
    }
    double value(const Vec3& p) const override { return (p - c_).norm() - r_; }
    uint64_t fingerprint() const override { return Fingerprint().add(c_).add(r_).value(); }

  private:
    Vec3 c_;
    double r_;
};

// A sphere whose function is `slope` times its distance: steeper than a distance.
class SteepSpherePrimitive : public SpherePrimitive {
  public:
    SteepSpherePrimitive(Vec3 c, double r, double slope) : SpherePrimitive(c, r), slope_(slope) {}
    double value(const Vec3& p) const override { return slope_ * SpherePrimitive::value(p); }

  private:
    double slope_;
};

std::vector<Vec3> spherePoints(const Vec3& c, double r, int n) {
    std::vector<Vec3> pts;
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n, s = std::sqrt(1 - z * z), a = 2.4 * i;
        pts.push_back(c + r * Vec3(s * std::cos(a), s * std::sin(a), z));
    }
    return pts;
}

// The grid's marching-tetrahedra mesh, checked to be one closed surface of genus 0.
TriangleMesh closedSphereLikeMesh(const openvdb::FloatGrid& grid) {
    TriangleMesh mesh = marchingTetrahedra(grid);
    const MeshTopology topology = meshTopology(mesh);
    EXPECT_EQ(topology.boundaryEdges, 0u);
    EXPECT_EQ(topology.components, 1u);
    EXPECT_EQ(topology.eulerCharacteristic, 2);
    return mesh;
}

} // namespace

TEST(NarrowBand, AnalyticSphereIsAValidLevelSet) {
    const Vec3 c(1.3, -2.1, 0.7);
    const double r = 10.0, h = 0.5;
    const OrganField field("bone", {std::make_shared<SpherePrimitive>(c, r)});
    NarrowBandOptions opt;
    opt.voxelSizeMm = h;
    NarrowBandStats stats;
    // One seed is enough: the flood finds the whole connected surface.
    auto grid = sampleNarrowBand(field, {c + Vec3(r, 0, 0)}, "bone", opt, &stats);
    EXPECT_EQ(levelSetProblems(*grid), "");
    EXPECT_EQ(grid->getName(), "bone");
    EXPECT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_FLOAT_EQ(grid->background(), float(3 * h));
    const double area = openvdb::tools::levelSetArea(*grid);
    const double volume = openvdb::tools::levelSetVolume(*grid);
    EXPECT_NEAR(area, 4 * M_PI * r * r, 0.01 * 4 * M_PI * r * r);
    EXPECT_NEAR(volume, 4.0 / 3 * M_PI * r * r * r, 0.01 * 4.0 / 3 * M_PI * r * r * r);
    // Sparse: the band is a shell, and evaluations stay close to the active voxels.
    const double shell = 4 * M_PI * r * r * 6 * h / (h * h * h);
    EXPECT_NEAR(double(stats.activeVoxels), shell, 0.1 * shell);
    EXPECT_LT(double(stats.fieldEvaluations), 3.0 * double(stats.activeVoxels));
    // Values are distances in mm.
    auto acc = grid->getConstAccessor();
    const openvdb::Coord probe(int(std::lround((c.x() + r + 0.4) / h)), int(std::lround(c.y() / h)),
                               int(std::lround(c.z() / h)));
    const Vec3 p = Vec3(probe.x(), probe.y(), probe.z()) * h;
    EXPECT_NEAR(acc.getValue(probe), (p - c).norm() - r, 0.05);
    // Deep inside and far outside: the background with the right sign.
    EXPECT_LT(acc.getValue(openvdb::Coord(int(c.x() / h), int(c.y() / h), int(c.z() / h))), 0.f);
    EXPECT_GT(acc.getValue(openvdb::Coord(1000, 0, 0)), 0.f);
}

// A ball in a spherical socket (a hollow sphere around it), the shape of a joint: checkLevelSet's
// Eikonal check (9) rejects the level set of two surfaces closer than about a voxel, whoever
// makes it. OpenVDB's own exact spheres joined by its CSG fail it as ours do; from 1.5 voxels
// on, both pass. Why issue 2's bone grids pass checks 1-8 and flag a few voxels per ten
// thousand at the joints (docs/performance.md, "Eikonal check at joints").
namespace {
class SocketPrimitive : public SpherePrimitive {
  public:
    SocketPrimitive(Vec3 c, double innerR, double outerR)
        : SpherePrimitive(c, outerR), c_(c), innerR_(innerR) {}
    double value(const Vec3& p) const override {
        return std::max(SpherePrimitive::value(p), innerR_ - (p - c_).norm());
    }
    uint64_t fingerprint() const override {
        return Fingerprint().add(SpherePrimitive::fingerprint()).add(innerR_).value();
    }

  private:
    Vec3 c_;
    double innerR_;
};
} // namespace

TEST(NarrowBand, EikonalCheckRejectsAJointCloserThanAVoxelWhoeverSamplesIt) {
    using openvdb::tools::createLevelSetSphere;
    const float h = 0.5f, ballR = 5.f, outerR = 9.f;
    const openvdb::Vec3f c(0.013f, 0.007f, 0.003f); // off the voxel lattice
    const Vec3 centre(c.x(), c.y(), c.z());
    for (const float gapVoxels : {0.5f, 1.0f, 1.5f, 2.0f}) {
        const float innerR = ballR + gapVoxels * h;
        auto openvdbGrid = createLevelSetSphere<openvdb::FloatGrid>(outerR, c, h);
        openvdb::tools::csgDifference(*openvdbGrid,
                                      *createLevelSetSphere<openvdb::FloatGrid>(innerR, c, h));
        openvdb::tools::csgUnion(*openvdbGrid,
                                 *createLevelSetSphere<openvdb::FloatGrid>(ballR, c, h));

        const OrganField field("bone", {std::make_shared<SpherePrimitive>(centre, ballR),
                                        std::make_shared<SocketPrimitive>(centre, innerR, outerR)});
        NarrowBandOptions opt;
        opt.voxelSizeMm = h;
        auto ours = sampleNarrowBand(
            field,
            {centre + Vec3(ballR, 0, 0), centre + Vec3(outerR, 0, 0), centre + Vec3(innerR, 0, 0)},
            "bone", opt);
        EXPECT_EQ(levelSetProblems(*ours, 8), "") << gapVoxels;
        const size_t flaggedOpenvdb = eikonalViolations(*openvdbGrid);
        const size_t flaggedOurs = eikonalViolations(*ours);
        std::printf("gap %.1f voxels: Eikonal flags OpenVDB %zu of %zu, ours %zu of %zu\n",
                    gapVoxels, flaggedOpenvdb, size_t(openvdbGrid->activeVoxelCount()), flaggedOurs,
                    size_t(ours->activeVoxelCount()));
        if (gapVoxels <= 1.0f) {
            EXPECT_GT(flaggedOpenvdb, 0u) << gapVoxels;
            EXPECT_NE(levelSetProblems(*openvdbGrid), "") << gapVoxels;
            EXPECT_GT(flaggedOurs, 0u) << gapVoxels;
        } else {
            EXPECT_EQ(levelSetProblems(*openvdbGrid), "") << gapVoxels;
            EXPECT_EQ(levelSetProblems(*ours), "") << gapVoxels;
        }
    }
}

// A function 12x steeper than a distance: at 0.5 mm voxels it changes by 6 mm per voxel, so at
// most places no voxel next to the surface reads within the band (1.5 mm). The sampler keeps the
// voxels on both sides of each such sign change, and the renormalisation gives them distances:
// the surface is closed and where it should be.
TEST(NarrowBand, SteepFunctionGivesAClosedSurface) {
    const Vec3 c(0.2, 0.1, -0.3);
    const double r = 6.0, h = 0.5;
    const OrganField field("bone", {std::make_shared<SteepSpherePrimitive>(c, r, 12.0)});
    NarrowBandOptions opt;
    opt.voxelSizeMm = h;
    auto grid = sampleNarrowBand(field, {c + Vec3(r, 0, 0)}, "bone", opt);
    EXPECT_EQ(levelSetProblems(*grid, 8), "");
    const TriangleMesh mesh = closedSphereLikeMesh(*grid);
    EXPECT_NEAR(meshArea(mesh), 4 * M_PI * r * r, 0.03 * 4 * M_PI * r * r);
}

// Every tile and every voxel beyond the band carries the function's sign: nothing far from the
// sphere reads inside (signedFloodFill alone once marked a 4096-voxel column above the skin
// inside), and the inside is where the sphere is.
TEST(NarrowBand, InsideIsOnlyWhereTheFunctionIsNegative) {
    const Vec3 c(30, -20, 10);
    const double r = 7.0, h = 0.5;
    const OrganField field("bone", {std::make_shared<SpherePrimitive>(c, r)});
    NarrowBandOptions opt;
    opt.voxelSizeMm = h;
    auto grid = sampleNarrowBand(field, {c + Vec3(0, 0, r)}, "bone", opt);
    const auto pieces = insidePieces(*grid);
    ASSERT_EQ(pieces.size(), 1u);
    const openvdb::CoordBBox inside = pieces[0]->evalActiveVoxelBoundingBox();
    for (int a = 0; a < 3; ++a) {
        EXPECT_GE(inside.min()[a] * h, c[a] - r - h) << a;
        EXPECT_LE(inside.max()[a] * h, c[a] + r + h) << a;
    }
    auto acc = grid->getConstAccessor();
    for (const openvdb::Coord far : {openvdb::Coord(0, 0, 0), openvdb::Coord(60, -40, 4000),
                                     openvdb::Coord(-3000, 0, 20), openvdb::Coord(60, 5000, 20)})
        EXPECT_GT(acc.getValue(far), 0.f) << far;
}

// A ball with a cavity, a smaller ball inside the cavity and a separate speck: only the ball is
// left, solid.
TEST(NarrowBand, KeepLargestPieceDropsSpecksAndFillsCavities) {
    using openvdb::tools::createLevelSetSphere;
    const float h = 0.5f;
    auto grid = createLevelSetSphere<openvdb::FloatGrid>(20.f, openvdb::Vec3f(0), h);
    openvdb::tools::csgDifference(
        *grid, *createLevelSetSphere<openvdb::FloatGrid>(5.f, openvdb::Vec3f(3, 0, 0), h));
    openvdb::tools::csgUnion(
        *grid, *createLevelSetSphere<openvdb::FloatGrid>(2.f, openvdb::Vec3f(3, 0, 0), h));
    openvdb::tools::csgUnion(
        *grid, *createLevelSetSphere<openvdb::FloatGrid>(3.f, openvdb::Vec3f(30, 0, 0), h));
    ASSERT_EQ(meshTopology(marchingTetrahedra(*grid)).components, 4u);
    keepLargestPiece(*grid);
    EXPECT_EQ(levelSetProblems(*grid, 8), "");
    const TriangleMesh mesh = closedSphereLikeMesh(*grid);
    const double ball = 4.0 / 3 * M_PI * 20 * 20 * 20;
    EXPECT_NEAR(meshVolume(mesh), ball, 0.005 * ball);
}

namespace {

// An HRBF fitted to 150 points of a sphere of radius 8 mm at the origin, as a bone would be.
struct SphereBone {
    std::vector<Vec3> points;
    Hrbf hrbf;
    Aabb box; // the points' bounds
};
const SphereBone& sphereBone() {
    static const SphereBone bone = [] {
        SphereBone b;
        std::vector<Vec3> normals;
        for (const Vec3& q : spherePoints(Vec3::Zero(), 8.0, 150)) {
            b.points.push_back(q);
            normals.push_back(q.normalized());
            b.box.expand(q);
        }
        b.hrbf = Hrbf::fit(b.points, normals);
        return b;
    }();
    return bone;
}

} // namespace

TEST(NarrowBand, HrbfSphereMatchesAnalyticArea) {
    const SphereBone& bone = sphereBone();
    const OrganField field("bone", {std::make_shared<HrbfBonePrimitive>(&bone.hrbf, bone.box,
                                                                        Rigid::Identity(), 3.0)});
    NarrowBandOptions opt;
    opt.voxelSizeMm = 0.4;
    auto grid = sampleNarrowBand(field, bone.points, "bone", opt);
    EXPECT_EQ(levelSetProblems(*grid), "");
    EXPECT_NEAR(openvdb::tools::levelSetArea(*grid), 4 * M_PI * 64, 0.015 * 4 * M_PI * 64);
}

// A bone primitive's value must not depend on how far its box reaches (the skin reads the bones
// through wider boxes than the sampler) and must not jump where the HRBF stops being trusted
// (4 mm beyond the vertex box): a jump there once put steps and a handle into the skin.
TEST(NarrowBand, BonePrimitiveIsContinuousAndIndependentOfItsMargin) {
    const SphereBone& bone = sphereBone();
    const HrbfBonePrimitive narrow(&bone.hrbf, bone.box, Rigid::Identity(), 4.0);
    const HrbfBonePrimitive wide(&bone.hrbf, bone.box, Rigid::Identity(), 20.0);
    const double edge = bone.box.hi.x() + HrbfBonePrimitive::kHrbfTrustMarginMm;
    for (const Vec3& dir :
         {Vec3(1, 0, 0), Vec3(1, 1, 0).normalized(), Vec3(1, 1, 1).normalized()}) {
        for (double r = 0; r < 30; r += 0.25) {
            const Vec3 q = r * dir;
            if (narrow.bounds().contains(q)) {
                EXPECT_EQ(narrow.value(q), wide.value(q)) << q.transpose();
            }
        }
    }
    // Across the face of the trust box: continuous.
    const double jump = wide.value(Vec3(edge + 1e-3, 0, 0)) - wide.value(Vec3(edge - 1e-3, 0, 0));
    EXPECT_LT(std::abs(jump), 0.01) << jump;
    // Beyond it: about the distance to the sphere (radius 8), and never inside.
    EXPECT_NEAR(wide.value(Vec3(25, 0, 0)), 17.0, 1.0);
    EXPECT_GT(wide.value(Vec3(15, 15, 15)), 0.0);
}

namespace {

double boxVolume(const Aabb& b) {
    return b.empty() ? 0.0 : (b.hi - b.lo).prod();
}

Aabb intersection(const Aabb& a, const Aabb& b) {
    Aabb c{a.lo.cwiseMax(b.lo), a.hi.cwiseMin(b.hi)};
    return (c.lo.array() <= c.hi.array()).all() ? c : Aabb{};
}

} // namespace

TEST(NarrowBand, BoxDifferenceCoversExactlyWhatIsOutside) {
    const Aabb a{Vec3(0, 0, 0), Vec3(10, 6, 4)};
    for (const Aabb& b :
         {Aabb{Vec3(2, 1, -1), Vec3(5, 9, 2)}, Aabb{Vec3(-3, -3, -3), Vec3(20, 20, 20)},
          Aabb{Vec3(20, 0, 0), Vec3(30, 6, 4)}, Aabb{Vec3(3, 2, 1), Vec3(4, 3, 2)}}) {
        std::vector<Aabb> pieces;
        appendBoxDifference(a, b, pieces);
        EXPECT_LE(pieces.size(), 6u);
        double volume = 0;
        for (size_t i = 0; i < pieces.size(); ++i) {
            volume += boxVolume(pieces[i]);
            EXPECT_NEAR(boxVolume(intersection(pieces[i], b)), 0.0, 1e-9); // outside b
            EXPECT_NEAR(boxVolume(intersection(pieces[i], a)), boxVolume(pieces[i]), 1e-9);
            for (size_t j = 0; j < i; ++j) // disjoint
                EXPECT_NEAR(boxVolume(intersection(pieces[i], pieces[j])), 0.0, 1e-9);
        }
        EXPECT_NEAR(volume, boxVolume(a) - boxVolume(intersection(a, b)), 1e-9);
    }
}

// The smooth union of two distances is their minimum where they differ by the blend radius or
// more, k/4 below it where they are equal, symmetric, continuous, and never above the minimum.
// Two spheres 0.8 mm apart joined with k = 2 mm fill the gap at its middle (negative there).
TEST(Field, SmoothMinimumBlendsOnlyNearBothSurfaces) {
    const double k = 2.0;
    EXPECT_DOUBLE_EQ(smoothMinimum(1.0, 3.5, k), 1.0);
    EXPECT_DOUBLE_EQ(smoothMinimum(-4.0, -2.0, k), -4.0);
    EXPECT_DOUBLE_EQ(smoothMinimum(0.7, 0.7, k), 0.7 - k / 4);
    double w = -1;
    smoothMinimum(0.7, 0.7, k, &w);
    EXPECT_DOUBLE_EQ(w, 0.5);
    for (double a = -3; a <= 3; a += 0.25)
        for (double b = -3; b <= 3; b += 0.25) {
            const double s = smoothMinimum(a, b, k);
            EXPECT_DOUBLE_EQ(s, smoothMinimum(b, a, k));
            EXPECT_LE(s, std::min(a, b));
            EXPECT_GE(s, std::min(a, b) - k / 4);
            EXPECT_NEAR(smoothMinimum(a + 1e-7, b, k), s, 2e-7); // continuous
        }
    // Spheres of radius 5 mm centred at x = -5.4 and 5.4: at the origin each reads 0.4 mm.
    EXPECT_LT(smoothMinimum(0.4, 0.4, k), 0.0);
    // Beside the gap (x = -0.5, y = 4.5) the two read 1.65 and 2.42 mm: still outside.
    const Vec3 p(-0.5, 4.5, 0);
    EXPECT_GT(smoothMinimum((p - Vec3(-5.4, 0, 0)).norm() - 5, (p - Vec3(5.4, 0, 0)).norm() - 5, k),
              0.0);
}

// An earlier frame's raw values are copied where no primitive changed (three spheres, the middle
// one moved), and the level set is the same voxel for voxel as a fresh sampling; claiming that
// nothing changed gives a different one, so the copies are really used.
TEST(NarrowBand, ReusedValuesGiveTheSameGrid) {
    auto a = std::make_shared<SpherePrimitive>(Vec3(0, 0, 0), 8.0);
    auto c = std::make_shared<SpherePrimitive>(Vec3(60, 0, 0), 5.0);
    const OrganField earlier("bone",
                             {a, std::make_shared<SpherePrimitive>(Vec3(30, 0, 0), 6.0), c});
    const OrganField now("bone", {a, std::make_shared<SpherePrimitive>(Vec3(31.5, 1, 0), 6.0), c});
    const std::vector<Vec3> seeds{Vec3(8, 0, 0), Vec3(36, 0, 0), Vec3(37.5, 1, 0), Vec3(65, 0, 0)};
    NarrowBandOptions opt;
    opt.voxelSizeMm = 0.5;
    opt.keepEvaluated = true;
    NarrowBandStats before;
    sampleNarrowBand(earlier, seeds, "bone", opt, &before);
    ASSERT_TRUE(before.evaluated);

    const std::vector<Aabb> changed = changedBounds(now, earlier);
    ASSERT_EQ(changed.size(), 2u); // the moved sphere, where it is and where it was
    EXPECT_TRUE(changedBounds(earlier, earlier).empty());

    NarrowBandReuse reuse{before.evaluated, changed};
    NarrowBandOptions withReuse = opt;
    withReuse.reuse = &reuse;
    NarrowBandStats reused, fresh;
    const auto gridReused = sampleNarrowBand(now, seeds, "bone", withReuse, &reused);
    const auto gridFresh = sampleNarrowBand(now, seeds, "bone", opt, &fresh);
    EXPECT_EQ(test::differingValues(*gridReused, *gridFresh), 0u);
    EXPECT_EQ(test::differingValues(*gridFresh, *gridReused), 0u);
    EXPECT_EQ(reused.fieldEvaluations + reused.reusedEvaluations, fresh.fieldEvaluations);
    // The two unchanged spheres hold most of the surface (8^2 + 5^2 against 6^2).
    EXPECT_GT(reused.reusedEvaluations, fresh.fieldEvaluations / 2);
    EXPECT_LT(reused.reusedEvaluations, fresh.fieldEvaluations * 9 / 10);
    EXPECT_EQ(levelSetProblems(*gridReused), "");

    NarrowBandReuse wrong{before.evaluated, {}};
    NarrowBandOptions withWrongReuse = opt;
    withWrongReuse.reuse = &wrong;
    EXPECT_GT(
        test::differingValues(*sampleNarrowBand(now, seeds, "bone", withWrongReuse), *gridFresh),
        100u);

    // At another voxel size the earlier values are not used.
    NarrowBandOptions coarse = withReuse;
    coarse.voxelSizeMm = 1.0;
    NarrowBandStats coarseStats;
    sampleNarrowBand(now, seeds, "bone", coarse, &coarseStats);
    EXPECT_EQ(coarseStats.reusedEvaluations, 0u);
}

TEST(NarrowBand, SameGridWithOneAndTwoThreads) {
    const OrganField field("bone", {std::make_shared<SpherePrimitive>(Vec3::Zero(), 6.0),
                                    std::make_shared<SpherePrimitive>(Vec3(9, 0, 0), 5.0)});
    NarrowBandOptions opt;
    opt.voxelSizeMm = 0.5;
    auto sample = [&](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        return sampleNarrowBand(field, {Vec3(6, 0, 0), Vec3(14, 0, 0)}, "bone", opt);
    };
    auto a = sample(1), b = sample(2);
    ASSERT_EQ(a->activeVoxelCount(), b->activeVoxelCount());
    auto acc = b->getConstAccessor();
    for (auto it = a->cbeginValueOn(); it; ++it)
        ASSERT_EQ(it.getValue(), acc.getValue(it.getCoord())) << it.getCoord();
}

namespace {

// Samples a skeleton's rest-pose bones and checks the level set: checks 1-8 of checkLevelSet
// (class, background, no active tiles, finite, range, inactive values) exactly; the Eikonal
// check flags voxels where bones come within about a voxel of each other (joints) or a scan has
// sub-voxel dimples (OpenVDB's meshToLevelSet on the same meshes shows the same), so those are
// bounded; the area matches the input meshes' (less the small overlaps and closed gaps at joints).
NarrowBandStats expectValidRestBoneGrid(const std::vector<NamedMesh>& bones, double voxelMm,
                                        double maxEikonalFraction, double minAreaRatio) {
    const Rig rig = buildRig(bones);
    std::vector<Rigid> rest;
    for (const RigBone& b : rig.bones)
        rest.push_back(b.worldFromBoneRest());
    NarrowBandOptions opt;
    opt.voxelSizeMm = voxelMm;
    NarrowBandStats stats;
    auto grid = sampleNarrowBand(boneField(rig, rest, 4.0), boneSurfacePoints(rig, rest), "bone",
                                 opt, &stats);
    EXPECT_EQ(levelSetProblems(*grid, 8), "");
    EXPECT_LT(double(eikonalViolations(*grid)), maxEikonalFraction * double(stats.activeVoxels));
    double meshAreaSum = 0;
    for (const NamedMesh& b : bones)
        meshAreaSum += meshArea(b.mesh);
    const double area = openvdb::tools::levelSetArea(*grid);
    EXPECT_GT(area, minAreaRatio * meshAreaSum);
    EXPECT_LT(area, 1.02 * meshAreaSum);
    std::printf("bones at %.2f mm: %zu active voxels, %zu evaluations, area %.0f mm^2 vs meshes "
                "%.0f mm^2\n",
                voxelMm, stats.activeVoxels, stats.fieldEvaluations, area, meshAreaSum);
    return stats;
}

} // namespace

TEST(NarrowBandMyoHand, BoneLevelSetIsValidAndMatchesMeshArea) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    // Under the sanitizers at 1 mm, with the built-in hand's 1 mm bounds below; the Release
    // suite checks the 0.5 mm bounds.
    const bool coarse = test::sanitizedRun();
    const NarrowBandStats stats =
        expectValidRestBoneGrid(readSkeletonObj(dir + "/bones.obj"), coarse ? 1.0 : 0.5,
                                coarse ? 5e-3 : 1e-3, coarse ? 0.85 : 0.90);
    EXPECT_LT(double(stats.fieldEvaluations), 4.0 * double(stats.activeVoxels));
}

TEST(NarrowBandDefaultHand, BoneLevelSetIsValid) {
    // At 1 mm every joint gap (0.6 mm) is below a voxel: more flagged voxels, and the closed gaps
    // remove a little area.
    expectValidRestBoneGrid(buildDefaultHandSkeleton(), 1.0, 5e-3, 0.85);
}

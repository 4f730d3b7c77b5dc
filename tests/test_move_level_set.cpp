// Moving rigid level sets (volume/MoveLevelSet.h) and the bones' grid of a pose built from them
// (pipeline/BoneLevelSet.h): against sampling the moved shape directly, and against analytic
// distances.
#include "TestUtil.h"

#include "animation/Animation.h"
#include "core/Fingerprint.h"
#include "organs/BoneField.h"
#include "pipeline/BoneLevelSet.h"
#include "pipeline/Frame.h"
#include "pipeline/Prepare.h"
#include "volume/MoveLevelSet.h"
#include "volume/NarrowBandSampler.h"

#include <openvdb/tools/LevelSetMeasure.h>

#include <cmath>

using namespace handvdb;

namespace {

// A capsule of radius r around the segment a-b: an exact distance.
class CapsulePrimitive : public FieldPrimitive {
  public:
    CapsulePrimitive(Vec3 a, Vec3 b, double r) : a_(a), b_(b), r_(r) {}
    Aabb bounds() const override {
        Aabb box;
        box.expand(a_);
        box.expand(b_);
        return box.dilated(r_ + 4);
    }
    double value(const Vec3& p) const override {
        const Vec3 ab = b_ - a_;
        const double t = std::clamp((p - a_).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        return (p - (a_ + t * ab)).norm() - r_;
    }
    uint64_t fingerprint() const override { return Fingerprint().add(a_).add(b_).add(r_).value(); }

  private:
    Vec3 a_, b_;
    double r_;
};

// halfWidth 3 voxels unless said: the sampler's band; a source to move has one more.
openvdb::FloatGrid::Ptr sampleCapsule(const Vec3& a, const Vec3& b, double r, double h,
                                      double halfWidthVoxels = 3) {
    const OrganField field("bone", {std::make_shared<CapsulePrimitive>(a, b, r)});
    NarrowBandOptions options;
    options.voxelSizeMm = h;
    options.halfWidthVoxels = halfWidthVoxels;
    const Vec3 side = (b - a).unitOrthogonal();
    return sampleNarrowBand(field, {a + r * side, b + r * side}, "bone", options);
}

// Over the voxels within a voxel of the surface in both grids: mean and largest |a - b| (mm).
struct Difference {
    double mean = 0, max = 0;
    size_t voxels = 0;
};
Difference nearSurfaceDifference(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
    const float h = float(a.voxelSize()[0]);
    auto bAcc = b.getConstAccessor();
    Difference d;
    for (auto it = a.cbeginValueOn(); it; ++it) {
        const float va = *it, vb = bAcc.getValue(it.getCoord());
        if (std::abs(va) >= h || std::abs(vb) >= h) continue;
        d.mean += std::abs(va - vb);
        d.max = std::max(d.max, double(std::abs(va - vb)));
        ++d.voxels;
    }
    if (d.voxels) d.mean /= double(d.voxels);
    return d;
}

Rigid obliqueMotion() {
    Rigid t = Rigid::Identity();
    t.rotate(Eigen::AngleAxisd(0.7, Vec3(1, 2, -0.5).normalized()));
    t.pretranslate(Vec3(3.3, -7.1, 12.45));
    return t;
}

} // namespace

TEST(MoveLevelSet, IdentityIsAnExactCopy) {
    const auto grid = sampleCapsule(Vec3(0, 0, 0), Vec3(20, 3, 1), 4.0, 0.5);
    const auto copy = moveLevelSet(*grid, Rigid::Identity(), grid->background());
    EXPECT_EQ(test::differingValues(*grid, *copy), 0u);
    EXPECT_EQ(copy->getName(), "bone");
    // A narrower background keeps the values within it.
    const auto wide = sampleCapsule(Vec3(0, 0, 0), Vec3(20, 3, 1), 4.0, 0.5, 4);
    const auto narrow = moveLevelSet(*wide, Rigid::Identity(), grid->background());
    EXPECT_EQ(levelSetProblems(*narrow, 9), "");
    EXPECT_EQ(narrow->background(), grid->background());
    auto wideAcc = wide->getConstAccessor();
    for (auto it = narrow->cbeginValueOn(); it; ++it)
        ASSERT_EQ(*it, wideAcc.getValue(it.getCoord()));
    EXPECT_NEAR(double(narrow->activeVoxelCount()), double(grid->activeVoxelCount()),
                0.02 * double(grid->activeVoxelCount()));
}

// A capsule moved by an oblique rotation and a translation reads what sampling the moved capsule
// reads, within the trilinear interpolation's error, and is a valid level set of the same size.
TEST(MoveLevelSet, MovedCapsuleMatchesSamplingItThere) {
    const double h = 0.5, r = 3.0;
    const Vec3 a(1.2, -0.4, 0.3), b(21.0, 4.0, -2.0);
    const Rigid motion = obliqueMotion();
    const auto rest = sampleCapsule(a, b, r, h, 4);
    const auto moved = moveLevelSet(*rest, motion, float(3 * h));
    const auto direct = sampleCapsule(motion * a, motion * b, r, h);
    EXPECT_EQ(levelSetProblems(*moved), "");
    EXPECT_EQ(moved->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_FLOAT_EQ(moved->background(), float(3 * h));

    const Difference d = nearSurfaceDifference(*moved, *direct);
    std::printf("moved vs sampled there: mean %.4f, max %.4f mm over %zu voxels\n", d.mean, d.max,
                d.voxels);
    EXPECT_GT(d.voxels, 3000u);
    EXPECT_LT(d.mean, 0.01);
    EXPECT_LT(d.max, 0.06);

    // Against the exact distance.
    const CapsulePrimitive exact(motion * a, motion * b, r);
    double worst = 0;
    for (auto it = moved->cbeginValueOn(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        const double truth = exact.value(Vec3(c.x(), c.y(), c.z()) * h);
        if (std::abs(truth) < h) worst = std::max(worst, std::abs(*it - truth));
    }
    EXPECT_LT(worst, 0.06);
    const double area = 2 * M_PI * r * (b - a).norm() + 4 * M_PI * r * r;
    EXPECT_NEAR(openvdb::tools::levelSetArea(*moved), area, 0.01 * area);
    EXPECT_NEAR(double(moved->activeVoxelCount()), double(direct->activeVoxelCount()),
                0.02 * double(direct->activeVoxelCount()));
}

// The union is the minimum wherever both are in their bands, the same in any order, and a valid
// level set without voxels left at the background.
TEST(MoveLevelSet, UnionIsTheMinimumInAnyOrder) {
    const double h = 0.5;
    const openvdb::FloatGrid::ConstPtr a = sampleCapsule(Vec3(0, 0, 0), Vec3(15, 0, 0), 3.0, h);
    const openvdb::FloatGrid::ConstPtr b = moveLevelSet(
        *sampleCapsule(Vec3(0, 0, 0), Vec3(0, 12, 0), 2.5, h, 4), obliqueMotion(), float(3 * h));
    const openvdb::FloatGrid::ConstPtr c = sampleCapsule(Vec3(14, 1, 0), Vec3(14, 10, 5), 2.0, h);
    const auto abc = unionOfLevelSets({a, b, c}, "bone");
    const auto cba = unionOfLevelSets({c, b, a}, "bone");
    EXPECT_EQ(test::differingValues(*abc, *cba), 0u);
    EXPECT_EQ(levelSetProblems(*abc, 8), "");
    EXPECT_EQ(abc->getName(), "bone");
    size_t checked = 0;
    auto aAcc = a->getConstAccessor(), bAcc = b->getConstAccessor(), cAcc = c->getConstAccessor();
    for (auto it = abc->cbeginValueOn(); it; ++it) {
        EXPECT_LT(std::abs(*it), abc->background());
        const openvdb::Coord p = it.getCoord();
        const float expected = std::min({aAcc.getValue(p), bAcc.getValue(p), cAcc.getValue(p)});
        if (*it != expected) ++checked;
    }
    EXPECT_EQ(checked, 0u) << "voxels whose value is not the minimum of the three";
    // Nothing outside the three is inside.
    EXPECT_GT(abc->tree().getValue(openvdb::Coord(200, 0, 0)), 0.f);
    EXPECT_LT(abc->tree().getValue(openvdb::Coord(10, 0, 0)), 0.f);
}

namespace {

// The bones' grid of a pose built from moved rest grids against sampling the posed bones' HRBFs
// directly (renormalised as one union): the same surface within the interpolation's error away
// from the joints (where the direct path renormalises the union across sub-voxel gaps).
// maxDifferingFraction: of the voxels away from the joints, those that may differ by more than
// 0.05 mm.
void expectPosedBonesMatchSampling(const Rig& rig, const Pose& pose, double h,
                                   double maxDifferingFraction, const std::string& what) {
    NarrowBandOptions options;
    options.voxelSizeMm = h;
    FrameOptions frameOptions;
    frameOptions.voxelSizeMm = h;
    const double margin = frameMarginMm(frameOptions);
    const RestBoneLevelSets rest = restBoneLevelSets(rig, options, margin);
    ASSERT_EQ(rest.bones.size(), rig.bones.size());
    const std::vector<Rigid> world = worldFromBone(rig, pose);
    size_t moved = 0;
    const auto posed = posedBoneLevelSet(rest, world, nullptr, &moved);
    const OrganField bones = boneField(rig, world, margin);
    const auto direct = sampleNarrowBand(bones, bones.surfacePoints(), "bone", options);

    EXPECT_EQ(levelSetProblems(*posed, 8), "") << what;
    EXPECT_EQ(posed->getName(), "bone");
    const double eikonal = double(eikonalViolations(*posed)) / double(posed->activeVoxelCount());
    const Difference d = nearSurfaceDifference(*posed, *direct);
    const double areaPosed = openvdb::tools::levelSetArea(*posed);
    const double areaDirect = openvdb::tools::levelSetArea(*direct);
    std::printf("%s: %zu bones moved; vs direct sampling mean %.4f, max %.3f mm; area %.1f / "
                "%.1f mm^2; Eikonal-flagged %.3f %%\n",
                what.c_str(), moved, d.mean, d.max, areaPosed, areaDirect, 100 * eikonal);
    EXPECT_GT(moved, 0u) << what;
    EXPECT_LT(d.mean, 0.01) << what;
    EXPECT_NEAR(areaPosed, areaDirect, 0.003 * areaDirect) << what;
    EXPECT_LT(eikonal, 0.0015) << what;
    // Off the joints the two agree to the interpolation's error: compare where the nearest bone
    // is more than 4 voxels farther than the next one.
    size_t farFromJoints = 0, differing = 0;
    auto directAcc = direct->getConstAccessor();
    for (auto it = posed->cbeginValueOn(); it; ++it) {
        if (std::abs(*it) >= h) continue;
        const openvdb::Coord c = it.getCoord();
        const Vec3 p = Vec3(c.x(), c.y(), c.z()) * h;
        double first = OrganField::kFarOutside, second = OrganField::kFarOutside;
        bones.forEachPrimitiveValue(p, [&](uint32_t, double v) {
            second = std::min(second, std::max(first, v));
            first = std::min(first, v);
        });
        if (second < 4 * h) continue;
        ++farFromJoints;
        differing += std::abs(*it - directAcc.getValue(c)) > 0.05;
    }
    EXPECT_GT(farFromJoints, 10000u) << what;
    std::printf("%s: %zu of %zu voxels away from the joints differ by more than 0.05 mm\n",
                what.c_str(), differing, farFromJoints);
    EXPECT_LT(double(differing), maxDifferingFraction * double(farFromJoints)) << what;
}

Pose lastFrameOf(const Rig& rig, const std::string& sample) {
    const Animation a =
        readAnimationFile(rig, test::sourceDir() + "/samples/animations/" + sample + ".json");
    return poseAtFrame(rig, a, a.keyframes.back().frame);
}

} // namespace

TEST(BoneLevelSet, PosedBonesMatchSamplingThePose) {
    const Rig rig = buildRig(buildDefaultHandSkeleton());
    expectPosedBonesMatchSampling(rig, lastFrameOf(rig, "fist"), 0.5, 1e-3, "built-in fist");
}

TEST(BoneLevelSetMyoHand, PosedBonesMatchSamplingThePose) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    PrepareOptions options;
    options.skeleton = dir + "/bones.obj";
    options.anatomy = "none";
    const Rig rig = prepareRig(options).rig;
    // The scan's sub-voxel pits on the pisiform and 5distph (docs/performance.md, "Eikonal check
    // at joints"): the renormalisation does not converge there, and a bone renormalised alone
    // differs from the union renormalised as a whole (measured 0.27 %, nearly all there).
    expectPosedBonesMatchSampling(rig, lastFrameOf(rig, "fist"), 0.5, 5e-3, "MyoHand fist");
}

// A frame's bone grid is the union of the moved rest grids; with a cache the bones the frame did
// not move are taken from the last frame, and the grid is the same voxel for voxel.
TEST(BoneLevelSet, CachedMovesGiveTheSameGrid) {
    const Rig rig = buildRig(buildDefaultHandSkeleton());
    NarrowBandOptions options;
    options.voxelSizeMm = 1.0;
    const RestBoneLevelSets rest = restBoneLevelSets(rig, options, 4.0);
    MovedBoneLevelSets moved;
    const Pose fist = lastFrameOf(rig, "fist"), wave = lastFrameOf(rig, "spread");
    size_t first = 0, again = 0, other = 0;
    posedBoneLevelSet(rest, worldFromBone(rig, fist), &moved, &first);
    const auto cachedFist = posedBoneLevelSet(rest, worldFromBone(rig, fist), &moved, &again);
    const auto freshFist = posedBoneLevelSet(rest, worldFromBone(rig, fist));
    const auto cachedOther = posedBoneLevelSet(rest, worldFromBone(rig, wave), &moved, &other);
    const auto freshOther = posedBoneLevelSet(rest, worldFromBone(rig, wave));
    EXPECT_GT(first, 10u);
    EXPECT_EQ(again, 0u);
    EXPECT_GT(other, 0u);
    EXPECT_EQ(test::differingValues(*cachedFist, *freshFist), 0u);
    EXPECT_EQ(test::differingValues(*cachedOther, *freshOther), 0u);
    // The rest pose moves nothing and is the union of the rest grids as they are.
    size_t atRest = 0;
    const auto restGrid = posedBoneLevelSet(rest, rest.worldFromBoneRest, nullptr, &atRest);
    EXPECT_EQ(atRest, 0u);
    EXPECT_EQ(test::differingValues(*restGrid, *unionOfLevelSets(rest.bones, "bone")), 0u);
}

// The skin (paper 3.3): enclosure of every organ in several poses on both hands, thickness at the
// control points, topology, contact between fingers, incremental refits, rig.json round trip.
#include "TestUtil.h"

#include "animation/Animation.h"
#include "animation/JointLimits.h"
#include "compare/MeshDistance.h"
#include "core/Error.h"
#include "field/Hrbf.h"
#include "io/RigFile.h"
#include "pipeline/Frame.h"
#include "pipeline/OrganFields.h"
#include "pipeline/Prepare.h"
#include "polygonize/MarchingTetrahedra.h"
#include "render/Camera.h"
#include "render/DemoScene.h"
#include "render/FieldRayMarch.h"
#include "render/RenderScene.h"
#include "render/Renderer.h"
#include "skin/SkinField.h"
#include "skin/SkinLevelling.h"
#include "skin/SkinPoints.h"
#include "skin/SkinRegions.h"
#include "volume/LevelSetPieces.h"
#include "volume/NarrowBandSampler.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <iostream>
#include <optional>
#include <random>
#include <set>

using namespace handvdb;

namespace {

const Rig& builtinRig() {
    static const Rig rig = [] {
        PrepareOptions options;
        options.skin = "builtin";
        return prepareRig(options).rig;
    }();
    return rig;
}

const Rig& myohandSkinRig(const std::string& dir) {
    static const Rig rig = [&] {
        PrepareOptions options;
        options.skeleton = dir + "/bones.obj";
        options.myohandTendons = dir + "/tendons.json";
        options.skin = "builtin";
        return prepareRig(options).rig;
    }();
    return rig;
}

Pose animationPose(const Rig& rig, const std::string& sample, int frame) {
    const Animation a = readAnimationFile(rig, std::string(HANDVDB_SOURCE_DIR) +
                                                   "/samples/animations/" + sample + ".json");
    return poseAtFrame(rig, a, frame < 0 ? a.frameCount() : frame);
}

openvdb::FloatGrid::Ptr gridNamed(const FrameResult& frame, const std::string& name) {
    for (const auto& g : frame.grids)
        if (g->getName() == name) return openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    return nullptr;
}

// Where the blend groups the skin's union joins at a point are one surface (their gradients'
// smallest cosine, skinJoinedGroupsCosine, at least this), the correction after the union takes
// the union's lift off the point in full; below it the point lies in a concave corner, under the
// union's fillet.
constexpr double kOneSurfaceCosine = 0.9;

// A pose's skin function with what it reads (the internal structure must outlive it).
struct PosedSkin {
    std::vector<Rigid> world;
    std::shared_ptr<const InternalField> internal;
    OrganField skin;
};
PosedSkin posedSkin(const Rig& rig, const Pose& pose) {
    PosedSkin out;
    out.world = worldFromBone(rig, pose);
    out.internal = skinInternalField(rig, out.world, 4.0);
    out.skin = skinField(rig, out.world, out.internal, out.internal->organs().front(), 4.0);
    return out;
}
PosedSkin restSkin(const Rig& rig) {
    return posedSkin(rig, restPose(rig));
}

// The skin function's gradient at p (central differences, 0.01 mm), which every turn measured in
// these tests and in docs/skin.md uses. Not OrganField::gradient: its step was 1e-4 mm until
// session 38, finer than the function's noise (normals flipped by up to 179 degrees within 0.5
// mm); it is 0.05 mm now (kGradientStepMm), which reads the sharpest turns a few degrees lower
// (the built-in spread's 75.4 as 71.6), so the thresholds below keep their own step. Other
// steps: a wider difference to compare with.
Vec3 skinGradient(const OrganField& skin, const Vec3& p, double stepMm = 0.01) {
    Vec3 g;
    for (int a = 0; a < 3; ++a) {
        const Vec3 e = stepMm * Vec3::Unit(a);
        g[a] = (skin.value(p + e) - skin.value(p - e)) / (2 * stepMm);
    }
    return g;
}

// Voxels inside bone, tendon or muscle (negative active voxels) that are not inside the skin.
size_t organVoxelsOutsideSkin(const FrameResult& frame, size_t* insideOut = nullptr) {
    const auto skin = gridNamed(frame, "skin");
    EXPECT_TRUE(skin);
    if (!skin) return SIZE_MAX;
    auto skinAcc = skin->getConstAccessor();
    size_t outside = 0, inside = 0;
    for (const char* organ : {"bone", "tendon", "muscle"}) {
        const auto grid = gridNamed(frame, organ);
        if (!grid) continue;
        for (auto it = grid->cbeginValueOn(); it; ++it) {
            if (*it >= 0) continue;
            ++inside;
            if (skinAcc.getValue(it.getCoord()) >= 0) ++outside;
        }
    }
    if (insideOut) *insideOut = inside;
    return outside;
}

// Under the sanitizers the thickness, surface and refit tests sample 1.5 mm voxels
// (test::sanitizedVoxel), same checks. Not coarser: at 2.5 mm the grid misses the thin dorsal skin
// over the finger joints (18 % of the built-in hand's control points off their thickness by more
// than half a voxel). The enclosure checks stay at 1 mm: at 1.5 mm 0.14 % of the organ voxels fall
// outside the skin grid (the bound is 0.1 %).
double skinTestVoxel(double voxelMm) {
    return test::sanitizedVoxel(voxelMm, std::max(voxelMm, 1.5));
}

// The skin grid is one closed surface: one piece of inside (face neighbours, inside tiles
// included), and marching tetrahedra gives a closed, manifold mesh of one component. Returns the
// mesh's Euler characteristic.
long long expectOneClosedSkin(const openvdb::FloatGrid& skin, const std::string& what) {
    const std::vector<openvdb::BoolGrid::Ptr> pieces = insidePieces(skin);
    EXPECT_EQ(pieces.size(), 1u) << what;
    // Inside only near the hand: no stray inside tiles far from it.
    if (!pieces.empty()) {
        openvdb::CoordBBox band = skin.evalActiveVoxelBoundingBox();
        EXPECT_TRUE(band.isInside(pieces[0]->evalActiveVoxelBoundingBox())) << what;
    }
    const MeshTopology topology = meshTopology(marchingTetrahedra(skin));
    EXPECT_EQ(topology.boundaryEdges, 0u) << what;
    EXPECT_EQ(topology.nonManifoldEdges, 0u) << what;
    EXPECT_EQ(topology.components, 1u) << what;
    return topology.eulerCharacteristic;
}

// Not one organ voxel outside the skin. (MyoHand once had 5 muscle voxels near the elbow
// outside: the skin's copy of the internal structure, with wider primitive boxes, had that muscle
// elsewhere. DefaultAnatomy.OrganSurfacesDoNotDependOnTheSamplingMargin guards against it.)
// Returns the skin mesh's Euler characteristic.
long long expectEnclosed(const Rig& rig, const Pose& pose, const std::string& what,
                         double skinSmoothingMm = 0.0, size_t* smoothingCoverVoxels = nullptr) {
    FrameOptions options;
    options.voxelSizeMm = 1.0;
    options.skinSmoothingMm = skinSmoothingMm;
    const FrameResult frame = sampleFrame(rig, pose, options);
    if (smoothingCoverVoxels) *smoothingCoverVoxels = frame.skinSmoothing.coverVoxels;
    size_t inside = 0;
    const size_t outside = organVoxelsOutsideSkin(frame, &inside);
    // The function encloses every organ by construction (min with I - 1 mm), and the grid keeps
    // one piece without cavities, so every organ voxel is inside it.
    EXPECT_EQ(outside, 0u) << what << ": " << outside << " of " << inside;
    EXPECT_GT(inside, 1000u) << what;
    const auto skin = gridNamed(frame, "skin");
    EXPECT_TRUE(skin) << what;
    if (!skin) return 0;
    EXPECT_EQ(levelSetProblems(*skin, 8), "") << what;
    EXPECT_EQ(skin->getGridClass(), openvdb::GRID_LEVEL_SET);
    return expectOneClosedSkin(*skin, what);
}

} // namespace

TEST(SkinRegions, OnePerPhalanxAndMetacarpalPlusEminencesAndWrist) {
    const Rig& rig = builtinRig();
    const std::vector<SkinRegion> regions = skinRegions(rig);
    size_t phalanges = 0, metacarpals = 0;
    for (const RigBone& b : rig.bones) {
        phalanges += b.kind == BoneKind::Phalanx;
        metacarpals += b.kind == BoneKind::Metacarpal;
    }
    std::set<std::string> names;
    for (const SkinRegion& r : regions)
        names.insert(r.name);
    EXPECT_EQ(regions.size(), phalanges + metacarpals + 3);
    EXPECT_TRUE(names.count("thenar") && names.count("hypothenar") && names.count("wrist"));
    // Palmar soft tissue is thicker than dorsal everywhere (docs/skin.md).
    for (const SkinRegion& r : regions) {
        EXPECT_GT(r.palmarThicknessMm, r.dorsalThicknessMm) << r.name;
        EXPECT_NEAR(skinThicknessMm(r, 1.0), r.palmarThicknessMm, 1e-12);
        EXPECT_NEAR(skinThicknessMm(r, -1.0), r.dorsalThicknessMm, 1e-12);
    }
    // Every region of the built-in hand got control points, fixed to bones.
    std::vector<size_t> count(rig.skin.regions.size(), 0);
    for (const SkinControlPoint& p : rig.skin.points) {
        ASSERT_LT(p.region, count.size());
        ASSERT_GE(p.bone, 0);
        ++count[p.region];
    }
    for (size_t r = 0; r < count.size(); ++r)
        EXPECT_GE(count[r], 8u) << rig.skin.regions[r].name;
}

// Each point's thickness is its region's averaged over the points within the blend radius (rest
// pose): inside a region it is the region's, and where the palm (5.5 mm palmar) meets the thenar
// and hypothenar (3.0 mm) it steps across about twice the radius instead of at the border. The
// fingers' points average only among the phalanges, so the palm's thickness stays out of them.
void expectSmoothThickness(const Rig& rig) {
    const std::vector<SkinThickness> thickness = skinPointThicknesses(rig);
    const std::vector<SkinControlPoint>& points = rig.skin.points;
    ASSERT_EQ(thickness.size(), points.size());
    const std::vector<Rigid> world = worldFromBone(rig, restPose(rig));
    std::vector<Vec3> rest;
    for (const SkinControlPoint& p : points)
        rest.push_back(world[size_t(p.bone)] * p.posBoneMm);
    auto isPhalanx = [](const SkinRegion& r) {
        return r.kind == SkinRegionKind::DistalPhalanx || r.kind == SkinRegionKind::MiddlePhalanx ||
               r.kind == SkinRegionKind::ProximalPhalanx;
    };
    // The palmar values' range among the phalanges' regions [1] and the palm's [0].
    double lo[2] = {1e9, 1e9}, hi[2] = {0, 0};
    for (const SkinRegion& r : rig.skin.regions) {
        lo[isPhalanx(r)] = std::min(lo[isPhalanx(r)], r.palmarThicknessMm);
        hi[isPhalanx(r)] = std::max(hi[isPhalanx(r)], r.palmarThicknessMm);
    }
    const double radius = skinThicknessBlendRadiusMm();
    size_t unchanged = 0;
    double steepest = 0, steepestUnblended = 0;
    for (size_t i = 0; i < points.size(); ++i) {
        const SkinRegion& region = rig.skin.regions[points[i].region];
        const bool phalanx = isPhalanx(region);
        // A blend of values stays between them.
        EXPECT_GE(thickness[i].palmarMm, lo[phalanx] - 1e-9);
        EXPECT_LE(thickness[i].palmarMm, hi[phalanx] + 1e-9);
        EXPECT_GT(thickness[i].palmarMm, thickness[i].dorsalMm);
        bool alone = true; // no point of another region it blends with is near
        for (size_t j = 0; j < points.size(); ++j) {
            const SkinRegion& other = rig.skin.regions[points[j].region];
            const double d = (rest[j] - rest[i]).norm();
            if (d < radius && &other != &region && isPhalanx(other) == phalanx) alone = false;
            if (j <= i || d > 6.0 || d < 1.0 || phalanx || isPhalanx(other)) continue;
            steepest =
                std::max(steepest, std::abs(thickness[j].palmarMm - thickness[i].palmarMm) / d);
            steepestUnblended =
                std::max(steepestUnblended,
                         std::abs(other.palmarThicknessMm - region.palmarThicknessMm) / d);
        }
        if (!alone) continue;
        ++unchanged;
        EXPECT_NEAR(thickness[i].palmarMm, region.palmarThicknessMm, 1e-9);
        EXPECT_NEAR(thickness[i].dorsalMm, region.dorsalThicknessMm, 1e-9);
    }
    std::cout << rig.source << ": " << unchanged << " of " << points.size()
              << " points keep their region's thickness; steepest palmar step between palm points "
                 "1-6 mm apart "
              << steepest << " mm/mm (" << steepestUnblended << " with the regions' values)\n";
    // 2026-12-22: built-in 49 % unchanged, steepest 0.26 mm/mm (2.50 unblended); MyoHand 64 %,
    // 0.21 (2.47).
    EXPECT_GT(double(unchanged), 0.4 * double(points.size()));
    EXPECT_GT(steepestUnblended, 2.0);
    EXPECT_LT(steepest, 0.3);
    // A finger's proximal phalanx has the same palmar value as the middle phalanx beside it, and
    // takes none of the metacarpals' beside it (the thumb's is next to its distal phalanx).
    for (size_t i = 0; i < points.size(); ++i) {
        const SkinRegion& region = rig.skin.regions[points[i].region];
        if (region.kind == SkinRegionKind::ProximalPhalanx && region.chain > 1) {
            EXPECT_NEAR(thickness[i].palmarMm, region.palmarThicknessMm, 1e-9) << region.name;
        }
    }
}

TEST(SkinRegions, PointThicknessStepsSmoothlyWhereRegionsMeetBuiltinHand) {
    expectSmoothThickness(builtinRig());
}

TEST(SkinRegions, PointThicknessStepsSmoothlyWhereRegionsMeetMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectSmoothThickness(myohandSkinRig(dir));
}

// A region's weight is the sum over its points of (1 - d^2 / radius^2)^3 within each point's
// support (skinSupportRadiusMm: R outward, up to `inward` x R below its tangent plane; on a
// finger, group 2-5, the inward growth steps to none as the normal turns dorsal, -y in the bone
// frame, cosine 0.35 .. -0.35): the vectorised loop against that definition, for point counts
// that leave padding, on the palm's group and a finger's.
TEST(SkinRegionField, WeightIsTheSumOfThePointsSupports) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    size_t faded = 0;
    for (const int group : {0, 3})
        for (size_t count : {1u, 4u, 37u}) {
            std::vector<Vec3> points, normals;
            for (size_t k = 0; k < count; ++k) {
                points.push_back(Vec3(u(rng), u(rng), u(rng)) * 10.0);
                normals.push_back(Vec3(u(rng), u(rng), u(rng)).normalized());
            }
            const double radius = 6.0;
            Rigid worldFromRegion = Rigid::Identity();
            worldFromRegion.translate(Vec3(3, -2, 1));
            // Half the points with a through depth (fading over the 2 mm before it), half without.
            std::vector<double> through;
            for (size_t k = 0; k < count; ++k)
                through.push_back(k % 2 ? radius + 4.0 + 6.0 * (1.0 + u(rng))
                                        : std::numeric_limits<double>::infinity());
            const SkinRegionField field(nullptr, points, normals, worldFromRegion, radius, group,
                                        through);
            size_t positive = 0;
            for (int i = 0; i < 3000; ++i) {
                const Vec3 pWorld = Vec3(u(rng), u(rng), u(rng)) * 25.0;
                const double inward = 1.0 + (i % 5) * 0.5; // 1 .. 3
                const Vec3 q = pWorld - Vec3(3, -2, 1);
                double expected = 0;
                for (size_t k = 0; k < count; ++k) {
                    const Vec3 d = q - points[k];
                    const double growth = group == 0 ? 1.0 : skinPalmarShare(normals[k].y());
                    const double r =
                        skinSupportRadiusMm(d, normals[k], radius, 1.0 + (inward - 1.0) * growth);
                    const double x = 1.0 - d.squaredNorm() / (r * r);
                    const double depth = -d.dot(normals[k]);
                    const double t = std::clamp((through[k] - depth) / 2.0, 0.0, 1.0);
                    faded += x > 0 && t < 1;
                    if (x > 0) expected += x * x * x * smoothStep(t);
                }
                const double w = field.weight(pWorld, inward);
                ASSERT_NEAR(w, expected, 1e-12 * (1.0 + expected))
                    << "group " << group << ", " << count << " points, " << i;
                positive += expected > 0;
            }
            // The supports were hit, not only missed (fewer on a finger: its dorsal points
            // reach only R inward).
            EXPECT_GT(positive, group == 0 ? 100u : 50u);
        }
    EXPECT_GT(faded, 10u); // and some points beyond their through depth
}

// Below a finger's dorsal point the support reaches only R (the back of the hand proximal of a
// knuckle is below the knuckle's tangent planes; docs/skin.md); below a palmar one, and below
// any point of the palm's group, up to 3 R.
TEST(SkinRegionField, FingerDorsalPointsDoNotReachInward) {
    const double radius = 8.0;
    auto weightBelow = [&](int group, const Vec3& normal) {
        const SkinRegionField field(nullptr, {Vec3::Zero()}, {normal}, Rigid::Identity(), radius,
                                    group);
        return field.weight(-1.5 * radius * normal, skinMaxInwardReach()); // 1.5 R inward
    };
    EXPECT_EQ(weightBelow(2, -Vec3::UnitY()), 0.0); // finger, dorsal
    EXPECT_GT(weightBelow(2, Vec3::UnitY()), 0.1);  // finger, palmar
    EXPECT_GT(weightBelow(0, -Vec3::UnitY()), 0.1); // palm, dorsal
    EXPECT_GT(weightBelow(1, -Vec3::UnitY()), 0.1); // thumb, dorsal
}

// In the palmar web a finger's skin may pass the mid-surface to the next digit by up to 1.5 mm
// (one sheet of skin between the fingers' bases, not two contact faces): full palmar of the
// bone's axis within the web's length from the knuckle, none dorsal of it, past 1.6 web lengths,
// or without a web. The region's value is at least the contact value less that overlap.
TEST(SkinRegionField, FingerMayPassTheMidSurfaceOnlyInThePalmarWeb) {
    std::vector<Vec3> points, normals;
    for (int i = 0; i < 40; ++i) { // a ball of radius 5 mm around the bone's axis
        const double z = -1.0 + (i + 0.5) / 20.0, r = std::sqrt(1.0 - z * z), a = 2.4 * i;
        normals.emplace_back(r * std::cos(a), r * std::sin(a), z);
        points.push_back(Vec3(10, 0, 0) + 5.0 * normals.back());
    }
    const auto hrbf = std::make_shared<const Hrbf>(Hrbf::fit(points, normals));
    const double webMm = 10.0;
    const SkinRegionField web(hrbf, points, normals, Rigid::Identity(), 8.0, 3, {}, webMm);
    const SkinRegionField noWeb(hrbf, points, normals, Rigid::Identity(), 8.0, 3);
    const Vec3 palmarInWeb(5, 4, 0), dorsalInWeb(5, -2, 0), palmarDistal(16, 4, 0);
    EXPECT_NEAR(web.webOverlapMm(palmarInWeb), 1.5, 1e-12);
    EXPECT_EQ(web.webOverlapMm(dorsalInWeb), 0.0);
    EXPECT_EQ(web.webOverlapMm(palmarDistal), 0.0);
    const double halfway = web.webOverlapMm(Vec3(13, 4, 0)); // halfway along the fade
    EXPECT_NEAR(halfway, 0.75, 1e-12);
    EXPECT_EQ(noWeb.webOverlapMm(palmarInWeb), 0.0);
    // The contact value far above the HRBF's: the value is the contact value less the overlap.
    for (const Vec3& p : {palmarInWeb, dorsalInWeb, palmarDistal}) {
        const double contactMm = noWeb.value(p, -1e9) + 10.0;
        EXPECT_NEAR(web.value(p, contactMm), contactMm - web.webOverlapMm(p), 1e-9);
        EXPECT_NEAR(noWeb.value(p, contactMm), contactMm, 1e-9);
    }
    // The palm's group has no contact value.
    const SkinRegionField palm(hrbf, points, normals, Rigid::Identity(), 8.0, 0, {}, webMm);
    EXPECT_NEAR(palm.value(palmarInWeb, 1e9), noWeb.value(palmarInWeb, -1e9), 1e-12);
}

// A control point's support stops past the far side of the organs below it: through a ball of
// radius 6 mm, 3 mm below the point, the far side is 15 mm down, so the support may reach 20 mm.
TEST(SkinRegionField, ThroughDepthIsPastTheFarSideOfTheOrgansBelow) {
    const Vec3 centre(1, 2, 3);
    const double radius = 6.0, above = 3.0;
    const auto internal = std::make_shared<const InternalField>(std::vector<OrganField>{
        OrganField("bone", {std::make_shared<const SpherePrimitive>(centre, radius, 30.0)})});
    const Vec3 normal = Vec3(1, -2, 2).normalized();
    const Vec3 point = centre + (radius + above) * normal;
    const double through = skinThroughDepthMm(*internal, point, normal, 4.0, 40.0);
    EXPECT_NEAR(through, above + 2.0 * radius + 5.0, 0.3); // 0.25 mm steps at the exit
    // Not past maxDepth: the line ends inside the ball, or meets nothing; at least minDepth.
    EXPECT_TRUE(std::isinf(skinThroughDepthMm(*internal, point, normal, 4.0, 10.0)));
    const Vec3 sideways = normal.unitOrthogonal();
    EXPECT_TRUE(
        std::isinf(skinThroughDepthMm(*internal, point + 20.0 * sideways, normal, 4.0, 40.0)));
    EXPECT_NEAR(skinThroughDepthMm(*internal, point, normal, 30.0, 40.0), 30.0, 1e-12);
}

// A blend group's points are one-sided past their edge, not among them nor in a gap between
// them (skinOneSidedness, which fades a digit's skin onto the palm's where its points end): a
// flat sheet of points 4 mm apart on z = 0, normals +z, ending at x = 0, with a hole of five
// points around (-20, 0). The fade is none below 0.35 and full from 0.65 (SkinPrimitive).
TEST(SkinOneSidedness, ZeroAmongPointsAndInGapsRisingPastTheirEdge) {
    std::vector<Vec3> points, normals;
    for (double x = -48; x <= 0; x += 4)
        for (double y = -48; y <= 48; y += 4) {
            if ((Vec3(x, y, 0) - Vec3(-20, 0, 0)).norm() < 4.5) continue;
            points.emplace_back(x, y, 0);
            normals.push_back(Vec3::UnitZ());
        }
    const double radius = 8.0; // a finger's weight radius
    const SkinRegionField field(nullptr, points, normals, Rigid::Identity(), radius, 3);
    auto oneSided = [&](const Vec3& p) {
        SkinRegionField::NeighbourMoments m;
        field.addNeighbourMoments(p, m);
        return skinOneSidedness(m, field.neighbourRadiusMm());
    };
    EXPECT_LT(oneSided(Vec3(-32, 8, 0)), 0.02);    // at a point among the points
    EXPECT_LT(oneSided(Vec3(-30, 2, 1.5)), 0.1);   // between them, above the sheet
    EXPECT_LT(oneSided(Vec3(-20, 0, 0)), 0.02);    // in the middle of the hole
    EXPECT_LT(oneSided(Vec3(0, 8, 0)), 0.35);      // on the edge: no fade yet
    EXPECT_GT(oneSided(Vec3(radius, 8, 0)), 0.65); // where the weight ends: full fade
    double previous = 0;
    for (double x = 0; x < field.neighbourRadiusMm(); x += 0.5) { // rising past the edge
        const double u = oneSided(Vec3(x, 6, 0));
        EXPECT_GT(u, previous) << x;
        previous = u;
    }
    EXPECT_EQ(oneSided(Vec3(30, 0, 0)), 1.0); // no point within reach
}

TEST(SkinLayout, RigFileRoundTripAndErrors) {
    const Rig& rig = builtinRig();
    const std::string dir = test::scratchDir("skin_rig");
    writeRigFile(rig, dir + "/rig.json");
    const Rig back = readRigFile(dir + "/rig.json");
    ASSERT_EQ(back.skin.points.size(), rig.skin.points.size());
    ASSERT_EQ(back.skin.regions.size(), rig.skin.regions.size());
    for (size_t i = 0; i < rig.skin.points.size(); ++i) {
        EXPECT_EQ(back.skin.points[i].region, rig.skin.points[i].region);
        EXPECT_EQ(back.skin.points[i].bone, rig.skin.points[i].bone);
        EXPECT_EQ(back.skin.points[i].posBoneMm, rig.skin.points[i].posBoneMm);
        EXPECT_EQ(back.skin.points[i].levelFillMm, rig.skin.points[i].levelFillMm);
        EXPECT_EQ(back.skin.points[i].levelledNormalBone, rig.skin.points[i].levelledNormalBone);
    }
    for (size_t r = 0; r < rig.skin.regions.size(); ++r)
        EXPECT_EQ(back.skin.regions[r].overlapPoints, rig.skin.regions[r].overlapPoints);
    // A region on an unknown bone is refused with the key named.
    nlohmann::json doc = rigToJson(rig);
    doc["skin"]["regions"][0]["bone"] = "nobone";
    try {
        rigFromJson(doc, "bad.json");
        FAIL() << "accepted an unknown bone";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("skin.regions[0].bone"), std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("nobone"), std::string::npos) << e.what();
    }
    // A rig from before the palm's levelling loads with no point levelled; a negative fill is
    // refused with its key named.
    {
        nlohmann::json legacy = rigToJson(rig);
        legacy["skin"]["points"].erase("level_fill_mm");
        legacy["skin"]["points"].erase("levelled_normal_bone");
        const Rig old = rigFromJson(legacy, "legacy.json");
        ASSERT_EQ(old.skin.points.size(), rig.skin.points.size());
        for (const SkinControlPoint& cp : old.skin.points) {
            EXPECT_EQ(cp.levelFillMm, 0.0);
            EXPECT_EQ(cp.levelledNormalBone, Vec3::Zero());
        }
        nlohmann::json negative = rigToJson(rig);
        negative["skin"]["points"]["level_fill_mm"][0] = -1.0;
        try {
            rigFromJson(negative, "bad.json");
            FAIL() << "accepted a negative fill";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("level_fill_mm[0]"), std::string::npos)
                << e.what();
        }
    }
    // prepare --skin none leaves the skin out, and the organs list then has none.
    const Rig bare = prepareRig(PrepareOptions{}).rig; // --skin none is the default
    EXPECT_TRUE(bare.skin.empty());
    for (const auto& o : organFields(bare, restPose(bare)))
        EXPECT_NE(o.first, "skin");
}

TEST(Skin, EnclosesEveryOrganBuiltinHand) {
    const Rig& rig = builtinRig();
    expectEnclosed(rig, animationPose(rig, "fist", -1), "fist");
    if (test::sanitizedRun()) return; // one pose is enough to exercise the code there
    expectEnclosed(rig, restPose(rig), "rest");
    // Spread, no digit touches another: no handle either (the built-in hand had a window in the
    // first web space until the adductor's oblique head filled it, docs/default-anatomy.md).
    EXPECT_EQ(expectEnclosed(rig, animationPose(rig, "spread", -1), "spread"), 2);
    // Frame 3: the index on its way, no handle. Frame 6: the index and middle fingertips touch,
    // and the slit between the fingers below the contact is a handle of the hand's own shape (at
    // most that one: Euler 0, measured 0).
    EXPECT_EQ(expectEnclosed(rig, animationPose(rig, "index-wave", 3), "wave 3"), 2);
    EXPECT_GE(expectEnclosed(rig, animationPose(rig, "index-wave", 6), "wave 6"), 0);
}

TEST(Skin, EnclosesEveryOrganMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    expectEnclosed(rig, restPose(rig), "MyoHand rest");
    expectEnclosed(rig, animationPose(rig, "fist", -1), "MyoHand fist");
    EXPECT_EQ(expectEnclosed(rig, animationPose(rig, "index-wave", 3), "MyoHand wave 3"), 2);
    EXPECT_EQ(expectEnclosed(rig, animationPose(rig, "spread", -1), "MyoHand spread"), 2);
}

// A pose drawn at random within the joint ranges (animation/JointLimits): each joint's flexion
// anywhere in its range, its abduction in the middle half of its range, no twist. The angles come
// from std::mt19937's raw output (the same on every platform, unlike the distributions).
Pose randomPoseWithinRanges(const Rig& rig, unsigned seed) {
    std::mt19937 rng(seed);
    auto within = [&](double lo, double hi) {
        return lo + (hi - lo) * (double(rng()) / 4294967296.0);
    };
    const std::vector<JointRange> ranges = jointRanges(rig);
    Pose pose = restPose(rig);
    for (size_t b = 0; b < rig.bones.size(); ++b) {
        if (rig.bones[b].parent < 0) continue; // the root does not move
        const JointRange& r = ranges[b];
        pose.angles[b].flexDeg = within(r.flex.minDeg, r.flex.maxDeg);
        pose.angles[b].abdDeg = within(0.5 * r.abd.minDeg, 0.5 * r.abd.maxDeg);
    }
    return pose;
}

// Beyond the poses above: poses drawn at random within the joint ranges (fixed seeds). Every
// organ voxel is inside the skin and the skin is one closed surface (its handles are not counted:
// random poses press digits together). Before this test, a throwaway program ran 40 built-in and 20
// MyoHand poses at 1 mm this way (2026-12-23): none had an organ voxel outside or a second piece.
TEST(Skin, EnclosesEveryOrganInRandomPosesBuiltinHand) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (four 1 mm frames)";
    const Rig& rig = builtinRig();
    for (unsigned seed = 1; seed <= 4; ++seed)
        expectEnclosed(rig, randomPoseWithinRanges(rig, seed),
                       "random pose " + std::to_string(seed));
}

TEST(Skin, EnclosesEveryOrganInRandomPosesMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    for (unsigned seed = 1; seed <= 3; ++seed)
        expectEnclosed(rig, randomPoseWithinRanges(rig, seed),
                       "MyoHand random pose " + std::to_string(seed));
}

// The smoothed skin (FrameOptions::skinSmoothingMm, docs/skin.md "Smoothing") still encloses
// every organ, is one closed surface, a sphere at rest, and is smoother: less area for about the
// same volume (ripples and steps add area).
void expectSmoothedSkin(const Rig& rig, const std::string& what) {
    const double sigmaMm = 2.0;
    size_t restCover = 0, fistCover = 0;
    EXPECT_EQ(expectEnclosed(rig, restPose(rig), what + " rest, smoothed", sigmaMm, &restCover), 2);
    expectEnclosed(rig, animationPose(rig, "fist", -1), what + " fist, smoothed", sigmaMm,
                   &fistCover);
    // The smoothing lowered bumps over some organ, which the cover lifted back (the curled
    // fingers' knuckles; at rest the skin over the tendons' crests is thick enough, since the
    // candidates stand on the crests).
    EXPECT_GT(restCover + fistCover, 0u) << what;
    FrameOptions options;
    options.voxelSizeMm = 1.0;
    const FrameResult plain = sampleFrame(rig, restPose(rig), options);
    options.skinSmoothingMm = sigmaMm;
    const FrameResult smoothed = sampleFrame(rig, restPose(rig), options);
    EXPECT_EQ(plain.skinSmoothing.boxHalfWidthVoxels, 0);
    EXPECT_EQ(smoothed.skinSmoothing.boxHalfWidthVoxels, 1); // sigma 1.63 mm at 1 mm voxels
    openvdb::tools::LevelSetMeasure<openvdb::FloatGrid> before(*gridNamed(plain, "skin"));
    openvdb::tools::LevelSetMeasure<openvdb::FloatGrid> after(*gridNamed(smoothed, "skin"));
    const double areaRatio = after.area() / before.area();
    const double volumeRatio = after.volume() / before.volume();
    EXPECT_LT(areaRatio, 0.985) << what;
    EXPECT_NEAR(volumeRatio, 1.0, 0.03) << what;
    std::printf("%s: smoothed skin's area x %.4f, volume x %.4f, %zu / %zu voxels (rest / "
                "fist) lowered to cover the organs\n",
                what.c_str(), areaRatio, volumeRatio, restCover, fistCover);
}

TEST(Skin, SmoothedSkinStillEnclosesEveryOrgan) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (four 1 mm frames)";
    expectSmoothedSkin(builtinRig(), "built-in");
}

TEST(Skin, SmoothedSkinStillEnclosesEveryOrganMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectSmoothedSkin(myohandSkinRig(dir), "MyoHand");
}

// The skin passes (nearly) through its moved control points, and those are the requested
// thickness from the internal structure: measured to the meshes of the bone, tendon and muscle
// level sets (an independent distance), within half a voxel.
// maxOffSkinShare: the share of the points the skin may miss by more than half a voxel, all of
// them inside it.
void expectThickness(const Rig& rig, double voxelMm, const std::string& what,
                     double maxOffSkinShare = 0.01) {
    voxelMm = skinTestVoxel(voxelMm);
    FrameOptions options;
    options.voxelSizeMm = voxelMm;
    const Pose pose = restPose(rig);
    const FrameResult frame = sampleFrame(rig, pose, options);
    openvdb::FloatGrid::Ptr internal;
    for (const char* organ : {"bone", "tendon", "muscle"}) {
        const auto g = gridNamed(frame, organ);
        if (!g) continue;
        if (!internal)
            internal = g->deepCopy();
        else {
            auto copy = g->deepCopy();
            openvdb::tools::csgUnion(*internal, *copy);
        }
    }
    ASSERT_TRUE(internal);
    const TriangleMesh internalMesh = marchingTetrahedra(*internal);
    const MeshDistanceQuery toInternal(internalMesh);
    const auto skin = gridNamed(frame, "skin");
    ASSERT_TRUE(skin);
    // The sampler's flood stays near the skin: 1.8 evaluations per active voxel on both hands.
    // Past the reach (14 mm from the organs) the value's bound was below the band, and on
    // MyoHand, whose forearm skin lies 10-11 mm over the gap between radius and ulna, the flood
    // ran out along that shell around the whole hand (3.4 per voxel, 617 waves; kReachShellMm).
    for (const OrganSampling& o : frame.organs)
        if (o.organ == "skin") {
            EXPECT_LT(double(o.stats.fieldEvaluations), 2.5 * double(o.stats.activeVoxels)) << what;
            EXPECT_LT(o.stats.waves, 100u) << what;
        }
    const PosedSkin rest = restSkin(rig);
    const auto restPrimitive =
        std::dynamic_pointer_cast<const SkinPrimitive>(rest.skin.primitives().front());
    ASSERT_TRUE(restPrimitive);
    const std::vector<PlacedSkinPoint> placed = placeSkinPoints(
        rig, rest.world, *rest.internal, digitBoneFields(rig, rest.internal->organs().front()));
    auto acc = skin->getConstAccessor();
    openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler>
        sampler(acc, skin->transform());
    size_t checked = 0, offSkin = 0, buried = 0, inCorners = 0, offThickness = 0, levelled = 0;
    size_t levelledOffThickness = 0, unlevelledOffThickness = 0;
    double worstSkin = 0, worstThickness = 0, deepestInCorner = 0;
    for (size_t i = 0; i < placed.size(); ++i) {
        const PlacedSkinPoint& p = placed[i];
        if (!p.kept || p.contact) continue;
        ++checked;
        const Vec3& x = p.positionMm;
        const double skinValue = sampler.wsSample(openvdb::Vec3d(x.x(), x.y(), x.z()));
        const double onSkin = std::abs(skinValue);
        if (skinValue < -0.5 * voxelMm) { // inside the skin: the skin lies over it
            ++buried;
            // In a concave corner between two groups the union's fillet lies over the point (by
            // the function: the grid may also have closed a sub-voxel channel there).
            if (skinJoinedGroupsCosine(*restPrimitive, x) < kOneSurfaceCosine) {
                ++inCorners;
                deepestInCorner = std::min(deepestInCorner, rest.skin.value(x));
            }
        }
        const double d = toInternal.closest(x).distance;
        worstSkin = std::max(worstSkin, onSkin);
        offSkin += onSkin > 0.5 * voxelMm;
        const bool off = std::abs(d - p.thicknessMm) > 0.5 * voxelMm;
        offThickness += off;
        // A levelled point is lifted by its fill along its normal, out of a groove: its nearest
        // organ may then be the crest beside the groove, nearer than the lifted thickness but
        // never nearer than the requested one (the region's, before the fill).
        const double fillMm = rig.skin.points[i].levelFillMm;
        if (fillMm > 0) {
            ++levelled;
            const double requestedMm = p.thicknessMm - fillMm;
            const bool within =
                d > requestedMm - 0.5 * voxelMm && d < p.thicknessMm + 0.5 * voxelMm;
            levelledOffThickness += !within;
            continue;
        }
        worstThickness = std::max(worstThickness, std::abs(d - p.thicknessMm));
        unlevelledOffThickness += off;
        if (off && unlevelledOffThickness <= 5)
            std::cout << what << ": off its thickness " << p.thicknessMm << " mm by "
                      << d - p.thicknessMm << " mm: the point at (" << x.transpose()
                      << ") of region " << rig.skin.points[i].region << "\n";
    }
    EXPECT_GT(checked, 500u) << what;
    std::cout << what << ": of " << checked << " control points (" << levelled << " levelled), "
              << offThickness << " off their levelled thickness (" << levelledOffThickness
              << " outside [requested, levelled]) and " << offSkin << " off the skin (" << buried
              << " of them inside it, " << inCorners
              << " under a corner's fillet, by the function at most " << -deepestInCorner
              << " mm) by more than half a voxel\n";
    // Each blend group is moved onto its points (SkinPassThrough: pulled in by at most 0.75 mm,
    // pushed out by at most 1.5 mm, not beside another digit), and the palm's group also dips
    // under the digits' points it covers near the knuckles; what is left is inside the skin,
    // where the blend bridges a groove or the digits' smooth union lies over a point (docs/skin.md,
    // known limits). On the skin within half a voxel (2026-12-24, session 29): 99.5 % built-in,
    // 99.1 % MyoHand, none outside it (99.6 % and 99.2 % before the minimum layer was made of
    // the organs' smooth union, the correction measured after it; 99.8 % and 99.5 % before the
    // minimum thickness was met by a smooth minimum; 99.6 % and 99.2 % before the palm's
    // regions fitted each other's points 2 R inward; 99.5 % built-in before the digits' edge
    // fade); 99.2 % and 98.8 % before the palm's dip and the outward cap,
    // 98.2 % and 99.0 % before the thumb's metacarpal regions were clipped at the mid-surface,
    // 96.2 % and 95.8 % before the correction; 71 % and 55 % with no cap on the fits' smoothing.
    // Every point not levelled is its thickness from the structure within half a voxel, every
    // levelled one between its requested and its levelled thickness: none thinner than asked
    // (17 / 18 levelled points are nearer than their lifted thickness, all of them in grooves,
    // 2026-12-25). On coarser grids (1.5 mm, the sanitized suite) the internal mesh, the
    // independent distance, loses the thin tendons' detail (1 mm radius, their round ends at the
    // forearm's cut): there 16 of 1,306 built-in points were off (12 not levelled, up to 1.2 mm).
    EXPECT_GT(levelled, 50u) << what;
    if (voxelMm <= 1.0) {
        EXPECT_EQ(unlevelledOffThickness, 0u) << what << ", worst " << worstThickness << " mm";
        EXPECT_EQ(levelledOffThickness, 0u) << what << " of " << levelled << " levelled points";
    } else {
        EXPECT_LE(double(unlevelledOffThickness + levelledOffThickness), 0.03 * double(checked))
            << what << " at " << voxelMm << " mm voxels";
    }
    std::cout << what << ": worst off its thickness, not levelled: " << worstThickness << " mm\n";
    EXPECT_LE(double(offSkin - inCorners), maxOffSkinShare * double(checked))
        << what << ": " << offSkin << " of " << checked << ", worst " << worstSkin;
    // Under a corner's fillet by at most the digits' union lift (0.5 mm) and the web's (0.125).
    EXPECT_GT(deepestInCorner, -0.625) << what;
    // Nowhere thinner than requested: no point is outside the skin by more than half a voxel.
    EXPECT_EQ(offSkin - buried, 0u) << what;
}

TEST(Skin, ThicknessAtControlPointsBuiltinHand) {
    // None of 1,312 off the skin but under a corner's fillet (1) since session 34's correction
    // after the union (2 since session 31, 3 for part of session 33, 6 in session 30).
    expectThickness(builtinRig(), 1.0, "built-in", 0.0);
}

TEST(Skin, ThicknessAtControlPointsMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    // None of 1,761 off the skin but under a corner's fillet (7, one of them in the ring-little
    // cleft the grid closes) since session 34's correction after the union (13 since session
    // 33's levelling of the digits, 18 in session 32; docs/skin.md, Known limits, "Thickness").
    expectThickness(myohandSkinRig(dir), 1.0, "MyoHand", 0.0);
}

// The skin's gradient (its normal in `render --rig` and its slope in `converge`'s distance
// estimate) is the function's slope: at points on the surface, found along rays through the hand
// from both sides on a 3 mm grid, it points within 20 degrees of a central difference over 0.25
// mm everywhere and within 10 degrees at all but 0.1% of them (sharp marks, where the wider
// difference averages across the turn), and its length agrees within 10% at all but 0.1%. With
// steps of 1e-4 mm (until session 38) the function's single-precision noise turned 389 of 3,570
// such normals on the built-in rest skin by more than 30 degrees, 479 lengths off by 10%: speckles
// all over `render --rig`'s skin. Now: the largest turn 4.4 built-in, 17.2 MyoHand (2 of 6,218
// over 10).
void expectGradientIsTheSlope(const Rig& rig, const std::string& what) {
    const PosedSkin posed = restSkin(rig);
    const OrganField& skin = posed.skin;
    const Aabb box = skin.primitives().front()->surfaceBounds();
    size_t hits = 0, turned10 = 0, turned20 = 0, stretched = 0;
    for (double side : {1.0, -1.0})
        for (double y = box.lo.y(); y < box.hi.y(); y += 3.0)
            for (double x = box.lo.x(); x < box.hi.x(); x += 3.0) {
                const Vec3 from(x, y, side > 0 ? box.lo.z() - 1 : box.hi.z() + 1);
                const std::optional<double> t = firstFieldCrossing(
                    skin, from, Vec3(0, 0, side), 0.0, box.hi.z() - box.lo.z() + 2, {});
                if (!t) continue;
                const Vec3 p = from + *t * Vec3(0, 0, side);
                const Vec3 slope = skinGradient(skin, p, 0.25);
                const Vec3 g = skin.gradient(p);
                const double cosine = g.normalized().dot(slope.normalized());
                ++hits;
                turned10 += cosine < std::cos(10.0 * kPi / 180);
                turned20 += cosine < std::cos(20.0 * kPi / 180);
                stretched += std::abs(g.norm() / slope.norm() - 1) > 0.1;
            }
    ASSERT_GT(hits, 1000u) << what;
    EXPECT_EQ(turned20, 0u) << what << ": of " << hits << " surface points";
    EXPECT_LE(turned10, hits / 1000) << what << ": of " << hits << " surface points";
    EXPECT_LE(stretched, hits / 1000) << what << ": of " << hits << " surface points";
}

TEST(Skin, GradientIsTheSlopeOnTheSurface) {
    // About 10^6 skin evaluations, two minutes under the sanitizers with the render test below.
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only";
    expectGradientIsTheSlope(builtinRig(), "built-in");
}

TEST(Skin, GradientIsTheSlopeOnTheSurfaceMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectGradientIsTheSlope(myohandSkinRig(dir), "MyoHand");
}

// `render --rig` traces the skin's function itself: over the built-in palm at the fingers' bases
// (0.2 mm pixels, no ambient occlusion or shadows) every pixel whose four neighbours show the
// skin shows it too. Until session 38 the march's check that a root is not inside another of the
// organ's primitives also ran for the skin, which has one: it read the function's noise at the
// root (its regions switch between single and double precision) and left 263 such holes in
// patches here.
TEST(Skin, RigRenderShowsTheSkinWithoutHoles) {
    // The march itself runs under the sanitizers in test_render.
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (90,000 rays through the skin)";
    const Rig& rig = builtinRig();
    RenderScene scene;
    for (auto& [name, field] : organFields(rig, restPose(rig)))
        if (name == "skin") scene.organs.push_back(fieldOrgan(name, field));
    ASSERT_EQ(scene.organs.size(), 1u);
    const int size = 300;
    const Camera camera =
        lookAtCamera(Vec3(50, -335, -160), Vec3(30, -335, 10), Vec3(0, -1, 0), 22, size, size);
    RenderOptions options;
    options.aoSamples = 0;
    options.shadows = false;
    const RenderImage image = renderScene(scene, camera, options);
    size_t skin = 0, holes = 0;
    for (int y = 1; y + 1 < size; ++y)
        for (int x = 1; x + 1 < size; ++x) {
            auto shown = [&](int px, int py) { return image.organ[size_t(py * size + px)] == 0; };
            skin += shown(x, y);
            holes += !shown(x, y) && shown(x - 1, y) && shown(x + 1, y) && shown(x, y - 1) &&
                     shown(x, y + 1);
        }
    EXPECT_GT(skin, size_t(size * size / 2));
    EXPECT_EQ(holes, 0u) << "of " << skin << " skin pixels";
}

// The skin's Euler characteristic by OpenVDB's LevelSetMeasure (the curvature integral over the
// narrow band), on a copy smoothed by 20 steps of mean-curvature flow (LevelSetFilter): on the
// grid itself the integral does not resolve the skin's voxel-sharp creases (webs, clefts) and
// reads 7 built-in and 37 MyoHand at 1 mm, 12 and 45 at 0.5 mm, where the marching-tetrahedra
// mesh counts exactly 2. Smoothed by 15-40 steps it reads 2 at rest on both hands at 1 mm and on
// the built-in hand at 1.5 mm (the sanitized suite's), and 0 in the built-in pinch, which has one
// handle (below).
int smoothedLevelSetEuler(const openvdb::FloatGrid& skin) {
    openvdb::FloatGrid::Ptr copy = skin.deepCopy();
    openvdb::tools::LevelSetFilter<openvdb::FloatGrid> filter(*copy);
    for (int step = 0; step < 20; ++step)
        filter.meanCurvature();
    return openvdb::tools::levelSetEulerCharacteristic(*copy);
}

// One closed surface in the rest pose, a sphere topologically: Euler characteristic 2, no
// handle (docs/skin.md tells where the handles were and how they were found).
void expectSphereInTheRestPose(const Rig& rig, double voxelMm, const std::string& what) {
    voxelMm = skinTestVoxel(voxelMm);
    FrameOptions options;
    options.voxelSizeMm = voxelMm;
    const FrameResult frame = sampleFrame(rig, restPose(rig), options);
    const auto skin = gridNamed(frame, "skin");
    ASSERT_TRUE(skin);
    const long long euler = expectOneClosedSkin(*skin, what);
    // Counted on the marching-tetrahedra mesh (V - E + F, exact), and by LevelSetMeasure on the
    // smoothed grid (the measure).
    EXPECT_EQ(euler, 2) << what;
    const int measured = smoothedLevelSetEuler(*skin);
    EXPECT_EQ(measured, 2) << what;
    std::cout << what << ": skin mesh Euler characteristic " << euler << ", LevelSetMeasure "
              << measured << " after 20 mean-curvature steps ("
              << openvdb::tools::levelSetEulerCharacteristic(*skin) << " on the grid itself)\n";
}

TEST(Skin, OneClosedSurfaceWithoutHandlesInTheRestPose) {
    expectSphereInTheRestPose(builtinRig(), 1.0, "built-in 1 mm");
}

TEST(Skin, OneClosedSurfaceWithoutHandlesInTheRestPoseMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectSphereInTheRestPose(myohandSkinRig(dir), 1.0, "MyoHand 1 mm");
}

// The smoothed LevelSetMeasure sees a handle: in the built-in pinch the thumb and index
// fingertips touch in a ring, and both counts read 0.
TEST(Skin, LevelSetMeasureSeesThePinchsHandle) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (a 1 mm pinch frame)";
    const Rig& rig = builtinRig();
    FrameOptions options;
    options.voxelSizeMm = 1.0;
    const FrameResult frame = sampleFrame(rig, animationPose(rig, "pinch", -1), options);
    const auto skin = gridNamed(frame, "skin");
    ASSERT_TRUE(skin);
    EXPECT_EQ(expectOneClosedSkin(*skin, "pinch"), 0);
    EXPECT_EQ(smoothedLevelSetEuler(*skin), 0);
}

// The smooth unions between groups lift the skin over points the groups themselves pass
// through: at the fingers' palmar webs the palm's group and two digits' are one surface there,
// and the digits' union lifted it by its full 0.5 mm; beside a neighbouring finger by 0.2-0.3 mm
// (before session 34, 17 built-in and 27 MyoHand points lay more than 0.25 mm inside the
// function, 8 of MyoHand's by 0.47-0.50). The union's own correction (SkinPrimitive, after the
// union) takes every point it buries by more than 0.2 mm back onto the skin where the groups
// are one surface there (kOneSurfaceCosine): by the function itself, no such kept
// point away from contact lies more than 0.25 mm inside the skin. Where the groups cross at an
// angle the lift is a concave corner's fillet and stays: at most the union's 0.5 mm (plus the
// web's 0.125 mm).
void expectNoPointBuriedByTheUnion(const Rig& rig, const std::string& what) {
    const PosedSkin rest = restSkin(rig);
    const std::vector<PlacedSkinPoint> placed = placeSkinPoints(
        rig, rest.world, *rest.internal, digitBoneFields(rig, rest.internal->organs().front()));
    const auto primitive =
        std::dynamic_pointer_cast<const SkinPrimitive>(rest.skin.primitives().front());
    ASSERT_TRUE(primitive);
    size_t checked = 0, buried = 0, corners = 0;
    double deepest = 0, deepestCorner = 0;
    for (const PlacedSkinPoint& p : placed) {
        if (!p.kept || p.contact) continue;
        ++checked;
        const double v = rest.skin.value(p.positionMm);
        if (v >= -0.25) continue;
        if (skinJoinedGroupsCosine(*primitive, p.positionMm) >= kOneSurfaceCosine) {
            ++buried;
            deepest = std::min(deepest, v);
        } else {
            ++corners;
            deepestCorner = std::min(deepestCorner, v);
        }
    }
    std::cout << what << ": of " << checked << " control points, " << buried
              << " more than 0.25 mm inside the skin's function where the groups are one surface"
              << " (deepest " << deepest << " mm), " << corners << " in corners (deepest "
              << deepestCorner << " mm)\n";
    EXPECT_GT(checked, 1000u) << what;
    EXPECT_EQ(buried, 0u) << what;
    EXPECT_GT(deepestCorner, -0.65) << what;
}

TEST(Skin, TheUnionBuriesNoControlPointBuiltinHand) {
    expectNoPointBuriedByTheUnion(builtinRig(), "built-in");
}

TEST(Skin, TheUnionBuriesNoControlPointMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectNoPointBuriedByTheUnion(myohandSkinRig(dir), "MyoHand");
}

// Distance (mm) from p (inside the skin) along the unit d to the skin's first crossing: 0.1 mm
// steps (the skin between close fingers is thin), then bisection.
double skinHeightMm(const OrganField& skin, const Vec3& p, const Vec3& d) {
    double lo = 0;
    while (lo < 40 && skin.value(p + (lo + 0.1) * d) <= 0)
        lo += 0.1;
    double hi = lo + 0.1;
    for (int it = 0; it < 12; ++it) {
        const double mid = 0.5 * (lo + hi);
        (skin.value(p + mid * d) <= 0 ? lo : hi) = mid;
    }
    return lo;
}

// The webs between the fingers: near the knuckles the skin bridges from one finger to the next
// (skinWebLengthMm) instead of following each phalanx's side down into the gap. A groove is
// measured along the fingers' dorsal and palmar directions: how far the skin above the midpoint
// of two neighbouring proximal phalanges' axes lies below the lower of the two fingers' skins, at
// 10, 20 and 30 % of the phalanges' length (three webs, two sides: 18 grooves). Before the webs
// the mean was 3.07 mm built-in and 4.56 mm MyoHand (deepest 8.5 and 14.9 mm: a visible pit
// between MyoHand's middle and ring fingers); with them 2.15 and 1.91 mm (deepest 8.0 and 5.8);
// 2.52 and 1.85 mm since the thumb's group stops at the mid-surface to the index (2026-12-21: it
// had filled the built-in index-middle web's palmar side, a surface of the wrong digit).
// The palmar webs' creases: along the line from one proximal phalanx's axis to its neighbour's
// (at the same 10, 20 and 30 %), the skin's palmar profile in 0.25 mm steps, and its sharpest
// turn between two steps; the mean over the nine lines. Until the fingers could pass the
// mid-surface in the palmar web (kWebOverlapMm, 2026-12-21) each finger's skin ended in a flat
// contact face there whose edge met the palm's web surface in a V-shaped crease: built-in mean
// 39.8 degrees (ring-little 71-82), MyoHand 34.7; since then 11.2 and 29.1, and 12.1 and 29.3
// since the control points' thicknesses are averaged (2026-12-22).
struct WebGrooves {
    double meanMm = 0, deepestMm = -1e9;
    double palmarTurnMeanDeg = 0;
};
WebGrooves webGrooves(const Rig& rig) {
    const PosedSkin rest = restSkin(rig);
    const std::vector<Rigid>& world = rest.world;
    const OrganField& skin = rest.skin;
    auto height = [&](const Vec3& p, const Vec3& d) { return skinHeightMm(skin, p, d); };
    WebGrooves out;
    int count = 0, lines = 0;
    const char* fingers[] = {"2proxph", "3proxph", "4proxph", "5proxph"};
    for (int k = 0; k < 3; ++k) {
        const int a = rig.find(fingers[k]), b = rig.find(fingers[k + 1]);
        const Vec3 palmar =
            (world[size_t(a)].linear() * Vec3::UnitY() + world[size_t(b)].linear() * Vec3::UnitY())
                .normalized();
        for (double t : {0.1, 0.2, 0.3}) {
            const Vec3 pa = world[size_t(a)] * Vec3(t * rig.bones[size_t(a)].lengthMm, 0, 0);
            const Vec3 pb = world[size_t(b)] * Vec3(t * rig.bones[size_t(b)].lengthMm, 0, 0);
            for (const Vec3& d : {palmar, Vec3(-palmar)}) {
                const double groove =
                    std::min(height(pa, d), height(pb, d)) - height(0.5 * (pa + pb), d);
                out.meanMm += groove;
                out.deepestMm = std::max(out.deepestMm, groove);
                ++count;
            }
            std::vector<Vec3> profile;
            const double lengthMm = (pb - pa).norm();
            for (double s = 0; s <= lengthMm; s += 0.25) {
                const Vec3 p = pa + (s / lengthMm) * (pb - pa);
                profile.push_back(p + height(p, palmar) * palmar);
            }
            double sharpestDeg = 0;
            for (size_t i = 1; i + 1 < profile.size(); ++i) {
                const double c = (profile[i] - profile[i - 1])
                                     .normalized()
                                     .dot((profile[i + 1] - profile[i]).normalized());
                sharpestDeg =
                    std::max(sharpestDeg, std::acos(std::clamp(c, -1.0, 1.0)) * 180 / kPi);
            }
            out.palmarTurnMeanDeg += sharpestDeg;
            ++lines;
        }
    }
    out.meanMm /= count;
    out.palmarTurnMeanDeg /= lines;
    return out;
}

TEST(Skin, WebsBridgeTheFingersBases) {
    const WebGrooves builtin = webGrooves(builtinRig());
    EXPECT_LT(builtin.meanMm, 2.6);
    EXPECT_LT(builtin.deepestMm, 10.0);
    EXPECT_LT(builtin.palmarTurnMeanDeg, 20.0);
    std::cout << "built-in: web grooves mean " << builtin.meanMm << " mm, deepest "
              << builtin.deepestMm << " mm; palmar profile's sharpest turn, mean "
              << builtin.palmarTurnMeanDeg << " degrees\n";
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const WebGrooves myohand = webGrooves(myohandSkinRig(dir));
    EXPECT_LT(myohand.meanMm, 2.6);
    EXPECT_LT(myohand.deepestMm, 10.0);
    EXPECT_LT(myohand.palmarTurnMeanDeg, 33.0);
    std::cout << "MyoHand: web grooves mean " << myohand.meanMm << " mm, deepest "
              << myohand.deepestMm << " mm; palmar profile's sharpest turn, mean "
              << myohand.palmarTurnMeanDeg << " degrees\n";
}

// A digit's skin is its own at its control points: the edge fade, which pulls it onto the
// palm's where its points end, is 1 at every own point of every digit group (rest pose).
void expectNoEdgeFadeAtOwnPoints(const Rig& rig, const std::string& what) {
    const PosedSkin rest = restSkin(rig);
    const auto* primitive =
        dynamic_cast<const SkinPrimitive*>(rest.skin.primitives().front().get());
    ASSERT_TRUE(primitive);
    size_t points = 0, faded = 0;
    for (const SkinRegionField& region : primitive->regions())
        if (region.group() > 0)
            for (const Vec3& x : region.ownPointsWorld()) {
                ++points;
                faded += primitive->edgeFade(region.group(), x) < 0.999;
            }
    EXPECT_GT(points, 500u) << what;
    EXPECT_EQ(faded, 0u) << what << ": of " << points << " digit points";
}

TEST(Skin, DigitEdgeFadeLeavesTheDigitsOwnPoints) {
    expectNoEdgeFadeAtOwnPoints(builtinRig(), "built-in");
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectNoEdgeFadeAtOwnPoints(myohandSkinRig(dir), "MyoHand");
}

// The skin's height (skinHeightMm from each line's points along d) over parallel lines: from
// each start, lengthMm along `along` in 0.25 mm steps. The steepest slope between two steps
// shows a cliff or a slit; the lowest and highest heights, that the lines run under the skin.
struct HeightProfile {
    double steepest = 0, lowestMm = 1e9, highestMm = -1e9;
};
HeightProfile heightProfile(const OrganField& skin, const std::vector<Vec3>& starts,
                            const Vec3& along, double lengthMm, const Vec3& d) {
    HeightProfile out;
    for (const Vec3& start : starts) {
        double previous = skinHeightMm(skin, start, d);
        for (double s = 0.25; s <= lengthMm + 1e-9; s += 0.25) {
            const double h = skinHeightMm(skin, start + s * along, d);
            out.steepest = std::max(out.steepest, std::abs(h - previous) / 0.25);
            out.lowestMm = std::min(out.lowestMm, h);
            out.highestMm = std::max(out.highestMm, h);
            previous = h;
        }
    }
    return out;
}

Vec3 skinNormal(const OrganField& skin, const Vec3& p) {
    return skinGradient(skin, p).normalized();
}

// p moved onto the skin function's zero set (four Newton steps along the gradient).
Vec3 ontoSkin(const OrganField& skin, Vec3 p) {
    for (int step = 0; step < 4; ++step) {
        const double v = skin.value(p);
        if (std::abs(v) < 1e-5) break;
        const Vec3 g = skinGradient(skin, p);
        if (g.squaredNorm() < 1e-12) break;
        p -= v * g / g.squaredNorm();
    }
    return p;
}

// The largest angle (degrees) between the skin's normal at the surface point p and at the
// surface points stepMm away in 8 tangent directions: a few degrees on smooth skin (a 2 mm
// radius turns 14 degrees over 0.5 mm), far more across a crease or a ridge.
double largestNormalTurnDeg(const OrganField& skin, const Vec3& p, double stepMm) {
    const Vec3 n = skinNormal(skin, p);
    const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    double largest = 0;
    for (int k = 0; k < 8; ++k) {
        const double a = k * M_PI / 4;
        const Vec3 q = ontoSkin(skin, p + stepMm * (std::cos(a) * t1 + std::sin(a) * t2));
        const double c = std::clamp(n.dot(skinNormal(skin, q)), -1.0, 1.0);
        largest = std::max(largest, std::acos(c) * 180 / M_PI);
    }
    return largest;
}

// Every stride-th vertex of a pose's skin mesh at 1 mm (marching tetrahedra of the grid).
std::vector<Vec3> skinMeshVertices(const Rig& rig, const Pose& pose, size_t stride) {
    FrameOptions options;
    options.voxelSizeMm = 1.0;
    const FrameResult frame = sampleFrame(rig, pose, options);
    const TriangleMesh mesh = marchingTetrahedra(*gridNamed(frame, "skin"));
    std::vector<Vec3> out;
    for (size_t i = 0; i < mesh.vertices.size(); i += stride)
        out.push_back(mesh.vertices[i]);
    return out;
}

// The skin's normal turn within 0.5 mm (largestNormalTurnDeg) at every stride-th vertex of a
// pose's 1 mm skin mesh, each vertex moved onto the function: the vertices inside `box` (all
// when none is given), and of those, when maxOrganMm is given, the turn only where the moved
// point lies within maxOrganMm of the internal structure (-1 elsewhere).
struct SkinTurns {
    std::vector<Vec3> points; ///< on the skin
    std::vector<double> turnDeg;
    size_t largest() const {
        return size_t(std::max_element(turnDeg.begin(), turnDeg.end()) - turnDeg.begin());
    }
    /// How many turns exceed deg (a negative deg counts the points measured).
    size_t over(double deg) const {
        return size_t(
            std::count_if(turnDeg.begin(), turnDeg.end(), [&](double t) { return t > deg; }));
    }
    size_t measured() const { return over(-0.5); }
};
SkinTurns skinTurns(const Rig& rig, const Pose& pose, size_t stride, const std::optional<Aabb>& box,
                    const std::optional<double>& maxOrganMm = std::nullopt) {
    SkinTurns out;
    for (const Vec3& v : skinMeshVertices(rig, pose, stride))
        if (!box || box->contains(v)) out.points.push_back(v);
    const PosedSkin posed = posedSkin(rig, pose);
    out.turnDeg.assign(out.points.size(), -1.0);
    tbb::parallel_for(size_t(0), out.points.size(), [&](size_t i) {
        out.points[i] = ontoSkin(posed.skin, out.points[i]);
        if (maxOrganMm && posed.internal->value(out.points[i]) > *maxOrganMm) return;
        out.turnDeg[i] = largestNormalTurnDeg(posed.skin, out.points[i], 0.5);
    });
    return out;
}

// Prints a SkinTurns measure and checks it: more than minPoints measured, at most allowedOver60
// turns over 60 degrees within 0.5 mm, every turn below allowedLargest; `where` says in the
// message which skin was measured.
void expectFewSharpTurns(const SkinTurns& turns, size_t minPoints, size_t allowedOver60,
                         double allowedLargest, const std::string& where, const std::string& what) {
    ASSERT_GT(turns.points.size(), minPoints) << what;
    const size_t at = turns.largest(), over60 = turns.over(60.0);
    std::cout << what << ": over " << turns.points.size() << " skin points " << where
              << ", the normal turns by more than 60 degrees within 0.5 mm at " << over60
              << " (at most " << turns.turnDeg[at] << " at " << turns.points[at].transpose()
              << " mm)\n";
    EXPECT_LE(over60, allowedOver60) << what;
    EXPECT_LT(turns.turnDeg[at], allowedLargest) << what << " at " << turns.points[at].transpose();
}

// The thumb's metacarpal and thenar regions are clipped at the mid-surface to the other digits
// (Contact between fingers) and meet it at an angle across the first web space and along the
// thenar's ulnar side. With a plain maximum the clip cut ridges there. Over the skin's vertices
// in a box around them (every other vertex of the rest pose's 1 mm mesh, each moved onto the
// function), the normal turned by up to 120 degrees within 0.5 mm on the built-in hand (at the
// thenar's ulnar edge) and 93 on MyoHand (the dorsal first web space). With the clip's smooth
// maximum (skinContactBlendMm, 1 mm) it turns by at most 38 and 35 degrees.
void expectNoRidgeWhereTheThumbIsClipped(const Rig& rig, const Aabb& box, const std::string& what) {
    const SkinTurns turns =
        skinTurns(rig, restPose(rig), 2, box); // every other vertex: ~1 per mm^2
    ASSERT_GT(turns.points.size(), 5000u) << what;
    const size_t at = turns.largest();
    const double largest = turns.turnDeg[at];
    EXPECT_LT(largest, 60.0) << what << " at " << turns.points[at].transpose();
    std::cout << what << ": over " << turns.points.size()
              << " skin points around the thumb's clip, the normal turns by at most " << largest
              << " degrees within 0.5 mm (at " << turns.points[at].transpose() << ")\n";
}

TEST(Skin, NoRidgeWhereTheThumbIsClipped) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (about 10^6 skin evaluations)";
    Aabb box;
    box.expand(Vec3(28, -320, -40));
    box.expand(Vec3(70, -265, 60));
    expectNoRidgeWhereTheThumbIsClipped(builtinRig(), box, "built-in");
}

TEST(Skin, NoRidgeWhereTheThumbIsClippedMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    Aabb box;
    box.expand(Vec3(40, -300, -40));
    box.expand(Vec3(75, -230, 80));
    expectNoRidgeWhereTheThumbIsClipped(myohandSkinRig(dir), box, "MyoHand");
}

// In a fist the thumb lies against the side of the index metacarpal. Its regions are clipped at
// the mid-surface to the index's bones, but the index metacarpal's skin is the palm's group,
// never clipped: the thumb's clipped face ended on the palm's skin, standing out of it by up to
// 0.65 mm (built-in), and the plain union left a slit along the side of the fist. Over every
// vertex of the fist's 1 mm skin mesh in a box around it (each moved onto the function), the
// normal turned by more than 60 degrees within 0.5 mm at 122 of 4,071 (at most 168) built-in
// and 32 of 6,834 (at most 116) on MyoHand; with the thumb joined to the palm smoothly where its
// clip ends on it (SkinPrimitive::value, kThumbPalmBlendMm) at 6 (at most 77) and 11 (at most 79).
void expectNoSlitWhereTheThumbLiesOnThePalm(const Rig& rig, const Aabb& box, size_t allowedOver60,
                                            const std::string& what) {
    const SkinTurns turns = skinTurns(rig, animationPose(rig, "fist", -1), 1, box);
    expectFewSharpTurns(turns, 3000, allowedOver60, 100.0,
                        "where the fist's thumb lies on the palm", what);
}

TEST(Skin, NoSlitWhereTheThumbLiesOnThePalmInAFist) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (about 10^6 skin evaluations)";
    Aabb box;
    box.expand(Vec3(45, -322, 6));
    box.expand(Vec3(62, -292, 28));
    expectNoSlitWhereTheThumbLiesOnThePalm(builtinRig(), box, 15, "built-in");
}

TEST(Skin, NoSlitWhereTheThumbLiesOnThePalmInAFistMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    Aabb box;
    box.expand(Vec3(40, -305, 12));
    box.expand(Vec3(62, -262, 36));
    expectNoSlitWhereTheThumbLiesOnThePalm(myohandSkinRig(dir), box, 20, "MyoHand");
}

// A sharp mark on the skin: turns over some angle (SkinTurns) grouped by place.
struct SharpMark {
    Vec3 at; ///< the sharpest point of the mark (mm)
    double largestDeg = 0;
    size_t count = 0; ///< how many measured points turn by more than the angle
};

// The turns over deg grouped greedily, sharpest first: each joins the first mark whose sharpest
// point lies within radiusMm, or starts a new one. Sharpest mark first.
std::vector<SharpMark> sharpMarks(const SkinTurns& turns, double deg, double radiusMm) {
    std::vector<size_t> order;
    for (size_t i = 0; i < turns.points.size(); ++i)
        if (turns.turnDeg[i] > deg) order.push_back(i);
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return turns.turnDeg[a] > turns.turnDeg[b]; });
    std::vector<SharpMark> marks;
    for (size_t i : order) {
        auto mark = std::find_if(marks.begin(), marks.end(), [&](const SharpMark& m) {
            return (m.at - turns.points[i]).norm() < radiusMm;
        });
        if (mark == marks.end())
            marks.push_back({turns.points[i], turns.turnDeg[i], 1});
        else
            ++mark->count;
    }
    return marks;
}

// Over the whole skin of a pose (every other vertex of the 1 mm mesh, each moved onto the
// function, about one per square millimetre), no more than allowedMarks places where the normal
// turns by more than 60 degrees within 0.5 mm, none by allowedLargest or more; the region tests
// above each look in a box, this one everywhere, so that a change that fixes one place and marks
// another is seen. Prints every mark over 45 degrees (a census of what is left, docs/skin.md,
// Known limits, "Sharp marks left"). Session 37 (2026-12-25): built-in rest none over 60 (the
// sharpest 55.6 degrees, at the middle-ring web's back), spread one (75.4, at the index's base,
// where the thumb's contact clip fades out by the index's bones' distance); MyoHand rest four
// (64-78 at the bottoms of the webs; a fifth, 112.6 at the forearm's cut end by the elbow, until
// session 38 cut the paths from the humerus at the elbow).
void expectFewSharpMarks(const Rig& rig, const Pose& pose, size_t allowedMarks,
                         double allowedLargest, const std::string& what) {
    const SkinTurns turns = skinTurns(rig, pose, 2, std::nullopt);
    ASSERT_GT(turns.points.size(), 50000u) << what;
    const std::vector<SharpMark> over45 = sharpMarks(turns, 45.0, 4.0);
    size_t marks60 = 0;
    std::cout << what << ": over " << turns.points.size()
              << " skin points, marks where the normal turns by more than 45 degrees within 0.5 mm "
                 "(4 mm apart):\n";
    for (const SharpMark& m : over45) {
        marks60 += m.largestDeg > 60.0;
        std::cout << "  " << m.largestDeg << " degrees at " << m.at.transpose() << " mm ("
                  << m.count << " points)\n";
    }
    EXPECT_LE(marks60, allowedMarks) << what << ": marks over 60 degrees";
    if (!over45.empty()) {
        EXPECT_LT(over45.front().largestDeg, allowedLargest)
            << what << " at " << over45.front().at.transpose();
    }
}

TEST(Skin, FewSharpMarksAnywhere) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (about 10^7 skin evaluations)";
    const Rig& rig = builtinRig();
    expectFewSharpMarks(rig, restPose(rig), 0, 60.0, "built-in, rest");
    expectFewSharpMarks(rig, animationPose(rig, "spread", -1), 1, 80.0, "built-in, spread");
}

TEST(Skin, FewSharpMarksAnywhereMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    expectFewSharpMarks(rig, restPose(rig), 5, 90.0, "MyoHand, rest");
}

// Where a group's fit passes under the organs moved out by the minimum thickness (over a tendon's
// ridge no control point sits on), the minimum forms the skin. Met by a plain minimum it cut
// creases along the ridge's edges: over the rest skin's vertices within 1.25 mm of the organs
// (every third of the 1 mm mesh, each moved onto the function), the normal turned by more than
// 30 degrees within 0.5 mm at 66 of 521 on the built-in hand (at most 59) and at 248 of 1,161 on
// MyoHand (at most 102); with the blend's radius set to zero here, at 70 and 76. Met by the
// smooth minimum (kMinThicknessBlendMm, 1.5 mm), the skin lifts off the minimum at most of them.
// Every vertex of the mesh is checked since 2026-12-24 (session 28): every third one missed most
// of the crease on MyoHand's middle finger's back where the index group's support begins, so the
// test passed or failed by which vertices a change elsewhere happened to put there. Over every
// vertex: 0 of 354 on the built-in hand (at most 21 degrees); on MyoHand 8 of 608 (at most 73,
// at that crease, about (24, -360, 49.6) mm; docs/skin.md, Known limits). Since the minimum
// layer holds soft tissue (session 29): 0 of 431 (at most 23) and 10 of 643 (at most 74).
void expectNoCreaseAtTheMinimumThickness(const Rig& rig, size_t allowedOver30,
                                         double allowedLargest, const std::string& what) {
    const SkinTurns turns =
        skinTurns(rig, restPose(rig), 1, std::nullopt, rig.skin.minThicknessMm + 0.25);
    const size_t near = turns.measured(), over30 = turns.over(30.0);
    const size_t worst = turns.largest();
    const double largest = turns.turnDeg[worst];
    std::cout << what << ": of " << near
              << " skin points within 1.25 mm of the organs, the normal turns by more than 30 "
                 "degrees within 0.5 mm at "
              << over30 << " (at most " << largest << " at " << turns.points[worst].transpose()
              << " mm)\n";
    EXPECT_GT(near, 0u) << what << ": the skin meets the minimum layer nowhere, nothing measured";
    EXPECT_LE(over30, allowedOver30) << what;
    EXPECT_LT(largest, allowedLargest) << what;
}

TEST(Skin, NoCreaseAtTheMinimumThickness) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (about 10^6 skin evaluations)";
    // Since the digits are levelled (session 33) the built-in rest skin comes within 1.25 mm of
    // the organs nowhere; without the levelling it does at a few vertices, where the smooth
    // minimum is checked.
    Rig unlevelled = builtinRig();
    clearSkinLevelling(unlevelled);
    expectNoCreaseAtTheMinimumThickness(unlevelled, 0, 60.0, "built-in, unlevelled");
}

TEST(Skin, NoCreaseAtTheMinimumThicknessMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectNoCreaseAtTheMinimumThickness(myohandSkinRig(dir), 14, 80.0, "MyoHand");
}

// The minimum layer is the organs joined by a smooth union (kSoftTissueBlendMm, 1.5 mm: soft
// tissue filling the valley where a tendon meets a bone), so the skin has no sharp-edged groove
// where it meets the layer or is formed by it. Over the rest skin's vertices within 3 mm of the
// organs (every third of the 1 mm mesh, each moved onto the function), the share where the
// normal turns by more than 20 degrees within 0.5 mm (2026-12-24, session 29): with the plain
// minimum 1.79 % on the built-in hand and 1.83 % on MyoHand (540 of 30,120 and 909 of 49,615);
// with the smooth union 0.78 % and 1.22 % (234 of 30,161 and 607 of 49,765).
void expectSoftTissueInTheMinimumLayer(const Rig& rig, double allowedShareOver20,
                                       const std::string& what) {
    const SkinTurns turns = skinTurns(rig, restPose(rig), 3, std::nullopt, 3.0);
    const size_t near = turns.measured(), over20 = turns.over(20.0);
    ASSERT_GT(near, 5000u) << what;
    const double share = double(over20) / double(near);
    std::cout << what << ": of " << near
              << " skin points within 3 mm of the organs, the normal turns by more than 20 "
                 "degrees within 0.5 mm at "
              << over20 << " (" << 100.0 * share << " %)\n";
    EXPECT_LE(share, allowedShareOver20) << what;
}

TEST(Skin, SoftTissueInTheMinimumLayer) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (about 10^6 skin evaluations)";
    expectSoftTissueInTheMinimumLayer(builtinRig(), 0.012, "built-in");
}

TEST(Skin, SoftTissueInTheMinimumLayerMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    expectSoftTissueInTheMinimumLayer(myohandSkinRig(dir), 0.015, "MyoHand");
}

// Where two fingers' skins and the palm's meet at the bottom of a web, the palm's group joins the
// two digits' smooth union by a smooth union of 0.5 mm (kWebUnionBlendMm). With the plain union
// the palm's surface crossed zero just before the digits' union did and left crevices. Over
// every vertex of the rest pose's 1 mm mesh in a box over the fingers' bases (built-in: all four
// webs, both sides; MyoHand: around the index-middle palmar fold), each moved onto the function,
// the normal turned by more than 60 degrees within 0.5 mm at 28 of 10,983 (built-in, at most
// 115) and 92 of 819 (MyoHand, at most 172, the fold); with the union at 12 and 63 (at most
// 116, the slit at the built-in middle-ring web's back that it leaves, and 120). Session 34:
// 0 and 0 (at most 53 and 39 degrees) since the phalanges' contact clip is a smooth maximum;
// with the plain one 13 and 0 (96 at the built-in middle-ring web's back, where the ring
// finger's round base met its clip, and 51).
void expectWebBottomsWithoutCrevices(const Rig& rig, const Aabb& box, size_t allowedOver60,
                                     double allowedLargest, const std::string& what) {
    const SkinTurns turns = skinTurns(rig, restPose(rig), 1, box);
    expectFewSharpTurns(turns, 200, allowedOver60, allowedLargest, "at the web's bottom", what);
}

TEST(Skin, WebBottomsWithoutCrevices) {
    if (test::sanitizedRun()) GTEST_SKIP() << "Release suite only (about 10^6 skin evaluations)";
    Aabb box;
    box.expand(Vec3(-12, -352, 5));
    box.expand(Vec3(40, -336, 40));
    expectWebBottomsWithoutCrevices(builtinRig(), box, 3, 75.0, "built-in");
}

TEST(Skin, WebBottomsWithoutCrevicesMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    Aabb box;
    box.expand(Vec3(22, -340, 17));
    box.expand(Vec3(34, -328, 29));
    expectWebBottomsWithoutCrevices(myohandSkinRig(dir), box, 3, 70.0, "MyoHand");
}

// A finger's skin may pass the mid-surface to the next digit in the palmar web
// (SkinRegionField::webOverlapMm), but only beside the finger (kWebLateralMm): in MyoHand's
// spread the ring finger's fit, let past that mid-surface 20 mm to the side of its axis, came up
// on the middle finger's radial side as a thin sheet about zero, which the grid sampled as
// a torn patch in the index-middle palmar web. Along a line through it (z = 16 .. 22 mm) the skin
// function's smallest value was -0.005 mm; with the overlap only beside the finger it is 0.93.
TEST(Skin, NoSheetOfTheNextFingerInTheSpreadWebMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    const PosedSkin spread = posedSkin(rig, animationPose(rig, "spread", -1));
    double smallest = OrganField::kFarOutside;
    for (double z = 16.0; z <= 22.0; z += 0.1)
        smallest = std::min(smallest, spread.skin.value(Vec3(27.3, -337.9, z)));
    std::cout << "MyoHand spread, index-middle palmar web: the skin function's smallest value "
                 "along the line "
              << smallest << " mm\n";
    EXPECT_GT(smallest, 0.5);
}

// Where a digit's points end over the palm its skin fades onto the palm's instead of ending in
// a cliff: MyoHand's middle finger wraps its extensor tendon in a ridge about 3.5 mm high that
// ends about 7 mm proximal of the knuckle. Along four lines over the ridge's crest (x = 21-24 mm,
// y = -328 .. -315 mm, heights from z = 40 mm up) the steepest slope between 0.25 mm steps was
// 1.14 before the fade (the group's weight ran out within 0.7 mm) and is 0.41.
TEST(Skin, DigitSkinEndsOverThePalmWithoutACliffMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    const PosedSkin rest = restSkin(rig);
    const OrganField& skin = rest.skin;
    std::vector<Vec3> starts;
    for (double x = 21; x <= 24; x += 1)
        starts.push_back(Vec3(x, -328, 40));
    const HeightProfile ridge = heightProfile(skin, starts, Vec3::UnitY(), 13, Vec3::UnitZ());
    EXPECT_GT(ridge.highestMm, 5.0); // the lines run over the skin, not through a gap
    EXPECT_LT(ridge.steepest, 0.6);
    std::cout << "MyoHand middle finger's extensor ridge end: steepest slope " << ridge.steepest
              << "\n";
}

// Where the skin spans a wide groove of the internal structure, its regions weigh it down to
// the groove's floor (the points' inward reach is gated only where the organs lie more than
// 11 mm below): gated at 6-8 mm, the weight fell to the fallback's just under the surface, and
// the fallback (the organs moved out by the minimum thickness) cut slits and steps 2-3 mm deep
// into the skin. Steepest slope between 0.25 mm steps, MyoHand at rest: on the forearm beside
// the ulna (x = -9 .. -2 mm, y = -125 .. -80 mm, heights from z = 0 toward the palm) 20.5 with
// the gate at 6 mm, 1.97 at 11; on the back of the hand between the diverging extensor tendons
// (x = 12 .. 40 mm, y = -300 .. -265 mm, from z = 30 mm up) 6.15 and 1.94; across the dorsal
// side of the first web space, where a slit ran along its free edge (x ~ 44 mm, y = -292 ..
// -286 mm), 24.4 and 0.72 (14.3 with the gate at 8 mm).
TEST(Skin, SpansWideGroovesWithoutSlitsMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    const PosedSkin rest = restSkin(rig);
    const OrganField& skin = rest.skin;
    std::vector<Vec3> forearmStarts, backStarts;
    for (double y = -125; y <= -80; y += 5)
        forearmStarts.push_back(Vec3(-9, y, 0));
    for (double y = -300; y <= -265; y += 2.5)
        backStarts.push_back(Vec3(12, y, 30));
    const HeightProfile forearm =
        heightProfile(skin, forearmStarts, Vec3::UnitX(), 7, -Vec3::UnitZ());
    const HeightProfile back = heightProfile(skin, backStarts, Vec3::UnitX(), 28, Vec3::UnitZ());
    // The web's lines run across its dorsal face, heights along the face's normal.
    const Vec3 webNormal = Vec3(0.666, 0, 0.747).normalized();
    std::vector<Vec3> webStarts;
    // From 1 mm proximal of the free edge (y = -290 mm since the candidates stand on crests,
    // session 31; before, the lines started at -290 and their lowest height was 3.45 mm).
    for (double y = -289; y <= -284; y += 1)
        webStarts.push_back(Vec3(42.9, y, 12.9));
    const HeightProfile web =
        heightProfile(skin, webStarts, Vec3(-0.227, 0, 0.974).normalized(), 8, webNormal);
    EXPECT_GT(forearm.lowestMm, 1.0); // the lines run under the skin
    EXPECT_GT(back.lowestMm, 1.0);
    EXPECT_GT(web.lowestMm, 1.0);
    EXPECT_LT(forearm.steepest, 3.0);
    EXPECT_LT(back.steepest, 3.0);
    EXPECT_LT(web.steepest, 3.0);
    std::cout << "MyoHand steepest slopes: forearm beside the ulna " << forearm.steepest
              << ", back of the hand " << back.steepest << ", first web space " << web.steepest
              << "\n";
}

// The skin's function has no jumps near its surface. Along lines through the control points
// (6 mm long, the 6 axes of an icosahedron; rest pose, and the built-in fist at every other
// point), sampled every 0.02 mm within 1.5 mm of the surface: wherever the value changes by
// more than 0.04 mm between two samples, the interval is halved 14 times (to about 1e-6 mm) toward
// the larger change. A steep but continuous value shrinks with the interval; a jump stays. Until
// 2026-12-22 a digit group whose weight had nearly faded (its value the fallback, I - 1 mm) still
// took part in the digits' smooth union with its full 2 mm radius and lifted the skin by up to 0.5
// mm, in patches that ended where that weight reached zero: beads and seams along the fingers'
// backs. Then 453 of 7878 lines built-in (fist: 307 of 2706) and 394 of 10566 MyoHand jumped, by
// up to 0.50 mm; since, none (the largest change left over 1e-6 mm is below 1e-4 mm).
struct SkinJumps {
    size_t lines = 0, jumps = 0;
    double largestMm = 0;
    Vec3 largestAt = Vec3::Zero();
};
SkinJumps skinJumps(const Rig& rig, const Pose& pose, size_t pointStride) {
    const PosedSkin posed = posedSkin(rig, pose);
    const OrganField& skin = posed.skin;
    const std::vector<PlacedSkinPoint> placed = placeSkinPoints(
        rig, posed.world, *posed.internal, digitBoneFields(rig, posed.internal->organs().front()));
    std::vector<Vec3> centres;
    for (size_t i = 0; i < placed.size(); i += pointStride)
        if (placed[i].kept) centres.push_back(placed[i].positionMm);
    const double phi = 0.5 * (1.0 + std::sqrt(5.0));
    const Vec3 axes[6] = {Vec3(0, 1, phi),  Vec3(0, -1, phi), Vec3(1, phi, 0),
                          Vec3(-1, phi, 0), Vec3(phi, 0, 1),  Vec3(-phi, 0, 1)};
    constexpr double kStepMm = 0.02, kHalfLengthMm = 3.0, kBandMm = 1.5, kSuspectMm = 0.04;
    constexpr double kJumpMm = 0.01;
    std::vector<SkinJumps> perCentre(centres.size());
    tbb::parallel_for(size_t(0), centres.size(), [&](size_t i) {
        SkinJumps& out = perCentre[i];
        for (const Vec3& axis : axes) {
            const Vec3 d = axis.normalized();
            ++out.lines;
            double worstMm = 0;
            Vec3 worstAt = centres[i];
            double s0 = -kHalfLengthMm, v0 = skin.value(centres[i] + s0 * d);
            for (double s1 = s0 + kStepMm; s1 <= kHalfLengthMm; s1 += kStepMm) {
                const double v1 = skin.value(centres[i] + s1 * d);
                if (std::abs(v1 - v0) > kSuspectMm &&
                    std::min(std::abs(v0), std::abs(v1)) < kBandMm) {
                    double a = s0, b = s1, va = v0, vb = v1;
                    for (int it = 0; it < 14; ++it) {
                        const double m = 0.5 * (a + b), vm = skin.value(centres[i] + m * d);
                        if (std::abs(vm - va) >= std::abs(vb - vm))
                            b = m, vb = vm;
                        else
                            a = m, va = vm;
                    }
                    if (std::abs(vb - va) > worstMm) {
                        worstMm = std::abs(vb - va);
                        worstAt = centres[i] + a * d;
                    }
                }
                s0 = s1;
                v0 = v1;
            }
            out.jumps += worstMm > kJumpMm;
            if (worstMm > out.largestMm) {
                out.largestMm = worstMm;
                out.largestAt = worstAt;
            }
        }
    });
    SkinJumps total;
    for (const SkinJumps& c : perCentre) {
        total.lines += c.lines;
        total.jumps += c.jumps;
        if (c.largestMm > total.largestMm) {
            total.largestMm = c.largestMm;
            total.largestAt = c.largestAt;
        }
    }
    return total;
}

void expectNoSkinJumps(const SkinJumps& jumps, const std::string& what) {
    EXPECT_GT(jumps.lines, 500u) << what;
    EXPECT_EQ(jumps.jumps, 0u) << what << ": largest " << jumps.largestMm << " mm at "
                               << jumps.largestAt.transpose();
    std::cout << what << ": " << jumps.jumps << " of " << jumps.lines
              << " lines jump, largest change over 1e-6 mm " << jumps.largestMm << " mm\n";
}

TEST(Skin, ValueIsContinuousNearTheSurfaceBuiltinHand) {
    // Every control point in Release; every 4th under the sanitizers (about 10x slower).
    const Rig& rig = builtinRig();
    const size_t stride = test::sanitizedRun() ? 4 : 1;
    expectNoSkinJumps(skinJumps(rig, restPose(rig), stride), "built-in");
    expectNoSkinJumps(skinJumps(rig, animationPose(rig, "fist", -1), 2 * stride), "built-in fist");
}

TEST(Skin, ValueIsContinuousNearTheSurfaceMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    expectNoSkinJumps(skinJumps(rig, restPose(rig), 1), "MyoHand");
}

// Index and middle fingers pressed together: their control points stop at the mid-surface
// between the two digits' bones (soft tissue compressed), and no organ leaves the skin.
TEST(Skin, FingersPressedTogetherMeetAtTheMidSurface) {
    const Rig& rig = builtinRig();
    const nlohmann::json doc = {{"2proxph", {{"abd", -8}}}, {"3proxph", {{"abd", 5}}}};
    const Pose pose = poseFromJson(rig, doc, "pressed");
    const std::vector<Rigid> world = worldFromBone(rig, pose);
    const auto internal = skinInternalField(rig, world, 4.0);
    const DigitBoneFields digits = digitBoneFields(rig, internal->organs().front());
    const std::vector<PlacedSkinPoint> placed = placeSkinPoints(rig, world, *internal, digits);
    size_t contact = 0;
    for (size_t i = 0; i < placed.size(); ++i) {
        const SkinRegion& region = rig.skin.regions[rig.skin.points[i].region];
        if (region.chain == 0) continue;
        // No point moves across the mid-surface to another digit (it may start beyond it where
        // the two digits' organs themselves overlap).
        EXPECT_LE(digitContactValue(digits, region.chain, placed[i].positionMm),
                  std::max(1e-6, digitContactValue(digits, region.chain, placed[i].surfaceMm)))
            << region.name;
        if (placed[i].contact && (region.chain == 2 || region.chain == 3)) ++contact;
    }
    EXPECT_GT(contact, 5u);
    // The pressed pose's skin still encloses everything.
    expectEnclosed(rig, pose, "pressed");
    // At rest the fingers are apart: no contact between index and middle.
    const std::vector<Rigid> rest = worldFromBone(rig, restPose(rig));
    const auto restInternal = skinInternalField(rig, rest, 4.0);
    const auto restPlaced = placeSkinPoints(rig, rest, *restInternal,
                                            digitBoneFields(rig, restInternal->organs().front()));
    size_t restContact = 0;
    for (size_t i = 0; i < restPlaced.size(); ++i) {
        const int chain = rig.skin.regions[rig.skin.points[i].region].chain;
        restContact += restPlaced[i].contact && (chain == 2 || chain == 3);
    }
    EXPECT_LT(restContact, contact);
}

// Moving only the index finger refits only the regions whose points it moves and evaluates the
// organs' functions only near it; a frame built with the cache is identical to one built from
// scratch, every organ voxel for voxel, but for the skin's regions solved with their last
// factorisation updated (Hrbf::fit's reuse): their coefficients agree within 1e-10 of the
// system, and the values within the single-precision kernel's accuracy (0.01 mm; the values
// within 0.05 mm of the surface are evaluated in double).
TEST(Skin, IncrementalRefitMatchesFullRefit) {
    const Rig& rig = builtinRig();
    FrameOptions options;
    options.voxelSizeMm = test::sanitizedVoxel(1.5, 2.5); // compares two refits: any voxel will do
    FrameCache cache;
    const FrameResult first = sampleFrame(rig, restPose(rig), options, &cache);
    EXPECT_EQ(first.skin.refittedRegions.size(), first.skin.regions);
    const Pose wave = animationPose(rig, "index-wave", 3);
    const FrameResult cached = sampleFrame(rig, wave, options, &cache);
    const FrameResult fresh = sampleFrame(rig, wave, options);
    EXPECT_EQ(fresh.skin.refittedRegions.size(), fresh.skin.regions);
    // Solved again: the index's regions and those fitting points on organs it moves (the first
    // dorsal interosseous reaches the thumb's metacarpal, the tendons slide over the palm), never
    // the ring or the little finger's (docs/skin.md). Measured: 11 of 22, at most 11 in the clang
    // sanitizer build (10 and 11 before the palm's regions fitted each other's points 2 R
    // inward, which added 4mc).
    EXPECT_GT(cached.skin.refittedRegions.size(), 0u);
    EXPECT_LE(cached.skin.refittedRegions.size(), cached.skin.regions / 2);
    // None of them with its last factorisation updated: that pays on systems of 2,000 unknowns
    // and more (the built-in hand has none), and the built-in wrist's moved too much from the rest
    // pose (MyoHand's wrist is updated in the wave, docs/skin.md;
    // Hrbf.ReusedFactorizationGivesTheFreshFit).
    EXPECT_LE(cached.skin.updatedRegions, cached.skin.refittedRegions.size());
    EXPECT_EQ(fresh.skin.updatedRegions, 0u);
    std::string refitted;
    for (uint32_t r : cached.skin.refittedRegions) {
        const SkinRegion& region = rig.skin.regions[r];
        EXPECT_NE(skinBlendGroup(rig, region), 4) << region.name;
        EXPECT_NE(skinBlendGroup(rig, region), 5) << region.name;
        refitted += " " + region.name;
    }
    std::cout << "refitted in the wave:" << refitted << "\n";
    ASSERT_EQ(cached.grids.size(), fresh.grids.size());
    for (size_t g = 0; g < fresh.grids.size(); ++g) {
        const auto a = openvdb::gridPtrCast<openvdb::FloatGrid>(cached.grids[g]);
        const auto b = openvdb::gridPtrCast<openvdb::FloatGrid>(fresh.grids[g]);
        ASSERT_TRUE(a && b);
        EXPECT_EQ(a->getName(), b->getName());
        EXPECT_EQ(a->activeVoxelCount(), b->activeVoxelCount()) << a->getName();
        const float tolerance = a->getName() == "skin" ? 0.01f : 0.0f;
        EXPECT_EQ(test::differingValues(*a, *b, tolerance), 0u) << a->getName();
        EXPECT_EQ(test::differingValues(*b, *a, tolerance), 0u) << a->getName();
        // Tendons and muscles were evaluated again only near the index finger and the tendons
        // it pulls. The skin copies little: the regions refitted because their fits interpolate
        // the index's points reach over nearly all of it (docs/performance.md). The bones are
        // not evaluated at all: their rest grids are moved, only the index's three phalanges.
        const NarrowBandStats& s = cached.organs[g].stats;
        const size_t all = fresh.organs[g].stats.fieldEvaluations;
        if (a->getName() == "bone") {
            EXPECT_GT(all, 0u);
            EXPECT_EQ(s.fieldEvaluations, 0u);
            EXPECT_EQ(cached.organs[g].bonesMoved, 3u);
            EXPECT_EQ(fresh.organs[g].bonesMoved, 3u);
            continue;
        }
        EXPECT_EQ(s.fieldEvaluations + s.reusedEvaluations, all) << a->getName();
        if (a->getName() != "skin") {
            EXPECT_GT(s.reusedEvaluations, all / 3) << a->getName();
        }
        std::printf("%-7s evaluated %zu, copied %zu of %zu\n", a->getName().c_str(),
                    s.fieldEvaluations, s.reusedEvaluations, all);
    }
    // The same pose again: nothing to solve.
    const FrameResult again = sampleFrame(rig, wave, options, &cache);
    EXPECT_EQ(again.skin.refittedRegions.size(), 0u);
    for (const OrganSampling& o : again.organs) { // all but the sign of a few tiles is copied
        if (o.organ == "bone") {
            EXPECT_EQ(o.bonesMoved, 0u);
            EXPECT_EQ(o.stats.fieldEvaluations, 0u);
        } else {
            EXPECT_LT(o.stats.fieldEvaluations, o.stats.reusedEvaluations / 20) << o.organ;
        }
    }
}

// MyoHand's wrist region (866 points, 3,468 unknowns) keeps its factorisation, and the index
// wave's frames solve it by updating that for the points that moved, were dropped (no longer
// exposed) or were added since. Frame 2 drops two of its points since the rest pose, frame 3
// moves some: both are updated, and the skin function is the fresh frames' (docs/skin.md,
// "Incremental frames"; Hrbf.ReusedFactorizationGivesTheFreshFit).
TEST(Skin, UpdatedFactorisationsGiveTheFreshSkinMyoHand) {
    HANDVDB_REQUIRE_MYOHAND(dir);
    HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS();
    const Rig& rig = myohandSkinRig(dir);
    auto skinFor = [&](const Pose& pose, SkinFitCache* cache, SkinFrameStats& stats) {
        const std::vector<Rigid> world = worldFromBone(rig, pose);
        const auto internal = skinInternalField(rig, world, 4.0);
        return skinField(rig, world, internal, internal->organs().front(), 4.0, cache, &stats);
    };
    SkinFitCache cache;
    SkinFrameStats stats;
    skinFor(restPose(rig), &cache, stats);
    EXPECT_EQ(stats.updatedRegions, 0u);
    for (const int frame : {2, 3}) {
        SCOPED_TRACE("wave frame " + std::to_string(frame));
        SkinFrameStats cachedStats, freshStats;
        const Pose pose = animationPose(rig, "index-wave", frame);
        const OrganField cached = skinFor(pose, &cache, cachedStats);
        const OrganField fresh = skinFor(pose, nullptr, freshStats);
        EXPECT_GE(cachedStats.updatedRegions, 1u);
        EXPECT_EQ(freshStats.updatedRegions, 0u);
        // On and around the skin: its flood's seeds and points 1.5 mm off them.
        double worst = 0;
        size_t compared = 0;
        for (const Vec3& p : fresh.surfacePoints())
            for (const Vec3& d :
                 {Vec3(0, 0, 0), Vec3(1.5, 0, 0), Vec3(0, -1.5, 0), Vec3(0, 0, 1.5)}) {
                worst = std::max(worst, std::abs(cached.value(p + d) - fresh.value(p + d)));
                ++compared;
            }
        EXPECT_GT(compared, 1000u);
        EXPECT_LT(worst, 1e-4);
        std::printf("frame %d: %zu of %zu regions solved, %zu updated; skin within %.2g mm of "
                    "the fresh frame's at %zu points\n",
                    frame, cachedStats.refittedRegions.size(), cachedStats.regions,
                    cachedStats.updatedRegions, worst, compared);
    }
}

#include "skin/SkinLevelling.h"

#include "core/Error.h"
#include "skeleton/Pose.h"
#include "skin/SkinField.h"
#include "skin/SkinPoints.h"
#include "skin/SkinRegions.h"

#include <Eigen/Cholesky>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace handvdb {

namespace {

// A point whose neighbours' weighted centroid lies farther than kOneSidedStart of the radius
// from it (skinOneSidedness: tangential to their mean normal) is at the border of its neighbourhood
// (where the palm's group ends), and is raised the less, not at all from kOneSidedEnd on: the plane
// through neighbours to one side of a convex surface passes above the point (by 0.26 mm at a corner
// of a patch of a 40 mm sphere). On a 3 mm grid with R = 12 mm the share is 0.32 at a corner, 0.22
// on a straight border, 0.10 one row in and 0.03 two rows in.
constexpr double kOneSidedStart = 0.15;
constexpr double kOneSidedEnd = 0.25;
// A digit's levelling fades in over this length (mm) past its web (skinWebLengthMm), where the
// palm's skin joins the two fingers'.
constexpr double kWebFadeMm = 4.0;
// The back of the hand and wrist (the palm's group, dorsal side) is levelled by this share of
// the palmar side's: its skin is thin and loose, and in a lean hand the extensor tendons show
// through it as low ridges, but not the lumps between the control points and over the carpals.
// A dorsal point fills at most half its groove's depth (1.5 mm) and turns its normal halfway.
// The back's roughness (SkinLevelling tests) falls 0.59 -> 0.35 mm built-in, 0.92 -> 0.78
// MyoHand; levelled in full, 0.25 / 0.68, the tendons no longer show (docs/skin.md, Thickness).
constexpr double kBackLevelShare = 0.5;

// A point's plane is fitted when at least this many points (itself included) lie within its
// radius with normals near its own. On the forearm and the wrist the 16 mm bridge leaves few
// points (skinBridgeRadiusMm); with 6, as for the quadric's twice its unknowns, a point there with
// four such neighbours stayed in a groove and pulled a dent 1.5 mm deep into the back of the
// built-in forearm (docs/skin.md, Thickness, "The skin is levelled").
constexpr int kMinPlaneNeighbours = 5;
// A quadric's curvature needs neighbours all round: twice its six unknowns.
constexpr int kMinQuadricNeighbours = 12;

struct NeighbourFit {
    double heightMm = 0;        ///< the fit's height above the point along its normal
    Vec3 normal = Vec3::Zero(); ///< the fit's unit normal at the point
    double oneSidedness = 0;    ///< skinOneSidedness of the neighbours
};

// The plane (options.quadric: the quadric) fitted to the neighbours of point `centre`; false when
// fewer than twice its unknowns' count of neighbours fit it.
bool neighbourFit(const std::vector<Vec3>& positions, const std::vector<Vec3>& normals,
                  size_t centre, const LevellingOptions& options, NeighbourFit& out) {
    const Vec3& x = positions[centre];
    const Vec3& n = normals[centre];
    const Vec3 u = n.unitOrthogonal(), v = n.cross(u);
    const double r2 = options.radiusMm * options.radiusMm;
    // Height h = a + b u + c v (+ d u^2 + e u v + f v^2) by weighted least squares (the normal
    // equations, 3 x 3 or 6 x 6). All points are visited: a group has a few hundred.
    using Matrix6 = Eigen::Matrix<double, 6, 6>;
    using Vector6 = Eigen::Matrix<double, 6, 1>;
    Matrix6 lhs = Matrix6::Zero();
    Vector6 rhs = Vector6::Zero();
    SkinRegionField::NeighbourMoments moments;
    int count = 0;
    for (size_t j = 0; j < positions.size(); ++j) {
        const Vec3 d = positions[j] - x;
        const double d2 = d.squaredNorm();
        if (d2 >= r2 || normals[j].dot(n) < options.normalCosine) continue;
        const double t = 1.0 - d2 / r2, w = t * t;
        const double du = d.dot(u), dv = d.dot(v);
        Vector6 row;
        row << 1.0, du, dv, du * du, du * dv, dv * dv;
        lhs += w * row * row.transpose();
        rhs += w * d.dot(n) * row;
        moments.weight += w;
        moments.offset += w * d;
        moments.normal += w * normals[j];
        ++count;
    }
    if (count < (options.quadric ? kMinQuadricNeighbours : kMinPlaneNeighbours)) return false;
    Vector6 fit = Vector6::Zero();
    if (options.quadric)
        fit = lhs.ldlt().solve(rhs);
    else
        fit.head<3>() = lhs.topLeftCorner<3, 3>().ldlt().solve(rhs.head<3>());
    if (!fit.allFinite()) return false;
    out.heightMm = fit[0];
    out.normal = (n - fit[1] * u - fit[2] * v).normalized();
    out.oneSidedness = skinOneSidedness(moments, options.radiusMm);
    return true;
}

} // namespace

void levelPoints(const std::vector<Vec3>& positionsMm, const std::vector<Vec3>& normals,
                 const std::vector<double>& weights, const LevellingOptions& options,
                 std::vector<double>& fillMm, std::vector<Vec3>& levelledNormals) {
    const size_t n = positionsMm.size();
    if (normals.size() != n || weights.size() != n)
        throw Error("levelPoints: " + std::to_string(n) + " points, " +
                    std::to_string(normals.size()) + " normals and " +
                    std::to_string(weights.size()) + " weights");
    std::vector<Vec3> positions = positionsMm;
    fillMm.assign(n, 0.0);
    for (int it = 0; it < options.iterations; ++it) {
        std::vector<double> step(n, 0.0);
        tbb::parallel_for(size_t(0), n, [&](size_t i) {
            NeighbourFit fit;
            if (weights[i] <= 0.0 || !neighbourFit(positions, normals, i, options, fit)) return;
            const double inside = 1.0 - smoothStep((fit.oneSidedness - kOneSidedStart) /
                                                   (kOneSidedEnd - kOneSidedStart));
            const double room = weights[i] * options.maxFillMm - fillMm[i];
            step[i] = std::clamp(inside * weights[i] * fit.heightMm, 0.0, std::max(room, 0.0));
        });
        for (size_t i = 0; i < n; ++i) {
            positions[i] += step[i] * normals[i];
            fillMm[i] += step[i];
        }
    }
    levelledNormals = normals;
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        NeighbourFit fit;
        if (weights[i] <= 0.0 || !neighbourFit(positions, normals, i, options, fit)) return;
        levelledNormals[i] = (normals[i] + weights[i] * (fit.normal - normals[i])).normalized();
    });
}

LevellingOptions palmLevellingOptions() {
    return LevellingOptions();
}

LevellingOptions digitLevellingOptions() {
    LevellingOptions options;
    options.radiusMm = 16.0;
    options.maxFillMm = 2.0;
    options.quadric = true;
    return options;
}

void clearSkinLevelling(Rig& rig) {
    for (SkinControlPoint& cp : rig.skin.points) {
        cp.levelFillMm = 0;
        cp.levelledNormalBone = Vec3::Zero();
    }
}

void levelSkin(const InternalField& restInternal, Rig& rig) {
    clearSkinLevelling(rig);
    const std::vector<Rigid> world = worldFromBone(rig, restPose(rig));
    const std::vector<PlacedSkinPoint> placed = placeSkinPoints(
        rig, world, restInternal, digitBoneFields(rig, restInternal.organs().front()));
    std::vector<int> groups(placed.size(), -1);
    for (size_t i = 0; i < placed.size(); ++i)
        if (placed[i].kept)
            groups[i] = skinBlendGroup(rig, rig.skin.regions.at(rig.skin.points[i].region));
    for (int group = 0; group < SkinPrimitive::kGroups; ++group) {
        std::vector<size_t> members;
        std::vector<Vec3> positions, normals;
        std::vector<double> weights;
        for (size_t i = 0; i < placed.size(); ++i) {
            if (groups[i] != group) continue;
            members.push_back(i);
            positions.push_back(placed[i].positionMm);
            normals.push_back(placed[i].normal);
            const SkinRegion& region = rig.skin.regions[rig.skin.points[i].region];
            const Vec3 palmar = world.at(size_t(region.bone)).linear() * Vec3::UnitY();
            double weight = 1.0;
            if (group == 0) {
                // Only the palm's palmar side lies on a fat pad; its back is levelled by half.
                const double palmarShare = skinPalmarShare(placed[i].normal.dot(palmar));
                weight = palmarShare + kBackLevelShare * (1.0 - palmarShare);
            } else {
                // Nor a web's palmar side, where the palm's skin and two digits' meet: raised
                // there, the digits' stood out past the palm's (a crevice at the web's bottom).
                const SkinControlPoint& cp = rig.skin.points[i];
                const double web = skinWebLengthMm(rig, region);
                if (web > 0 && cp.bone == region.bone)
                    weight = std::max(smoothStep((cp.posBoneMm.x() - web) / kWebFadeMm),
                                      1.0 - skinPalmarShare(placed[i].normal.dot(palmar)));
            }
            weights.push_back(weight);
        }
        if (members.empty()) continue;
        std::vector<double> fill;
        std::vector<Vec3> levelled;
        levelPoints(positions, normals, weights,
                    group == 0 ? palmLevellingOptions() : digitLevellingOptions(), fill, levelled);
        for (size_t k = 0; k < members.size(); ++k) {
            if (weights[k] <= 0) continue;
            SkinControlPoint& cp = rig.skin.points[members[k]];
            cp.levelFillMm = fill[k];
            cp.levelledNormalBone = world[size_t(cp.bone)].linear().transpose() * levelled[k];
        }
    }
}

} // namespace handvdb

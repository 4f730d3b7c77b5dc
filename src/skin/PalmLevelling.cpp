#include "skin/PalmLevelling.h"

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

struct NeighbourPlane {
    double heightMm = 0;        ///< the plane's height above the point along its normal
    Vec3 normal = Vec3::Zero(); ///< the plane's unit normal
    double oneSidedness = 0;    ///< skinOneSidedness of the neighbours
};

// The plane fitted to the neighbours of point `centre`; false when fewer than 6 neighbours fit
// it.
bool neighbourPlane(const std::vector<Vec3>& positions, const std::vector<Vec3>& normals,
                    size_t centre, const LevellingOptions& options, NeighbourPlane& out) {
    const Vec3& x = positions[centre];
    const Vec3& n = normals[centre];
    const Vec3 u = n.unitOrthogonal(), v = n.cross(u);
    const double r2 = options.radiusMm * options.radiusMm;
    // Height h = a + b u + c v by weighted least squares (the normal equations, 3 x 3). All
    // points are visited: the palm has a few hundred.
    Eigen::Matrix3d lhs = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    SkinRegionField::NeighbourMoments moments;
    int count = 0;
    for (size_t j = 0; j < positions.size(); ++j) {
        const Vec3 d = positions[j] - x;
        const double d2 = d.squaredNorm();
        if (d2 >= r2 || normals[j].dot(n) < options.normalCosine) continue;
        const double t = 1.0 - d2 / r2, w = t * t;
        const Eigen::Vector3d row(1.0, d.dot(u), d.dot(v));
        lhs += w * row * row.transpose();
        rhs += w * d.dot(n) * row;
        moments.weight += w;
        moments.offset += w * d;
        moments.normal += w * normals[j];
        ++count;
    }
    if (count < 6) return false;
    const Eigen::Vector3d plane = lhs.ldlt().solve(rhs);
    if (!plane.allFinite()) return false;
    out.heightMm = plane[0];
    out.normal = (n - plane[1] * u - plane[2] * v).normalized();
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
            NeighbourPlane plane;
            if (weights[i] <= 0.0 || !neighbourPlane(positions, normals, i, options, plane)) return;
            const double inside = 1.0 - smoothStep((plane.oneSidedness - kOneSidedStart) /
                                                   (kOneSidedEnd - kOneSidedStart));
            const double room = weights[i] * options.maxFillMm - fillMm[i];
            step[i] = std::clamp(inside * weights[i] * plane.heightMm, 0.0, std::max(room, 0.0));
        });
        for (size_t i = 0; i < n; ++i) {
            positions[i] += step[i] * normals[i];
            fillMm[i] += step[i];
        }
    }
    levelledNormals = normals;
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        NeighbourPlane plane;
        if (weights[i] <= 0.0 || !neighbourPlane(positions, normals, i, options, plane)) return;
        levelledNormals[i] = (normals[i] + weights[i] * (plane.normal - normals[i])).normalized();
    });
}

void levelPalmarSkin(const InternalField& restInternal, Rig& rig) {
    for (SkinControlPoint& cp : rig.skin.points) {
        cp.levelFillMm = 0;
        cp.levelledNormalBone = Vec3::Zero();
    }
    const std::vector<Rigid> world = worldFromBone(rig, restPose(rig));
    const std::vector<PlacedSkinPoint> placed = placeSkinPoints(
        rig, world, restInternal, digitBoneFields(rig, restInternal.organs().front()));
    std::vector<size_t> palm;
    std::vector<Vec3> positions, normals;
    std::vector<double> weights;
    for (size_t i = 0; i < placed.size(); ++i) {
        const SkinRegion& region = rig.skin.regions.at(rig.skin.points[i].region);
        if (!placed[i].kept || skinBlendGroup(rig, region) != 0) continue;
        const Vec3 palmar = world.at(size_t(region.bone)).linear() * Vec3::UnitY();
        palm.push_back(i);
        positions.push_back(placed[i].positionMm);
        normals.push_back(placed[i].normal);
        weights.push_back(skinPalmarShare(placed[i].normal.dot(palmar)));
    }
    std::vector<double> fill;
    std::vector<Vec3> levelled;
    levelPoints(positions, normals, weights, LevellingOptions(), fill, levelled);
    for (size_t k = 0; k < palm.size(); ++k) {
        if (weights[k] <= 0) continue;
        SkinControlPoint& cp = rig.skin.points[palm[k]];
        cp.levelFillMm = fill[k];
        cp.levelledNormalBone = world[size_t(cp.bone)].linear().transpose() * levelled[k];
    }
}

} // namespace handvdb

#include "skin/SkinBinding.h"

#include "core/Error.h"
#include "polygonize/MarchingTetrahedra.h"
#include "skeleton/Pose.h"
#include "skin/SkinField.h"
#include "skin/SkinPoints.h"
#include "skin/SkinRegions.h"
#include "volume/NarrowBandSampler.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace handvdb {

namespace {

// Two palm regions fit each other's points up to this many weight radii below an own point's
// tangent plane (inward, skinSupportRadiusMm): not the weight's full 3 R, which adds a fifth
// more overlap points for no point more on the skin, and more than 1 R, within which MyoHand's
// metacarpals left their neighbours' backs 1-6 mm under the skin (2 R: points off the skin at
// rest 5 / 14 -> 3 / 8, a frame at 1 mm about 2 % slower; docs/skin.md, Control points).
constexpr double kPalmOverlapInwardReach = 2.0;
// Candidates are scored by how far they stand out of the internal structure's surface within
// this radius (mm): about a tendon's width and its sides.
constexpr double kCrestRadiusMm = 3.0;

// Integer cell of p in a grid of cellMm, packed into one key.
int64_t cellKey(const Vec3& p, double cellMm) {
    const int64_t x = int64_t(std::floor(p.x() / cellMm)) + (1 << 20);
    const int64_t y = int64_t(std::floor(p.y() / cellMm)) + (1 << 20);
    const int64_t z = int64_t(std::floor(p.z() / cellMm)) + (1 << 20);
    return (x << 42) | (y << 21) | z;
}

// Indices of points filed by cellKey at a cell size.
using CellIndex = std::unordered_map<int64_t, std::vector<size_t>>;

// Calls visit(j) for every point j filed in cells (cellKey at radiusMm) closer than radiusMm to
// p, until visit returns false.
template <class Visit>
void forEachWithin(const CellIndex& cells, const std::vector<Vec3>& points, const Vec3& p,
                   double radiusMm, Visit visit) {
    for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz) {
                auto it = cells.find(cellKey(p + radiusMm * Vec3(dx, dy, dz), radiusMm));
                if (it == cells.end()) continue;
                for (size_t j : it->second)
                    if ((points[j] - p).squaredNorm() < radiusMm * radiusMm && !visit(j)) return;
            }
}

// Greedy Poisson-disk selection in the given order: a point is taken when none taken so far is
// closer than spacingMm. Returns indices into points.
std::vector<size_t> poissonDisk(const std::vector<Vec3>& points, double spacingMm) {
    CellIndex grid;
    std::vector<size_t> taken;
    for (size_t i = 0; i < points.size(); ++i) {
        const Vec3& p = points[i];
        bool free = true;
        forEachWithin(grid, points, p, spacingMm, [&](size_t) { return free = false; });
        if (!free) continue;
        grid[cellKey(p, spacingMm)].push_back(i);
        taken.push_back(i);
    }
    return taken;
}

// How far each vertex stands out of the surface around it (mm): its offset from the mean of the
// vertices within radiusMm, along the internal structure's outward normal there. Positive on a
// crest (a tendon's ridge on a bone), negative in a groove, about 0 on flat or evenly curved
// surface.
std::vector<double> crestScores(const std::vector<Vec3>& vertices, const InternalField& internal,
                                double radiusMm) {
    CellIndex cells;
    for (size_t i = 0; i < vertices.size(); ++i)
        cells[cellKey(vertices[i], radiusMm)].push_back(i);
    std::vector<double> scores(vertices.size(), 0.0);
    tbb::parallel_for(size_t(0), vertices.size(), [&](size_t i) {
        const Vec3& p = vertices[i];
        Vec3 gradient;
        internal.valueAndGradient(p, gradient);
        if (gradient.squaredNorm() < 1e-12) return;
        Vec3 sum = Vec3::Zero();
        double count = 0;
        forEachWithin(cells, vertices, p, radiusMm, [&](size_t j) {
            sum += vertices[j];
            count += 1;
            return true;
        });
        scores[i] = gradient.normalized().dot(p - sum / count);
    });
    return scores;
}

} // namespace

SkinLayout bindSkin(const Rig& rig, std::shared_ptr<const InternalField> internal,
                    const OrganField& restBones, const SkinBindOptions& options) {
    const std::vector<Rigid> world = worldFromBone(rig, restPose(rig));
    const InternalField& restInternal = *internal;
    // Points on the internal structure: the vertices of its level set's mesh.
    const double h = options.surfaceVoxelMm;
    OrganField unionField("internal",
                          {std::make_shared<InternalFieldPrimitive>(internal, 0.0, 4.0 * h)});
    NarrowBandOptions nb;
    nb.voxelSizeMm = h;
    nb.renormalize = false;
    const auto grid = sampleNarrowBand(unionField, restInternal.surfacePoints(), "internal", nb);
    const TriangleMesh mesh = marchingTetrahedra(*grid);
    if (mesh.vertices.empty()) throw Error("skin: the internal structure has no surface");

    // Candidates about a voxel apart: in each cell of 1.5 voxels the vertex that stands out most
    // (crestScores), cells in mesh order (deterministic). The first vertex of a cell lay on a
    // narrow tendon's side as often as on its crest, and its moved point then failed the
    // exposure test, so no point held the skin over the crest and it sagged onto the minimum
    // layer between points: beads along the fingers' backs (docs/skin.md, Control points).
    std::vector<Vec3> candidates;
    std::vector<double> candidateScores;
    {
        const std::vector<double> scores = crestScores(mesh.vertices, restInternal, kCrestRadiusMm);
        std::unordered_map<int64_t, size_t> bestOfCell;
        std::vector<int64_t> cellOrder;
        for (size_t i = 0; i < mesh.vertices.size(); ++i) {
            const int64_t key = cellKey(mesh.vertices[i], 1.5 * h);
            auto [it, inserted] = bestOfCell.emplace(key, i);
            if (inserted)
                cellOrder.push_back(key);
            else if (scores[i] > scores[it->second])
                it->second = i;
        }
        for (int64_t key : cellOrder) {
            candidates.push_back(mesh.vertices[bestOfCell[key]]);
            candidateScores.push_back(scores[bestOfCell[key]]);
        }
    }

    SkinLayout layout;
    layout.regions = skinRegions(rig);
    layout.minThicknessMm = options.minThicknessMm;
    const DigitBoneFields digits = digitBoneFields(rig, restBones);
    struct Candidate {
        int bone = -1;
        uint32_t region = 0;
        Vec3 moved = Vec3::Zero(), normal = Vec3::Zero();
        bool kept = false;
    };
    std::vector<Candidate> cands(candidates.size());
    tbb::parallel_for(size_t(0), candidates.size(), [&](size_t i) {
        const Vec3& p = candidates[i];
        Candidate& c = cands[i];
        double best = OrganField::kFarOutside;
        for (size_t b = 0; b < restBones.primitives().size(); ++b) {
            const FieldPrimitive& prim = *restBones.primitives()[b];
            if (!prim.bounds().contains(p)) continue;
            const double v = prim.value(p);
            if (v < best) best = v, c.bone = int(b);
        }
        if (c.bone < 0) return;
        Vec3 g;
        restInternal.valueAndGradient(p, g);
        if (g.squaredNorm() < 1e-12) return;
        c.region = skinRegionOf(rig, layout.regions, c.bone, g.normalized());
        const Vec3 posBone = world[size_t(c.bone)].inverse() * p;
        // The region's own thickness: the points' blend (skinPointThicknesses) needs the points.
        const SkinRegion& region = layout.regions[c.region];
        SkinControlPoint point;
        point.region = c.region;
        point.bone = c.bone;
        point.posBoneMm = posBone;
        const PlacedSkinPoint placed =
            placeSkinPoint(region, {region.palmarThicknessMm, region.dorsalThicknessMm}, point,
                           skinWebLengthMm(rig, region), world, restInternal, digits);
        c.kept = placed.kept;
        c.moved = placed.positionMm;
        c.normal = placed.normal;
    });

    // Per region: exposed candidates spread at the region's spacing.
    std::vector<std::vector<Vec3>> ownMoved(layout.regions.size()),
        ownNormals(layout.regions.size());
    for (uint32_t r = 0; r < layout.regions.size(); ++r) {
        // Crests first, so that the spacing keeps the points on them and drops their sides'.
        std::vector<size_t> idx;
        for (size_t i = 0; i < cands.size(); ++i)
            if (cands[i].kept && cands[i].region == r) idx.push_back(i);
        std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
            return candidateScores[a] > candidateScores[b];
        });
        std::vector<Vec3> moved;
        for (size_t i : idx)
            moved.push_back(cands[i].moved);
        for (size_t k : poissonDisk(moved, skinPointSpacingMm(layout.regions[r].kind))) {
            const Candidate& c = cands[idx[k]];
            SkinControlPoint cp;
            cp.region = r;
            cp.bone = c.bone;
            cp.posBoneMm = world[size_t(c.bone)].inverse() * candidates[idx[k]];
            layout.points.push_back(cp);
            ownMoved[r].push_back(c.moved);
            ownNormals[r].push_back(c.normal);
        }
    }
    // Overlap (rest pose, moved positions): a neighbour's points wherever the region's weight
    // reaches (up to 3 R inward), so that every region weighing a point passes through it; within
    // the palm only those up to 2 R inward. Groups are joined by a union, which keeps the outer
    // surface: a region fitted only within R buried the other group's points its weight reached
    // beyond R (95 of the built-in hand's 1,329 points); inside a digit, the blend moved the skin
    // off 10 of them (MyoHand 22 of 1,757). Inside the palm, fitted within R only, a metacarpal's
    // HRBF extrapolated 10-560 mm "inside" over the next metacarpals' backs, where its weight still
    // reached, and the blend lay up to 6 mm outside MyoHand's dorsal points there (docs/skin.md,
    // Control points). Reaching as far inside a digit once made the skins of neighbouring fingers
    // touch beside the knuckles (handles); the digits' smooth union (SkinPrimitive) closes that
    // cleft.
    std::vector<Vec3> movedOf;
    std::vector<int> groupOf;
    for (uint32_t r = 0; r < layout.regions.size(); ++r) {
        movedOf.insert(movedOf.end(), ownMoved[r].begin(), ownMoved[r].end());
        groupOf.push_back(skinBlendGroup(rig, layout.regions[r]));
    }
    tbb::parallel_for(size_t(0), layout.regions.size(), [&](size_t r) {
        SkinRegion& region = layout.regions[r];
        const double radius = skinWeightRadiusMm(region.kind);
        for (uint32_t i = 0; i < layout.points.size(); ++i) {
            const SkinControlPoint& cp = layout.points[i];
            if (cp.region == r) continue;
            // Across the first web space the thumb's group meets regions it is not adjacent to
            // (the index's proximal phalanx, the palm): they pass through the thumb's points as
            // far as their weight reaches, or the union buries those points under their surface
            // (built-in hand 69 -> 60 of 1,305 points off the skin, MyoHand 79 -> 76 of 1,733).
            // Not the other way: the thumb's regions through the others' points moved 6 more
            // onto the skin but deepened the built-in hand's webs (mean groove 2.15 -> 2.49 mm);
            // between the palm and the fingers, or two fingers, it made handles (docs/skin.md).
            const bool thumbPointElsewhere = groupOf[cp.region] == 1 && groupOf[r] != 1;
            if (!thumbPointElsewhere &&
                !skinRegionsAdjacent(rig, region, layout.regions[cp.region]))
                continue;
            const bool bothInPalm = groupOf[r] == 0 && groupOf[cp.region] == 0;
            const double inward = bothInPalm ? kPalmOverlapInwardReach : skinMaxInwardReach();
            for (size_t k = 0; k < ownMoved[r].size(); ++k) {
                const Vec3 d = movedOf[i] - ownMoved[r][k];
                const double reach = skinSupportRadiusMm(d, ownNormals[r][k], radius, inward);
                if (d.squaredNorm() < reach * reach) {
                    region.overlapPoints.push_back(i);
                    break;
                }
            }
        }
    });
    return layout;
}

} // namespace handvdb

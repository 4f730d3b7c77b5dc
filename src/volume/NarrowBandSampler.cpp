#include "volume/NarrowBandSampler.h"

#include "core/Error.h"
#include "volume/LevelSetPieces.h"

#include <openvdb/tools/Diagnostics.h>
#include <openvdb/tools/LevelSetTracker.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace handvdb {

using openvdb::Coord;

namespace {

// Renormalised values may leave the band: those voxels become inactive +-background; so do
// voxels farther than the half width (in voxels, along the axes and diagonals) from every sign
// change: the function is small there (the skin's blend between organs can be) but no surface
// is near, and the renormalisation's few steps would take long to say so.
void trimBand(openvdb::FloatGrid& grid, int halfWidthVoxels) {
    const float background = grid.background();
    // Voxels at a sign change (both ends of each face-neighbour pair), found in parallel per leaf.
    std::vector<const openvdb::FloatTree::LeafNodeType*> leaves;
    for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf)
        leaves.push_back(leaf.getLeaf());
    std::vector<std::vector<Coord>> perLeaf(leaves.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()),
                      [&](const tbb::blocked_range<size_t>& r) {
                          auto acc = grid.getConstAccessor();
                          for (size_t l = r.begin(); l != r.end(); ++l)
                              for (auto it = leaves[l]->cbeginValueOn(); it; ++it) {
                                  const bool inside = *it < 0;
                                  const Coord c = it.getCoord();
                                  for (int axis = 0; axis < 3; ++axis) {
                                      Coord n = c;
                                      n[axis] += 1;
                                      if ((acc.getValue(n) < 0) != inside) {
                                          perLeaf[l].push_back(c);
                                          perLeaf[l].push_back(n);
                                      }
                                  }
                              }
                      });
    openvdb::MaskGrid nearSurface;
    {
        auto mask = nearSurface.getAccessor();
        for (const auto& coords : perLeaf)
            for (const Coord& c : coords)
                mask.setValueOn(c);
    }
    openvdb::tools::dilateActiveValues(nearSurface.tree(), halfWidthVoxels,
                                       openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    auto nearAcc = nearSurface.getConstAccessor();
    for (auto leaf = grid.tree().beginLeaf(); leaf; ++leaf) {
        for (auto it = leaf->beginValueOn(); it; ++it) {
            const float v = it.getValue();
            if (!(std::abs(v) < background) || !nearAcc.isValueOn(it.getCoord())) {
                it.setValue(v < 0 ? -background : background);
                it.setValueOff();
            }
        }
    }
    openvdb::tools::pruneLevelSet(grid.tree());
}

struct SteepCrossing {
    Coord a, b;
    float va, vb;
};

// Sign changes between a voxel evaluated outside the band and an evaluated neighbour along a cube
// edge or diagonal (outside the band or in it), with the function's values, in a fixed order (the
// leaves' and voxels').
// Where the function is a distance there are none: its values change by at most the edge length.
// Only pairs with a voxel of `fresh` (evaluated since the last call, outside the band) are new.
std::vector<SteepCrossing> steepCrossings(const openvdb::FloatGrid& evaluated, float background,
                                          const std::vector<Coord>& fresh,
                                          const openvdb::MaskGrid& freshMask) {
    const size_t blocks = (fresh.size() + 255) / 256;
    std::vector<std::vector<SteepCrossing>> perBlock(blocks);
    tbb::parallel_for(size_t(0), blocks, [&](size_t b) {
        auto acc = evaluated.getConstAccessor();
        auto freshAcc = freshMask.getConstAccessor();
        for (size_t i = b * 256; i < std::min(fresh.size(), (b + 1) * 256); ++i) {
            const Coord c = fresh[i];
            const float v = acc.getValue(c);
            const bool inside = v < 0;
            for (int dx = -1; dx <= 1; ++dx)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dz = -1; dz <= 1; ++dz) {
                        const Coord n = c.offsetBy(dx, dy, dz);
                        float w;
                        if (!acc.probeValue(n, w) || (w < 0) == inside) continue;
                        // A pair of two fresh voxels outside the band once (n after c).
                        if (std::abs(w) < background || !freshAcc.isValueOn(n) || n > c)
                            perBlock[b].push_back({c, n, v, w});
                    }
        }
    });
    std::vector<SteepCrossing> all;
    for (const auto& v : perBlock)
        all.insert(all.end(), v.begin(), v.end());
    return all;
}

} // namespace

openvdb::FloatGrid::Ptr sampleNarrowBand(const OrganField& field,
                                         const std::vector<Vec3>& seedPointsMm,
                                         const std::string& gridName,
                                         const NarrowBandOptions& options,
                                         NarrowBandStats* statsOut) {
    const double h = options.voxelSizeMm;
    if (!(h > 0) || !std::isfinite(h)) throw Error("voxel size must be a positive number of mm");
    if (!(options.halfWidthVoxels >= 1)) throw Error("narrow band half width must be >= 1 voxel");
    const float background = float(options.halfWidthVoxels * h);

    auto grid = openvdb::FloatGrid::create(background);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(h));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName(gridName);
    auto acc = grid->getAccessor();

    // Voxels already queued or evaluated.
    openvdb::MaskGrid visited;
    auto seen = visited.getAccessor();
    // Every voxel evaluated, with the function's value. Those outside the band keep their own sign
    // (not signedFloodFill's guess), and one of them next to a voxel of the other sign holds a
    // piece of surface where the function is steeper than a distance (the skin's blend has such
    // places; distance-like functions do not).
    openvdb::FloatGrid evaluated(0.0f);
    auto evalAcc = evaluated.getAccessor();

    std::vector<Coord> frontier;
    auto enqueue = [&](const Coord& c) {
        if (seen.isValueOn(c)) return;
        seen.setValueOn(c);
        frontier.push_back(c);
    };
    auto enqueueNeighbours = [&](const Coord& c) {
        enqueue(c.offsetBy(1, 0, 0));
        enqueue(c.offsetBy(-1, 0, 0));
        enqueue(c.offsetBy(0, 1, 0));
        enqueue(c.offsetBy(0, -1, 0));
        enqueue(c.offsetBy(0, 0, 1));
        enqueue(c.offsetBy(0, 0, -1));
    };
    auto voxelOf = [h](const Vec3& p) {
        return Coord(int(std::lround(p.x() / h)), int(std::lround(p.y() / h)),
                     int(std::lround(p.z() / h)));
    };
    for (const Vec3& p : seedPointsMm) {
        const Coord c = voxelOf(p);
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) enqueue(c.offsetBy(dx, dy, dz));
    }

    // Voxels kept at steep crossings: the band around them is widened below.
    openvdb::MaskGrid crossings;
    // A steep crossing between out-of-band voxels a (value va) and b: both join the band with
    // their distance to the crossing interpolated along the edge (in mm, signs kept).
    auto keepCrossing = [&](const Coord& a, float va, const Coord& b, float vb) {
        const float edge = float(h * (b - a).asVec3d().length());
        const float ta = edge * std::abs(va) / (std::abs(va) + std::abs(vb));
        const float da = std::copysign(std::max(ta, 1e-4f * float(h)), va);
        const float db = std::copysign(std::max(edge - ta, 1e-4f * float(h)), vb);
        for (const auto& [c, d] : {std::pair<Coord, float>(a, da), std::pair<Coord, float>(b, db)}) {
            if (acc.isValueOn(c)) {
                if (std::abs(d) < std::abs(acc.getValue(c))) acc.setValue(c, d);
                continue;
            }
            acc.setValueOn(c, d);
            crossings.tree().setValueOn(c);
            // All 26 neighbours: marching tetrahedra reads the cube corners and diagonals.
            for (int dx = -1; dx <= 1; ++dx)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dz = -1; dz <= 1; ++dz) enqueue(c.offsetBy(dx, dy, dz));
        }
    };

    NarrowBandStats stats;
    std::vector<float> values;
    std::vector<Coord> freshOutOfBand; // evaluated outside the band since the last crossing scan
    while (!frontier.empty()) {
        ++stats.waves;
        std::vector<Coord> wave;
        wave.swap(frontier);
        values.resize(wave.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, wave.size(), 256),
                          [&](const tbb::blocked_range<size_t>& r) {
                              for (size_t i = r.begin(); i != r.end(); ++i) {
                                  const Coord& c = wave[i];
                                  values[i] = float(field.value(Vec3(c.x(), c.y(), c.z()) * h));
                              }
                          });
        stats.fieldEvaluations += wave.size();
        // Wave order is deterministic (it follows from the seeds), so is the flood.
        for (size_t i = 0; i < wave.size(); ++i) {
            const Coord& c = wave[i];
            const float v = values[i];
            if (!std::isfinite(v)) continue;
            evalAcc.setValueOn(c, v);
            if (std::abs(v) < background) {
                acc.setValueOn(c, v);
                enqueueNeighbours(c);
            } else {
                freshOutOfBand.push_back(c);
            }
        }
        if (!frontier.empty()) continue;
        {
            openvdb::MaskGrid freshMask;
            auto freshAcc = freshMask.getAccessor();
            for (const Coord& c : freshOutOfBand)
                freshAcc.setValueOn(c);
            for (const SteepCrossing& x :
                 steepCrossings(evaluated, background, freshOutOfBand, freshMask))
                keepCrossing(x.a, x.va, x.b, x.vb);
            freshOutOfBand.clear();
        }
        // Marching tetrahedra reads every corner of every cube with an active corner, so every
        // voxel next to the band, diagonals included, needs the function's own sign: evaluate the
        // ones the face-neighbour flood missed (and flood on from any that lie in the band).
        openvdb::MaskGrid corners;
        corners.topologyUnion(*grid);
        openvdb::tools::dilateActiveValues(corners.tree(), 1,
                                           openvdb::tools::NN_FACE_EDGE_VERTEX,
                                           openvdb::tools::IGNORE_TILES);
        corners.topologyDifference(visited);
        for (auto it = corners.cbeginValueOn(); it; ++it)
            enqueue(it.getCoord());
    }
    // Where the function is steep, the voxels a few steps from a kept crossing read beyond the
    // band although they are within it: they join it at the band's edge, so that the
    // renormalisation gives them (and the crossing voxels next to them) distances.
    openvdb::tools::dilateActiveValues(crossings.tree(),
                                       std::max(1, int(std::ceil(options.halfWidthVoxels)) - 1),
                                       openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    for (auto it = crossings.cbeginValueOn(); it; ++it) {
        float v;
        if (!acc.isValueOn(it.getCoord()) && evalAcc.probeValue(it.getCoord(), v))
            acc.setValueOn(it.getCoord(), std::copysign(0.999f * background, v));
    }
    // Inside regions beyond the band become -background (tiles where whole nodes are inside);
    // then every voxel the flood evaluated outside the band gets its own sign back.
    openvdb::tools::signedFloodFill(grid->tree());
    for (auto it = evaluated.cbeginValueOn(); it; ++it)
        if (!acc.isValueOn(it.getCoord()))
            acc.setValueOff(it.getCoord(), *it < 0 ? -background : background);
    // signedFloodFill gives a tile the sign at the end of its neighbour node, which is wrong
    // where that end is a dent of the band: the skin once had a 4096-voxel column of "inside"
    // above the hand. No surface crosses a tile, so the function's sign at its centre is its sign.
    // Checked: every inside tile, and the leaf-sized outside tiles within the band's box (the
    // larger ones far outside are many and right).
    const openvdb::CoordBBox bandBox = grid->evalActiveVoxelBoundingBox();
    auto checkedTile = [&](const auto& it) {
        return !it.isVoxelValue() &&
               (*it < 0 || (it.getLevel() == 1 && bandBox.hasOverlap(it.getBoundingBox())));
    };
    std::vector<openvdb::CoordBBox> tiles;
    for (auto it = grid->tree().cbeginValueOff(); it; ++it)
        if (checkedTile(it)) tiles.push_back(it.getBoundingBox());
    std::vector<char> tileInside(tiles.size());
    tbb::parallel_for(size_t(0), tiles.size(), [&](size_t i) {
        const openvdb::Vec3d c = tiles[i].getCenter();
        tileInside[i] = field.value(Vec3(c.x(), c.y(), c.z()) * h) < 0;
    });
    stats.fieldEvaluations += tiles.size();
    size_t tile = 0;
    for (auto it = grid->tree().beginValueOff(); it; ++it)
        if (checkedTile(it)) it.setValue(tileInside[tile++] ? -background : background);

    // Before renormalising, so that the band next to a dropped piece is renormalised away.
    if (field.onePiece()) {
        std::vector<Coord> keep;
        for (const Vec3& p : field.onePieceKeepPoints())
            keep.push_back(voxelOf(p));
        keepLargestPiece(*grid, keep);
    }

    if (options.renormalize && grid->activeVoxelCount() > 0) {
        // The HRBF quotient f/|grad f| is a distance only to first order: re-initialise it.
        // WENO5 with forward Euler steps: half the cost of TVD-RK2, fewer voxels flagged by
        // checkLevelSet's Eikonal check, the surface moves by 0.002-0.003 mm on average at 0.5 mm
        // voxels. First order would be 6.7x cheaper but flags twice the bound on the tendons
        // (docs/performance.md, "What the renormalisation costs and buys").
        openvdb::tools::LevelSetTracker<openvdb::FloatGrid> tracker(*grid);
        tracker.setSpatialScheme(openvdb::math::HJWENO5_BIAS);
        tracker.setTemporalScheme(openvdb::math::TVD_RK1);
        tracker.setNormCount(int(std::ceil(2 * options.halfWidthVoxels)) + 2);
        tracker.normalize();
        trimBand(*grid, int(std::ceil(options.halfWidthVoxels)));
    }
    stats.activeVoxels = size_t(grid->activeVoxelCount());
    if (statsOut) *statsOut = stats;
    return grid;
}

std::string levelSetProblems(const openvdb::FloatGrid& grid, int checks) {
    return openvdb::tools::checkLevelSet(grid, size_t(checks));
}

size_t eikonalViolations(const openvdb::FloatGrid& grid) {
    openvdb::tools::CheckLevelSet<openvdb::FloatGrid> check(grid);
    check.checkEikonal(/*updateMask=*/true);
    return check.mask() ? size_t(check.mask()->activeVoxelCount()) : 0;
}

} // namespace handvdb

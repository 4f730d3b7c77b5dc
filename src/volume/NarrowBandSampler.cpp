#include "volume/NarrowBandSampler.h"

#include "core/Error.h"
#include "volume/LevelSetPieces.h"
#include "volume/ThinTunnels.h"
#include "volume/VoxelCube.h"

#include <openvdb/tools/Diagnostics.h>
#include <openvdb/tools/LevelSetTracker.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>

namespace handvdb {

using openvdb::Coord;

namespace {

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
            forEachInCube(c, [&](const Coord& n) {
                float w;
                if (!acc.probeValue(n, w) || (w < 0) == inside) return;
                // A pair of two fresh voxels outside the band once (n after c).
                if (std::abs(w) < background || !freshAcc.isValueOn(n) || n > c)
                    perBlock[b].push_back({c, n, v, w});
            });
        }
    });
    std::vector<SteepCrossing> all;
    for (const auto& v : perBlock)
        all.insert(all.end(), v.begin(), v.end());
    return all;
}

// The breadth-first flood of sampleNarrowBand: from the seeds over face neighbours, wave by wave,
// evaluating each wave in parallel. Voxels within the band join `grid`; every voxel evaluated is
// kept in `evaluated` with the function's value.
class BandFlood {
  public:
    BandFlood(const OrganField& field, double voxelMm, float background, openvdb::FloatGrid& grid,
              const NarrowBandReuse* reuse)
        : field_(field), h_(voxelMm), background_(background), grid_(grid),
          acc_(grid.getAccessor()), seen_(visited_.getAccessor()),
          evalAcc_(evaluated_->getAccessor()) {
        const bool bounded =
            reuse && std::all_of(reuse->changedBoundsMm.begin(), reuse->changedBoundsMm.end(),
                                 [](const Aabb& b) {
                                     return b.empty() || (b.lo.allFinite() && b.hi.allFinite());
                                 });
        if (bounded && reuse->evaluated &&
            std::abs(reuse->evaluated->voxelSize()[0] - voxelMm) <= 1e-12 * voxelMm) {
            earlier_ = reuse->evaluated;
            // Blocks holding a voxel centre in a changed box (a face counts as inside, and a
            // voxel more on each side): hundreds of boxes fill quickly at that resolution, and a
            // voxel tests its block. Blocks of about 4 mm (8^3 voxels at 0.5 mm, one voxel at
            // 4 mm and more), so that coarse voxels do not mark much more than the boxes.
            blockVoxels_ = std::clamp(int(4.0 / h_), 1, 8);
            for (const Aabb& box : reuse->changedBoundsMm) {
                if (box.empty()) continue;
                auto block = [&](double mm, bool up) {
                    const double v = (up ? std::floor(mm / h_) + 1 : std::ceil(mm / h_) - 1);
                    return blockOf(int(std::clamp(v, -1e9, 1e9)));
                };
                const Coord lo(block(box.lo.x(), false), block(box.lo.y(), false),
                               block(box.lo.z(), false));
                const Coord hi(block(box.hi.x(), true), block(box.hi.y(), true),
                               block(box.hi.z(), true));
                changedBlocks_.sparseFill(openvdb::CoordBBox(lo, hi), true);
            }
        }
    }
    /// The raw values of every voxel evaluated (or copied).
    openvdb::FloatGrid::Ptr evaluated() const { return evaluated_; }

    Coord voxelOf(const Vec3& pMm) const {
        return Coord(int(std::lround(pMm.x() / h_)), int(std::lround(pMm.y() / h_)),
                     int(std::lround(pMm.z() / h_)));
    }

    void seed(const std::vector<Vec3>& pointsMm) {
        for (const Vec3& p : pointsMm)
            forEachInCube(voxelOf(p), [&](const Coord& c) { enqueue(c); });
    }

    void run(NarrowBandStats& stats) {
        while (!frontier_.empty()) {
            ++stats.waves;
            stats.fieldEvaluations += evaluateWave();
            stats.reusedEvaluations = reused_;
            if (!frontier_.empty()) continue;
            // The face-neighbour flood has stopped: add what it cannot reach, then go on from it.
            keepSteepCrossings();
            queueCorners();
        }
    }

    // Where the function is steep, the voxels a few steps from a kept crossing read beyond the
    // band although they are within it: they join it at the band's edge, so that the
    // renormalisation gives them (and the crossing voxels next to them) distances.
    void widenAroundCrossings(int voxels) {
        openvdb::tools::dilateActiveValues(crossings_.tree(), voxels,
                                           openvdb::tools::NN_FACE_EDGE_VERTEX,
                                           openvdb::tools::IGNORE_TILES);
        for (auto it = crossings_.cbeginValueOn(); it; ++it) {
            float v;
            if (!acc_.isValueOn(it.getCoord()) && evalAcc_.probeValue(it.getCoord(), v))
                acc_.setValueOn(it.getCoord(), std::copysign(0.999f * background_, v));
        }
    }

    // Inside regions beyond the band become -background (tiles where whole nodes are inside);
    // then every voxel the flood evaluated outside the band gets its own sign back.
    void fillSigns() {
        openvdb::tools::signedFloodFill(grid_.tree());
        for (auto it = evaluated_->cbeginValueOn(); it; ++it)
            if (!acc_.isValueOn(it.getCoord()))
                acc_.setValueOff(it.getCoord(), *it < 0 ? -background_ : background_);
    }

  private:
    void enqueue(const Coord& c) {
        if (seen_.isValueOn(c)) return;
        seen_.setValueOn(c);
        frontier_.push_back(c);
    }

    void enqueueFaceNeighbours(const Coord& c) {
        for (int axis = 0; axis < 3; ++axis)
            for (int step : {1, -1}) {
                Coord n = c;
                n[axis] += step;
                enqueue(n);
            }
    }

    // Evaluates the frontier in parallel; band voxels join the grid and flood on. Returns the
    // number of evaluations. Wave order follows from the seeds, so the flood is deterministic.
    size_t evaluateWave() {
        std::vector<Coord> wave;
        wave.swap(frontier_);
        values_.resize(wave.size());
        std::atomic<size_t> copied{0};
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, wave.size(), 256),
            [&](const tbb::blocked_range<size_t>& r) {
                size_t copiedHere = 0;
                auto earlier =
                    earlier_ ? earlier_->getConstAccessor() : evaluated_->getConstAccessor();
                auto changed = changedBlocks_.getConstAccessor();
                for (size_t i = r.begin(); i != r.end(); ++i) {
                    const Coord& c = wave[i];
                    if (earlier_ &&
                        !changed.isValueOn(Coord(blockOf(c.x()), blockOf(c.y()), blockOf(c.z()))) &&
                        earlier.probeValue(c, values_[i])) {
                        ++copiedHere;
                        continue;
                    }
                    values_[i] = float(field_.value(Vec3(c.x(), c.y(), c.z()) * h_));
                }
                copied += copiedHere;
            });
        reused_ += copied;
        for (size_t i = 0; i < wave.size(); ++i) {
            const Coord& c = wave[i];
            const float v = values_[i];
            if (!std::isfinite(v)) continue;
            evalAcc_.setValueOn(c, v);
            if (std::abs(v) < background_) {
                acc_.setValueOn(c, v);
                enqueueFaceNeighbours(c);
            } else {
                freshOutOfBand_.push_back(c);
            }
        }
        return wave.size() - copied;
    }

    // Sign changes with an end outside the band (the function steeper than a distance) found
    // among the voxels evaluated since the last call.
    void keepSteepCrossings() {
        openvdb::MaskGrid freshMask;
        auto freshAcc = freshMask.getAccessor();
        for (const Coord& c : freshOutOfBand_)
            freshAcc.setValueOn(c);
        for (const SteepCrossing& x :
             steepCrossings(*evaluated_, background_, freshOutOfBand_, freshMask))
            keepCrossing(x.a, x.va, x.b, x.vb);
        freshOutOfBand_.clear();
    }

    // A steep crossing between out-of-band voxels a (value va) and b: both join the band with
    // their distance to the crossing interpolated along the edge (in mm, signs kept).
    void keepCrossing(const Coord& a, float va, const Coord& b, float vb) {
        const float edge = float(h_ * (b - a).asVec3d().length());
        const float ta = edge * std::abs(va) / (std::abs(va) + std::abs(vb));
        const float da = std::copysign(std::max(ta, 1e-4f * float(h_)), va);
        const float db = std::copysign(std::max(edge - ta, 1e-4f * float(h_)), vb);
        for (const auto& [c, d] :
             {std::pair<Coord, float>(a, da), std::pair<Coord, float>(b, db)}) {
            if (acc_.isValueOn(c)) {
                if (std::abs(d) < std::abs(acc_.getValue(c))) acc_.setValue(c, d);
                continue;
            }
            acc_.setValueOn(c, d);
            crossings_.tree().setValueOn(c);
            forEachInCube(c, [&](const Coord& n) { enqueue(n); });
        }
    }

    // Marching tetrahedra reads every corner of every cube with an active corner, so every voxel
    // next to the band, diagonals included, needs the function's own sign: queue the ones the
    // face-neighbour flood missed (the flood goes on from any that lie in the band).
    void queueCorners() {
        openvdb::MaskGrid corners;
        corners.topologyUnion(grid_);
        openvdb::tools::dilateActiveValues(corners.tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                           openvdb::tools::IGNORE_TILES);
        corners.topologyDifference(visited_);
        for (auto it = corners.cbeginValueOn(); it; ++it)
            enqueue(it.getCoord());
    }

    const OrganField& field_;
    const double h_;
    const float background_;
    openvdb::FloatGrid& grid_;
    openvdb::FloatGrid::Accessor acc_;
    openvdb::MaskGrid visited_; // voxels already queued or evaluated
    openvdb::MaskGrid::Accessor seen_;
    // Every voxel evaluated, with the function's value. Those outside the band keep their own sign
    // (not signedFloodFill's guess), and one of them next to a voxel of the other sign holds a
    // piece of surface where the function is steeper than a distance (the skin's blend has such
    // places; distance-like functions do not).
    openvdb::FloatGrid::Ptr evaluated_ = openvdb::FloatGrid::create(0.0f);
    openvdb::FloatGrid::Accessor evalAcc_;
    openvdb::FloatGrid::ConstPtr earlier_; // NarrowBandReuse::evaluated, when usable
    openvdb::MaskGrid changedBlocks_;      // blocks (blockVoxels_^3) where the function may differ
    int blockVoxels_ = 8;
    int blockOf(int voxel) const {
        return voxel >= 0 ? voxel / blockVoxels_ : -((blockVoxels_ - 1 - voxel) / blockVoxels_);
    }
    size_t reused_ = 0;
    openvdb::MaskGrid crossings_; // voxels kept at steep crossings
    std::vector<Coord> frontier_;
    std::vector<Coord> freshOutOfBand_; // evaluated outside the band since the last crossing scan
    std::vector<float> values_;
};

// signedFloodFill gives a tile the sign at the end of its neighbour node, which is wrong where
// that end is a dent of the band: the skin once had a 4096-voxel column of "inside" above the
// hand. No surface crosses a tile, so the function's sign at its centre is its sign. Checked:
// every inside tile, and the leaf-sized outside tiles within the band's box (the larger ones far
// outside are many and right). Returns the number of evaluations.
size_t signTiles(const OrganField& field, openvdb::FloatGrid& grid) {
    const double h = grid.voxelSize()[0];
    const float background = grid.background();
    const openvdb::CoordBBox bandBox = grid.evalActiveVoxelBoundingBox();
    auto checkedTile = [&](const auto& it) {
        return !it.isVoxelValue() &&
               (*it < 0 || (it.getLevel() == 1 && bandBox.hasOverlap(it.getBoundingBox())));
    };
    std::vector<openvdb::CoordBBox> tiles;
    for (auto it = grid.tree().cbeginValueOff(); it; ++it)
        if (checkedTile(it)) tiles.push_back(it.getBoundingBox());
    std::vector<char> tileInside(tiles.size());
    tbb::parallel_for(size_t(0), tiles.size(), [&](size_t i) {
        const openvdb::Vec3d c = tiles[i].getCenter();
        tileInside[i] = field.value(Vec3(c.x(), c.y(), c.z()) * h) < 0;
    });
    size_t tile = 0;
    for (auto it = grid.tree().beginValueOff(); it; ++it)
        if (checkedTile(it)) it.setValue(tileInside[tile++] ? -background : background);
    return tiles.size();
}

// The HRBF quotient f/|grad f| is a distance only to first order: re-initialise it. WENO5 with
// forward Euler steps: half the cost of TVD-RK2, fewer voxels flagged by checkLevelSet's Eikonal
// check, the surface moves by 0.002-0.003 mm on average at 0.5 mm voxels. First order would be
// 6.7x cheaper but flags twice the bound on the tendons (docs/performance.md, "What the
// renormalisation costs and buys").
void renormalize(openvdb::FloatGrid& grid, double halfWidthVoxels) {
    openvdb::tools::LevelSetTracker<openvdb::FloatGrid> tracker(grid);
    tracker.setSpatialScheme(openvdb::math::HJWENO5_BIAS);
    tracker.setTemporalScheme(openvdb::math::TVD_RK1);
    tracker.setNormCount(int(std::ceil(2 * halfWidthVoxels)) + 2);
    tracker.normalize();
    trimLevelSetBand(grid, int(std::ceil(halfWidthVoxels)));
}

} // namespace

// Renormalised values may leave the band: those voxels become inactive +-background; so do
// voxels farther than the half width (in voxels, along the axes and diagonals) from every sign
// change: the function is small there (the skin's blend between organs can be) but no surface
// is near, and the renormalisation's few steps would take long to say so.
void trimLevelSetBand(openvdb::FloatGrid& grid, int halfWidthVoxels) {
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

double thinTunnelValueMm(double voxelSizeMm) {
    return std::max(0.5, 0.5 * voxelSizeMm);
}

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

    NarrowBandStats stats;
    {
        BandFlood flood(field, h, background, *grid, options.reuse);
        flood.seed(seedPointsMm);
        flood.run(stats);
        flood.widenAroundCrossings(std::max(1, int(std::ceil(options.halfWidthVoxels)) - 1));
        flood.fillSigns();
        stats.fieldEvaluations += signTiles(field, *grid);
        // Before renormalising, so that the band next to a dropped piece is renormalised away.
        if (field.onePiece()) {
            std::vector<Coord> keep;
            for (const Vec3& p : field.onePieceKeepPoints())
                keep.push_back(flood.voxelOf(p));
            keepLargestPiece(*grid, keep);
        }
        if (options.keepEvaluated) {
            stats.evaluated = flood.evaluated();
            stats.evaluated->setTransform(grid->transform().copy());
        }
    }
    if (options.renormalize && grid->activeVoxelCount() > 0)
        renormalize(*grid, options.halfWidthVoxels);
    // After the renormalisation, which could open a channel again by moving a value across zero.
    if (field.onePiece()) closeThinTunnels(*grid, thinTunnelValueMm(h), &stats.thinTunnels);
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

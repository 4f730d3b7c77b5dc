#include "volume/NarrowBandSampler.h"

#include "core/Error.h"

#include <openvdb/tools/Diagnostics.h>
#include <openvdb/tools/LevelSetTracker.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace handvdb {

using openvdb::Coord;

namespace {

// Renormalised values may leave the band: those voxels become inactive +-background.
void trimBand(openvdb::FloatGrid& grid) {
    const float background = grid.background();
    for (auto leaf = grid.tree().beginLeaf(); leaf; ++leaf) {
        for (auto it = leaf->beginValueOn(); it; ++it) {
            const float v = it.getValue();
            if (!(std::abs(v) < background)) {
                it.setValue(v < 0 ? -background : background);
                it.setValueOff();
            }
        }
    }
    openvdb::tools::pruneLevelSet(grid.tree());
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

    std::vector<Coord> frontier;
    auto enqueue = [&](const Coord& c) {
        if (seen.isValueOn(c)) return;
        seen.setValueOn(c);
        frontier.push_back(c);
    };
    for (const Vec3& p : seedPointsMm) {
        const Coord c(int(std::lround(p.x() / h)), int(std::lround(p.y() / h)),
                      int(std::lround(p.z() / h)));
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) enqueue(c.offsetBy(dx, dy, dz));
    }

    NarrowBandStats stats;
    std::vector<float> values;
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
            if (!(std::abs(values[i]) < background)) continue;
            acc.setValueOn(wave[i], values[i]);
            const Coord& c = wave[i];
            enqueue(c.offsetBy(1, 0, 0));
            enqueue(c.offsetBy(-1, 0, 0));
            enqueue(c.offsetBy(0, 1, 0));
            enqueue(c.offsetBy(0, -1, 0));
            enqueue(c.offsetBy(0, 0, 1));
            enqueue(c.offsetBy(0, 0, -1));
        }
    }
    // Inside regions beyond the band become -background (tiles where whole nodes are inside).
    openvdb::tools::signedFloodFill(grid->tree());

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
        trimBand(*grid);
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

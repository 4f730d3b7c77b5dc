#pragma once
/// @file NarrowBandSampler.h
/// @brief Samples an organ's scalar function into a sparse OpenVDB level set, only near its
/// surface: a breadth-first flood over voxels from seed points on the surface, evaluating the
/// function in parallel wave by wave, and never over a dense box.

#include "field/Field.h"
#include "volume/ThinTunnels.h"

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace handvdb {

/// @brief An earlier sampling of the function's previous version (the last frame), whose raw
/// values are copied instead of evaluated wherever the function cannot have changed: outside
/// changedBoundsMm (world mm, from changedBounds in field/Field.h). The flood, and so the level
/// set, is the same as without it, voxel for voxel.
struct NarrowBandReuse {
    openvdb::FloatGrid::ConstPtr evaluated; ///< NarrowBandStats::evaluated of that sampling
    std::vector<Aabb> changedBoundsMm;
};

struct NarrowBandOptions {
    double voxelSizeMm = 0.5;
    double halfWidthVoxels = 3.0; ///< band on each side; background = halfWidth * voxel size
    bool renormalize = true;      ///< LevelSetTracker::normalize to a true distance
    const NarrowBandReuse* reuse = nullptr; ///< optional; ignored at another voxel size
    bool keepEvaluated = false;             ///< return the raw values (NarrowBandStats::evaluated)
};

struct NarrowBandStats {
    size_t fieldEvaluations = 0;  ///< voxels at which the organ's function was evaluated
    size_t reusedEvaluations = 0; ///< voxels whose value was copied from options.reuse instead
    size_t activeVoxels = 0;      ///< voxels in the final band
    size_t waves = 0;             ///< flood iterations
    ThinTunnelStats thinTunnels;  ///< field.onePiece(): the tunnels closed (closeThinTunnels)
    /// With options.keepEvaluated: every voxel the flood evaluated (or copied), with the
    /// function's raw value (index space of the level set), for the next frame's reuse.
    openvdb::FloatGrid::Ptr evaluated;
};

/// @brief The value (mm) below which outside voxels may close a tunnel through a one-piece
/// organ's inside (closeThinTunnels): half a millimetre, or half a voxel on coarser grids, so
/// channels up to about 1 mm (a voxel) wide, whose sampled surface is a hole or not depending on
/// where the lattice points fall.
double thinTunnelValueMm(double voxelSizeMm);

/// @brief Level set (GRID_LEVEL_SET, negative inside, distances in mm, world = index * voxel
/// size, background = halfWidth * voxel) of `field`, named `gridName`. Every connected piece of
/// surface must hold at least one seed point (world mm, on or within a voxel of the surface).
/// Passes checkLevelSet's checks 1-8; the Eikonal check (9) can flag a few voxels per thousand
/// where two surfaces come closer than about a voxel (bones at joints, see docs/performance.md).
/// Every voxel next to the band (diagonals included) holds the function's own sign, and where
/// the function is too steep for a voxel to fall inside the band (two neighbours with opposite
/// signs, both beyond it) both join the band: the sign changes only next to active voxels, so
/// marching tetrahedra gives a closed mesh. field.onePiece(): keepLargestPiece afterwards, and
/// after the renormalisation closeThinTunnels (thinTunnelValueMm).
/// Multithreaded with TBB; the result does not depend on the thread count.
openvdb::FloatGrid::Ptr sampleNarrowBand(const OrganField& field,
                                         const std::vector<Vec3>& seedPointsMm,
                                         const std::string& gridName,
                                         const NarrowBandOptions& options,
                                         NarrowBandStats* statsOut = nullptr);

/// @brief checkLevelSet's verdict (checks 1..checks), empty when the grid is a valid level set.
std::string levelSetProblems(const openvdb::FloatGrid& grid, int checks = 9);

/// @brief Makes inactive (+-background, the voxel's sign) every active voxel whose value reaches
/// the background or that lies farther than halfWidthVoxels (along the axes and diagonals) from
/// every sign change between face neighbours: the band the sampler leaves, for grids made
/// otherwise (moved, volume/MoveLevelSet.h).
void trimLevelSetBand(openvdb::FloatGrid& grid, int halfWidthVoxels);

/// @brief Zero-crossing voxels whose gradient norm checkLevelSet's Eikonal test rejects.
size_t eikonalViolations(const openvdb::FloatGrid& grid);

} // namespace handvdb

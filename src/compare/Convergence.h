#pragma once
/// @file Convergence.h
/// @brief How the sampled iso-surface converges to the organ's own function as the voxel size
/// falls: at every vertex of the marching-tetrahedra mesh of each resolution's level set, the
/// function's value converted to a distance, f / |grad f| (mm, first order in the distance; the
/// functions are near signed distances, so this is close to the distance to their zero set).
/// Summarised with area weights (compare/SurfaceDistance.h), with the observed order of
/// convergence between resolutions.

#include "compare/SurfaceDistance.h"
#include "field/Field.h"
#include "skeleton/Pose.h"
#include "volume/NarrowBandSampler.h"

#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>

#include <functional>
#include <string>
#include <vector>

namespace handvdb {

/// @brief f(p) / |grad f(p)| (mm, signed, negative inside): the first-order distance from p to
/// the zero set of field. +inf where the gradient vanishes.
double fieldDistanceEstimate(const OrganField& field, const Vec3& pWorld);

/// @brief fieldDistanceEstimate at every vertex of mesh (TBB, deterministic).
std::vector<double> meshDistancesToField(const TriangleMesh& mesh, const OrganField& field);

/// @brief One organ at one voxel size.
struct ResolutionResult {
    double voxelSizeMm = 0;
    DistanceStats error; ///< of meshDistancesToField over the mesh's vertices
    size_t activeVoxels = 0;
    size_t leafNodes = 0;
    size_t fieldEvaluations = 0; ///< by the sampler
    double gridBytes = 0;        ///< openvdb Grid::memUsage()
    double meshBytes = 0;        ///< TriangleMesh arrays (positions, normals, triangles)
    double peakRssBytes = 0;     ///< process peak resident memory after this step (VmHWM)
    size_t vertices = 0, triangles = 0;
    double areaMm2 = 0, volumeMm3 = 0;
    double sampleSeconds = 0, meshSeconds = 0, errorSeconds = 0;
};

/// @brief Observed order between two resolutions: log(e1 / e2) / log(h1 / h2). NaN when an error
/// is not positive or h1 == h2.
double observedOrder(double h1, double e1, double h2, double e2);

/// @brief Least-squares slope of log(e) against log(h) over the positive pairs; NaN for fewer
/// than two.
double fittedOrder(const std::vector<double>& h, const std::vector<double>& e);

/// @brief One organ over all resolutions, coarse to fine, with orders of its mean, RMS and max
/// error: per consecutive pair (size = resolutions - 1) and fitted over all.
struct OrganConvergence {
    std::string organ;
    std::vector<ResolutionResult> resolutions;
    std::vector<double> orderMean, orderRms, orderMax;
    double fittedOrderMean = 0, fittedOrderRms = 0, fittedOrderMax = 0;
};

/// @brief Fills the orders of c from its resolutions.
void computeOrders(OrganConvergence& c);

struct ConvergenceReport {
    std::string source; ///< what was sampled (rig file, "sphere r = 8 mm", ...)
    std::string pose;   ///< pose file; empty = rest pose
    std::vector<OrganConvergence> organs;
    double totalSeconds = 0;
};

/// @brief Checked voxel sizes sorted coarse to fine, duplicates dropped. Throws handvdb::Error
/// (prefixed by command) on an empty list or a size that is not a positive finite number.
std::vector<double> convergenceVoxelSizes(const std::vector<double>& voxelsMm,
                                          const std::string& command);

/// @brief Measures one sampled grid (its mesh, the error against field, sizes and memory).
ResolutionResult measureResolution(const OrganField& field, const openvdb::FloatGrid& grid,
                                   double sampleSeconds, size_t fieldEvaluations);

/// @brief Samples field (sampleNarrowBand from its surface points, with options' half width and
/// renormalisation) at every voxel size and measures each.
OrganConvergence convergeField(const OrganField& field, const std::vector<double>& voxelsMm,
                               const NarrowBandOptions& options = {});

/// @brief Every organ of the rig in the pose (pipeline/OrganFields), sampled with sampleFrame at
/// every voxel size (coarse to fine; one frame in memory at a time), each measured against the
/// functions with the sampler's primitive margins (frameMarginMm). progress, when set, gets one
/// line per organ and resolution.
ConvergenceReport convergeRig(const Rig& rig, const Pose& pose, const std::vector<double>& voxelsMm,
                              const std::function<void(const std::string&)>& progress = {});

/// @brief The report as JSON: {"source", "pose", "total_seconds", "organs": [{"organ",
/// "resolutions": [...], "order_mean", "order_rms", "order_max", "fitted_order_mean", ...}]}.
nlohmann::json convergenceJson(const ConvergenceReport& report);

/// @brief The report as Markdown: one table per organ (voxel, error mean / RMS / p95 / max,
/// order, voxels, memory, times, area, volume).
std::string convergenceMarkdown(const ConvergenceReport& report);

/// @brief SVG plot: error (mean and max per organ, with a slope-2 reference) and time (sampling
/// and total per organ) against voxel size, log-log.
std::string convergencePlotSvg(const ConvergenceReport& report);

} // namespace handvdb

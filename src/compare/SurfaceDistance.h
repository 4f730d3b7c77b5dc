#pragma once
/// @file SurfaceDistance.h
/// @brief Distances between two iso-surfaces: each grid is meshed by marching tetrahedra, every
/// vertex of one mesh is measured to the other mesh (closest point, compare/MeshDistance.h), and
/// the distances are summarised with area weights. World mm. A distance is signed: positive where
/// the point lies outside the other surface, negative inside (the sign is read from the other
/// grid's trilinearly interpolated value; it only matters where the distance is not tiny).

#include "compare/MeshDistance.h"
#include "core/TriangleMesh.h"

#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace handvdb {

/// @brief Area-weighted summary of distances sampled at mesh vertices (mm). Each vertex weighs a
/// third of the area of its triangles, so dense and sparse parts of a mesh count by area.
struct DistanceStats {
    size_t samples = 0;
    double weightMm2 = 0;      ///< total weight (the area the samples stand for)
    double meanMm = 0;         ///< weighted mean of |d|
    double rmsMm = 0;          ///< weighted root mean square of d
    double p95Mm = 0;          ///< weighted 95th percentile of |d|
    double maxMm = 0;          ///< maximum of |d| (one-sided Hausdorff distance at the vertices)
    double signedMeanMm = 0;   ///< weighted mean of d (> 0: mostly outside the other surface)
    Vec3 maxAt = Vec3::Zero(); ///< where the maximum is, world mm
};

/// @brief A third of the area of every triangle around each vertex (mm^2).
std::vector<double> vertexAreas(const TriangleMesh& mesh);

/// @brief Statistics of the distances d (with weights w, same size; positions optional, for
/// maxAt). Empty input gives all zeros.
DistanceStats distanceStats(const std::vector<double>& d, const std::vector<double>& w,
                            const std::vector<Vec3>* positions = nullptr);

/// @brief The statistics of two sample sets pooled (the symmetric surface distance: mean = (sum
/// over A of |d_B| dA + sum over B of |d_A| dB) / (area A + area B), max = Hausdorff distance).
DistanceStats pooledDistanceStats(const std::vector<double>& d1, const std::vector<double>& w1,
                                  const std::vector<Vec3>& p1, const std::vector<double>& d2,
                                  const std::vector<double>& w2, const std::vector<Vec3>& p2);

/// @brief Signed distance (mm) from each point to the mesh of `to`, signed by the value of
/// `toGrid` at the point (negative inside). Multithreaded (TBB); deterministic.
std::vector<double> signedDistancesToSurface(const std::vector<Vec3>& points,
                                             const MeshDistanceQuery& to,
                                             const openvdb::FloatGrid& toGrid);

/// @brief One place where the surfaces differ most: a vertex of surface `surface` ('a' or 'b').
struct LargestDifference {
    char surface = 'a';
    uint32_t vertex = 0;          ///< index into that surface's mesh
    Vec3 position = Vec3::Zero(); ///< the vertex, world mm
    double signedDistanceMm = 0;  ///< to the other surface, > 0 outside it
    Vec3 nearestOnOther = Vec3::Zero();
};

/// @brief Size, area and volume of a surface, with the grid it came from.
struct SurfaceMeasures {
    std::string label;      ///< file name or any label
    std::string grid;       ///< grid name
    double voxelSizeMm = 0; ///< grid voxel size (x axis of the transform)
    size_t activeVoxels = 0;
    size_t vertices = 0, triangles = 0;
    double areaMm2 = 0, volumeMm3 = 0;
};

struct SurfaceComparison {
    TriangleMesh a, b;        ///< marching-tetrahedra meshes of the two grids
    std::vector<double> aToB; ///< per vertex of a: signed distance to surface b (mm)
    std::vector<double> bToA; ///< per vertex of b: signed distance to surface a (mm)
    DistanceStats aToBStats, bToAStats, symmetric;
    SurfaceMeasures measuresA, measuresB;
    std::vector<LargestDifference> largest; ///< up to CompareOptions::largestCount, largest first
};

struct CompareOptions {
    double isoValue = 0.0;   ///< iso value of both surfaces (mm)
    size_t largestCount = 5; ///< places listed in SurfaceComparison::largest
    /// Two listed places are at least this far apart (mm); 0 = 10 x the coarser voxel size.
    double largestSeparationMm = 0;
};

/// @brief Compares the iso-surfaces of two level sets (any voxel sizes and transforms). Throws
/// handvdb::Error (prefixed "compare: ") when either surface is empty.
SurfaceComparison compareSurfaces(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b,
                                  const CompareOptions& options = {});

/// @brief Compares two meshes whose inside/outside is given by the two grids (used by
/// compareSurfaces once meshed; exposed for meshes from elsewhere).
SurfaceComparison compareMeshes(TriangleMesh meshA, const openvdb::FloatGrid& gridA,
                                TriangleMesh meshB, const openvdb::FloatGrid& gridB,
                                const CompareOptions& options = {});

/// @brief JSON of the statistics (keys carry units: mean_mm, rms_mm, p95_mm, max_mm,
/// signed_mean_mm, samples, weight_mm2, max_at).
nlohmann::json toJson(const DistanceStats& stats);
nlohmann::json toJson(const SurfaceMeasures& measures);
/// @brief Whole comparison (measures, the three statistics, area and volume differences b - a,
/// largest differences) without the per-vertex arrays.
nlohmann::json comparisonJson(const SurfaceComparison& comparison);

} // namespace handvdb

#include "compare/SurfaceDistance.h"

#include "core/Error.h"
#include "io/JsonUtil.h"
#include "polygonize/MarchingTetrahedra.h"

#include <openvdb/tools/Interpolation.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace handvdb {

std::vector<double> vertexAreas(const TriangleMesh& mesh) {
    std::vector<double> w(mesh.vertices.size(), 0.0);
    for (const auto& t : mesh.triangles) {
        const Vec3& a = mesh.vertices[t[0]];
        const double third = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm() / 6.0;
        for (uint32_t i : t)
            w[i] += third;
    }
    return w;
}

namespace {

struct Sample {
    double d, w;
};

DistanceStats statsOf(std::vector<Sample>& samples, const Vec3& maxAt, double maxAbs) {
    DistanceStats s;
    s.samples = samples.size();
    if (samples.empty()) return s;
    double sw = 0, sAbs = 0, sSq = 0, sSigned = 0;
    for (const Sample& x : samples) {
        sw += x.w;
        sAbs += x.w * std::abs(x.d);
        sSq += x.w * x.d * x.d;
        sSigned += x.w * x.d;
    }
    s.weightMm2 = sw;
    s.maxMm = maxAbs;
    s.maxAt = maxAt;
    if (!(sw > 0)) return s;
    s.meanMm = sAbs / sw;
    s.rmsMm = std::sqrt(sSq / sw);
    s.signedMeanMm = sSigned / sw;
    // Weighted 95th percentile of |d|: the smallest |d| whose cumulative weight reaches 95 %.
    std::sort(samples.begin(), samples.end(),
              [](const Sample& x, const Sample& y) { return std::abs(x.d) < std::abs(y.d); });
    double cumulative = 0;
    s.p95Mm = std::abs(samples.back().d);
    for (const Sample& x : samples) {
        cumulative += x.w;
        if (cumulative >= 0.95 * sw) {
            s.p95Mm = std::abs(x.d);
            break;
        }
    }
    return s;
}

void appendSamples(const std::vector<double>& d, const std::vector<double>& w,
                   const std::vector<Vec3>* positions, std::vector<Sample>& out, Vec3& maxAt,
                   double& maxAbs) {
    if (d.size() != w.size() || (positions && positions->size() != d.size()))
        throw Error("distance statistics: " + std::to_string(d.size()) + " distances but " +
                    std::to_string(w.size()) + " weights");
    for (size_t i = 0; i < d.size(); ++i) {
        out.push_back({d[i], w[i]});
        if (std::abs(d[i]) > maxAbs || out.size() == 1) {
            maxAbs = std::max(maxAbs, std::abs(d[i]));
            if (positions) maxAt = (*positions)[i];
        }
    }
}

} // namespace

DistanceStats distanceStats(const std::vector<double>& d, const std::vector<double>& w,
                            const std::vector<Vec3>* positions) {
    std::vector<Sample> samples;
    samples.reserve(d.size());
    Vec3 maxAt = Vec3::Zero();
    double maxAbs = 0;
    appendSamples(d, w, positions, samples, maxAt, maxAbs);
    return statsOf(samples, maxAt, maxAbs);
}

DistanceStats pooledDistanceStats(const std::vector<double>& d1, const std::vector<double>& w1,
                                  const std::vector<Vec3>& p1, const std::vector<double>& d2,
                                  const std::vector<double>& w2, const std::vector<Vec3>& p2) {
    std::vector<Sample> samples;
    samples.reserve(d1.size() + d2.size());
    Vec3 maxAt = Vec3::Zero();
    double maxAbs = 0;
    appendSamples(d1, w1, &p1, samples, maxAt, maxAbs);
    appendSamples(d2, w2, &p2, samples, maxAt, maxAbs);
    return statsOf(samples, maxAt, maxAbs);
}

std::vector<double> signedDistancesToSurface(const std::vector<Vec3>& points,
                                             const MeshDistanceQuery& to,
                                             const openvdb::FloatGrid& toGrid) {
    std::vector<double> d(points.size());
    // Sampling the tree (not an accessor) is thread-safe.
    const openvdb::tools::GridSampler<openvdb::FloatTree, openvdb::tools::BoxSampler> sampler(
        toGrid.tree(), toGrid.transform());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 1024), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const Vec3& p = points[i];
            const double dist = to.closest(p).distance;
            const double side = sampler.wsSample(openvdb::Vec3d(p.x(), p.y(), p.z()));
            d[i] = side < 0 ? -dist : dist;
        }
    });
    return d;
}

namespace {

SurfaceMeasures measuresOf(const TriangleMesh& mesh, const openvdb::FloatGrid& grid) {
    SurfaceMeasures m;
    m.grid = grid.getName();
    m.voxelSizeMm = grid.voxelSize().x();
    m.activeVoxels = size_t(grid.activeVoxelCount());
    m.vertices = mesh.vertices.size();
    m.triangles = mesh.triangles.size();
    m.areaMm2 = meshArea(mesh);
    m.volumeMm3 = meshVolume(mesh);
    return m;
}

/// The largest |distance| first, then the largest at least separation from every place taken.
std::vector<LargestDifference> largestOf(const SurfaceComparison& c, const MeshDistanceQuery& onA,
                                         const MeshDistanceQuery& onB, size_t count,
                                         double separation) {
    struct Candidate {
        double absD;
        char surface;
        uint32_t vertex;
    };
    std::vector<Candidate> all;
    all.reserve(c.aToB.size() + c.bToA.size());
    for (size_t i = 0; i < c.aToB.size(); ++i)
        all.push_back({std::abs(c.aToB[i]), 'a', uint32_t(i)});
    for (size_t i = 0; i < c.bToA.size(); ++i)
        all.push_back({std::abs(c.bToA[i]), 'b', uint32_t(i)});
    std::sort(all.begin(), all.end(), [](const Candidate& x, const Candidate& y) {
        if (x.absD != y.absD) return x.absD > y.absD;
        if (x.surface != y.surface) return x.surface < y.surface;
        return x.vertex < y.vertex;
    });
    std::vector<LargestDifference> picked;
    for (const Candidate& k : all) {
        if (picked.size() >= count) break;
        const Vec3& p = (k.surface == 'a' ? c.a : c.b).vertices[k.vertex];
        bool farEnough = true;
        for (const LargestDifference& q : picked)
            farEnough = farEnough && (q.position - p).norm() >= separation;
        if (!farEnough) continue;
        LargestDifference l;
        l.surface = k.surface;
        l.vertex = k.vertex;
        l.position = p;
        l.signedDistanceMm = k.surface == 'a' ? c.aToB[k.vertex] : c.bToA[k.vertex];
        l.nearestOnOther = (k.surface == 'a' ? onB : onA).closest(p).point;
        picked.push_back(l);
    }
    return picked;
}

} // namespace

SurfaceComparison compareMeshes(TriangleMesh meshA, const openvdb::FloatGrid& gridA,
                                TriangleMesh meshB, const openvdb::FloatGrid& gridB,
                                const CompareOptions& options) {
    if (meshA.triangles.empty() || meshB.triangles.empty())
        throw Error(std::string("compare: the ") + (meshA.triangles.empty() ? "first" : "second") +
                    " grid ('" + (meshA.triangles.empty() ? gridA : gridB).getName() +
                    "') has no surface at iso value " + std::to_string(options.isoValue));
    SurfaceComparison c;
    c.a = std::move(meshA);
    c.b = std::move(meshB);
    const MeshDistanceQuery onA(c.a), onB(c.b);
    c.aToB = signedDistancesToSurface(c.a.vertices, onB, gridB);
    c.bToA = signedDistancesToSurface(c.b.vertices, onA, gridA);
    const std::vector<double> wA = vertexAreas(c.a), wB = vertexAreas(c.b);
    c.aToBStats = distanceStats(c.aToB, wA, &c.a.vertices);
    c.bToAStats = distanceStats(c.bToA, wB, &c.b.vertices);
    c.symmetric = pooledDistanceStats(c.aToB, wA, c.a.vertices, c.bToA, wB, c.b.vertices);
    c.measuresA = measuresOf(c.a, gridA);
    c.measuresB = measuresOf(c.b, gridB);
    const double separation =
        options.largestSeparationMm > 0
            ? options.largestSeparationMm
            : 10.0 * std::max(c.measuresA.voxelSizeMm, c.measuresB.voxelSizeMm);
    c.largest = largestOf(c, onA, onB, options.largestCount, separation);
    return c;
}

SurfaceComparison compareSurfaces(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b,
                                  const CompareOptions& options) {
    MarchingTetrahedraOptions mt;
    mt.isoValue = options.isoValue;
    return compareMeshes(marchingTetrahedra(a, mt), a, marchingTetrahedra(b, mt), b, options);
}

nlohmann::json toJson(const DistanceStats& s) {
    return {{"samples", s.samples},
            {"weight_mm2", s.weightMm2},
            {"mean_mm", s.meanMm},
            {"rms_mm", s.rmsMm},
            {"p95_mm", s.p95Mm},
            {"max_mm", s.maxMm},
            {"signed_mean_mm", s.signedMeanMm},
            {"max_at", handvdb::toJson(s.maxAt)}};
}

nlohmann::json toJson(const SurfaceMeasures& m) {
    return {{"label", m.label},
            {"grid", m.grid},
            {"voxel_size_mm", m.voxelSizeMm},
            {"active_voxels", m.activeVoxels},
            {"vertices", m.vertices},
            {"triangles", m.triangles},
            {"area_mm2", m.areaMm2},
            {"volume_mm3", m.volumeMm3}};
}

nlohmann::json comparisonJson(const SurfaceComparison& c) {
    nlohmann::json j;
    j["a"] = toJson(c.measuresA);
    j["b"] = toJson(c.measuresB);
    j["a_to_b"] = toJson(c.aToBStats);
    j["b_to_a"] = toJson(c.bToAStats);
    j["symmetric"] = toJson(c.symmetric);
    const double dA = c.measuresB.areaMm2 - c.measuresA.areaMm2;
    const double dV = c.measuresB.volumeMm3 - c.measuresA.volumeMm3;
    j["area_difference_mm2"] = dA;
    j["area_difference_percent"] = 100.0 * dA / c.measuresA.areaMm2;
    j["volume_difference_mm3"] = dV;
    j["volume_difference_percent"] = 100.0 * dV / c.measuresA.volumeMm3;
    nlohmann::json largest = nlohmann::json::array();
    for (const LargestDifference& l : c.largest)
        largest.push_back({{"surface", std::string(1, l.surface)},
                           {"position", handvdb::toJson(l.position)},
                           {"signed_distance_mm", l.signedDistanceMm},
                           {"nearest_on_other", handvdb::toJson(l.nearestOnOther)}});
    j["largest_differences"] = largest;
    return j;
}

} // namespace handvdb

#include "compare/Convergence.h"

#include "core/Clock.h"
#include "core/Error.h"
#include "io/SvgPlot.h"
#include "pipeline/Frame.h"
#include "pipeline/OrganFields.h"
#include "polygonize/MarchingTetrahedra.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

namespace handvdb {

namespace {

/// Peak resident memory of this process so far (VmHWM), bytes; 0 when unknown.
double peakResidentBytes() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) * 1024.0;
    return 0;
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();

} // namespace

double fieldDistanceEstimate(const OrganField& field, const Vec3& p) {
    const double f = field.value(p);
    const double g = field.gradient(p).norm();
    return g > 0 ? f / g : std::numeric_limits<double>::infinity();
}

std::vector<double> meshDistancesToField(const TriangleMesh& mesh, const OrganField& field) {
    std::vector<double> d(mesh.vertices.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, d.size(), 512), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i)
            d[i] = fieldDistanceEstimate(field, mesh.vertices[i]);
    });
    return d;
}

double observedOrder(double h1, double e1, double h2, double e2) {
    if (!(e1 > 0) || !(e2 > 0) || !(h1 > 0) || !(h2 > 0) || h1 == h2) return kNaN;
    return std::log(e1 / e2) / std::log(h1 / h2);
}

double fittedOrder(const std::vector<double>& h, const std::vector<double>& e) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (size_t i = 0; i < std::min(h.size(), e.size()); ++i) {
        if (!(h[i] > 0) || !(e[i] > 0) || !std::isfinite(e[i])) continue;
        const double x = std::log(h[i]), y = std::log(e[i]);
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
        ++n;
    }
    const double den = n * sxx - sx * sx;
    if (n < 2 || !(std::abs(den) > 0)) return kNaN;
    return (n * sxy - sx * sy) / den;
}

void computeOrders(OrganConvergence& c) {
    c.orderMean.clear();
    c.orderRms.clear();
    c.orderMax.clear();
    std::vector<double> h, mean, rms, max;
    for (size_t i = 0; i < c.resolutions.size(); ++i) {
        const ResolutionResult& r = c.resolutions[i];
        h.push_back(r.voxelSizeMm);
        mean.push_back(r.error.meanMm);
        rms.push_back(r.error.rmsMm);
        max.push_back(r.error.maxMm);
        if (i == 0) continue;
        const ResolutionResult& q = c.resolutions[i - 1];
        c.orderMean.push_back(
            observedOrder(q.voxelSizeMm, q.error.meanMm, r.voxelSizeMm, r.error.meanMm));
        c.orderRms.push_back(
            observedOrder(q.voxelSizeMm, q.error.rmsMm, r.voxelSizeMm, r.error.rmsMm));
        c.orderMax.push_back(
            observedOrder(q.voxelSizeMm, q.error.maxMm, r.voxelSizeMm, r.error.maxMm));
    }
    c.fittedOrderMean = fittedOrder(h, mean);
    c.fittedOrderRms = fittedOrder(h, rms);
    c.fittedOrderMax = fittedOrder(h, max);
}

std::vector<double> convergenceVoxelSizes(const std::vector<double>& voxelsMm,
                                          const std::string& command) {
    if (voxelsMm.empty()) throw Error(command + ": --voxels is empty");
    for (double h : voxelsMm)
        if (!(h > 0) || !std::isfinite(h))
            throw Error(command + ": voxel sizes must be positive numbers of mm, got " +
                        std::to_string(h));
    std::vector<double> v = voxelsMm;
    std::sort(v.begin(), v.end(), std::greater<double>());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
}

ResolutionResult measureResolution(const OrganField& field, const openvdb::FloatGrid& grid,
                                   double sampleSeconds, size_t fieldEvaluations) {
    ResolutionResult r;
    r.voxelSizeMm = grid.voxelSize().x();
    r.sampleSeconds = sampleSeconds;
    r.fieldEvaluations = fieldEvaluations;
    r.activeVoxels = size_t(grid.activeVoxelCount());
    r.leafNodes = size_t(grid.tree().leafCount());
    r.gridBytes = double(grid.memUsage());
    auto t0 = std::chrono::steady_clock::now();
    const TriangleMesh mesh = marchingTetrahedra(grid);
    r.meshSeconds = secondsSince(t0);
    r.vertices = mesh.vertices.size();
    r.triangles = mesh.triangles.size();
    r.meshBytes = double(mesh.vertices.size() * sizeof(Vec3) + mesh.normals.size() * sizeof(Vec3) +
                         mesh.triangles.size() * sizeof(mesh.triangles[0]));
    r.areaMm2 = meshArea(mesh);
    r.volumeMm3 = meshVolume(mesh);
    t0 = std::chrono::steady_clock::now();
    const std::vector<double> d = meshDistancesToField(mesh, field);
    r.error = distanceStats(d, vertexAreas(mesh), &mesh.vertices);
    r.errorSeconds = secondsSince(t0);
    r.peakRssBytes = peakResidentBytes();
    return r;
}

OrganConvergence convergeField(const OrganField& field, const std::vector<double>& voxelsMm,
                               const NarrowBandOptions& options) {
    OrganConvergence c;
    c.organ = field.name();
    for (double h : convergenceVoxelSizes(voxelsMm, "converge")) {
        NarrowBandOptions nb = options;
        nb.voxelSizeMm = h;
        NarrowBandStats stats;
        const auto t0 = std::chrono::steady_clock::now();
        const auto grid = sampleNarrowBand(field, field.surfacePoints(), field.name(), nb, &stats);
        const double seconds = secondsSince(t0);
        c.resolutions.push_back(measureResolution(field, *grid, seconds, stats.fieldEvaluations));
    }
    computeOrders(c);
    return c;
}

ConvergenceReport convergeRig(const Rig& rig, const Pose& pose, const std::vector<double>& voxelsMm,
                              const std::function<void(const std::string&)>& progress) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<double> voxels = convergenceVoxelSizes(voxelsMm, "converge");
    ConvergenceReport report;
    for (const auto& [name, field] : organFields(rig, pose))
        report.organs.push_back(OrganConvergence{name, {}, {}, {}, {}, 0, 0, 0});
    for (double h : voxels) {
        FrameOptions options;
        options.voxelSizeMm = h;
        const FrameResult frame = sampleFrame(rig, pose, options);
        // The functions as the sampler saw them (same primitive margins).
        const auto fields = organFields(rig, pose, frameMarginMm(options));
        if (fields.size() != report.organs.size())
            throw Error("converge: the rig's organ list changed between resolutions");
        for (size_t k = 0; k < fields.size(); ++k) {
            const std::string& name = fields[k].first;
            openvdb::FloatGrid::ConstPtr grid;
            const OrganSampling* sampling = nullptr;
            for (const auto& g : frame.grids)
                if (g->getName() == name) grid = openvdb::gridConstPtrCast<openvdb::FloatGrid>(g);
            for (const auto& s : frame.organs)
                if (s.organ == name) sampling = &s;
            if (!grid || !sampling)
                throw Error("converge: the sampler made no '" + name + "' grid");
            report.organs[k].resolutions.push_back(measureResolution(
                fields[k].second, *grid, sampling->seconds, sampling->stats.fieldEvaluations));
            if (progress) {
                const ResolutionResult& r = report.organs[k].resolutions.back();
                char line[256];
                std::snprintf(line, sizeof(line),
                              "%s at %g mm: %zu voxels, %zu triangles, error mean %.4g max %.4g "
                              "mm (sample %.2f s, mesh %.2f s, error %.2f s)",
                              name.c_str(), h, r.activeVoxels, r.triangles, r.error.meanMm,
                              r.error.maxMm, r.sampleSeconds, r.meshSeconds, r.errorSeconds);
                progress(line);
            }
        }
    }
    for (OrganConvergence& c : report.organs)
        computeOrders(c);
    report.totalSeconds = secondsSince(start);
    return report;
}

namespace {

nlohmann::json orderJson(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

nlohmann::json ordersJson(const std::vector<double>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (double x : v)
        a.push_back(orderJson(x));
    return a;
}

std::string fixed(double v, int digits) {
    if (!std::isfinite(v)) return "-";
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
    return buf;
}

std::string significant(double v) {
    if (!std::isfinite(v)) return "-";
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.3g", v);
    return buf;
}

} // namespace

nlohmann::json convergenceJson(const ConvergenceReport& report) {
    nlohmann::json j;
    j["source"] = report.source;
    j["pose"] = report.pose.empty() ? nlohmann::json() : nlohmann::json(report.pose);
    j["total_seconds"] = report.totalSeconds;
    j["error_definition"] =
        "f/|grad f| of the organ's function at every vertex of the marching-tetrahedra mesh of "
        "the sampled level set, mm; statistics weighted by vertex area";
    nlohmann::json organs = nlohmann::json::array();
    for (const OrganConvergence& c : report.organs) {
        nlohmann::json o;
        o["organ"] = c.organ;
        nlohmann::json rs = nlohmann::json::array();
        for (const ResolutionResult& r : c.resolutions) {
            rs.push_back({{"voxel_size_mm", r.voxelSizeMm},
                          {"error", toJson(r.error)},
                          {"active_voxels", r.activeVoxels},
                          {"leaf_nodes", r.leafNodes},
                          {"field_evaluations", r.fieldEvaluations},
                          {"grid_bytes", r.gridBytes},
                          {"mesh_bytes", r.meshBytes},
                          {"peak_rss_bytes", r.peakRssBytes},
                          {"vertices", r.vertices},
                          {"triangles", r.triangles},
                          {"area_mm2", r.areaMm2},
                          {"volume_mm3", r.volumeMm3},
                          {"sample_seconds", r.sampleSeconds},
                          {"mesh_seconds", r.meshSeconds},
                          {"error_seconds", r.errorSeconds}});
        }
        o["resolutions"] = rs;
        o["order_mean"] = ordersJson(c.orderMean);
        o["order_rms"] = ordersJson(c.orderRms);
        o["order_max"] = ordersJson(c.orderMax);
        o["fitted_order_mean"] = orderJson(c.fittedOrderMean);
        o["fitted_order_rms"] = orderJson(c.fittedOrderRms);
        o["fitted_order_max"] = orderJson(c.fittedOrderMax);
        organs.push_back(o);
    }
    j["organs"] = organs;
    return j;
}

std::string convergenceMarkdown(const ConvergenceReport& report) {
    std::ostringstream md;
    md << "# Convergence of the sampled iso-surface to the function\n\n";
    md << "- source: `" << report.source << "`\n";
    md << "- pose: " << (report.pose.empty() ? std::string("rest") : "`" + report.pose + "`")
       << "\n";
    md << "- total time: " << fixed(report.totalSeconds, 1) << " s\n\n";
    md << "Error = f / |grad f| of the organ's function at the vertices of the marching-tetrahedra "
          "mesh of the sampled level set (mm), weighted by vertex area. Order = observed order "
          "of convergence against the previous (coarser) row, log(e1/e2) / log(h1/h2), for the "
          "mean / RMS / max error.\n";
    for (const OrganConvergence& c : report.organs) {
        md << "\n## " << c.organ << "\n\n";
        md << "| voxel mm | mean mm | RMS mm | p95 mm | max mm | order mean / RMS / max | "
              "max at (x, y, z) mm | active voxels | grid MB | peak RSS MB | triangles | area mm^2 "
              "| volume mm^3 | sample s | mesh s | error s |\n";
        md << "|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
        for (size_t i = 0; i < c.resolutions.size(); ++i) {
            const ResolutionResult& r = c.resolutions[i];
            const std::string order = i == 0 ? std::string("-")
                                             : fixed(c.orderMean[i - 1], 2) + " / " +
                                                   fixed(c.orderRms[i - 1], 2) + " / " +
                                                   fixed(c.orderMax[i - 1], 2);
            md << "| " << significant(r.voxelSizeMm) << " | " << significant(r.error.meanMm)
               << " | " << significant(r.error.rmsMm) << " | " << significant(r.error.p95Mm)
               << " | " << significant(r.error.maxMm) << " | " << order << " | ("
               << fixed(r.error.maxAt.x(), 1) << ", " << fixed(r.error.maxAt.y(), 1) << ", "
               << fixed(r.error.maxAt.z(), 1) << ") | " << r.activeVoxels << " | "
               << fixed(r.gridBytes / 1e6, 1) << " | " << fixed(r.peakRssBytes / 1e6, 0) << " | "
               << r.triangles << " | " << fixed(r.areaMm2, 1) << " | " << fixed(r.volumeMm3, 1)
               << " | " << fixed(r.sampleSeconds, 2) << " | " << fixed(r.meshSeconds, 2) << " | "
               << fixed(r.errorSeconds, 2) << " |\n";
        }
        md << "\nFitted order (least squares over all rows): mean " << fixed(c.fittedOrderMean, 2)
           << ", RMS " << fixed(c.fittedOrderRms, 2) << ", max " << fixed(c.fittedOrderMax, 2)
           << ".\n";
    }
    return md.str();
}

std::string convergencePlotSvg(const ConvergenceReport& report) {
    static const char* kPalette[] = {"#1f4e9c", "#c0392b", "#27864a",
                                     "#8e44ad", "#d68910", "#17a2b8"};
    PlotPanel error, time;
    error.title = "error against the function";
    error.xLabel = "voxel size (mm)";
    error.yLabel = "error (mm)";
    time.title = "time per resolution";
    time.xLabel = "voxel size (mm)";
    time.yLabel = "seconds";
    for (size_t k = 0; k < report.organs.size(); ++k) {
        const OrganConvergence& c = report.organs[k];
        const std::string color = kPalette[k % std::size(kPalette)];
        PlotSeries mean{c.organ + " mean", {}, {}, color, "", true};
        PlotSeries max{c.organ + " max", {}, {}, color, "6 4", true};
        PlotSeries sample{c.organ + " sampling", {}, {}, color, "6 4", true};
        PlotSeries total{c.organ + " sampling + mesh + error", {}, {}, color, "", true};
        for (const ResolutionResult& r : c.resolutions) {
            mean.x.push_back(r.voxelSizeMm);
            mean.y.push_back(r.error.meanMm);
            max.x.push_back(r.voxelSizeMm);
            max.y.push_back(r.error.maxMm);
            sample.x.push_back(r.voxelSizeMm);
            sample.y.push_back(r.sampleSeconds);
            total.x.push_back(r.voxelSizeMm);
            total.y.push_back(r.sampleSeconds + r.meshSeconds + r.errorSeconds);
            if (k == 0) {
                error.xTicks.push_back(r.voxelSizeMm);
                time.xTicks.push_back(r.voxelSizeMm);
            }
        }
        error.series.push_back(mean);
        error.series.push_back(max);
        time.series.push_back(total);
        time.series.push_back(sample);
    }
    // Reference slope 2 through the first organ's finest mean error.
    if (!report.organs.empty() && report.organs[0].resolutions.size() >= 2) {
        const auto& rs = report.organs[0].resolutions;
        const double hf = rs.back().voxelSizeMm, ef = rs.back().error.meanMm;
        PlotSeries ref{"slope 2", {}, {}, "#888888", "2 3", false};
        for (const ResolutionResult& r : rs) {
            ref.x.push_back(r.voxelSizeMm);
            ref.y.push_back(ef * (r.voxelSizeMm / hf) * (r.voxelSizeMm / hf));
        }
        error.series.push_back(ref);
    }
    return logLogPlotSvg({error, time}, "convergence: " + report.source);
}

} // namespace handvdb

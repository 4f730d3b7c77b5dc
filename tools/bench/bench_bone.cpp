// Bone benchmarks (issues 2 and 9): HRBF fit time vs N, HRBF evaluation cost per centre, rig
// preparation, and narrow-band sampling of all bones side by side with
// openvdb::tools::meshToLevelSet on the same bone meshes, for MyoHand and the built-in hand.
#include "Bench.h"

#include "field/Hrbf.h"
#include "io/SkeletonObj.h"
#include "organs/BoneField.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Pose.h"
#include "skeleton/Rig.h"
#include "volume/NarrowBandSampler.h"

#include <openvdb/tools/MeshToVolume.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#endif

#include <cmath>
#include <fstream>
#include <random>
#include <string>

namespace {
using namespace handvdb;

// Flops per centre counted from the loops in Hrbf.cpp (every add, sub, mul as one flop; the
// sqrt and the division not counted): value() 20, valueAndGradient() 43.
constexpr double kFlopsPerCentreValue = 20.0;
constexpr double kFlopsPerCentreValueAndGradient = 43.0;
// The single-precision kernel (Hrbf.cpp, valueAndGradientSingle) computes value and gradient in
// one pass: 39 flops per centre counted the same way (the reciprocal square root estimate not
// counted, its Newton step counted).
constexpr double kFlopsPerCentreSingle = 39.0;

int threadCount() {
    return tbb::info::default_concurrency();
}

// Clock from /proc/cpuinfo's first "cpu MHz" line (GHz); 0 when unreadable.
double cpuGhz() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("cpu MHz", 0) == 0) {
            const size_t colon = line.find(':');
            if (colon != std::string::npos) return std::stod(line.substr(colon + 1)) / 1000.0;
        }
    return 0.0;
}

std::string cpuModel() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0) {
            const size_t colon = line.find(':');
            return colon == std::string::npos ? line : line.substr(colon + 2);
        }
    return "unknown";
}

// Peak double-precision FMA throughput of one core for this build (-march=x86-64-v3, AVX2):
// 2 FMA units x 4 doubles x 2 flops x clock.
double peakGflopsPerCore() {
    return 2.0 * 4.0 * 2.0 * cpuGhz();
}
double peakSingleGflopsPerCore() {
    return 2.0 * 8.0 * 2.0 * cpuGhz();
}

// Single-precision FMA throughput of one core measured in this run (GFLOPS): twelve independent
// chains of 8-wide FMAs, enough to cover the FMA latency on every x86 core with two FMA units.
// /proc/cpuinfo's clock is the base clock; a boosting core runs faster, so the kernel's fraction
// of the assumed peak can exceed 1, and its fraction of this measured peak cannot.
double measuredSinglePeakGflopsPerCore(int repeats) {
#if defined(__AVX2__) && defined(__FMA__)
    constexpr long kIterations = 20'000'000, kChains = 12;
    float out = 0;
    const double seconds = handvdb::bench::bestSeconds(
        [&] {
            // Twelve named registers, not an array: an array is kept on the stack, and the
            // stores, not the FMAs, would then set the pace.
            __m256 c0 = _mm256_set1_ps(1.000f), c1 = _mm256_set1_ps(1.001f),
                   c2 = _mm256_set1_ps(1.002f), c3 = _mm256_set1_ps(1.003f),
                   c4 = _mm256_set1_ps(1.004f), c5 = _mm256_set1_ps(1.005f),
                   c6 = _mm256_set1_ps(1.006f), c7 = _mm256_set1_ps(1.007f),
                   c8 = _mm256_set1_ps(1.008f), c9 = _mm256_set1_ps(1.009f),
                   c10 = _mm256_set1_ps(1.010f), c11 = _mm256_set1_ps(1.011f);
            const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
            for (long i = 0; i < kIterations; ++i) {
                c0 = _mm256_fmadd_ps(c0, a, b);
                c1 = _mm256_fmadd_ps(c1, a, b);
                c2 = _mm256_fmadd_ps(c2, a, b);
                c3 = _mm256_fmadd_ps(c3, a, b);
                c4 = _mm256_fmadd_ps(c4, a, b);
                c5 = _mm256_fmadd_ps(c5, a, b);
                c6 = _mm256_fmadd_ps(c6, a, b);
                c7 = _mm256_fmadd_ps(c7, a, b);
                c8 = _mm256_fmadd_ps(c8, a, b);
                c9 = _mm256_fmadd_ps(c9, a, b);
                c10 = _mm256_fmadd_ps(c10, a, b);
                c11 = _mm256_fmadd_ps(c11, a, b);
                // Opaque to the optimiser, so that it keeps every chain and every iteration.
                asm volatile(""
                             : "+x"(c0), "+x"(c1), "+x"(c2), "+x"(c3), "+x"(c4), "+x"(c5), "+x"(c6),
                               "+x"(c7), "+x"(c8), "+x"(c9), "+x"(c10), "+x"(c11));
            }
            const __m256 sum = _mm256_add_ps(
                _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(c0, c1), _mm256_add_ps(c2, c3)),
                              _mm256_add_ps(_mm256_add_ps(c4, c5), _mm256_add_ps(c6, c7))),
                _mm256_add_ps(_mm256_add_ps(c8, c9), _mm256_add_ps(c10, c11)));
            out += _mm256_cvtss_f32(sum);
        },
        repeats);
    if (!(out > -1e30f)) return 0.0; // out is read, so the sum is computed
    return double(kIterations) * double(kChains) * 8.0 * 2.0 / seconds * 1e-9;
#else
    (void)repeats;
    return 0.0;
#endif
}

// Slope of log(y) against log(x), least squares.
double logLogSlope(const std::vector<double>& x, const std::vector<double>& y) {
    const size_t n = x.size();
    if (n < 2) return 0.0;
    double mx = 0, my = 0;
    for (size_t i = 0; i < n; ++i) {
        mx += std::log(x[i]);
        my += std::log(y[i]);
    }
    mx /= double(n);
    my /= double(n);
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < n; ++i) {
        const double dx = std::log(x[i]) - mx;
        sxy += dx * (std::log(y[i]) - my);
        sxx += dx * dx;
    }
    return sxy / sxx;
}

// N points on an ellipsoid with semi-axes 20 x 8 x 6 mm (about a phalanx), Fibonacci spiral,
// with the exact outward normals.
void ellipsoidPoints(size_t n, std::vector<Vec3>& points, std::vector<Vec3>& normals) {
    const Vec3 axes(20.0, 8.0, 6.0);
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    points.clear();
    normals.clear();
    for (size_t i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (double(i) + 0.5) / double(n);
        const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
        const Vec3 s(rho * std::cos(golden * double(i)), rho * std::sin(golden * double(i)), z);
        points.push_back(s.cwiseProduct(axes));
        normals.push_back(s.cwiseQuotient(axes).cwiseQuotient(axes).normalized());
    }
}

// Query points uniform in the ellipsoid's box dilated by 3 mm: the region a narrow band visits.
std::vector<Vec3> queryPoints(size_t count) {
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Vec3> q(count);
    for (Vec3& p : q)
        p = Vec3(23.0 * u(rng), 11.0 * u(rng), 9.0 * u(rng));
    return q;
}

bench::Registration fitReg("hrbf_fit", [](const bench::Options& opt, nlohmann::json& out) {
    const std::vector<size_t> sizes = opt.quick ? std::vector<size_t>{25, 50, 100, 200}
                                                : std::vector<size_t>{25, 50, 100, 200, 400, 800};
    std::vector<double> xs, ts;
    nlohmann::json rows = nlohmann::json::array();
    for (size_t n : sizes) {
        std::vector<Vec3> pts, nrm;
        ellipsoidPoints(n, pts, nrm);
        Hrbf h;
        const int repeats = n >= 400 || opt.quick ? 1 : 3;
        const double s = bench::bestSeconds([&] { h = Hrbf::fit(pts, nrm); }, repeats);
        rows.push_back({{"centres", h.size()},
                        {"system_size", 4 * h.size() + 4},
                        {"seconds", s},
                        {"repeats_best_of", repeats}});
        xs.push_back(double(n));
        ts.push_back(s);
    }
    out["shape"] = "ellipsoid 20 x 8 x 6 mm, Fibonacci points, exact normals";
    out["threads"] = threadCount();
    out["by_centres"] = rows;
    // Dense LU of the 4N+4 system: the slope tends to 3 for large N.
    out["log_log_slope_seconds_vs_centres"] = logLogSlope(xs, ts);
});

bench::Registration hrbfEvalReg("hrbf_eval", [](const bench::Options& opt, nlohmann::json& out) {
    const std::vector<size_t> sizes =
        opt.quick ? std::vector<size_t>{100} : std::vector<size_t>{50, 100, 200, 400};
    const double peak = peakGflopsPerCore();
    out["cpu_model"] = cpuModel();
    out["cpu_ghz_from_proc_cpuinfo"] = cpuGhz();
    out["assumed_peak_gflops_per_core"] = peak;
    out["assumed_peak"] =
        "AVX2 (the build's -march=x86-64-v3): 2 FMA units x 4 doubles x 2 flops x cpu MHz";
    out["flops_per_centre_value"] = kFlopsPerCentreValue;
    out["flops_per_centre_value_and_gradient"] = kFlopsPerCentreValueAndGradient;
    out["flops_per_centre_single_precision_kernel"] = kFlopsPerCentreSingle;
    out["assumed_single_precision_peak_gflops_per_core"] = peakSingleGflopsPerCore();
    const double measuredSinglePeak = measuredSinglePeakGflopsPerCore(opt.quick ? 1 : 3);
    out["measured_single_precision_peak_gflops_per_core"] = measuredSinglePeak;
    out["measured_peak"] = "12 independent chains of _mm256_fmadd_ps on one thread, this run";
    out["threads_parallel_run"] = threadCount();
    nlohmann::json rows = nlohmann::json::array();
    for (size_t n : sizes) {
        std::vector<Vec3> pts, nrm;
        ellipsoidPoints(n, pts, nrm);
        const Hrbf h = Hrbf::fit(pts, nrm);
        // About 2e7 centre visits per timed call (0.05-0.2 s).
        const size_t m = size_t((opt.quick ? 5e6 : 2e7) / double(h.size()));
        const std::vector<Vec3> q = queryPoints(m);
        const int repeats = opt.quick ? 1 : 5;
        double sink = 0;
        double sValue, sBoth, sDouble, sReference, sParallel;
        {
            const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
            sDouble = bench::bestSeconds(
                [&] {
                    for (const Vec3& p : q) {
                        Vec3 g;
                        sink += h.valueAndGradientDouble(p, g) + g.x();
                    }
                },
                repeats);
            sReference = bench::bestSeconds(
                [&] {
                    for (const Vec3& p : q) {
                        Vec3 g;
                        sink += h.valueAndGradientReference(p, g) + g.x();
                    }
                },
                repeats);
            sValue = bench::bestSeconds(
                [&] {
                    for (const Vec3& p : q)
                        sink += h.value(p);
                },
                repeats);
            sBoth = bench::bestSeconds(
                [&] {
                    for (const Vec3& p : q) {
                        Vec3 g;
                        sink += h.valueAndGradient(p, g) + g.x();
                    }
                },
                repeats);
        }
        std::vector<double> vals(m);
        sParallel = bench::bestSeconds(
            [&] {
                tbb::parallel_for(tbb::blocked_range<size_t>(0, m, 256),
                                  [&](const tbb::blocked_range<size_t>& r) {
                                      for (size_t i = r.begin(); i != r.end(); ++i) {
                                          Vec3 g;
                                          vals[i] = h.valueAndGradient(q[i], g);
                                      }
                                  });
            },
            repeats);
        const double visits = double(m) * double(h.size());
        const double nsValue = sValue / visits * 1e9, nsBoth = sBoth / visits * 1e9;
        const double nsDouble = sDouble / visits * 1e9, nsReference = sReference / visits * 1e9;
        const double singlePeak = peakSingleGflopsPerCore();
        const double nsParallelPerCore = sParallel * threadCount() / visits * 1e9;
        rows.push_back(
            {{"centres", h.size()},
             {"evaluations", m},
             {"single_precision_kernel", h.singlePrecision()},
             {"double_kernel_value_and_gradient_ns_per_centre", nsDouble},
             {"double_kernel_fraction_of_double_peak",
              peak > 0 ? kFlopsPerCentreValueAndGradient / nsDouble / peak : 0.0},
             {"scalar_reference_value_and_gradient_ns_per_centre", nsReference},
             {"single_thread_value_and_gradient_fraction_of_single_peak",
              singlePeak > 0 ? kFlopsPerCentreSingle / nsBoth / singlePeak : 0.0},
             {"single_thread_value_and_gradient_fraction_of_measured_single_peak",
              measuredSinglePeak > 0 ? kFlopsPerCentreSingle / nsBoth / measuredSinglePeak : 0.0},
             {"single_thread_value_ns_per_centre", nsValue},
             {"single_thread_value_and_gradient_ns_per_centre", nsBoth},
             {"parallel_value_and_gradient_ns_per_centre_per_core", nsParallelPerCore},
             {"single_thread_value_fraction_of_peak",
              peak > 0 ? kFlopsPerCentreValue / nsValue / peak : 0.0},
             {"single_thread_value_and_gradient_fraction_of_peak",
              peak > 0 ? kFlopsPerCentreValueAndGradient / nsBoth / peak : 0.0},
             {"checksum", sink + vals[m / 2]}});
    }
    out["by_centres"] = rows;
});

// All bones of one skeleton as one triangle soup in world mm: the meshToLevelSet overload taking
// a transform and point vectors converts world to index space itself (MeshToVolume.h, OpenVDB 10;
// index-space points would be scaled by 1/voxel twice).
void worldSpaceSoup(const std::vector<NamedMesh>& bones, std::vector<openvdb::Vec3s>& points,
                    std::vector<openvdb::Vec3I>& triangles) {
    points.clear();
    triangles.clear();
    for (const NamedMesh& bone : bones) {
        const uint32_t base = uint32_t(points.size());
        for (const Vec3& v : bone.mesh.vertices)
            points.emplace_back(float(v.x()), float(v.y()), float(v.z()));
        for (const auto& t : bone.mesh.triangles)
            triangles.emplace_back(base + uint32_t(t[0]), base + uint32_t(t[1]),
                                   base + uint32_t(t[2]));
    }
}

// Active voxels inside (value < 0), and active voxels whose |value| is the background (not a
// distance: a sign of a failed inside/outside classification).
void bandCensus(const openvdb::FloatGrid& grid, size_t& inside, size_t& atBackground) {
    inside = atBackground = 0;
    const float bg = grid.background();
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        const float v = *it;
        if (v < 0) ++inside;
        if (std::abs(v) >= 0.999f * bg) ++atBackground;
    }
}

// HRBF centres the field visits at p: the bones whose (margin-dilated) box holds p in its frame.
size_t centresVisitedAt(const Rig& rig, const std::vector<Rigid>& boneFromWorld, double marginMm,
                        const Vec3& p) {
    size_t n = 0;
    for (size_t i = 0; i < rig.bones.size(); ++i)
        if (rig.bones[i].boundsBone.dilated(marginMm).contains(boneFromWorld[i] * p))
            n += rig.bones[i].hrbf.size();
    return n;
}

nlohmann::json skeletonBench(const std::vector<NamedMesh>& bones, const bench::Options& opt) {
    nlohmann::json out;
    const int threads = threadCount();
    out["threads"] = threads;
    out["bones"] = bones.size();
    size_t triangles = 0;
    for (const NamedMesh& b : bones)
        triangles += b.mesh.triangles.size();
    out["mesh_triangles"] = triangles;

    Rig rig;
    const int rigRepeats = opt.quick ? 1 : 2;
    const double rigSeconds = bench::bestSeconds([&] { rig = buildRig(bones); }, rigRepeats);
    size_t centres = 0;
    for (const RigBone& b : rig.bones)
        centres += b.hrbf.size();
    out["rig"] = {{"seconds", rigSeconds},
                  {"repeats_best_of", rigRepeats},
                  {"hrbf_centres_total", centres},
                  {"target_seconds_on_2_cores", 10.0},
                  {"ratio_to_target", rigSeconds / 10.0}};

    const std::vector<Rigid> world = worldFromBone(rig, restPose(rig));
    std::vector<Rigid> boneFromWorld;
    for (const Rigid& t : world)
        boneFromWorld.push_back(t.inverse());
    const std::vector<Vec3> seeds = boneSurfacePoints(rig, world);

    std::vector<double> voxelSizes = {2.0, 1.0, 0.5};
    if (!opt.quick) voxelSizes.push_back(0.25);
    std::vector<double> hs, tOurs, tTheirs, nVoxels;
    nlohmann::json rows = nlohmann::json::array();
    for (double h : voxelSizes) {
        NarrowBandOptions nb;
        nb.voxelSizeMm = h;
        nb.halfWidthVoxels = 3.0;
        // As the pipeline does (sampleFrame): the box margin covers the band.
        const double margin = std::max(4.0, (nb.halfWidthVoxels + 1.0) * h);
        const OrganField field = boneField(rig, world, margin);
        const int repeats = opt.quick ? 1 : (h < 0.4 ? 1 : h < 0.9 ? 2 : 3);
        openvdb::FloatGrid::Ptr grid;
        NarrowBandStats stats;
        const double ours = bench::bestSeconds(
            [&] { grid = sampleNarrowBand(field, seeds, "bone", nb, &stats); }, repeats);

        // The flood alone (no renormalisation): its time, and how wide the band it evaluates is.
        NarrowBandOptions floodOnly = nb;
        floodOnly.renormalize = false;
        NarrowBandStats floodStats;
        const double floodSeconds = bench::bestSeconds(
            [&] { (void)sampleNarrowBand(field, seeds, "bone", floodOnly, &floodStats); }, 1);

        std::vector<openvdb::Vec3s> points;
        std::vector<openvdb::Vec3I> tris;
        worldSpaceSoup(bones, points, tris);
        const auto xf = openvdb::math::Transform::createLinearTransform(h);
        openvdb::FloatGrid::Ptr theirGrid;
        const double theirs = bench::bestSeconds(
            [&] {
                theirGrid =
                    openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xf, points, tris, 3.0f);
            },
            repeats);

        // HRBF centres per field evaluation, averaged over the final band's voxels (the flood
        // also evaluates a shell just outside the band, so this is an estimate).
        double centreVisits = 0;
        for (auto it = grid->cbeginValueOn(); it; ++it) {
            const openvdb::Coord c = it.getCoord();
            centreVisits +=
                double(centresVisitedAt(rig, boneFromWorld, margin, Vec3(c.x(), c.y(), c.z()) * h));
        }
        const double centresPerEvaluation =
            centreVisits / double(std::max<size_t>(1, stats.activeVoxels));
        size_t oursInside, oursAtBg, theirsInside, theirsAtBg;
        bandCensus(*grid, oursInside, oursAtBg);
        bandCensus(*theirGrid, theirsInside, theirsAtBg);
        nlohmann::json row = {
            {"voxel_mm", h},
            {"repeats_best_of", repeats},
            {"seconds_ours", ours},
            {"seconds_meshToLevelSet", theirs},
            {"ratio_meshToLevelSet_over_ours", theirs / ours},
            {"active_voxels", stats.activeVoxels},
            {"active_voxels_meshToLevelSet", theirGrid->activeVoxelCount()},
            {"active_voxels_inside", oursInside},
            {"active_voxels_inside_meshToLevelSet", theirsInside},
            {"active_voxels_at_background", oursAtBg},
            {"active_voxels_at_background_meshToLevelSet", theirsAtBg},
            {"field_evaluations", stats.fieldEvaluations},
            {"field_evaluations_per_active_voxel",
             double(stats.fieldEvaluations) / double(stats.activeVoxels)},
            {"waves", stats.waves},
            {"seconds_ours_without_renormalize", floodSeconds},
            {"active_voxels_before_renormalize", floodStats.activeVoxels},
            {"hrbf_centres_per_field_evaluation_estimate", centresPerEvaluation},
            // Whole sampler time (flood, renormalisation) charged to the HRBF sums: an upper bound.
            {"sampler_ns_per_centre_per_core_upper_bound",
             ours * threads / (double(stats.fieldEvaluations) * centresPerEvaluation) * 1e9},
            {"microseconds_per_active_voxel_per_core",
             ours * threads / double(stats.activeVoxels) * 1e6}};
        if (h == 0.5) {
            row["level_set_problems"] = levelSetProblems(*grid);
            row["level_set_problems_meshToLevelSet"] = levelSetProblems(*theirGrid);
        }
        rows.push_back(row);
        hs.push_back(h);
        tOurs.push_back(ours);
        tTheirs.push_back(theirs);
        nVoxels.push_back(double(stats.activeVoxels));
    }
    out["by_voxel_size"] = rows;
    // Surface sampling: voxels ~ h^-2, so slope -2 is the ideal for both.
    out["log_log_slope_seconds_vs_voxel_mm"] = logLogSlope(hs, tOurs);
    out["log_log_slope_seconds_meshToLevelSet_vs_voxel_mm"] = logLogSlope(hs, tTheirs);
    out["log_log_slope_active_voxels_vs_voxel_mm"] = logLogSlope(hs, nVoxels);
    return out;
}

bench::Registration myoReg("bone_myohand", [](const bench::Options& opt, nlohmann::json& out) {
    if (opt.dataDir.empty()) {
        out["skipped"] = "no MyoHand data (--data DIR or HANDVDB_DATA)";
        return;
    }
    out = skeletonBench(readSkeletonObj(opt.dataDir + "/bones.obj"), opt);
});

bench::Registration defaultReg("bone_default_hand",
                               [](const bench::Options& opt, nlohmann::json& out) {
                                   out = skeletonBench(buildDefaultHandSkeleton(), opt);
                               });

} // namespace

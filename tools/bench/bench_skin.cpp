// Skin benchmark (issue 6): per-frame skin update at 1.0 and 0.5 mm voxels, full refit (every
// region solved) and incremental (the index wave's next frame with the previous frame's fits
// cached: only the regions the index finger moves are solved), built-in hand and MyoHand.
#include "Bench.h"

#include "animation/Animation.h"
#include "core/Clock.h"
#include "pipeline/Frame.h"
#include "pipeline/OrganFields.h"
#include "pipeline/Prepare.h"
#include "volume/NarrowBandSampler.h"
#include "volume/SmoothLevelSet.h"

#include <tbb/global_control.h>

#include <chrono>
#include <filesystem>

namespace {
using namespace handvdb;

// One skin update: build the organ functions (placing the points, fitting the regions), then
// sample the skin's level set.
nlohmann::json skinUpdate(const Rig& rig, const Pose& pose, double voxelMm, SkinFitCache* cache) {
    FrameOptions frame;
    frame.voxelSizeMm = voxelMm;
    const auto t0 = std::chrono::steady_clock::now();
    SkinFrameStats stats;
    const auto organs = organFields(rig, pose, frameMarginMm(frame), cache, &stats);
    const double buildSeconds = secondsSince(t0);
    NarrowBandOptions nb;
    nb.voxelSizeMm = voxelMm;
    NarrowBandStats sampled;
    const auto t1 = std::chrono::steady_clock::now();
    openvdb::FloatGrid::Ptr skin;
    for (const auto& [name, field] : organs)
        if (name == "skin")
            skin = sampleNarrowBand(field, field.surfacePoints(), name, nb, &sampled);
    const double sampleSeconds = secondsSince(t1);
    // The optional smoothing (--skin-smoothing 2), not part of the update: without the other
    // organs' grids to cover, so its Gaussian and renormalisation alone.
    const auto t2 = std::chrono::steady_clock::now();
    if (skin) smoothLevelSetSurface(*skin, 2.0);
    const double smoothSeconds = secondsSince(t2);
    const size_t solved = stats.refittedRegions.size();
    return {{"organ_functions_s", buildSeconds},
            {"place_points_s", stats.placeSeconds},
            {"fit_regions_s", stats.fitSeconds},
            {"sample_skin_s", sampleSeconds},
            {"smooth_skin_2mm_s", smoothSeconds},
            {"total_s", buildSeconds + sampleSeconds},
            {"regions", stats.regions},
            {"regions_solved", solved},
            {"control_points_kept", stats.keptPoints},
            {"skin_active_voxels", sampled.activeVoxels}};
}

nlohmann::json benchHand(const Rig& rig, const std::string& samplesDir, bool quick) {
    const Animation wave = readAnimationFile(rig, samplesDir + "/index-wave.json");
    const Pose previous = poseAtFrame(rig, wave, 2), pose = poseAtFrame(rig, wave, 3);
    nlohmann::json out;
    for (double voxel : quick ? std::vector<double>{1.0} : std::vector<double>{1.0, 0.5}) {
        nlohmann::json& v = out[voxel == 1.0 ? "voxel_1.0mm" : "voxel_0.5mm"];
        v["full"] = skinUpdate(rig, pose, voxel, nullptr);
        SkinFitCache primed;
        skinUpdate(rig, previous, voxel, &primed);
        SkinFitCache cache = primed;
        v["incremental"] = skinUpdate(rig, pose, voxel, &cache);
        v["incremental_over_full"] =
            v["incremental"]["total_s"].get<double>() / v["full"]["total_s"].get<double>();
    }
    return out;
}

// Runs benchHand(rig, samples folder, quick) on the built-in hand and, with --data, on MyoHand
// (both with the built-in skin), into out["builtin"] and out["myohand"].
template <class BenchHand>
void forBothHands(const bench::Options& opt, nlohmann::json& out, BenchHand benchHand) {
    const std::string samples = std::string(HANDVDB_BENCH_SOURCE_DIR) + "/samples/animations";
    PrepareOptions builtin;
    builtin.skin = "builtin";
    out["builtin"] = benchHand(prepareRig(builtin).rig, samples, opt.quick);
    if (!opt.dataDir.empty()) {
        PrepareOptions myo;
        myo.skin = "builtin";
        myo.skeleton = opt.dataDir + "/bones.obj";
        myo.myohandTendons = opt.dataDir + "/tendons.json";
        out["myohand"] = benchHand(prepareRig(myo).rig, samples, opt.quick);
    }
}

bench::Registration skinReg("skin", [](const bench::Options& opt, nlohmann::json& out) {
    forBothHands(opt, out, benchHand);
});
// A whole frame (all organs' level sets) of the index wave, from scratch and after the previous
// frame with its FrameCache (skin fits and raw samples reused where nothing changed); issue 9's
// incremental target is 25 % of a full frame.
nlohmann::json frameIncremental(const Rig& rig, const std::string& samplesDir, bool quick) {
    const Animation wave = readAnimationFile(rig, samplesDir + "/index-wave.json");
    const Pose previous = poseAtFrame(rig, wave, 2), pose = poseAtFrame(rig, wave, 3);
    nlohmann::json out;
    for (double voxel : quick ? std::vector<double>{1.0} : std::vector<double>{1.0, 0.5}) {
        FrameOptions options;
        options.voxelSizeMm = voxel;
        auto describe = [](const FrameResult& frame, double seconds) {
            nlohmann::json organs;
            for (const OrganSampling& o : frame.organs)
                organs[o.organ] = {{"seconds", o.seconds},
                                   {"evaluations", o.stats.fieldEvaluations},
                                   {"copied_from_previous_frame", o.stats.reusedEvaluations},
                                   {"active_voxels", o.stats.activeVoxels}};
            return nlohmann::json{{"total_s", seconds}, {"organs", organs}};
        };
        nlohmann::json& v = out[voxel == 1.0 ? "voxel_1.0mm" : "voxel_0.5mm"];
        auto t0 = std::chrono::steady_clock::now();
        const FrameResult full = sampleFrame(rig, pose, options);
        v["full"] = describe(full, secondsSince(t0));
        FrameCache cache;
        sampleFrame(rig, previous, options, &cache);
        t0 = std::chrono::steady_clock::now();
        const FrameResult incremental = sampleFrame(rig, pose, options, &cache);
        v["incremental"] = describe(incremental, secondsSince(t0));
        v["incremental_over_full"] =
            v["incremental"]["total_s"].get<double>() / v["full"]["total_s"].get<double>();
    }
    return out;
}

bench::Registration frameIncrementalReg("frame_incremental",
                                        [](const bench::Options& opt, nlohmann::json& out) {
                                            forBothHands(opt, out, frameIncremental);
                                        });

// Cost of one evaluation of the skin's function and of the internal structure under it, single
// thread, at the centres of every third voxel of the rest pose's skin band at 1 mm (the points
// the sampler visits).
bench::Registration skinEvalReg("skin_eval", [](const bench::Options&, nlohmann::json& out) {
    PrepareOptions builtin;
    builtin.skin = "builtin";
    const Rig rig = prepareRig(builtin).rig;
    const Pose pose = restPose(rig);
    FrameOptions frame;
    frame.voxelSizeMm = 1.0;
    const auto organs = organFields(rig, pose, frameMarginMm(frame));
    const OrganField& skin = organs.back().second;
    NarrowBandOptions nb;
    nb.voxelSizeMm = 1.0;
    const auto grid = sampleNarrowBand(skin, skin.surfacePoints(), "skin", nb);
    std::vector<Vec3> points;
    size_t k = 0;
    for (auto it = grid->tree().cbeginValueOn(); it; ++it)
        if (k++ % 3 == 0)
            points.emplace_back(it.getCoord().x(), it.getCoord().y(), it.getCoord().z());
    const auto internal = skinInternalField(rig, worldFromBone(rig, pose), frameMarginMm(frame));
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    double sink = 0;
    auto microseconds = [&](auto&& f) {
        const double s = bench::bestSeconds(
            [&] {
                for (const Vec3& p : points)
                    sink += f(p);
            },
            3);
        return s / double(points.size()) * 1e6;
    };
    out["points"] = points.size();
    out["skin_us_per_evaluation"] = microseconds([&](const Vec3& p) { return skin.value(p); });
    out["internal_us_per_evaluation"] =
        microseconds([&](const Vec3& p) { return internal->value(p); });
    for (const OrganField& o : internal->organs())
        out["internal_" + o.name() + "_us_per_evaluation"] =
            microseconds([&](const Vec3& p) { return o.value(p); });
    out["checksum"] = sink;
});
} // namespace

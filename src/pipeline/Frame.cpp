#include "pipeline/Frame.h"

#include "core/Error.h"
#include "io/VdbFile.h"
#include "pipeline/OrganFields.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

namespace handvdb {

namespace {

double availableMemoryBytes() {
    std::ifstream in("/proc/meminfo");
    std::string key;
    double kb = 0;
    while (in >> key >> kb) {
        if (key == "MemAvailable:") return kb * 1024.0;
        in.ignore(256, '\n');
    }
    return 8.0 * 1024 * 1024 * 1024; // unknown: assume a modest machine
}

} // namespace

double estimateFrameBytes(const Rig& rig, const FrameOptions& options) {
    double area = 0;
    for (const RigBone& b : rig.bones) {
        const Vec3 e = b.boundsBone.extent();
        area += 2.0 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
    }
    const double h = options.voxelSizeMm;
    const double voxels = area / (h * h) * 2.0 * options.halfWidthVoxels;
    // Leaf storage (4 B value + masks) plus the flood's bookkeeping, with room for other organs.
    return voxels * 16.0 * 4.0;
}

double frameMarginMm(const FrameOptions& options) {
    // Primitive boxes must cover the band so that every band voxel sees its primitive.
    return std::max(4.0, (options.halfWidthVoxels + 1) * options.voxelSizeMm);
}

void checkFrameOptions(const Rig& rig, const FrameOptions& options) {
    if (!(options.voxelSizeMm > 0) || !std::isfinite(options.voxelSizeMm))
        throw Error("--voxel must be a positive number of mm, got " +
                    std::to_string(options.voxelSizeMm));
    if (options.voxelSizeMm > 20)
        throw Error("--voxel " + std::to_string(options.voxelSizeMm) +
                    " mm is coarser than a finger: use at most 20 mm");
    if (!(options.skinSmoothingMm >= 0) || !(options.skinSmoothingMm <= 20))
        throw Error("--skin-smoothing must be a number of mm in [0, 20], got " +
                    std::to_string(options.skinSmoothingMm));
    // Silently ignoring it would leave the user wondering why nothing changed.
    if (options.skinSmoothingMm > 0 && rig.skin.empty())
        throw Error("--skin-smoothing needs a rig with a skin: this one has none (prepare it "
                    "with --skin builtin)");
}

FrameResult sampleFrame(const Rig& rig, const Pose& pose, const FrameOptions& options,
                        FrameCache* cache) {
    checkFrameOptions(rig, options);
    const double need = estimateFrameBytes(rig, options), have = availableMemoryBytes();
    if (need > 0.8 * have) {
        std::ostringstream msg;
        msg.precision(3);
        msg << "voxel size " << options.voxelSizeMm << " mm needs about " << need / 1e9
            << " GB, more than the " << have / 1e9 << " GB available: use a coarser --voxel";
        throw Error(msg.str());
    }
    FrameResult frame;
    frame.pose = pose.source;
    frame.voxelSizeMm = options.voxelSizeMm;
    NarrowBandOptions nb;
    nb.voxelSizeMm = options.voxelSizeMm;
    nb.halfWidthVoxels = options.halfWidthVoxels;
    // The skin's time includes placing its points and fitting its regions.
    const auto organs = organFields(rig, pose, frameMarginMm(options),
                                    cache ? &cache->skinFits : nullptr, &frame.skin);
    const std::vector<Rigid> world = worldFromBone(rig, pose);
    for (const auto& [name, field] : organs) {
        const auto t0 = std::chrono::steady_clock::now();
        OrganSampling sampling{name, {}, 0};
        if (name == "bone") {
            // Bones are rigid: each is sampled once in the rest pose and moved.
            RestBoneLevelSets fresh;
            const bool reuseRest = cache && !cache->restBones.bones.empty() &&
                                   cache->restBones.voxelSizeMm == nb.voxelSizeMm &&
                                   cache->restBones.halfWidthVoxels == nb.halfWidthVoxels;
            if (!reuseRest) {
                fresh = restBoneLevelSets(rig, nb, frameMarginMm(options));
                sampling.stats.fieldEvaluations = fresh.stats.fieldEvaluations;
                sampling.stats.waves = fresh.stats.waves;
                if (cache) {
                    cache->restBones = fresh;
                    cache->movedBones = MovedBoneLevelSets();
                }
            }
            const RestBoneLevelSets& rest = cache ? cache->restBones : fresh;
            frame.grids.push_back(posedBoneLevelSet(
                rest, world, cache ? &cache->movedBones : nullptr, &sampling.bonesMoved));
            sampling.stats.activeVoxels = size_t(frame.grids.back()->activeVoxelCount());
        } else {
            NarrowBandOptions organOptions = nb;
            NarrowBandReuse reuse;
            if (cache) {
                organOptions.keepEvaluated = true;
                const auto earlier = cache->organs.find(name);
                if (earlier != cache->organs.end()) {
                    reuse.evaluated = earlier->second.evaluated;
                    reuse.changedBoundsMm = changedBounds(field, earlier->second.field);
                    organOptions.reuse = &reuse;
                }
            }
            frame.grids.push_back(sampleNarrowBand(field, field.surfacePoints(), name, organOptions,
                                                   &sampling.stats));
            if (name == "skin" && options.skinSmoothingMm > 0) {
                // The other organs' grids come first (organFields' order): the smoothed skin
                // still covers them by the skin's minimum thickness.
                std::vector<openvdb::FloatGrid::ConstPtr> organGrids;
                for (size_t g = 0; g + 1 < frame.grids.size(); ++g)
                    organGrids.push_back(
                        openvdb::gridConstPtrCast<openvdb::FloatGrid>(frame.grids[g]));
                frame.skinSmoothing = smoothLevelSetSurface(
                    *openvdb::gridPtrCast<openvdb::FloatGrid>(frame.grids.back()),
                    options.skinSmoothingMm, organGrids, rig.skin.minThicknessMm);
            }
            if (cache) {
                cache->organs[name] = FrameCache::Organ{field, sampling.stats.evaluated};
                sampling.stats.evaluated.reset(); // the cache holds it; the result need not
            }
        }
        sampling.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() +
            (name == "skin" ? frame.skin.placeSeconds + frame.skin.fitSeconds : 0.0);
        frame.organs.push_back(sampling);
    }
    return frame;
}

void writeFrameVdb(const FrameResult& frame, const std::string& path, bool halfFloat) {
    VdbMetadata meta;
    meta.strings["pose"] = frame.pose.dump();
    meta.numbers["voxel_size_mm"] = frame.voxelSizeMm;
    writeVdbFile(frame.grids, meta, path, halfFloat);
}

} // namespace handvdb

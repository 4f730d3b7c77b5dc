// The bones' grid of a posed frame (issue 9: "at least 10x faster than meshToLevelSet voxelising
// the same posed bone meshes"): our per-frame path (each bone's rest grid moved, joined by a CSG
// union: pipeline/BoneLevelSet.h), side by side in the same run with OpenVDB's meshToLevelSet on
// the posed bone meshes and with sampling the posed bones' HRBFs directly. The rest grids are
// sampled once per rig and voxel size; their time is reported apart.
#include "Bench.h"

#include "animation/Animation.h"
#include "io/SkeletonObj.h"
#include "organs/BoneField.h"
#include "pipeline/BoneLevelSet.h"
#include "pipeline/Frame.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"

#include <openvdb/tools/MeshToVolume.h>

#include <map>

namespace {
using namespace handvdb;

// The bone meshes moved into the pose, as one world-space triangle soup for meshToLevelSet.
void posedSoup(const Rig& rig, const std::vector<NamedMesh>& meshes,
               const std::vector<Rigid>& restWorld, const std::vector<Rigid>& world,
               std::vector<openvdb::Vec3s>& points, std::vector<openvdb::Vec3I>& triangles) {
    std::map<std::string, size_t> boneIndex;
    for (size_t i = 0; i < rig.bones.size(); ++i)
        boneIndex[rig.bones[i].name] = i;
    points.clear();
    triangles.clear();
    for (const NamedMesh& m : meshes) {
        const size_t i = boneIndex.at(m.name);
        const Rigid movedFromRest = world[i] * restWorld[i].inverse();
        const uint32_t base = uint32_t(points.size());
        for (const Vec3& v : m.mesh.vertices) {
            const Vec3 p = movedFromRest * v;
            points.emplace_back(float(p.x()), float(p.y()), float(p.z()));
        }
        for (const auto& t : m.mesh.triangles)
            triangles.emplace_back(base + uint32_t(t[0]), base + uint32_t(t[1]),
                                   base + uint32_t(t[2]));
    }
}

nlohmann::json posedBonesBench(const std::vector<NamedMesh>& meshes, const bench::Options& opt) {
    const Rig rig = buildRig(meshes);
    const std::vector<Rigid> restWorld = worldFromBone(rig, restPose(rig));
    const std::string samples = std::string(HANDVDB_BENCH_SOURCE_DIR) + "/samples/animations/";
    const Animation wave = readAnimationFile(rig, samples + "index-wave.json");
    const Animation fist = readAnimationFile(rig, samples + "fist.json");
    const std::vector<std::pair<std::string, Pose>> poses = {
        {"index_wave_frame_3", poseAtFrame(rig, wave, 3)},
        {"fist_last_frame", poseAtFrame(rig, fist, fist.frameCount())}};
    const Pose waveFrame2 = poseAtFrame(rig, wave, 2);
    const int repeats = opt.quick ? 1 : 3;

    nlohmann::json out;
    for (double h : opt.quick ? std::vector<double>{1.0} : std::vector<double>{1.0, 0.5}) {
        nlohmann::json& v = out[h == 1.0 ? "voxel_1.0mm" : "voxel_0.5mm"];
        NarrowBandOptions nb;
        nb.voxelSizeMm = h;
        FrameOptions frameOptions;
        frameOptions.voxelSizeMm = h;
        const double margin = frameMarginMm(frameOptions);
        RestBoneLevelSets rest;
        v["rest_grids_once_s"] =
            bench::bestSeconds([&] { rest = restBoneLevelSets(rig, nb, margin); }, 1);
        for (const auto& [poseName, pose] : poses) {
            const std::vector<Rigid> world = worldFromBone(rig, pose);
            size_t moved = 0;
            openvdb::FloatGrid::Ptr grid;
            const double ours = bench::bestSeconds(
                [&] {
                    moved = 0;
                    grid = posedBoneLevelSet(rest, world, nullptr, &moved);
                },
                repeats);
            std::vector<openvdb::Vec3s> points;
            std::vector<openvdb::Vec3I> triangles;
            posedSoup(rig, meshes, restWorld, world, points, triangles);
            const auto xf = openvdb::math::Transform::createLinearTransform(h);
            openvdb::FloatGrid::Ptr theirs;
            const double meshToLevelSet = bench::bestSeconds(
                [&] {
                    theirs = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xf, points,
                                                                                triangles, 3.0f);
                },
                repeats);
            const OrganField field = boneField(rig, world, margin);
            const double direct = bench::bestSeconds(
                [&] { (void)sampleNarrowBand(field, field.surfacePoints(), "bone", nb); },
                opt.quick ? 1 : 2);
            nlohmann::json row = {{"bones_moved", moved},
                                  {"seconds_ours_moved_rest_grids", ours},
                                  {"seconds_meshToLevelSet", meshToLevelSet},
                                  {"seconds_sampling_the_hrbfs", direct},
                                  {"ratio_meshToLevelSet_over_ours", meshToLevelSet / ours},
                                  {"ratio_sampling_over_ours", direct / ours},
                                  {"active_voxels", grid->activeVoxelCount()},
                                  {"active_voxels_meshToLevelSet", theirs->activeVoxelCount()}};
            if (poseName == "index_wave_frame_3") {
                // As `animate` runs it: the bones moved for frame 2 are kept, only those whose
                // transform changed again are moved.
                MovedBoneLevelSets previous;
                posedBoneLevelSet(rest, worldFromBone(rig, waveFrame2), &previous);
                size_t movedAgain = 0;
                const double incremental = bench::bestSeconds(
                    [&] {
                        MovedBoneLevelSets cache = previous;
                        movedAgain = 0;
                        (void)posedBoneLevelSet(rest, world, &cache, &movedAgain);
                    },
                    repeats);
                row["seconds_ours_after_frame_2"] = incremental;
                row["bones_moved_after_frame_2"] = movedAgain;
                row["ratio_meshToLevelSet_over_ours_after_frame_2"] = meshToLevelSet / incremental;
            }
            v[poseName] = row;
        }
    }
    return out;
}

bench::Registration posedReg("bone_posed", [](const bench::Options& opt, nlohmann::json& out) {
    out["builtin"] = posedBonesBench(buildDefaultHandSkeleton(), opt);
    if (!opt.dataDir.empty())
        out["myohand"] = posedBonesBench(readSkeletonObj(opt.dataDir + "/bones.obj"), opt);
});

} // namespace

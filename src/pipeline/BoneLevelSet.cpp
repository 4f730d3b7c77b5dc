#include "pipeline/BoneLevelSet.h"

#include "core/Error.h"
#include "organs/BoneField.h"
#include "volume/MoveLevelSet.h"

#include <tbb/parallel_for.h>

#include <algorithm>

namespace handvdb {

RestBoneLevelSets restBoneLevelSets(const Rig& rig, const NarrowBandOptions& options,
                                    double marginMm) {
    RestBoneLevelSets rest;
    rest.voxelSizeMm = options.voxelSizeMm;
    rest.halfWidthVoxels = options.halfWidthVoxels;
    rest.worldFromBoneRest = worldFromBone(rig, restPose(rig));
    // One voxel more band than the output (so that a moved voxel interpolates from inside the
    // band), and the primitives' bounds one voxel wider to cover it.
    const OrganField all = boneField(rig, rest.worldFromBoneRest, marginMm + options.voxelSizeMm);
    NarrowBandOptions wide = options;
    wide.halfWidthVoxels = options.halfWidthVoxels + 1;
    const float background = float(options.halfWidthVoxels * options.voxelSizeMm);
    // The bones side by side: each one's flood and renormalisation are too small to keep both
    // cores busy alone. Each grid is the same as sampled alone.
    const size_t n = rig.bones.size();
    rest.sources.resize(n);
    rest.bones.resize(n);
    std::vector<NarrowBandStats> stats(n);
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        OrganField one("bone", {all.primitives()[i]});
        std::vector<Vec3> seeds;
        for (const Vec3& c : rig.bones[i].hrbf.centres())
            seeds.push_back(rest.worldFromBoneRest[i] * c);
        rest.sources[i] = sampleNarrowBand(one, seeds, "bone", wide, &stats[i]);
        rest.bones[i] = moveLevelSet(*rest.sources[i], Rigid::Identity(), background);
    });
    for (size_t i = 0; i < n; ++i) {
        rest.stats.fieldEvaluations += stats[i].fieldEvaluations;
        rest.stats.activeVoxels += size_t(rest.bones[i]->activeVoxelCount());
        rest.stats.waves = std::max(rest.stats.waves, stats[i].waves);
    }
    return rest;
}

openvdb::FloatGrid::Ptr posedBoneLevelSet(const RestBoneLevelSets& rest,
                                          const std::vector<Rigid>& worldFromBone,
                                          MovedBoneLevelSets* moved, size_t* movedBonesOut) {
    const size_t n = rest.bones.size();
    if (worldFromBone.size() != n || n == 0)
        throw Error("posedBoneLevelSet: one transform per bone, at least one bone");
    if (moved && moved->bones.size() != n) {
        moved->bones.assign(n, nullptr);
        moved->movedFromRest.assign(n, Rigid::Identity());
    }
    // A bone at its rest transform, bit for bit, is not resampled at all.
    std::vector<Rigid> movedFromRest(n);
    std::vector<char> atRest(n);
    for (size_t i = 0; i < n; ++i) {
        atRest[i] = worldFromBone[i].matrix() == rest.worldFromBoneRest[i].matrix();
        movedFromRest[i] =
            atRest[i] ? Rigid::Identity() : worldFromBone[i] * rest.worldFromBoneRest[i].inverse();
    }
    std::vector<openvdb::FloatGrid::ConstPtr> posed(n);
    std::vector<size_t> toMove;
    for (size_t i = 0; i < n; ++i) {
        if (atRest[i])
            posed[i] = rest.bones[i];
        else if (moved && moved->bones[i] &&
                 moved->movedFromRest[i].matrix() == movedFromRest[i].matrix())
            posed[i] = moved->bones[i];
        else
            toMove.push_back(i);
    }
    const float background = rest.bones.front()->background();
    tbb::parallel_for(size_t(0), toMove.size(), [&](size_t k) {
        const size_t i = toMove[k];
        posed[i] = moveLevelSet(*rest.sources[i], movedFromRest[i], background);
    });
    if (moved)
        for (size_t i = 0; i < n; ++i) {
            moved->bones[i] = posed[i];
            moved->movedFromRest[i] = movedFromRest[i];
        }
    if (movedBonesOut) *movedBonesOut += toMove.size();
    return unionOfLevelSets(posed, "bone");
}

} // namespace handvdb

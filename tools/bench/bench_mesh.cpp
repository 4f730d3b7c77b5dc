// Marching tetrahedra against openvdb::tools::volumeToMesh on the same level sets.
#include "Bench.h"

#include "polygonize/MarchingTetrahedra.h"
#include "skeleton/DefaultHand.h"

#if __has_include("io/SkeletonObj.h")
#include "io/SkeletonObj.h"
#define HANDVDB_BENCH_HAVE_SKELETON_OBJ 1
#endif

#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <limits>

namespace {
using namespace handvdb;

/// Best wall-clock and best process CPU seconds (all threads) over the calls of one function.
struct Timing {
    double wall = std::numeric_limits<double>::infinity();
    double cpu = std::numeric_limits<double>::infinity();
    template <typename Fn> void measure(const Fn& fn) {
        const std::clock_t c0 = std::clock();
        const auto t0 = std::chrono::steady_clock::now();
        fn();
        const auto t1 = std::chrono::steady_clock::now();
        const std::clock_t c1 = std::clock();
        wall = std::min(wall, std::chrono::duration<double>(t1 - t0).count());
        cpu = std::min(cpu, double(c1 - c0) / CLOCKS_PER_SEC);
    }
};

/// Ours with and without normals and volumeToMesh, interleaved (one call of each per round, so a
/// change in the machine's load hits all three alike), best of `repeats` rounds.
nlohmann::json compare(const openvdb::FloatGrid& grid, int repeats) {
    MarchingTetrahedraOptions withNormals, noNormals;
    noNormals.computeNormals = false;
    Timing ours, oursNoNormals, theirs;
    size_t triangles = 0, vertices = 0, trianglesNoNormals = 0, theirTriangles = 0, theirPoints = 0;
    for (int r = 0; r < repeats; ++r) {
        ours.measure([&] {
            const TriangleMesh mesh = marchingTetrahedra(grid, withNormals);
            triangles = mesh.triangles.size();
            vertices = mesh.vertices.size();
        });
        oursNoNormals.measure(
            [&] { trianglesNoNormals = marchingTetrahedra(grid, noNormals).triangles.size(); });
        theirs.measure([&] {
            std::vector<openvdb::Vec3s> points;
            std::vector<openvdb::Vec3I> tris;
            std::vector<openvdb::Vec4I> quads;
            openvdb::tools::volumeToMesh(grid, points, tris, quads, 0.0, 0.0);
            theirTriangles = tris.size() + 2 * quads.size();
            theirPoints = points.size();
        });
    }
    nlohmann::json out;
    out["active_voxels"] = grid.activeVoxelCount();
    out["threads"] = tbb::info::default_concurrency();
    out["repeats_best_of"] = repeats;
    out["triangles"] = triangles;
    out["triangles_without_normals"] = trianglesNoNormals;
    out["vertices"] = vertices;
    out["triangles_volumeToMesh"] = theirTriangles;
    out["vertices_volumeToMesh"] = theirPoints;
    out["seconds_ours"] = ours.wall;
    out["seconds_ours_without_normals"] = oursNoNormals.wall;
    out["seconds_volumeToMesh"] = theirs.wall;
    out["cpu_seconds_ours"] = ours.cpu;
    out["cpu_seconds_ours_without_normals"] = oursNoNormals.cpu;
    out["cpu_seconds_volumeToMesh"] = theirs.cpu;
    // < 1: faster than volumeToMesh (which computes no normals).
    out["ratio"] = ours.wall / theirs.wall;
    out["ratio_without_normals"] = oursNoNormals.wall / theirs.wall;
    out["cpu_ratio"] = ours.cpu / theirs.cpu;
    out["cpu_ratio_without_normals"] = oursNoNormals.cpu / theirs.cpu;
    out["triangles_per_second"] = double(triangles) / ours.wall;
    out["triangles_per_second_without_normals"] = double(trianglesNoNormals) / oursNoNormals.wall;
    out["triangles_per_second_volumeToMesh"] = double(theirTriangles) / theirs.wall;
    return out;
}

/// All bones of a skeleton as one level set at `voxel` mm (meshToLevelSet of the union).
openvdb::FloatGrid::Ptr bonesLevelSet(const std::vector<NamedMesh>& bones, double voxel) {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    for (const NamedMesh& bone : bones) {
        const uint32_t base = uint32_t(points.size());
        for (const Vec3& v : bone.mesh.vertices)
            points.emplace_back(float(v.x()), float(v.y()), float(v.z()));
        for (const auto& t : bone.mesh.triangles)
            triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
    }
    const auto xf = openvdb::math::Transform::createLinearTransform(voxel);
    return openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xf, points, triangles, 3.0f);
}

bench::Registration meshReg("mesh", [](const bench::Options& opt, nlohmann::json& out) {
    const int repeats = opt.quick ? 1 : 7; // best of 7: the machine is shared and noisy
    // Sphere of radius 40 mm at 0.5 mm voxels (radius 80 voxels), band 3 voxels each side.
    const float radius = opt.quick ? 20.0f : 40.0f;
    const auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        radius, openvdb::Vec3f(0.0f), 0.5f, 3.0f);
    out["sphere"] = compare(*sphere, repeats);
    out["sphere"]["radius_mm"] = radius;
    out["sphere"]["voxel_mm"] = 0.5;

    // All bones of the built-in hand in one level set at 0.5 mm.
    out["default_hand_bones"] = compare(*bonesLevelSet(buildDefaultHandSkeleton(), 0.5), repeats);
    out["default_hand_bones"]["voxel_mm"] = 0.5;

#ifdef HANDVDB_BENCH_HAVE_SKELETON_OBJ
    if (!opt.dataDir.empty()) {
        // All MyoHand bones in one level set at 0.5 mm.
        out["bones"] =
            compare(*bonesLevelSet(readSkeletonObj(opt.dataDir + "/bones.obj"), 0.5), repeats);
        out["bones"]["voxel_mm"] = 0.5;
    }
#endif
});
} // namespace

// Marching tetrahedra against openvdb::tools::volumeToMesh on the same level sets.
#include "Bench.h"

#include "polygonize/MarchingTetrahedra.h"

#if __has_include("io/SkeletonObj.h")
#include "io/SkeletonObj.h"
#define HANDVDB_BENCH_HAVE_SKELETON_OBJ 1
#endif

#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <iostream>

namespace {
using namespace handvdb;

nlohmann::json compare(const openvdb::FloatGrid& grid, int repeats) {
    TriangleMesh mesh;
    const double ours = bench::bestSeconds([&] { mesh = marchingTetrahedra(grid); }, repeats);
    MarchingTetrahedraOptions noNormals;
    noNormals.computeNormals = false;
    const double oursNoNormals =
        bench::bestSeconds([&] { (void)marchingTetrahedra(grid, noNormals); }, repeats);
    size_t theirTriangles = 0;
    const double theirs = bench::bestSeconds(
        [&] {
            std::vector<openvdb::Vec3s> points;
            std::vector<openvdb::Vec3I> tris;
            std::vector<openvdb::Vec4I> quads;
            openvdb::tools::volumeToMesh(grid, points, tris, quads, 0.0, 0.0);
            theirTriangles = tris.size() + 2 * quads.size();
        },
        repeats);
    nlohmann::json out;
    out["active_voxels"] = grid.activeVoxelCount();
    out["triangles"] = mesh.triangles.size();
    out["vertices"] = mesh.vertices.size();
    out["triangles_volumeToMesh"] = theirTriangles;
    out["seconds_ours"] = ours;
    out["seconds_ours_without_normals"] = oursNoNormals;
    out["seconds_volumeToMesh"] = theirs;
    out["ratio"] = ours / theirs; // < 1: faster than volumeToMesh
    out["triangles_per_second"] = double(mesh.triangles.size()) / ours;
    out["triangles_per_second_volumeToMesh"] = double(theirTriangles) / theirs;
    return out;
}

bench::Registration reg("mesh", [](const bench::Options& opt, nlohmann::json& out) {
    const int repeats = opt.quick ? 1 : 5; // best of 5: the machine is shared and noisy
    // Sphere of radius 40 mm at 0.5 mm voxels (radius 80 voxels), band 3 voxels each side.
    const float radius = opt.quick ? 20.0f : 40.0f;
    const auto sphere =
        openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(radius, openvdb::Vec3f(0.0f), 0.5f, 3.0f);
    out["sphere"] = compare(*sphere, repeats);
    out["sphere"]["radius_mm"] = radius;
    out["sphere"]["voxel_mm"] = 0.5;

#ifdef HANDVDB_BENCH_HAVE_SKELETON_OBJ
    if (!opt.dataDir.empty()) {
        // All MyoHand bones in one level set at 0.5 mm.
        std::vector<openvdb::Vec3s> points;
        std::vector<openvdb::Vec3I> triangles;
        for (const NamedMesh& bone : readSkeletonObj(opt.dataDir + "/bones.obj")) {
            const uint32_t base = uint32_t(points.size());
            for (const Vec3& v : bone.mesh.vertices) points.emplace_back(float(v.x()), float(v.y()), float(v.z()));
            for (const auto& t : bone.mesh.triangles)
                triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
        }
        const auto xf = openvdb::math::Transform::createLinearTransform(0.5);
        const auto bones = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xf, points, triangles, 3.0f);
        out["bones"] = compare(*bones, repeats);
        out["bones"]["voxel_mm"] = 0.5;
    }
#endif
});
} // namespace

#include "TestUtil.h"

#include "core/TriangleMesh.h"
#include "io/AtomicFile.h"

#include <filesystem>
#include <fstream>

using namespace handvdb;

namespace {
TriangleMesh unitCube() {
    TriangleMesh m;
    for (int i = 0; i < 8; ++i)
        m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    // Outward, counter-clockwise seen from outside.
    m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                   {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    return m;
}
} // namespace

TEST(TriangleMesh, CubeAreaVolumeTopology) {
    const TriangleMesh cube = unitCube();
    EXPECT_NEAR(meshArea(cube), 6.0, 1e-12);
    EXPECT_NEAR(meshVolume(cube), 1.0, 1e-12);
    const MeshTopology topo = meshTopology(cube);
    EXPECT_EQ(topo.boundaryEdges, 0u);
    EXPECT_EQ(topo.nonManifoldEdges, 0u);
    EXPECT_EQ(topo.misorientedEdges, 0u);
    EXPECT_EQ(topo.eulerCharacteristic, 2);
    EXPECT_EQ(topo.components, 1u);
}

TEST(TriangleMesh, NormalsPointOutwardEvenWhenWindingIsInverted) {
    TriangleMesh cube = unitCube();
    for (auto& t : cube.triangles)
        std::swap(t[1], t[2]);
    EXPECT_LT(meshVolume(cube), 0.0);
    EXPECT_EQ(meshTopology(cube).misorientedEdges, 0u);
    const auto n = areaWeightedNormals(cube);
    for (size_t i = 0; i < cube.vertices.size(); ++i)
        EXPECT_GT(n[i].dot(cube.vertices[i] - Vec3(0.5, 0.5, 0.5)), 0.0);
}

TEST(TriangleMesh, OpenMeshHasBoundary) {
    TriangleMesh cube = unitCube();
    cube.triangles.pop_back();
    EXPECT_EQ(meshTopology(cube).boundaryEdges, 3u);
}

TEST(AtomicFile, FailedWriteKeepsPreviousContent) {
    const std::string dir = test::scratchDir("atomic");
    const std::string path = dir + "/out.txt";
    writeTextFileAtomically(path, "first");
    EXPECT_THROW(writeFileAtomically(path,
                                     [](const std::string& tmp) {
                                         std::ofstream(tmp) << "partial";
                                         throw std::runtime_error("killed");
                                     }),
                 std::runtime_error);
    std::ifstream in(path);
    std::string content((std::istreambuf_iterator<char>(in)), {});
    EXPECT_EQ(content, "first");
    // Nothing but the finished file is left in the folder.
    size_t files = 0;
    for (auto& e : std::filesystem::directory_iterator(dir))
        (void)e, ++files;
    EXPECT_EQ(files, 1u);
}

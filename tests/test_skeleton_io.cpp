#include "TestUtil.h"

#include "core/Error.h"
#include "io/SkeletonObj.h"
#include "io/VdbFile.h"
#include "volume/NarrowBandSampler.h"

#include <cstring>
#include <fstream>

using namespace handvdb;

namespace {

// A tetrahedron, outward CCW triangles.
TriangleMesh tetrahedron(const Vec3& o) {
    TriangleMesh m;
    m.vertices = {o, o + Vec3(10, 0, 0), o + Vec3(0, 10, 0), o + Vec3(0, 0, 10)};
    m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    return m;
}

int runCliQuiet(const std::string& args) {
    return std::system((test::cliPath() + " " + args + " >/dev/null 2>&1").c_str());
}

} // namespace

TEST(SkeletonIo, ObjWithoutNormalsGetsOutwardAreaWeightedNormals) {
    const std::string dir = test::scratchDir("objnormals");
    test::writeText(dir + "/t.obj", "o a\nv 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\n"
                                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
                                    "g b\nv 20 0 0\nv 30 0 0\nv 20 10 0\nv 20 0 10\n"
                                    "f -4 -2 -3\nf -4 -3 -1\nf -4 -1 -2\nf -3 -2 -1\n");
    const auto bones = readSkeletonObj(dir + "/t.obj");
    ASSERT_EQ(bones.size(), 2u);
    EXPECT_EQ(bones[0].name, "a");
    EXPECT_EQ(bones[1].name, "b");
    for (const NamedMesh& b : bones) {
        ASSERT_EQ(b.mesh.vertices.size(), 4u);
        ASSERT_EQ(b.mesh.normals.size(), 4u);
        const Vec3 c = b.mesh.bounds().center();
        for (size_t i = 0; i < 4; ++i)
            EXPECT_GT(b.mesh.normals[i].dot(b.mesh.vertices[i] - c), 0);
    }
}

TEST(SkeletonIo, ObjRoundTripKeepsGroupsAndNormals) {
    const std::string dir = test::scratchDir("objround");
    std::vector<NamedMesh> bones = {{"first", tetrahedron(Vec3::Zero())},
                                    {"second", tetrahedron(Vec3(20, 0, 0))}};
    writeSkeletonObj(bones, dir + "/s.obj");
    const auto back = readSkeletonObj(dir + "/s.obj");
    ASSERT_EQ(back.size(), 2u);
    for (size_t b = 0; b < 2; ++b) {
        EXPECT_EQ(back[b].name, bones[b].name);
        ASSERT_EQ(back[b].mesh.triangles.size(), 4u);
        // Vertices are renumbered in first-use order: compare the triangles' corners.
        for (size_t k = 0; k < 4; ++k)
            for (int c = 0; c < 3; ++c)
                EXPECT_LT((back[b].mesh.vertices[back[b].mesh.triangles[k][c]] -
                           bones[b].mesh.vertices[bones[b].mesh.triangles[k][c]])
                              .norm(),
                          1e-4);
    }
}

TEST(SkeletonIo, MalformedObjGivesFileAndLine) {
    const std::string dir = test::scratchDir("objbad");
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"v 0 0 zero\n", ":1: bad number"},
        {"v 0 0 nan\n", ":1: number is not finite"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\ng x\nf 1 2 9\n", ":5: vertex index 9 out of range"},
        {"v 0 0 0\n", "no faces"},
        {"v 0 0 0\nv 1 0 0\nf 1 2\n", ":3: face with fewer than 3"}};
    for (const auto& [text, expected] : cases) {
        test::writeText(dir + "/bad.obj", text);
        try {
            readSkeletonObj(dir + "/bad.obj");
            ADD_FAILURE() << "accepted: " << text;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
        }
    }
}

TEST(SkeletonIo, StlFolderBinaryAndAscii) {
    const std::string dir = test::scratchDir("stl");
    const TriangleMesh t = tetrahedron(Vec3(1, 2, 3));
    { // ASCII
        std::ofstream out(dir + "/alpha.stl");
        out << "solid alpha\n";
        for (const auto& tri : t.triangles) {
            out << " facet normal 0 0 0\n  outer loop\n";
            for (uint32_t i : tri)
                out << "   vertex " << t.vertices[i].x() << " " << t.vertices[i].y() << " "
                    << t.vertices[i].z() << "\n";
            out << "  endloop\n endfacet\n";
        }
        out << "endsolid alpha\n";
    }
    { // binary
        std::ofstream out(dir + "/beta.STL", std::ios::binary);
        char header[80] = {0};
        std::strcpy(header, "solid but actually binary");
        out.write(header, 80);
        const uint32_t n = uint32_t(t.triangles.size());
        out.write(reinterpret_cast<const char*>(&n), 4);
        for (const auto& tri : t.triangles) {
            float rec[12] = {0};
            for (int c = 0; c < 3; ++c)
                for (int a = 0; a < 3; ++a)
                    rec[3 + 3 * c + a] = float(t.vertices[tri[c]][a] + 10);
            out.write(reinterpret_cast<const char*>(rec), 48);
            const uint16_t attr = 0;
            out.write(reinterpret_cast<const char*>(&attr), 2);
        }
    }
    test::writeText(dir + "/notes.txt", "ignored");
    const auto bones = readSkeleton(dir);
    ASSERT_EQ(bones.size(), 2u);
    EXPECT_EQ(bones[0].name, "alpha");
    EXPECT_EQ(bones[1].name, "beta");
    for (const NamedMesh& b : bones) {
        // Corners welded: 4 shared vertices, a closed outward mesh.
        EXPECT_EQ(b.mesh.vertices.size(), 4u) << b.name;
        EXPECT_EQ(meshTopology(b.mesh).boundaryEdges, 0u) << b.name;
        EXPECT_NEAR(meshVolume(b.mesh), 1000.0 / 6.0, 1e-3) << b.name;
    }
    test::writeText(dir + "/gamma.stl", "not an stl at all");
    EXPECT_THROW(readSkeleton(dir), Error);
}

TEST(Cli, PrepareSampleInfoOnTheBuiltInHand) {
    const std::string dir = test::scratchDir("cli_bones");
    ASSERT_EQ(runCliQuiet("prepare --out " + dir + "/rig.json"), 0);
    test::writeText(dir + "/pose.json", R"({"2proxph": {"flex": 45}, "wrist": {"abd": 10}})");
    ASSERT_EQ(runCliQuiet("sample --rig " + dir + "/rig.json --pose " + dir +
                          "/pose.json --voxel 1.5 --out " + dir + "/bones.vdb"),
              0);
    ASSERT_EQ(runCliQuiet("info " + dir + "/bones.vdb"), 0);
    VdbMetadata meta;
    const auto grids = readVdbFile(dir + "/bones.vdb", &meta);
    // The built-in hand comes with the built-in anatomy: bone, tendon, muscle, each valid.
    ASSERT_EQ(grids.size(), 3u);
    std::vector<std::string> names;
    for (const auto& g : grids) {
        names.push_back(g->getName());
        EXPECT_EQ(levelSetProblems(*openvdb::gridPtrCast<openvdb::FloatGrid>(g), 8), "")
            << g->getName();
    }
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"bone", "muscle", "tendon"}));
    EXPECT_EQ(meta.strings["units"], "mm");
    EXPECT_EQ(meta.strings["creator"].rfind("handvdb", 0), 0u);
    EXPECT_NE(meta.strings["pose"].find("2proxph"), std::string::npos);
    EXPECT_DOUBLE_EQ(meta.numbers["voxel_size_mm"], 1.5);
    // Bad input: one line, non-zero exit, no output file.
    test::writeText(dir + "/badpose.json", R"({"6proxph": {"flex": 45}})");
    EXPECT_NE(runCliQuiet("sample --rig " + dir + "/rig.json --pose " + dir +
                          "/badpose.json --voxel 1 --out " + dir + "/bad.vdb"),
              0);
    EXPECT_NE(runCliQuiet("sample --rig " + dir + "/rig.json --voxel -1 --out " + dir + "/bad.vdb"),
              0);
    EXPECT_NE(
        runCliQuiet("sample --rig " + dir + "/missing.json --voxel 1 --out " + dir + "/bad.vdb"),
        0);
    EXPECT_FALSE(std::filesystem::exists(dir + "/bad.vdb"));
    EXPECT_NE(runCliQuiet("prepare --skeleton " + dir + "/nothing.obj --out " + dir + "/r2.json"),
              0);
    EXPECT_FALSE(std::filesystem::exists(dir + "/r2.json"));
    EXPECT_EQ(runCliQuiet("no-such-subcommand"), 2 << 8); // std::system's status: exit code 2
    for (const std::string sub : {"prepare", "sample", "info", "demo", "skeleton"})
        EXPECT_EQ(runCliQuiet(sub + " --help"), 0) << sub;
}

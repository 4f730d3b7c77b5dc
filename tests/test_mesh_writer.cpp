#include "TestUtil.h"

#include "core/Error.h"
#include "core/OrganColors.h"
#include "io/MeshWriter.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

using namespace handvdb;
namespace fs = std::filesystem;

namespace {

/// Unit cube, outward and counter-clockwise seen from outside, shifted so floats are not trivial.
TriangleMesh cubeMesh(const Vec3& shift) {
    TriangleMesh m;
    for (int i = 0; i < 8; ++i)
        m.vertices.push_back(Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1) * 1.7 + shift);
    m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                   {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    return m;
}

std::string readAll(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

struct Ply {
    std::vector<std::string> header;
    std::string body;
};

Ply splitPly(const std::string& bytes) {
    Ply ply;
    const std::string end = "end_header\n";
    const size_t at = bytes.find(end);
    EXPECT_NE(at, std::string::npos);
    if (at == std::string::npos) return ply;
    std::istringstream h(bytes.substr(0, at + end.size()));
    for (std::string line; std::getline(h, line);)
        ply.header.push_back(line);
    ply.body = bytes.substr(at + end.size());
    return ply;
}

template <typename T> T getAt(const std::string& s, size_t offset) {
    T v;
    std::memcpy(&v, s.data() + offset, sizeof(T));
    return v;
}

std::vector<std::string> expectedPlyProperties() {
    return {"property float x",   "property float y",     "property float z",
            "property float nx",  "property float ny",    "property float nz",
            "property uchar red", "property uchar green", "property uchar blue"};
}

size_t countPrefix(const std::string& text, const std::string& prefix) {
    size_t n = 0;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        n += line.rfind(prefix, 0) == 0;
    return n;
}

std::vector<std::string> sortedFilesIn(const std::string& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

} // namespace

TEST(OrganColors, PaperColoursByName) {
    const Rgb bone = organColor("bone"), tendon = organColor("tendon"),
              muscle = organColor("muscle"), skin = organColor("skin"), other = organColor("nerve");
    EXPECT_GT(std::min({bone.r, bone.g, bone.b}), 190); // white-ish ivory
    EXPECT_GE(bone.r, bone.b);                          // warm
    EXPECT_GT(tendon.r, 180);                           // yellow
    EXPECT_GT(tendon.g, 150);
    EXPECT_LT(tendon.b, tendon.g / 2);
    EXPECT_GT(muscle.r, 2 * muscle.g); // red
    EXPECT_GT(muscle.r, 2 * muscle.b);
    EXPECT_TRUE(skin.r > skin.g && skin.g > skin.b);       // skin tone
    EXPECT_TRUE(other.r == other.g && other.g == other.b); // grey
    EXPECT_EQ(organColor("Bones"), bone);
    EXPECT_EQ(organColor("tendon_fdp2"), tendon);
    EXPECT_EQ(organColor("SKIN"), skin);
    EXPECT_EQ(organColor("boneyard"), other);
    EXPECT_EQ(organColor(""), other);
    EXPECT_NE(bone, skin);
}

TEST(MeshWriter, PlyRoundTrip) {
    const std::string dir = test::scratchDir("ply_round_trip");
    TriangleMesh mesh = cubeMesh(Vec3(10.25, -3.5, 100.125));
    mesh.normals = areaWeightedNormals(mesh);
    const Rgb color{12, 200, 255};
    const std::string path = dir + "/cube.ply";
    writeMeshPly(mesh, color, path);

    const Ply ply = splitPly(readAll(path));
    ASSERT_GE(ply.header.size(), 3u);
    EXPECT_EQ(ply.header[0], "ply");
    EXPECT_EQ(ply.header[1], "format binary_little_endian 1.0");
    std::vector<std::string> elements;
    for (const auto& l : ply.header)
        if (l.rfind("comment", 0) != 0) elements.push_back(l);
    std::vector<std::string> expected = {"ply", "format binary_little_endian 1.0",
                                         "element vertex 8"};
    for (const auto& p : expectedPlyProperties())
        expected.push_back(p);
    expected.insert(expected.end(),
                    {"element face 12", "property list uchar int vertex_indices", "end_header"});
    EXPECT_EQ(elements, expected);

    const size_t vertexBytes = 6 * 4 + 3;
    ASSERT_EQ(ply.body.size(), 8 * vertexBytes + 12 * 13);
    for (size_t i = 0; i < 8; ++i) {
        const size_t o = i * vertexBytes;
        for (int a = 0; a < 3; ++a) {
            EXPECT_EQ(getAt<float>(ply.body, o + 4 * a), float(mesh.vertices[i][a]));
            EXPECT_EQ(getAt<float>(ply.body, o + 12 + 4 * a), float(mesh.normals[i][a]));
        }
        EXPECT_EQ(getAt<uint8_t>(ply.body, o + 24), color.r);
        EXPECT_EQ(getAt<uint8_t>(ply.body, o + 25), color.g);
        EXPECT_EQ(getAt<uint8_t>(ply.body, o + 26), color.b);
    }
    for (size_t t = 0; t < 12; ++t) {
        const size_t o = 8 * vertexBytes + t * 13;
        EXPECT_EQ(getAt<uint8_t>(ply.body, o), 3);
        for (int k = 0; k < 3; ++k)
            EXPECT_EQ(getAt<int32_t>(ply.body, o + 1 + 4 * k), int32_t(mesh.triangles[t][k]));
    }
}

TEST(MeshWriter, PlyWithoutNormalsGetsOutwardOnes) {
    const std::string dir = test::scratchDir("ply_no_normals");
    const TriangleMesh mesh = cubeMesh(Vec3::Zero()); // no normals
    writeMeshPly(mesh, Rgb{1, 2, 3}, dir + "/cube.ply");
    const Ply ply = splitPly(readAll(dir + "/cube.ply"));
    const Vec3 center = Vec3::Constant(0.85);
    for (size_t i = 0; i < 8; ++i) {
        Vec3 n;
        for (int a = 0; a < 3; ++a)
            n[a] = getAt<float>(ply.body, i * 27 + 12 + 4 * a);
        EXPECT_NEAR(n.norm(), 1.0, 1e-6);
        EXPECT_GT(n.dot(mesh.vertices[i] - center), 0.0);
    }
}

TEST(MeshWriter, ScenePlyHoldsEveryOrganInItsColour) {
    const std::string dir = test::scratchDir("scene_ply");
    std::vector<OrganMesh> organs = {{"bone", cubeMesh(Vec3::Zero())},
                                     {"tendon", cubeMesh(Vec3(5, 0, 0))}};
    organs[1].mesh.triangles.pop_back();
    writeScenePly(organs, dir + "/scene.ply");
    const Ply ply = splitPly(readAll(dir + "/scene.ply"));
    const auto has = [&](const std::string& line) {
        return std::find(ply.header.begin(), ply.header.end(), line) != ply.header.end();
    };
    EXPECT_TRUE(has("element vertex 16"));
    EXPECT_TRUE(has("element face 23"));
    EXPECT_TRUE(has("comment organ bone 8 12"));
    EXPECT_TRUE(has("comment organ tendon 8 11"));
    ASSERT_EQ(ply.body.size(), 16 * 27 + 23 * 13);
    for (size_t i = 0; i < 16; ++i) {
        const Rgb want = organColor(i < 8 ? "bone" : "tendon");
        EXPECT_EQ(getAt<uint8_t>(ply.body, i * 27 + 24), want.r);
        EXPECT_EQ(getAt<uint8_t>(ply.body, i * 27 + 25), want.g);
        EXPECT_EQ(getAt<uint8_t>(ply.body, i * 27 + 26), want.b);
        EXPECT_EQ(getAt<float>(ply.body, i * 27), float(organs[i / 8].mesh.vertices[i % 8].x()));
    }
    // The second organ's faces index its own vertices, after the first organ's.
    const size_t firstTendonFace = 16 * 27 + 12 * 13;
    EXPECT_EQ(getAt<int32_t>(ply.body, firstTendonFace + 1),
              int32_t(8 + organs[1].mesh.triangles[0][0]));
}

TEST(MeshWriter, ObjRoundTrip) {
    const std::string dir = test::scratchDir("obj_round_trip");
    TriangleMesh mesh = cubeMesh(Vec3(0.1, 0.2, 0.3));
    mesh.normals = areaWeightedNormals(mesh);
    const Rgb color{255, 128, 0};
    writeMeshObj(mesh, "bone", color, dir + "/bone.obj");
    EXPECT_EQ(sortedFilesIn(dir), (std::vector<std::string>{"bone.mtl", "bone.obj"}));

    std::istringstream obj(readAll(dir + "/bone.obj"));
    std::vector<Vec3> v, vn;
    std::vector<std::array<uint32_t, 3>> f;
    std::string mtllib, usemtl;
    for (std::string line; std::getline(obj, line);) {
        std::istringstream ls(line);
        std::string tag;
        ls >> tag;
        if (tag == "v" || tag == "vn") {
            Vec3 p;
            ls >> p.x() >> p.y() >> p.z();
            (tag == "v" ? v : vn).push_back(p);
        } else if (tag == "f") {
            std::array<uint32_t, 3> t{};
            for (int k = 0; k < 3; ++k) {
                std::string corner;
                ls >> corner;
                const size_t slash = corner.find("//");
                ASSERT_NE(slash, std::string::npos) << line;
                t[k] = uint32_t(std::stoul(corner.substr(0, slash)));
                EXPECT_EQ(corner.substr(slash + 2), corner.substr(0, slash));
            }
            f.push_back(t);
        } else if (tag == "mtllib") {
            ls >> mtllib;
        } else if (tag == "usemtl") {
            ls >> usemtl;
        }
    }
    EXPECT_EQ(mtllib, "bone.mtl");
    EXPECT_EQ(usemtl, "bone");
    ASSERT_EQ(v.size(), 8u);
    ASSERT_EQ(vn.size(), 8u);
    ASSERT_EQ(f.size(), 12u);
    for (size_t i = 0; i < 8; ++i)
        for (int a = 0; a < 3; ++a) {
            EXPECT_EQ(float(v[i][a]), float(mesh.vertices[i][a])); // shortest form round-trips
            EXPECT_EQ(float(vn[i][a]), float(mesh.normals[i][a]));
        }
    for (size_t t = 0; t < 12; ++t)
        for (int k = 0; k < 3; ++k)
            EXPECT_EQ(f[t][k], mesh.triangles[t][k] + 1);

    std::istringstream mtl(readAll(dir + "/bone.mtl"));
    bool sawMaterial = false, sawKd = false;
    for (std::string line; std::getline(mtl, line);) {
        std::istringstream ls(line);
        std::string tag;
        ls >> tag;
        if (tag == "newmtl") {
            std::string name;
            ls >> name;
            sawMaterial = name == "bone";
        } else if (tag == "Kd") {
            double r, g, b;
            ls >> r >> g >> b;
            EXPECT_NEAR(r, 1.0, 1e-6);
            EXPECT_NEAR(g, 128.0 / 255.0, 1e-6);
            EXPECT_NEAR(b, 0.0, 1e-6);
            sawKd = true;
        }
    }
    EXPECT_TRUE(sawMaterial);
    EXPECT_TRUE(sawKd);
}

TEST(MeshWriter, SceneObjHasOneObjectAndMaterialPerOrgan) {
    const std::string dir = test::scratchDir("scene_obj");
    const std::vector<OrganMesh> organs = {{"bone", cubeMesh(Vec3::Zero())},
                                           {"muscle", cubeMesh(Vec3(3, 0, 0))},
                                           {"skin", cubeMesh(Vec3(6, 0, 0))}};
    writeSceneObj(organs, dir + "/scene.obj");
    const std::string obj = readAll(dir + "/scene.obj"), mtl = readAll(dir + "/scene.mtl");
    EXPECT_EQ(countPrefix(obj, "v "), 24u);
    EXPECT_EQ(countPrefix(obj, "vn "), 24u);
    EXPECT_EQ(countPrefix(obj, "f "), 36u);
    EXPECT_EQ(countPrefix(obj, "o "), 3u);
    EXPECT_NE(obj.find("mtllib scene.mtl\n"), std::string::npos);
    EXPECT_NE(obj.find("usemtl muscle\n"), std::string::npos);
    EXPECT_EQ(countPrefix(mtl, "newmtl "), 3u);
    EXPECT_NE(mtl.find("newmtl skin\n"), std::string::npos);
    // Last face of the last organ: indices past the first two organs' 16 vertices.
    const size_t lastF = obj.rfind("\nf ");
    EXPECT_EQ(obj.substr(lastF + 1, obj.find('\n', lastF + 1) - lastF - 1),
              "f 20//20 24//24 22//22");
}

TEST(MeshWriter, FailedWriteKeepsThePreviousFile) {
    const std::string dir = test::scratchDir("atomic_mesh");
    const TriangleMesh good = cubeMesh(Vec3::Zero());
    TriangleMesh bad = good;
    bad.triangles.back()[2] = 99; // found while the faces are being written
    writeMeshPly(good, Rgb{1, 2, 3}, dir + "/m.ply");
    writeMeshObj(good, "m", Rgb{1, 2, 3}, dir + "/m.obj");
    const std::string ply = readAll(dir + "/m.ply"), obj = readAll(dir + "/m.obj");
    EXPECT_THROW(writeMeshPly(bad, Rgb{4, 5, 6}, dir + "/m.ply"), Error);
    EXPECT_THROW(writeMeshObj(bad, "m", Rgb{4, 5, 6}, dir + "/m.obj"), Error);
    EXPECT_THROW(writeScenePly({{"bone", bad}}, dir + "/m.ply"), Error);
    EXPECT_EQ(readAll(dir + "/m.ply"), ply);
    EXPECT_EQ(readAll(dir + "/m.obj"), obj);
    // No temporary left behind.
    EXPECT_EQ(sortedFilesIn(dir), (std::vector<std::string>{"m.mtl", "m.obj", "m.ply"}));
    // Unwritable target: a folder where the file should go.
    fs::create_directories(dir + "/taken.ply");
    EXPECT_THROW(writeMeshPly(good, Rgb{}, dir + "/taken.ply"), Error);
}

TEST(MeshCommand, MeshesEveryLevelSetOfAFile) {
    openvdb::initialize();
    const std::string dir = test::scratchDir("cli_mesh");
    auto bone =
        openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(5.0f, openvdb::Vec3f(0.0f), 0.5f);
    bone->setName("bone");
    auto skin =
        openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(8.0f, openvdb::Vec3f(1.0f), 0.5f);
    skin->setName("skin");
    auto fog = openvdb::FloatGrid::create(0.0f);
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    const std::string vdb = dir + "/hand.vdb";
    openvdb::io::File(vdb).write({bone, skin, fog});

    test::CliResult r = test::runCliCaptured("mesh '" + vdb + "' --out-dir '" + dir + "/ply'", dir);
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    EXPECT_EQ(sortedFilesIn(dir + "/ply"),
              (std::vector<std::string>{"bone.ply", "scene.ply", "skin.ply"}));
    EXPECT_NE(r.out.find("bone: "), std::string::npos) << r.out << r.err;
    EXPECT_NE(r.out.find(" triangles, area "), std::string::npos) << r.out << r.err;
    EXPECT_NE(r.out.find(" mm^3"), std::string::npos) << r.out << r.err;
    EXPECT_EQ(r.out.find("density"), std::string::npos) << r.out << r.err;
    const Ply scene = splitPly(readAll(dir + "/ply/scene.ply"));
    EXPECT_NE(
        std::find_if(scene.header.begin(), scene.header.end(),
                     [](const std::string& l) { return l.rfind("comment organ skin ", 0) == 0; }),
        scene.header.end());

    r = test::runCliCaptured(
        "mesh '" + vdb + "' --grid skin --format obj --out-dir '" + dir + "/obj'", dir);
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    EXPECT_EQ(sortedFilesIn(dir + "/obj"),
              (std::vector<std::string>{"scene.mtl", "scene.obj", "skin.mtl", "skin.obj"}));

    // Bad input: one line, exit code 1.
    auto oneLineError = [](const test::CliResult& res) {
        return res.exitCode == 1 && res.out.empty() &&
               std::count(res.err.begin(), res.err.end(), '\n') == 1;
    };
    r = test::runCliCaptured("mesh '" + vdb + "' --grid tendon --out-dir '" + dir + "/x'", dir);
    EXPECT_TRUE(oneLineError(r)) << r.out << r.err;
    EXPECT_NE(r.err.find("(grids: bone, density, skin)"), std::string::npos) << r.out << r.err;
    r = test::runCliCaptured("mesh '" + vdb + "' --grid density --out-dir '" + dir + "/x'", dir);
    EXPECT_TRUE(oneLineError(r)) << r.out << r.err;
    r = test::runCliCaptured("mesh '" + dir + "/missing.vdb' --out-dir '" + dir + "/x'", dir);
    EXPECT_TRUE(oneLineError(r)) << r.out << r.err;
    std::ofstream(dir + "/corrupt.vdb") << "this is not a vdb file\n";
    r = test::runCliCaptured("mesh '" + dir + "/corrupt.vdb' --out-dir '" + dir + "/x'", dir);
    EXPECT_TRUE(oneLineError(r)) << r.out << r.err;
    const std::string whole = readAll(vdb);
    std::ofstream(dir + "/truncated.vdb", std::ios::binary) << whole.substr(0, whole.size() / 2);
    r = test::runCliCaptured("mesh '" + dir + "/truncated.vdb' --out-dir '" + dir + "/x'", dir);
    EXPECT_TRUE(oneLineError(r)) << r.out << r.err;
    EXPECT_FALSE(fs::exists(dir + "/x"));
    r = test::runCliCaptured("mesh --help", dir);
    EXPECT_EQ(r.exitCode, 0);
    EXPECT_NE(r.out.find("--out-dir"), std::string::npos);
}

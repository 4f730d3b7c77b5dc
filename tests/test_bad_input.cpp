// Bad input, degenerate geometry and resource guards (issue 10, docs/errors.md): every reader
// refuses malformed input with one line naming the file and the line or key, and the CLI exits 1
// with that line on stderr and writes nothing.
#include "TestUtil.h"

#include "animation/Animation.h"
#include "core/Error.h"
#include "io/AnatomyFile.h"
#include "io/JsonUtil.h"
#include "io/MyoHandTendons.h"
#include "io/RigFile.h"
#include "io/SkeletonObj.h"
#include "io/VdbFile.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Pose.h"
#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sys/wait.h>

namespace handvdb {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// The message of the handvdb::Error that read() throws; a failure when it throws nothing or
/// something else.
std::string errorOf(const std::function<void()>& read) {
    try {
        read();
    } catch (const Error& e) {
        return e.what();
    } catch (const std::exception& e) {
        return std::string("NOT A handvdb::Error: ") + e.what();
    }
    return "NO ERROR";
}

/// Expects one line that starts with `file` and holds `expected`.
void expectOneLine(const std::string& message, const std::string& file, const std::string& expected,
                   const std::string& context) {
    EXPECT_EQ(message.find('\n'), std::string::npos) << context << ": " << message;
    EXPECT_EQ(message.rfind(file, 0), 0u)
        << context << ": does not start with the file: " << message;
    EXPECT_NE(message.find(expected), std::string::npos)
        << context << ": expected '" << expected << "' in: " << message;
}

/// Exit 1, exactly one line on stderr holding every `expected` part.
void expectCliError(const std::string& args, const std::string& dir,
                    const std::vector<std::string>& expected) {
    const test::CliResult r = test::runCliCaptured(args, dir);
    EXPECT_EQ(r.exitCode, 1) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
    for (const std::string& e : expected)
        EXPECT_NE(r.err.find(e), std::string::npos) << args << ": expected '" << e << "' in\n"
                                                    << r.err;
}

/// rig.json of the built-in bones (no anatomy: quick to sample), once per test process.
/// A closed tetrahedron (4 vertices, outward) at corner `o`, as an OBJ group; `firstIndex` is
/// the 1-based index its first vertex gets.
std::string tetraGroup(const std::string& name, size_t firstIndex, const Vec3& o) {
    std::string s = "g " + name + "\n";
    const Vec3 p[4] = {o, o + Vec3(10, 0, 0), o + Vec3(0, 10, 0), o + Vec3(0, 0, 10)};
    for (const Vec3& v : p)
        s += "v " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " +
             std::to_string(v.z()) + "\n";
    const size_t b = firstIndex;
    auto f = [&](size_t i, size_t j, size_t k) {
        s += "f " + std::to_string(b + i) + " " + std::to_string(b + j) + " " +
             std::to_string(b + k) + "\n";
    };
    f(0, 2, 1), f(0, 1, 3), f(0, 3, 2), f(1, 2, 3);
    return s;
}

} // namespace

// ---------------------------------------------------------------------------------------------
// OBJ and STL

TEST(BadInputObj, EveryMalformedLineIsNamed) {
    const std::string dir = test::scratchDir("bad_obj");
    const std::string path = dir + "/bad.obj";
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"v 0 0 zero\n", ":1: bad number 'zero'"},
        {"v 0 0\n", ":1: 'v' needs three numbers"},
        {"v 0 0 nan\n", ":1: number is not finite"},
        {"v 0 0 inf\n", ":1: number is not finite"},
        {"v 0 0 1e400\n", ":1: number is not finite"},
        {"v 0 0 1e7\n", ":1: coordinate 1e7 is beyond 1e6 mm"},
        {"vn 0 x 0\n", ":1: bad number"},
        {tri + "f 1 2 4\n", ":4: vertex index 4 out of range (3 defined)"},
        {tri + "f 0 1 2\n", ":4: vertex index 0 out of range"},
        {tri + "f -4 1 2\n", ":4: vertex index -4 out of range"},
        {tri + "f 1 2 3x\n", ":4: bad vertex index '3x'"},
        {tri + "vn 0 0 1\nf 1//1 2//2 3//1\n", ":5: normal index 2 out of range (1 defined)"},
        {tri + "f 1 2\n", ":4: face with fewer than 3 vertices"},
        {tri + "g\nf 1 2 3\n", ":4: 'g' without a name"},
        {tri + "g empty\ng full\nf 1 2 3\n", ":4: group 'empty' has no faces"},
        {tri, "no faces found"},
        {"", "no faces found"},
    };
    for (const auto& [text, expected] : cases) {
        test::writeText(path, text);
        expectOneLine(errorOf([&] { readSkeletonObj(path); }), path, expected, text);
    }
    expectOneLine(errorOf([&] { readSkeleton(dir + "/missing.obj"); }), dir + "/missing.obj",
                  "no such file", "missing file");
    test::writeText(dir + "/bones.xyz", "v 0 0 0\n");
    expectOneLine(errorOf([&] { readSkeleton(dir + "/bones.xyz"); }), dir + "/bones.xyz",
                  "unknown skeleton format", "extension");
}

TEST(BadInputStl, BinaryAndAsciiProblemsAreNamed) {
    const std::string dir = test::scratchDir("bad_stl");
    const std::string path = dir + "/bad.stl";
    auto binary = [](const std::vector<std::array<float, 9>>& tris, size_t dropBytes = 0) {
        std::string b(80, ' ');
        const uint32_t n = uint32_t(tris.size());
        b.append(reinterpret_cast<const char*>(&n), 4);
        for (const auto& t : tris) {
            const float normal[3] = {0, 0, 0};
            b.append(reinterpret_cast<const char*>(normal), 12);
            b.append(reinterpret_cast<const char*>(t.data()), 36);
            b.append(2, '\0');
        }
        b.resize(b.size() - dropBytes);
        return b;
    };
    const std::array<float, 9> ok{0, 0, 0, 1, 0, 0, 0, 1, 0};
    std::array<float, 9> nan = ok, far = ok;
    nan[4] = std::nanf("");
    far[2] = 1e7f;
    const std::vector<std::pair<std::string, std::string>> cases = {
        {binary({ok, nan}), "triangle 1: coordinate is not finite"},
        {binary({far}), "triangle 0: coordinate beyond 1e6 mm"},
        {binary({ok, ok}, 7), "neither a binary STL"}, // truncated: size and count disagree
        {binary({}), "no triangles"},
        {"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n",
         ":6: facet with 2 vertices"},
        {"solid x\n vertex 0 0 nan\n", ":2: number is not finite"},
        {"solid x\n vertex 0 0\n", ":2: 'vertex' needs three numbers"},
        {"solid x\nendsolid x\n", "no triangles"},
        {"garbage", "neither a binary STL"},
        {"", "neither a binary STL"},
    };
    for (const auto& [bytes, expected] : cases) {
        test::writeText(path, bytes);
        expectOneLine(errorOf([&] { readStl(path); }), path, expected, expected);
    }
    fs::create_directories(dir + "/empty_folder");
    expectOneLine(errorOf([&] { readSkeleton(dir + "/empty_folder"); }), dir + "/empty_folder",
                  "folder holds no .stl files", "empty folder");
}

TEST(DegenerateGeometry, DuplicateVerticesZeroAndInwardNormalsStillGiveOutwardNormals) {
    const std::string dir = test::scratchDir("degenerate_obj");
    // A tetrahedron whose corner 1 appears twice (v 5 duplicates v 1) and whose file normals are
    // zero at one corner and pointing inward everywhere else.
    test::writeText(dir + "/t.obj", "g bone\n"
                                    "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nv 0 0 0\n"
                                    "vn 1 1 1\nvn -1 0 0\nvn 0 -1 0\nvn 0 0 0\n"
                                    "f 1//1 3//3 2//2\nf 5//1 2//2 4//4\nf 1//1 4//4 3//3\n"
                                    "f 2//2 3//3 4//4\n");
    const auto bones = readSkeletonObj(dir + "/t.obj");
    ASSERT_EQ(bones.size(), 1u);
    const TriangleMesh& m = bones[0].mesh;
    ASSERT_EQ(m.normals.size(), m.vertices.size());
    Vec3 centre = Vec3::Zero();
    for (const Vec3& v : m.vertices)
        centre += v / double(m.vertices.size());
    for (size_t i = 0; i < m.vertices.size(); ++i) {
        EXPECT_NEAR(m.normals[i].norm(), 1.0, 1e-9) << i;
        EXPECT_GT(m.normals[i].dot(m.vertices[i] - centre), 0) << "normal " << i << " points in";
    }
    // Welding STL corners: coincident corners become one vertex, degenerate triangles go.
    TriangleMesh soup;
    soup.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0),
                     Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1e9, -1e9, 1e12)};
    soup.triangles = {{0, 1, 2}, {3, 4, 2}, {0, 3, 5}};
    weldVertices(soup, 1e-6);
    EXPECT_EQ(soup.vertices.size(), 4u);
    EXPECT_EQ(soup.triangles.size(), 2u); // {0,3,5} collapsed to an edge
}

TEST(DegenerateGeometry, RiggingRefusesSkeletonsItCannotUseNamingTheFileAndBone) {
    const std::string dir = test::scratchDir("degenerate_rig");
    // Two tetrahedra: 4 vertices each, too few to fit an HRBF.
    test::writeText(dir + "/tiny.obj", tetraGroup("radius", 1, Vec3(0, 0, 0)) +
                                           tetraGroup("lunate", 5, Vec3(0, -12, 0)));
    // The built-in hand with one phalanx moved 500 mm away: it touches nothing.
    auto bones = buildDefaultHandSkeleton();
    for (NamedMesh& b : bones)
        if (b.name == "3distph")
            for (Vec3& v : b.mesh.vertices)
                v += Vec3(0, 0, 500);
    writeSkeletonObj(bones, dir + "/far.obj");
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"tiny.obj", "bone 'radius' has 4 vertices, too few to fit its shape"},
        {"far.obj", "3distph"},
    };
    for (const auto& [file, expected] : cases) {
        const std::string path = dir + "/" + file;
        const test::CliResult r =
            test::runCliCaptured("prepare --skeleton " + path + " --out " + dir + "/rig.json", dir);
        EXPECT_EQ(r.exitCode, 1) << file << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_NE(r.err.find("handvdb: error: " + path + ": "), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    }
    EXPECT_FALSE(fs::exists(dir + "/rig.json"));
}

// ---------------------------------------------------------------------------------------------
// JSON readers

TEST(BadInputJson, SyntaxErrorsAndTruncationNameTheFile) {
    const std::string dir = test::scratchDir("bad_json");
    const std::string path = dir + "/x.json";
    for (const std::string text : {"", "{", "{\"a\": [1, 2", "{\"a\": nan}", "[1,]", "\xff\xfe"}) {
        test::writeText(path, text);
        expectOneLine(errorOf([&] { readJsonFile(path); }), path, "not valid JSON", text);
    }
    expectOneLine(errorOf([&] { readJsonFile(dir + "/none.json"); }), dir + "/none.json",
                  "cannot open", "missing");
    // Numbers too large for a double are refused by the parser (nlohmann's out_of_range).
    test::writeText(path, R"({"v": 1e999})");
    expectOneLine(errorOf([&] { readJsonFile(path); }), path, "number overflow", "1e999");
    test::writeText(path, R"({"i": 2.5, "j": -1, "k": "3"})");
    const json d2 = readJsonFile(path);
    expectOneLine(errorOf([&] { JsonCursor(d2, path)["i"].integer(0, 5); }), path,
                  "i: expected a whole number in 0..5, got 2.5", "fraction");
    expectOneLine(errorOf([&] { JsonCursor(d2, path)["j"].integer(0, 5); }), path,
                  "j: expected a whole number in 0..5", "negative");
    expectOneLine(errorOf([&] { JsonCursor(d2, path)["k"].integer(0, 5); }), path,
                  "k: expected a number, got string", "string");
}

TEST(BadInputJson, RigFileKeysTypesAndStructure) {
    const std::string dir = test::scratchDir("bad_rig");
    const json good = readJsonFile(test::builtinRigFile());
    ASSERT_NO_THROW(rigFromJson(good, "rig.json"));
    std::vector<size_t> jointed; // bones moved by a joint
    for (size_t i = 0; i < good["bones"].size(); ++i)
        if (!good["bones"][i]["joint"].is_null()) jointed.push_back(i);
    ASSERT_GE(jointed.size(), 2u);
    struct Case {
        std::function<void(json&)> edit;
        std::string expected;
    };
    const std::vector<Case> cases = {
        {[](json& d) { d["format"] = "other"; }, "format: not a handvdb rig"},
        {[](json& d) { d["version"] = "1"; }, "version: expected a number, got string"},
        {[](json& d) { d.erase("bones"); }, "(top level): missing key 'bones'"},
        {[](json& d) { d["bones"] = json::object(); }, "bones: expected an array, got object"},
        {[](json& d) { d["hand"]["handedness"] = "both"; }, "hand.handedness: must be"},
        {[](json& d) { d["bones"][3]["digit"] = 2.5; }, "bones[3].digit: expected a whole number"},
        {[](json& d) { d["bones"][3]["digit"] = 1e300; },
         "bones[3].digit: expected a whole number"},
        {[](json& d) { d["bones"][3]["fit"]["vertices"] = -4; }, "bones[3].fit.vertices"},
        {[](json& d) {
             d["bones"][2]["axes"]["x"] = {1, 1, 0};
         },
         "bones[2].axes: axes are not"},
        {[](json& d) {
             d["bones"][2]["rotation_center_mm"] = {1, 2};
         },
         "bones[2].rotation_center_mm: expected [x, y, z]"},
        {[](json& d) {
             d["bones"][2]["bounds_bone_mm"]["lo"] = {50, 50, 50};
         },
         "bones[2].bounds_bone_mm: lo must not exceed hi"},
        {[](json& d) {
             d["bones"][2]["bounds_bone_mm"] = {{"lo", {-1, -1, -1}}, {"hi", {5e3, 1, 1}}};
         },
         "bones[2].bounds_bone_mm: a bone larger than 1 m"},
        {[](json& d) { d["bones"][2]["hrbf"]["scale_mm"] = 0; }, "bones[2].hrbf: HRBF: scale"},
        {[](json& d) { d["bones"][2]["hrbf"]["alpha"] = {1.0}; }, "bones[2].hrbf: HRBF: centres"},
        {[](json& d) { d["bones"][2]["parent"] = "nobody"; }, "bones[2].parent: unknown bone"},
        {[](json& d) { d["bones"][2]["parent"] = d["bones"][2]["name"]; }, "its own parent"},
        {[](json& d) { d["bones"][2]["name"] = d["bones"][3]["name"]; }, "a second bone named"},
        {[](json& d) { d["bones"][5]["parent"] = nullptr; }, "a second root bone"},
        {[&](json& d) { d["bones"][jointed[1]]["joint"] = d["bones"][jointed[0]]["joint"]; },
         "also moves bone"},
    };
    const std::string path = dir + "/rig.json";
    for (size_t i = 0; i < cases.size(); ++i) {
        json doc = good;
        cases[i].edit(doc);
        test::writeText(path, doc.dump());
        expectOneLine(errorOf([&] { readRigFile(path); }), path, cases[i].expected,
                      "case " + std::to_string(i));
    }
    // Cut anywhere, the file is refused as JSON.
    const std::string text = good.dump();
    for (size_t cut : {size_t(1), text.size() / 3, text.size() - 2}) {
        test::writeText(path, text.substr(0, cut));
        expectOneLine(errorOf([&] { readRigFile(path); }), path, "not valid JSON",
                      "cut at " + std::to_string(cut));
    }
}

TEST(BadInputJson, PoseAnimationAndAnatomyKeys) {
    const std::string dir = test::scratchDir("bad_pose");
    const Rig rig = readRigFile(test::builtinRigFile());
    const std::string path = dir + "/x.json";
    const std::vector<std::pair<std::string, std::string>> poses = {
        {R"([1, 2])", "(top level): expected an object, got array"},
        {R"({"9proxph": {"flex": 1}, "toe": {}})", "unknown joint(s): '9proxph', 'toe' (joints:"},
        // An empty name is a key JSON allows (found by fuzz_pose: it used to index angle -1).
        {R"({"": {"flex": 1}, "2midph": {"flex": 6}})", "unknown joint(s): '' (joints:"},
        {R"({"scaphoid": {"flex": 1}})", "scaphoid: bone 'scaphoid' is rigid"},
        {R"({"2proxph": {"flex": "40"}})", "2proxph.flex: expected a number, got string"},
        {R"({"2proxph": {"flex": 1e999}})", "not valid JSON: number overflow"},
        {R"({"2proxph": {"bend": 4}})", "2proxph: unknown key 'bend'"},
        {R"({"2proxph": 40})", "2proxph: expected an object, got number"},
    };
    for (const auto& [text, expected] : poses) {
        test::writeText(path, text);
        expectOneLine(errorOf([&] { readPoseFile(rig, path); }), path, expected, text);
    }
    const std::vector<std::pair<std::string, std::string>> animations = {
        {R"({"keyframes": []})", "keyframes: needs at least one keyframe"},
        {R"({"keyframes": {}})", "keyframes: expected an array, got object"},
        {R"({"keyframes": [{"frame": 0, "pose": {}}]})", "keyframes[0].frame: must be a whole"},
        {R"({"keyframes": [{"frame": 1.5, "pose": {}}]})", "keyframes[0].frame: must be a whole"},
        {R"({"keyframes": [{"frame": 2, "pose": {}}, {"frame": 2, "pose": {}}]})",
         "keyframes[1].frame: frame 2 does not come after"},
        {R"({"keyframes": [{"frame": 1, "pose": {"6proxph": {}}}]})",
         "keyframes[0].pose: (top level): unknown joint(s): '6proxph'"},
        {R"({"fps": -1, "keyframes": [{"frame": 1, "pose": {}}]})", "fps: must be in (0, 1000]"},
        {R"({"interpolation": "cubic", "keyframes": [{"frame": 1, "pose": {}}]})",
         "interpolation: 'cubic' is not one of"},
        {R"({"keyframes": [{"frame": 1, "pose": {}}], "loop": true})", "unknown key 'loop'"},
    };
    for (const auto& [text, expected] : animations) {
        test::writeText(path, text);
        expectOneLine(errorOf([&] { readAnimationFile(rig, path); }), path, expected, text);
    }
    const std::string head = R"({"format": "handvdb-anatomy", "version": 1, )";
    const std::string point = R"({"bone": "2mc", "pos_mm": [0, 0, 0]})";
    const std::vector<std::pair<std::string, std::string>> anatomies = {
        {R"({"format": "handvdb-anatomy", "version": 2})", "version: unsupported"},
        {head + R"("units": "cm"})", "units: units must be \"mm\""},
        {head + R"("tendons": [{"name": "T", "radius_mm": 0, "path": []}]})",
         "tendons[0].radius_mm: must be in (0, 50] mm"},
        {head + R"("tendons": [{"name": "T", "radius_mm": 1e6, "path": []}]})",
         "tendons[0].radius_mm: must be in (0, 50] mm"},
        {head + R"("tendons": [{"name": "T", "radius_mm": 1, "path": [{"bone": "2mc"}]}]})",
         "tendons[0].path[0]: missing key 'pos_mm'"},
        {head +
             R"("tendons": [{"name": "T", "radius_mm": 1, "path": [{"bone": "2mc", "pos_mm": [1e9, 0, 0]}]}]})",
         "tendons[0].path[0].pos_mm: coordinate beyond 1e6 mm"},
        {head + R"("muscles": [{"name": "M", "radius_profile_mm": [[0, 1], [0.5, 2]], "path": [)" +
             point + "," + point + "]}]}",
         "muscles[0].radius_profile_mm: needs at least two"},
        {head +
             R"("wraps": [{"name": "W", "bone": "2mc", "type": "torus", "center_mm": [0,0,0], "radius_mm": 1}]})",
         "wraps[0].type: unknown wrap type 'torus'"},
        {head +
             R"("wraps": [{"name": "W", "bone": "2mc", "type": "cylinder", "center_mm": [0,0,0], "radius_mm": 1, "axis": [0,0,0], "half_length_mm": 3}]})",
         "wraps[0].axis: must not be zero"},
    };
    for (const auto& [text, expected] : anatomies) {
        test::writeText(path, text);
        expectOneLine(errorOf([&] { readAnatomyFile(path); }), path, expected, text);
    }
    const std::vector<std::pair<std::string, std::string>> myohand = {
        {R"({"wraps": [], "tendons": []})", "wraps: expected an object, got array"},
        {R"({"wraps": {"W": {"bone": "radius", "type": "sphere", "size_mm": [-1], "center_mm": [0,0,0], "quat_wxyz": [1,0,0,0]}}, "tendons": []})",
         "wraps.W.size_mm[0]: radius must be > 0"},
        {R"({"wraps": {"W": {"bone": "radius", "type": "cylinder", "size_mm": [1, 0], "center_mm": [0,0,0], "quat_wxyz": [1,0,0,0]}}, "tendons": []})",
         "wraps.W.size_mm[1]: half length must be > 0"},
        {R"({"wraps": {"W": {"bone": "radius", "type": "sphere", "size_mm": [1], "center_mm": [0,0,0], "quat_wxyz": [0,0,0,0]}}, "tendons": []})",
         "wraps.W.quat_wxyz: zero quaternion"},
        {R"({"wraps": {}, "tendons": [{"name": 7, "path": []}]})",
         "tendons[0].name: expected a string, got number"},
    };
    for (const auto& [text, expected] : myohand) {
        test::writeText(path, text);
        expectOneLine(errorOf([&] { readMyoHandTendons(path); }), path, expected, text);
    }
}

// Names and keys from the input are quoted in messages; a control character in them must not
// break the one line (found by fuzz_anatomy in CI: an unknown key "a\nb" gave a two-line error).
TEST(BadInputJson, ControlCharactersInNamesAndKeysStayOnOneLine) {
    const std::string controls = std::string("a\nb\rc\td") + char(0x01) + "e" + char(0x7F);
    EXPECT_EQ(std::string(Error(controls).what()), "a\\nb\\rc\\td\\x01e\\x7F");
    EXPECT_EQ(escapeControlCharacters("ok: 'name' \xC3\xA9"), "ok: 'name' \xC3\xA9"); // UTF-8 kept
    const std::string dir = test::scratchDir("bad_control");
    const Rig rig = readRigFile(test::builtinRigFile());
    const std::string path = dir + "/x.json";
    const std::string head = R"({"format": "handvdb-anatomy", "version": 1, )";
    struct Case {
        std::string text, expected;
        std::function<void()> read;
    };
    const std::vector<Case> cases = {
        {head + R"("a\nb": 1})", "unknown key 'a\\nb'", [&] { readAnatomyFile(path); }},
        {head + R"("wraps": [{"name": "W", "bone": "2mc", "type": "to\r\nrus"}]})",
         "unknown wrap type 'to\\r\\nrus'", [&] { readAnatomyFile(path); }},
        {R"({"wraps": {"W\n": {"bone": "radius", "type": "cone\u001b[31m", "size_mm": [1]}}, "tendons": []})",
         "wraps.W\\n.type: unknown wrap type 'cone\\x1B[31m'", [&] { readMyoHandTendons(path); }},
        {R"({"2proxph\n": {"flex": 1}})", "unknown joint(s): '2proxph\\n'",
         [&] { readPoseFile(rig, path); }},
        {R"({"interpolation": "\t", "keyframes": [{"frame": 1, "pose": {}}]})",
         "interpolation: '\\t' is not one of", [&] { readAnimationFile(rig, path); }},
    };
    for (const Case& c : cases) {
        test::writeText(path, c.text);
        expectOneLine(errorOf(c.read), path, c.expected, c.text);
    }
    // Through the command line, where the message is printed.
    test::writeText(dir + "/pose.json", R"({"2proxph": {"fl\nex": 1}})");
    expectCliError("sample --rig " + test::builtinRigFile() + " --pose " + dir +
                       "/pose.json --voxel 2 --out " + dir + "/o.vdb",
                   dir, {"2proxph: unknown key 'fl\\nex'"});
    EXPECT_FALSE(fs::exists(dir + "/o.vdb"));
}

// ---------------------------------------------------------------------------------------------
// .vdb files

TEST(BadInputVdb, TruncatedCorruptAndMissingGridsAreOneLine) {
    const std::string dir = test::scratchDir("bad_vdb");
    // A real file to damage: a small sphere-like level set.
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(3.0f);
    grid->setName("bone");
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0));
    for (int x = -8; x <= 8; ++x)
        for (int y = -8; y <= 8; ++y)
            for (int z = -8; z <= 8; ++z) {
                const float d = std::sqrt(float(x * x + y * y + z * z)) - 5.0f;
                if (std::abs(d) < 3) grid->tree().setValue(openvdb::Coord(x, y, z), d);
            }
    const std::string good = dir + "/good.vdb";
    writeVdbFile({grid}, VdbMetadata{}, good, false);
    const std::string bytes = test::slurp(good);
    ASSERT_GT(bytes.size(), 200u);
    std::vector<std::pair<std::string, std::string>> damaged = {
        {"empty.vdb", ""},
        {"text.vdb", "this is not a vdb file at all, just some text that is long enough"},
        {"header.vdb", bytes.substr(0, 8)},
        {"magic.vdb", std::string("\x20\x42\x44\x56\0\0\0\0", 8) + std::string(100, '\xff')},
    };
    for (size_t cut : {size_t(30), size_t(100), bytes.size() / 4, bytes.size() / 2,
                       bytes.size() - 10, bytes.size() - 1})
        damaged.push_back({"cut" + std::to_string(cut) + ".vdb", bytes.substr(0, cut)});
    std::string flipped = bytes;
    for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 16; ++i)
        flipped[i] = char(~flipped[i]);
    damaged.push_back({"flipped.vdb", flipped});
    for (const auto& [name, content] : damaged) {
        const std::string path = dir + "/" + name;
        test::writeText(path, content);
        // The library: refused or read, never a crash; the CLI: exit 1 and one line, or success.
        const std::string msg = errorOf([&] { readVdbFile(path); });
        if (name != "flipped.vdb") {
            EXPECT_NE(msg, "NO ERROR") << name;
        }
        if (msg != "NO ERROR") expectOneLine(msg, path, "", name);
        if (name.rfind("cut", 0) == 0) {
            EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
        }
        std::vector<std::string> commands = {"info " + path};
        if (name == "magic.vdb" || name == "cut" + std::to_string(bytes.size() / 2) + ".vdb")
            commands.push_back("mesh " + path + " --out-dir " + dir + "/m");
        for (const std::string& cmd : commands) {
            const test::CliResult r = test::runCliCaptured(cmd, dir);
            if (name == "flipped.vdb" && r.exitCode == 0) continue; // damage may hit no data
            EXPECT_EQ(r.exitCode, 1) << cmd << "\n" << r.err;
            EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << "\n" << r.err;
            EXPECT_NE(r.err.find(path), std::string::npos) << cmd << "\n" << r.err;
        }
    }
    expectOneLine(errorOf([&] { readFloatGrid(good, "skin"); }), good,
                  "no grid named 'skin' (grids: bone)", "missing grid");
    expectCliError("mesh " + good + " --grid skin --out-dir " + dir + "/m2", dir,
                   {good, "no grid named 'skin'", "bone"});
    expectCliError("compare " + good + " " + good + " --grid skin", dir, {"skin"});
    EXPECT_FALSE(fs::exists(dir + "/m2"));
}

// ---------------------------------------------------------------------------------------------
// The CLI: each reader's error reaches the user as one line, with exit code 1 and no output

TEST(BadInputCli, EachReaderThroughTheCommandLine) {
    const std::string dir = test::scratchDir("bad_cli");
    const std::string rig = test::builtinRigFile();
    test::writeText(dir + "/bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\ng x\nf 1 2 7\n");
    test::writeText(dir + "/bad.stl", "solid s\n vertex 1 2 nan\n");
    test::writeText(dir + "/anatomy.json",
                    R"({"format": "handvdb-anatomy", "version": 1, "tendons": 3})");
    test::writeText(dir + "/tendons.json", R"({"wraps": {}, "tendons": [{"name": "T"}]})");
    test::writeText(dir + "/pose.json", R"({"2proxph": {"flex": true}})");
    test::writeText(dir + "/anim.json",
                    R"({"keyframes": [{"frame": 1, "pose": {"wrist": {"abd": "x"}}}]})");
    test::writeText(dir + "/rig.json", R"({"format": "handvdb-rig", "version": 1, "hand": {}})");
    const std::string out = " --out " + dir + "/out.json";
    expectCliError("prepare --skeleton " + dir + "/bad.obj" + out, dir,
                   {dir + "/bad.obj:5: vertex index 7 out of range"});
    expectCliError("prepare --skeleton " + dir + "/bad.stl" + out, dir,
                   {dir + "/bad.stl:2: number is not finite"});
    expectCliError("prepare --anatomy " + dir + "/anatomy.json" + out, dir,
                   {dir + "/anatomy.json: tendons: expected an array, got number"});
    expectCliError("prepare --myohand-tendons " + dir + "/tendons.json" + out, dir,
                   {dir + "/tendons.json: tendons[0]: missing key 'path'"});
    expectCliError("sample --rig " + dir + "/rig.json --voxel 2 --out " + dir + "/o.vdb", dir,
                   {dir + "/rig.json: hand: missing key 'handedness'"});
    expectCliError("sample --rig " + rig + " --pose " + dir + "/pose.json --voxel 2 --out " + dir +
                       "/o.vdb",
                   dir, {dir + "/pose.json: 2proxph.flex: expected a number, got boolean"});
    expectCliError("animate --rig " + rig + " --animation " + dir + "/anim.json --voxel 2 " +
                       "--out-dir " + dir + "/seq",
                   dir, {dir + "/anim.json: keyframes[0].pose: wrist.abd: expected a number"});
    expectCliError("render --rig " + rig + " --pose " + dir + "/pose.json --out " + dir + "/r.png",
                   dir, {"pose.json: 2proxph.flex"});
    expectCliError("info " + dir + "/none.vdb", dir, {dir + "/none.vdb"});
    std::set<std::string> left;
    for (const auto& e : fs::directory_iterator(dir))
        left.insert(e.path().filename().string());
    for (const std::string made : {"out.json", "o.vdb", "seq", "r.png"})
        EXPECT_FALSE(left.count(made)) << made << " was written";
}

TEST(ResourceGuards, AbsurdVoxelSizesAreRefusedBeforeAnyWork) {
    const std::string dir = test::scratchDir("guards");
    const std::string rig = test::builtinRigFile();
    const std::string sample = "sample --rig " + rig + " --out " + dir + "/o.vdb --voxel ";
    expectCliError(sample + "0", dir, {"--voxel must be a positive number"});
    expectCliError(sample + "-1", dir, {"--voxel must be a positive number"});
    expectCliError(sample + "nan", dir, {"--voxel"});
    expectCliError(sample + "inf", dir, {"--voxel"});
    expectCliError(sample + "50", dir, {"coarser than a finger"});
    expectCliError(sample + "2 --skin-smoothing -1", dir, {"--skin-smoothing must be"});
    expectCliError(sample + "2 --skin-smoothing nan", dir, {"--skin-smoothing must be"});
    // This rig has bones only: a smoothing would be silently ignored.
    expectCliError(sample + "2 --skin-smoothing 2", dir,
                   {"--skin-smoothing needs a rig with a skin"});
    // 1e-4 mm voxels would need terabytes: refused with the estimate, before allocating.
    expectCliError(sample + "0.0001", dir, {"voxel size 0.0001 mm needs about", "GB", "available"});
    test::writeText(dir + "/a.json",
                    R"({"keyframes": [{"frame": 1, "pose": {}}, {"frame": 3, "pose": {}}]})");
    expectCliError("animate --rig " + rig + " --animation " + dir + "/a.json --out-dir " + dir +
                       "/seq --voxel 0.0001",
                   dir, {"needs about", "GB"});
    expectCliError("animate --rig " + rig + " --animation " + dir + "/a.json --out-dir " + dir +
                       "/seq --voxel 2 --skin-smoothing 30",
                   dir, {"--skin-smoothing must be"});
    expectCliError("animate --rig " + rig + " --animation " + dir + "/a.json --out-dir " + dir +
                       "/seq --voxel 2 --skin-smoothing 1",
                   dir, {"--skin-smoothing needs a rig with a skin"});
    expectCliError("validate --rig " + rig + " --voxel 0.0001 --out-dir " + dir + "/val", dir,
                   {"needs about", "GB"});
    expectCliError("converge --rig " + rig + " --voxels 2,0 --out-dir " + dir + "/conv", dir,
                   {"--voxels", "'0'"});
    expectCliError("converge --rig " + rig + " --voxels 100 --out-dir " + dir + "/conv", dir,
                   {"coarser than a finger"});
    expectCliError("render --rig " + rig + " --width 0 --out " + dir + "/r.png", dir,
                   {"--width and --height"});
    for (const std::string made : {"o.vdb", "seq", "val", "conv", "r.png"})
        EXPECT_FALSE(fs::exists(dir + "/" + made)) << made;
}

} // namespace handvdb

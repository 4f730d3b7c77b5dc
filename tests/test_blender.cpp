// Blender reads our .vdb sequences: when `blender` is on PATH (tools/install-deps.sh installs it),
// run it headless with tests/blender_import_sequence.py on a short 2 mm sequence and check what
// it found. Skipped, with a message, when Blender is absent.
#include "TestUtil.h"

#include "io/JsonUtil.h"
#include "io/RigFile.h"
#include "pipeline/Prepare.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace handvdb {
namespace {

int runShell(const std::string& command) {
    const int rc = std::system(command.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(Blender, ImportsTheSequenceChecksGridsAndFramesAndMeshesAGrid) {
    // Blender is not built with the sanitizers, and the files it reads are written by code the
    // other tests run there (84 s under ASan for no extra checking).
    if (test::sanitizedRun()) GTEST_SKIP() << "Blender import: Release suite only";
    if (runShell("command -v blender >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "blender is not on PATH (tools/install-deps.sh installs it); skipping the "
                        "Blender import check";
    const std::string dir = test::scratchDir("blender");
    // The built-in hand with its anatomy and skin: every organ the rig has goes into the files.
    PrepareOptions prepare;
    prepare.skin = "builtin";
    writeRigFile(prepareRig(prepare).rig, dir + "/rig.json");
    std::ofstream(dir + "/wave.json") << R"({"keyframes": [
        {"frame": 1, "pose": {}}, {"frame": 3, "pose": {"2proxph": {"abd": 20}}}]})";
    ASSERT_EQ(runShell(test::cliPath() + " animate --rig " + dir + "/rig.json --animation " + dir +
                       "/wave.json --voxel 2 --density --out-dir " + dir + "/seq >" + dir +
                       "/animate.txt 2>&1"),
              0)
        << test::slurp(dir + "/animate.txt");

    const std::string script = test::sourceDir() + "/tests/blender_import_sequence.py";
    const std::string result = dir + "/result.json", log = dir + "/blender.txt";
    ASSERT_EQ(runShell("blender -b --factory-startup --python-exit-code 3 --python " + script +
                       " -- " + dir + "/seq " + result + " >" + log + " 2>&1"),
              0)
        << test::slurp(log);
    const nlohmann::json r = readJsonFile(result);

    // One volume object holding the three files as a sequence.
    EXPECT_TRUE(r["is_sequence"].get<bool>()) << r.dump();
    EXPECT_EQ(r["frame_start"], 1);
    EXPECT_EQ(r["frame_duration"], 3);
    // Our grids by name: every organ level set (bone, tendon, muscle; skin when it comes) and the
    // density fog grids.
    const auto grids = r["grids"].get<std::vector<std::string>>();
    auto has = [&](const std::string& name) {
        return std::find(grids.begin(), grids.end(), name) != grids.end();
    };
    EXPECT_TRUE(has("bone")) << r["grids"].dump();
    EXPECT_TRUE(has("bone_density")) << r["grids"].dump();
    EXPECT_TRUE(has("density")) << r["grids"].dump();
    EXPECT_TRUE(has("tendon") && has("muscle")) << r["grids"].dump();
    for (const std::string organ : {"tendon", "muscle", "skin"}) {
        if (has(organ)) {
            EXPECT_TRUE(has(organ + "_density")) << organ;
        }
    }
    // Each scene frame reads its own file, with the same grids.
    ASSERT_EQ(r["frames"].size(), 3u);
    for (int f = 0; f < 3; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "hand_%04d.vdb", f + 1);
        EXPECT_EQ(r["frames"][size_t(f)]["file"], name);
        EXPECT_EQ(r["frames"][size_t(f)]["grids"].size(), grids.size());
    }
    // Volume to Mesh on skin gives a surface in our mm frame: the
    // built-in hand lies between y = -420 and -180 or so.
    EXPECT_TRUE(has("skin"));
    EXPECT_EQ(r["mesh_grid"], "skin");
    EXPECT_GT(r["mesh_vertices"].get<int>(), 1000);
    for (const auto& v : r["mesh_sample_vertices"]) {
        EXPECT_LT(v[1].get<double>(), -100.0) << v.dump();
        EXPECT_GT(v[1].get<double>(), -500.0) << v.dump();
    }
}

} // namespace
} // namespace handvdb

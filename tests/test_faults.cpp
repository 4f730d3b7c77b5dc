// Faults (issue 10, docs/errors.md): atomic outputs when a run is killed at any moment, and
// byte-identical meshes whatever the thread count.
#include "TestUtil.h"

#include "animation/Animation.h"
#include "io/AtomicFile.h"
#include "io/MeshWriter.h"
#include "io/PngIo.h"
#include "io/RigFile.h"
#include "io/VdbFile.h"
#include "pipeline/Animate.h"
#include "pipeline/Frame.h"
#include "polygonize/MarchingTetrahedra.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <spawn.h>
#include <sstream>
#include <sys/wait.h>
#include <thread>

extern char** environ;

namespace handvdb {
namespace {

namespace fs = std::filesystem;

std::set<std::string> namesIn(const std::string& dir) {
    std::set<std::string> names;
    if (!fs::exists(dir)) return names;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        names.insert(fs::relative(e.path(), dir).string());
    return names;
}

/// rig.json of the built-in bones (no anatomy), once per test process.
/// Throws unless the binary PLY is complete: its header's element counts match the bytes.
void checkCompletePly(const std::string& path) {
    const std::string bytes = test::slurp(path);
    const size_t end = bytes.find("end_header\n");
    ASSERT_NE(end, std::string::npos) << path;
    std::istringstream header(bytes.substr(0, end));
    std::string line, element;
    size_t vertices = 0, faces = 0, vertexBytes = 0;
    while (std::getline(header, line)) {
        std::istringstream ls(line);
        std::string word, type;
        ls >> word;
        if (word == "element") {
            size_t n = 0;
            ls >> element >> n;
            (element == "vertex" ? vertices : faces) = n;
        } else if (word == "property" && element == "vertex") {
            ls >> type;
            vertexBytes += type == "float" ? 4 : type == "uchar" ? 1 : 0;
        }
    }
    ASSERT_GT(vertices, 0u) << path;
    // Faces are "list uchar int": 1 + 3 x 4 bytes each (triangles).
    EXPECT_EQ(bytes.size(), end + 11 + vertices * vertexBytes + faces * 13) << path;
}

/// Every file under `dir` must be a finished output with its final name and complete content.
void checkEveryFileIsComplete(const std::string& dir, size_t* framesOut) {
    const std::regex vdb(R"(hand_\d{4}\.vdb)"), ply(R"(meshes/bone_\d{4}\.ply)"),
        png(R"(renders/palmar_\d{4}\.png)");
    size_t frames = 0;
    for (const std::string& name : namesIn(dir)) {
        const std::string path = dir + "/" + name;
        if (fs::is_directory(path)) {
            EXPECT_TRUE(name == "meshes" || name == "renders") << "unexpected folder " << name;
            continue;
        }
        if (std::regex_match(name, vdb)) {
            ++frames;
            const openvdb::GridPtrVec grids = readVdbFile(path);
            ASSERT_EQ(grids.size(), 1u) << name;
            EXPECT_EQ(grids[0]->getName(), "bone") << name;
            EXPECT_GT(grids[0]->activeVoxelCount(), 1000u) << name;
        } else if (std::regex_match(name, ply)) {
            checkCompletePly(path);
        } else if (std::regex_match(name, png)) {
            const PngImage image = readPng(path);
            EXPECT_EQ(image.width, 64) << name;
            EXPECT_EQ(image.height, 96) << name;
        } else {
            ADD_FAILURE() << "left in the output folder: " << name
                          << " (a temporary or partial file)";
        }
    }
    *framesOut = frames;
}

pid_t spawnCli(const std::vector<std::string>& args, const std::string& logPath) {
    std::vector<std::string> argv = {test::cliPath()};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (std::string& a : argv)
        cargv.push_back(a.data());
    cargv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, logPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, cargv[0], &actions, nullptr, cargv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    return rc == 0 ? pid : -1;
}

} // namespace

TEST(AtomicWrite, TheFileBeingWrittenHasNoNameUntilItIsComplete) {
    const std::string dir = test::scratchDir("atomic_unnamed");
    const std::string path = dir + "/out.txt";
    writeTextFileAtomically(path, "old");
    writeFileAtomically(path, [&](const std::string& tmp) {
        std::ofstream(tmp) << "new, half written";
        // While the new content is being written, the folder shows only the previous file.
        EXPECT_EQ(namesIn(dir), std::set<std::string>{"out.txt"});
        EXPECT_EQ(test::slurp(path), "old");
        // A nested atomic write into the temporary writes it directly (the .vdb UUID stamp).
        writeTextFileAtomically(tmp, "new");
    });
    EXPECT_EQ(test::slurp(path), "new");
    EXPECT_EQ(namesIn(dir), std::set<std::string>{"out.txt"});
    // A new file appears only complete.
    writeFileAtomically(dir + "/sub/fresh.txt", [&](const std::string& tmp) {
        std::ofstream(tmp) << "fresh";
        EXPECT_FALSE(fs::exists(dir + "/sub/fresh.txt"));
    });
    EXPECT_EQ(test::slurp(dir + "/sub/fresh.txt"), "fresh");
    EXPECT_EQ(namesIn(dir), (std::set<std::string>{"out.txt", "sub", "sub/fresh.txt"}));
}

TEST(Faults, AnimateKilledMidSequenceLeavesOnlyCompleteFiles) {
    const std::string dir = test::scratchDir("faults_kill");
    const std::string anim = dir + "/wave.json";
    std::ofstream(anim) << R"({"interpolation": "linear", "keyframes": [
        {"frame": 1, "pose": {}}, {"frame": 6, "pose": {"2proxph": {"abd": 15}}},
        {"frame": 12, "pose": {"2proxph": {"abd": -10}}}]})";
    const std::string out = dir + "/seq";
    const std::vector<std::string> args = {"animate",     "--rig",     test::builtinRigFile(),
                                           "--animation", anim,        "--voxel",
                                           "1.5",         "--out-dir", out,
                                           "--meshes",    "--renders", "palmar",
                                           "--width",     "64",        "--height",
                                           "96"};
    // Kill at different moments after the first frame is on disk, so that some kills land in
    // the middle of writing a .vdb, a mesh or a render.
    size_t kills = 0;
    for (int delayMs : {0, 37, 113, 251}) {
        fs::remove_all(out);
        const pid_t pid = spawnCli(args, dir + "/log.txt");
        ASSERT_GT(pid, 0);
        const auto start = std::chrono::steady_clock::now();
        bool exited = false;
        int status = 0;
        while (!fs::exists(out + "/hand_0001.vdb")) {
            if (waitpid(pid, &status, WNOHANG) == pid) {
                exited = true;
                break;
            }
            ASSERT_LT(std::chrono::steady_clock::now() - start, std::chrono::minutes(5))
                << test::slurp(dir + "/log.txt");
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        ASSERT_FALSE(exited) << "animate ended before it could be killed: "
                             << test::slurp(dir + "/log.txt");
        std::this_thread::sleep_for(std::chrono::milliseconds(delayMs));
        ASSERT_EQ(kill(pid, SIGKILL), 0);
        ASSERT_EQ(waitpid(pid, &status, 0), pid);
        if (WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) ++kills;
        size_t frames = 0;
        checkEveryFileIsComplete(out, &frames);
        EXPECT_GE(frames, 1u) << "delay " << delayMs;
        EXPECT_LT(frames, 12u) << "delay " << delayMs << ": the run was not cut short";
    }
    EXPECT_GE(kills, 3u) << "most runs must really have been killed";
    // A rerun into the same folder finishes the sequence (every frame complete).
    const int rc =
        std::system((test::cliPath() + " animate --rig " + test::builtinRigFile() +
                     " --animation " + anim + " --voxel 1.5 --out-dir " + out + " --frames 11-12 " +
                     "--meshes --renders palmar --width 64 --height 96 >/dev/null 2>&1")
                        .c_str());
    ASSERT_EQ(rc, 0);
    size_t frames = 0;
    checkEveryFileIsComplete(out, &frames);
    EXPECT_GE(frames, 3u);
}

TEST(Determinism, MeshFilesAreByteIdenticalWithOneAndTwoThreads) {
    const Rig rig = readRigFile(test::builtinRigFile());
    const Animation a =
        animationFromJson(rig, nlohmann::json::parse(R"({"keyframes": [{"frame": 1, "pose": {}},
            {"frame": 2, "pose": {"2proxph": {"flex": 30, "abd": 10}, "wrist": {"flex": 15}}}]})"),
                          "bend.json");
    AnimateOptions options;
    options.voxelSizeMm = 1.5;
    options.frames = FrameSpan{2, 2};
    options.meshes = true;
    const AnimationPlan plan = planAnimation(rig, a, options);
    std::string dirs[2];
    std::string objs[2];
    for (int threads : {1, 2}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        const std::string dir = test::scratchDir("determinism_meshes" + std::to_string(threads));
        dirs[threads - 1] = dir;
        animate(rig, a, plan, dir, options);
        // The OBJ writer too (handvdb mesh --format obj): the same frame sampled and meshed.
        FrameOptions frameOptions;
        frameOptions.voxelSizeMm = 1.5;
        const FrameResult frame = sampleFrame(rig, plan.poses[0], frameOptions);
        std::vector<OrganMesh> organs;
        for (const auto& g : frame.grids)
            organs.push_back(OrganMesh{
                g->getName(), marchingTetrahedra(*openvdb::gridPtrCast<openvdb::FloatGrid>(g))});
        writeSceneObj(organs, dir + "/scene.obj");
        objs[threads - 1] =
            test::slurp(dir + "/scene.obj") + test::slurp(mtlPathFor(dir + "/scene.obj"));
    }
    const std::set<std::string> names = namesIn(dirs[0]);
    EXPECT_EQ(names, namesIn(dirs[1]));
    ASSERT_TRUE(names.count("meshes/bone_0002.ply"));
    for (const std::string& name : names) {
        if (fs::is_directory(dirs[0] + "/" + name)) continue;
        const std::string one = test::slurp(dirs[0] + "/" + name),
                          two = test::slurp(dirs[1] + "/" + name);
        if (name.find(".mtl") == std::string::npos) {
            ASSERT_GT(one.size(), 1000u) << name;
        }
        EXPECT_TRUE(one == two) << name << " differs between 1 and 2 threads";
    }
    ASSERT_GT(objs[0].size(), 10000u);
    EXPECT_TRUE(objs[0] == objs[1]) << "scene.obj differs between 1 and 2 threads";
}

} // namespace handvdb

#pragma once
// Shared helpers for the tests: where the real data is, temporary folders, files, the CLI.
#include "io/RigFile.h"
#include "skeleton/DefaultHand.h"
#include "skeleton/Rig.h"

#include <gtest/gtest.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace handvdb::test {

/// MyoHand folder from HANDVDB_DATA or ../shared/data/myohand; empty when it is absent.
inline std::string myohandDir() {
    const char* env = std::getenv("HANDVDB_DATA");
    std::string dir = env ? env : HANDVDB_DEFAULT_DATA_DIR;
    return std::filesystem::exists(dir + "/bones.obj") ? dir : std::string();
}

#define HANDVDB_REQUIRE_MYOHAND(dirVar)                                                            \
    const std::string dirVar = ::handvdb::test::myohandDir();                                      \
    if (dirVar.empty())                                                                            \
    GTEST_SKIP() << "MyoHand data not found (set HANDVDB_DATA or provide ../shared/data/myohand)"

// The MyoHand skin tests take 5-10 minutes each under ASan (its skin rig's region fits and 1 mm
// frames); the sanitized suite runs the built-in hand's skin tests, which go through the same code.
#define HANDVDB_SKIP_MYOHAND_SKIN_UNDER_SANITIZERS()                                               \
    if (::handvdb::test::sanitizedRun())                                                           \
    GTEST_SKIP() << "MyoHand skin: Release suite only (built-in hand's skin tests cover the code)"

/// The process's folder for test files, TMPDIR/handvdb_test_PID (ctest runs tests in parallel
/// processes that may ask for the same scratch name). It is removed when the process exits
/// normally, so that repeated runs leave nothing in the temp dir; HANDVDB_KEEP_TEST_FILES=1 keeps
/// it for a look.
inline const std::filesystem::path& scratchRoot() {
    struct Root {
        std::filesystem::path path =
            std::filesystem::temp_directory_path() / ("handvdb_test_" + std::to_string(::getpid()));
        ~Root() {
            const char* keep = std::getenv("HANDVDB_KEEP_TEST_FILES");
            if (keep && *keep && std::string(keep) != "0") return;
            std::error_code ignored; // nothing to report from a destructor at exit
            std::filesystem::remove_all(path, ignored);
        }
    };
    static const Root root;
    return root.path;
}

/// A fresh empty folder scratchRoot()/NAME, removed and re-created.
inline std::string scratchDir(const std::string& name) {
    const auto dir = scratchRoot() / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

/// True when the suite runs under AddressSanitizer + UBSan (`make test-asan` sets
/// HANDVDB_SANITIZED=1): the heaviest tests then sample coarser voxels, keeping every check
/// (docs/errors.md, "Sanitizers"). Use sanitizedVoxel(fine, coarse) for the voxel size.
inline bool sanitizedRun() {
    const char* env = std::getenv("HANDVDB_SANITIZED");
    return env && *env && std::string(env) != "0";
}
inline double sanitizedVoxel(double voxelMm, double sanitizedVoxelMm) {
    return sanitizedRun() ? sanitizedVoxelMm : voxelMm;
}

inline std::string sourceDir() {
    return HANDVDB_SOURCE_DIR;
}
inline std::string cliPath() {
    return HANDVDB_CLI;
}

/// The file's bytes; empty when it cannot be read.
inline std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Writes TEXT as the whole file (bytes as given).
inline void writeText(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

/// Number of '\n' in S.
inline size_t lineCount(const std::string& s) {
    return size_t(std::count(s.begin(), s.end(), '\n'));
}

/// Runs `handvdb ARGS` through the shell with stdout and stderr redirected to the two files
/// (`/dev/null` to drop one); returns the exit code, -1 when it did not exit normally.
inline int runCli(const std::string& args, const std::string& outFile, const std::string& errFile) {
    const int rc = std::system((cliPath() + " " + args + " >" + outFile + " 2>" + errFile).c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

struct CliResult {
    int exitCode = -1;
    std::string out, err;
};

/// Runs `handvdb ARGS` and returns its exit code, stdout and stderr (kept in DIR/cli_out.txt and
/// DIR/cli_err.txt).
inline CliResult runCliCaptured(const std::string& args, const std::string& dir) {
    CliResult r;
    r.exitCode = runCli(args, dir + "/cli_out.txt", dir + "/cli_err.txt");
    r.out = slurp(dir + "/cli_out.txt");
    r.err = slurp(dir + "/cli_err.txt");
    return r;
}

/// rig.json of the built-in hand (bones only, as `handvdb prepare` writes it), written once per
/// process.
inline std::string builtinRigFile() {
    static const std::string path = [] {
        const std::string dir = scratchDir("builtin_rig");
        Rig rig = buildRig(buildDefaultHandSkeleton());
        rig.source = "builtin";
        writeRigFile(rig, dir + "/rig.json");
        return dir + "/rig.json";
    }();
    return path;
}

/// Voxels where two grids differ: value (by more than toleranceMm), or active state, over every
/// value of a (voxels and tiles), plus 1 when their active voxel counts differ. 0: the same
/// voxel for voxel.
inline size_t differingValues(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b,
                              float toleranceMm = 0.0f) {
    size_t differ = a.activeVoxelCount() != b.activeVoxelCount();
    auto bAcc = b.getConstAccessor();
    for (auto it = a.cbeginValueAll(); it; ++it)
        differ += std::abs(bAcc.getValue(it.getCoord()) - *it) > toleranceMm ||
                  bAcc.isValueOn(it.getCoord()) != it.isValueOn();
    return differ;
}

} // namespace handvdb::test

#pragma once
// Shared helpers for the tests: where the real data is, and temporary folders.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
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

/// A fresh empty folder under the temp dir, removed and re-created. The process id is part of
/// the name because ctest runs tests in parallel processes that may ask for the same name.
inline std::string scratchDir(const std::string& name) {
    auto dir = std::filesystem::temp_directory_path() /
               ("handvdb_test_" + name + "_" + std::to_string(::getpid()));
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

inline std::string sourceDir() { return HANDVDB_SOURCE_DIR; }
inline std::string cliPath() { return HANDVDB_CLI; }

} // namespace handvdb::test

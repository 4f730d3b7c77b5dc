#pragma once
/// @file FuzzUtil.h
/// @brief Shared pieces of the libFuzzer targets (tests/fuzz/fuzz_*.cpp). The readers take file
/// paths, so each input is written to a per-process scratch file first. A reader may reject any
/// input with handvdb::Error (one line naming the file); any other exception, a crash or a
/// sanitizer report is a bug, and the target aborts so that libFuzzer records the input.

#include "core/Error.h"
#include "skeleton/Rig.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace handvdb::fuzz {

/// @brief Writes the input to $TMPDIR/handvdb_fuzz_PID.EXT and returns the path.
inline std::string writeInput(const uint8_t* data, size_t size, const std::string& extension) {
    static const std::string path = (std::filesystem::temp_directory_path() /
                                     ("handvdb_fuzz_" + std::to_string(::getpid()) + extension))
                                        .string();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    out.close();
    if (!out) {
        std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
        std::abort();
    }
    return path;
}

/// @brief Runs read(); handvdb::Error is an accepted rejection, but its message must be one line
/// that names the file. Anything else thrown aborts.
template <class Read> void expectCleanRejection(const std::string& path, Read&& read) {
    try {
        read();
    } catch (const Error& e) {
        const std::string what = e.what();
        if (what.find('\n') != std::string::npos || what.rfind(path, 0) != 0) {
            std::fprintf(stderr, "fuzz: error message is not one line starting with the file: %s\n",
                         what.c_str());
            std::abort();
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz: %s threw a non-handvdb exception: %s\n", path.c_str(),
                     e.what());
        std::abort();
    }
}

/// @brief A small rig with the built-in hand's names for the index finger and the wrist, enough
/// for the pose and animation readers (they only look at names and joints).
inline Rig smallRig() {
    Rig rig;
    rig.hand.handedness = "right";
    const char* names[] = {"radius", "lunate", "2mc", "2proxph", "2midph", "2distph"};
    const char* joints[] = {"", "wrist", "", "2proxph", "2midph", "2distph"};
    for (int i = 0; i < 6; ++i) {
        RigBone b;
        b.name = names[i];
        b.joint = joints[i];
        b.parent = i - 1;
        rig.bones.push_back(b);
    }
    rig.root = 0;
    return rig;
}

} // namespace handvdb::fuzz

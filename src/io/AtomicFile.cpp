#include "io/AtomicFile.h"

#include "core/Error.h"

#include <atomic>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace handvdb {

namespace fs = std::filesystem;

void writeFileAtomically(const std::string& finalPath,
                         const std::function<void(const std::string& tmpPath)>& write) {
    static std::atomic<unsigned> counter{0};
    const fs::path target(finalPath);
    if (target.has_parent_path()) {
        std::error_code ec;
        fs::create_directories(target.parent_path(), ec);
        if (ec) throw Error(finalPath + ": cannot create folder: " + ec.message());
    }
    // Hidden temporary in the same folder so that rename() is atomic (same file system).
    const fs::path tmp = target.parent_path() /
                         ("." + target.filename().string() + ".tmp" + std::to_string(getpid()) +
                          "_" + std::to_string(counter++));
    try {
        write(tmp.string());
        std::error_code ec;
        fs::rename(tmp, target, ec);
        if (ec) throw Error(finalPath + ": cannot move the finished file into place: " + ec.message());
    } catch (...) {
        std::error_code ignored;
        fs::remove(tmp, ignored);
        throw;
    }
}

void writeTextFileAtomically(const std::string& finalPath, const std::string& content) {
    writeFileAtomically(finalPath, [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary);
        if (!out) throw Error(finalPath + ": cannot open for writing");
        out << content;
        out.close();
        if (!out) throw Error(finalPath + ": write failed (disk full?)");
    });
}

} // namespace handvdb

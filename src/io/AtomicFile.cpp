#include "io/AtomicFile.h"

#include "core/Error.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace handvdb {

namespace fs = std::filesystem;

namespace {

const char* const kOpenFilePrefix = "/proc/self/fd/";

/// A hidden name next to the target, unique per process and call.
fs::path hiddenTemporary(const fs::path& target) {
    static std::atomic<unsigned> counter{0};
    return target.parent_path() / ("." + target.filename().string() + ".tmp" +
                                   std::to_string(getpid()) + "_" + std::to_string(counter++));
}

/// Closes a file descriptor when it goes out of scope.
struct FdCloser {
    int fd;
    ~FdCloser() {
        if (fd >= 0) ::close(fd);
    }
};

void renameIntoPlace(const fs::path& from, const fs::path& target, const std::string& finalPath) {
    std::error_code ec;
    fs::rename(from, target, ec);
    if (ec) {
        std::error_code ignored;
        fs::remove(from, ignored);
        throw Error(finalPath + ": cannot move the finished file into place: " + ec.message());
    }
}

/// Writes through an unnamed O_TMPFILE inode; false when the file system cannot make one.
bool writeUnnamed(const fs::path& target, const std::string& finalPath,
                  const std::function<void(const std::string&)>& write) {
#ifdef O_TMPFILE
    const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
    const int fd = ::open(folder.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
    if (fd < 0) return false;
    FdCloser closer{fd};
    const std::string procPath = kOpenFilePrefix + std::to_string(fd);
    struct stat st;
    if (::stat(procPath.c_str(), &st) != 0) return false; // no /proc: use a named temporary
    write(procPath); // on an exception the unnamed file vanishes with its descriptor
    // Give it its name: directly when the target is new, else a hidden name renamed over it.
    if (::linkat(AT_FDCWD, procPath.c_str(), AT_FDCWD, target.c_str(), AT_SYMLINK_FOLLOW) == 0)
        return true;
    if (errno != EEXIST)
        throw Error(finalPath + ": cannot name the finished file: " + std::strerror(errno));
    const fs::path hidden = hiddenTemporary(target);
    if (::linkat(AT_FDCWD, procPath.c_str(), AT_FDCWD, hidden.c_str(), AT_SYMLINK_FOLLOW) != 0)
        throw Error(finalPath + ": cannot name the finished file: " + std::strerror(errno));
    renameIntoPlace(hidden, target, finalPath);
    return true;
#else
    (void)target, (void)finalPath, (void)write;
    return false;
#endif
}

} // namespace

void writeFileAtomically(const std::string& finalPath,
                         const std::function<void(const std::string& tmpPath)>& write) {
    if (finalPath.rfind(kOpenFilePrefix, 0) == 0) {
        write(finalPath); // already the temporary of an enclosing atomic write
        return;
    }
    const fs::path target(finalPath);
    if (target.has_parent_path()) {
        std::error_code ec;
        fs::create_directories(target.parent_path(), ec);
        if (ec) throw Error(finalPath + ": cannot create folder: " + ec.message());
    }
    if (writeUnnamed(target, finalPath, write)) return;
    // Hidden temporary in the same folder so that rename() is atomic (same file system).
    const fs::path tmp = hiddenTemporary(target);
    try {
        write(tmp.string());
    } catch (...) {
        std::error_code ignored;
        fs::remove(tmp, ignored);
        throw;
    }
    renameIntoPlace(tmp, target, finalPath);
}

void writeTextFileAtomically(const std::string& finalPath, const std::string& content) {
    writeFileAtomically(finalPath, [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw Error(finalPath + ": cannot open for writing");
        out << content;
        out.close();
        if (!out) throw Error(finalPath + ": write failed (disk full?)");
    });
}

} // namespace handvdb

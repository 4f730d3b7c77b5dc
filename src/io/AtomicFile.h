#pragma once
/// @file AtomicFile.h
/// @brief Atomic output: every file handvdb writes is produced under no name or a temporary name
/// in the same folder and given its final name only when complete, so a run killed at any moment
/// leaves either the previous file or the complete new one, never a partial file
/// (docs/errors.md, "Atomic outputs").

#include <functional>
#include <string>

namespace handvdb {

/// @brief Calls write(tmpPath) to produce the file, then gives it the name finalPath in one step.
/// Where the file system allows (Linux O_TMPFILE: ext4, xfs, btrfs, tmpfs), the file being written
/// has no name at all (tmpPath is /proc/self/fd/N), so a killed run leaves nothing behind; the
/// finished file is linked in under finalPath, or, when finalPath exists, under a hidden temporary
/// name that is at once renamed over it. Elsewhere tmpPath is a hidden temporary
/// ".NAME.tmpPID_K" next to finalPath, renamed into place when complete (a killed run may leave
/// such a hidden file, never a partial finalPath). On any exception the temporary is removed and
/// the exception propagates; finalPath keeps its previous content. Creates missing parent folders.
/// A finalPath that is itself an open temporary (/proc/self/fd/N, a nested atomic write) is
/// written directly.
void writeFileAtomically(const std::string& finalPath,
                         const std::function<void(const std::string& tmpPath)>& write);

/// @brief Writes a whole string to a file atomically.
void writeTextFileAtomically(const std::string& finalPath, const std::string& content);

} // namespace handvdb

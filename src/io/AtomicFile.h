#pragma once
/// @file AtomicFile.h
/// @brief Atomic output: every file handvdb writes goes to a temporary name in the same folder and
/// is renamed into place only when complete, so a killed run never leaves a partial file.

#include <functional>
#include <string>

namespace handvdb {

/// @brief Calls write(tmpPath) to produce the file at a temporary path next to finalPath, then
/// renames it to finalPath. On any exception the temporary file is removed and the exception
/// propagates; finalPath keeps its previous content. Creates missing parent folders.
void writeFileAtomically(const std::string& finalPath,
                         const std::function<void(const std::string& tmpPath)>& write);

/// @brief Writes a whole string to a file atomically.
void writeTextFileAtomically(const std::string& finalPath, const std::string& content);

} // namespace handvdb

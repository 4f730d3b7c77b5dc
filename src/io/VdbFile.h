#pragma once
/// @file VdbFile.h
/// @brief .vdb files: writing level sets with handvdb's metadata (Blosc compressed, atomic), and
/// reading them back with one-line errors.

#include <openvdb/openvdb.h>

#include <map>
#include <string>
#include <vector>

namespace handvdb {

/// @brief File-level metadata handvdb writes: creator "handvdb VERSION", units "mm", plus the
/// given string entries (e.g. "pose" as JSON, "voxel_size_mm").
struct VdbMetadata {
    std::map<std::string, std::string> strings;
    std::map<std::string, double> numbers;
};

/// @brief Writes the grids to path atomically, Blosc-compressed; optionally as half floats.
void writeVdbFile(const openvdb::GridPtrVec& grids, const VdbMetadata& metadata,
                  const std::string& path, bool halfFloat = false);

/// @brief Checks, before OpenVDB reads it, that the file is a .vdb whose header, metadata and
/// grid table lie within the file and whose every grid ends within it: truncated or cut files
/// (which OpenVDB may take minutes to reject, or read as a file without grids) give one line,
/// "PATH: truncated or corrupt .vdb file (...)". Files without grid offsets are left to OpenVDB.
void checkVdbFile(const std::string& path);

/// @brief All grids of a .vdb file (checkVdbFile first). Missing or corrupt files give "PATH: ..."
/// as handvdb::Error.
openvdb::GridPtrVec readVdbFile(const std::string& path, VdbMetadata* metadataOut = nullptr);

/// @brief The named float grid of a file; the error lists the grids present when absent.
openvdb::FloatGrid::Ptr readFloatGrid(const std::string& path, const std::string& gridName);

} // namespace handvdb

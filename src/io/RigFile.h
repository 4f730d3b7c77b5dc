#pragma once
/// @file RigFile.h
/// @brief rig.json: the rig with every bone's parent, rotation centres, rest frame and HRBF
/// coefficients, so that `sample` and later steps never refit. Schema: docs/rig-format.md.

#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>

#include <string>

namespace handvdb {

nlohmann::json rigToJson(const Rig& rig);
/// @brief Parses a rig document; `file` names it in error messages.
Rig rigFromJson(const nlohmann::json& doc, const std::string& file);

/// @brief Writes rig.json atomically.
void writeRigFile(const Rig& rig, const std::string& path);
/// @brief Reads rig.json; malformed content gives one line naming the key.
Rig readRigFile(const std::string& path);

} // namespace handvdb

#pragma once
/// @file SkinLayoutJson.h
/// @brief The skin's regions and control points as stored in rig.json under "skin"
/// (docs/rig-format.md): bones by name, control points in their bone's frame (mm).

#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>

#include <string>

namespace handvdb {

nlohmann::json skinLayoutToJson(const SkinLayout& skin, const Rig& rig);
/// @brief Reads the "skin" object of rig.json against rig's bones; errors (handvdb::Error, one
/// line) name `file` and the key.
SkinLayout skinLayoutFromJson(const nlohmann::json& doc, const Rig& rig, const std::string& file);

} // namespace handvdb

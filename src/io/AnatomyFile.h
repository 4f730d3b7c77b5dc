#pragma once
/// @file AnatomyFile.h
/// @brief Anatomy files (tendons, muscles and wrap objects; schema in docs/anatomy-format.md) and
/// the bound anatomy stored in rig.json.
///
/// An anatomy file gives positions in world mm at the rest pose (the skeleton file's frame) with
/// bone names; rig.json stores the same in each bone's frame ("pos_bone_mm"), with rest lengths.

#include "skeleton/Anatomy.h"
#include "skeleton/Rig.h"

#include <nlohmann/json.hpp>

#include <string>

namespace handvdb {

nlohmann::json anatomyDescriptionToJson(const AnatomyDescription& anatomy);
/// @brief Parses an anatomy document; errors (handvdb::Error, one line) name `file` and the key.
AnatomyDescription anatomyDescriptionFromJson(const nlohmann::json& doc, const std::string& file);
AnatomyDescription readAnatomyFile(const std::string& path);
/// @brief Writes an anatomy file atomically.
void writeAnatomyFile(const AnatomyDescription& anatomy, const std::string& path);

/// @brief The rig's anatomy as stored in rig.json (bone frames, bone names, rest lengths).
nlohmann::json boundAnatomyToJson(const Anatomy& anatomy, const Rig& rig);
/// @brief Reads the "anatomy" object of rig.json against rig's bones.
Anatomy boundAnatomyFromJson(const nlohmann::json& doc, const Rig& rig, const std::string& file);

} // namespace handvdb

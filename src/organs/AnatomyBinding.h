#pragma once
/// @file AnatomyBinding.h
/// @brief From an anatomy as a user writes it (world rest-pose positions, bone names) to the one
/// the rig stores (bone indices, positions in bone frames, rest lengths), and back.

#include "organs/CurvePath.h"
#include "skeleton/Rig.h"

#include <string>

namespace handvdb {

/// @brief Checks description (unique names, at least two control points per curve, no wrap
/// first or last, positive radii, a muscle profile over t in [0, 1], known wraps and bones) and
/// binds it to rig: bone names become indices, world rest positions (mm) become bone-frame
/// positions, and every curve's rest length is measured on its rest-pose path (wrapped and pushed
/// out of the bones with `options`). Problems are a handvdb::Error prefixed with `file`.
Anatomy bindAnatomy(const AnatomyDescription& description, const Rig& rig, const std::string& file,
                    const CurvePathOptions& options = {});

/// @brief The bound anatomy back in world rest-pose coordinates and bone names.
AnatomyDescription describeAnatomy(const Anatomy& anatomy, const Rig& rig);

} // namespace handvdb

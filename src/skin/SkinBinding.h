#pragma once
/// @file SkinBinding.h
/// @brief Initialisation of the skin (paper 3.3): control points on the surface of the internal
/// structure in the rest pose, each fixed to its nearest bone and owned by a region.

#include "field/Field.h"
#include "skeleton/Rig.h"
#include "skin/InternalField.h"

#include <memory>

namespace handvdb {

struct SkinBindOptions {
    /// Voxel size (mm) at which the rest pose's internal structure is sampled and meshed to find
    /// points on its surface.
    double surfaceVoxelMm = 1.0;
    /// Least soft tissue over any organ (mm), see SkinLayout::minThicknessMm.
    double minThicknessMm = 1.0;
};

/// @brief Places the skin's control points for rig (whose bones and anatomy are bound):
/// restInternal and restBones are the rest pose's internal structure and bone organ (world mm).
/// Points are spread at least skinPointSpacingMm apart in each region; points the rest pose
/// hides (folds and gaps narrower than twice the thickness, other than between digits) are left
/// out. Deterministic. Throws handvdb::Error when the internal structure has no surface.
SkinLayout bindSkin(const Rig& rig, std::shared_ptr<const InternalField> restInternal,
                    const OrganField& restBones, const SkinBindOptions& options = {});

} // namespace handvdb

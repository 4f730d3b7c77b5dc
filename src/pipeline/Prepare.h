#pragma once
/// @file Prepare.h
/// @brief The pre-processing step (paper section 2): a skeleton mesh and an anatomy in, a rig with
/// its tendons, muscles and skin out (what `handvdb prepare` writes to rig.json).

#include "skeleton/Anatomy.h"
#include "skeleton/Rig.h"

#include <string>

namespace handvdb {

struct PrepareOptions {
    /// OBJ with one group per bone, a folder of per-bone STL files, or "builtin".
    std::string skeleton = "builtin";
    /// "builtin" (our anatomy placed on the rig's bones), "none", or an anatomy JSON file
    /// (docs/anatomy-format.md).
    std::string anatomy = "builtin";
    /// A MyoHand tendons.json to import instead of `anatomy` (empty: unused).
    std::string myohandTendons;
    /// With myohandTendons: give the extrinsic muscles bellies in the forearm (readMyoHandTendons).
    bool myohandForearmBellies = false;
    /// "builtin" (skin regions and control points placed over the bones and the anatomy,
    /// docs/skin.md) or "none" (the default while the skin's known limits stand, docs/skin.md).
    std::string skin = "none";
    RigOptions rig;
};

struct PreparedRig {
    Rig rig;                    ///< with rig.anatomy and rig.skin bound
    AnatomyDescription anatomy; ///< the anatomy as given (world rest pose)
    /// What the result lacks that the user may not expect, one line each (the CLI prints them).
    std::vector<std::string> warnings;
};

/// @brief Reads the skeleton, rigs it, reads or builds the anatomy and binds it to the rig, then
/// places the skin's control points over the rest pose.
/// Errors are handvdb::Error naming the file and what is wrong.
PreparedRig prepareRig(const PrepareOptions& options);

} // namespace handvdb

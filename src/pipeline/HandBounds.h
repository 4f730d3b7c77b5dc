#pragma once
/// @file HandBounds.h
/// @brief The box a picture of the hand is framed on. A skeleton may carry the whole forearm
/// (MyoHand: radius and ulna up to the elbow, twice the hand's length), which would shrink the
/// hand to a corner of the image; framing on the hand keeps the wrist and only the forearm's
/// distal end in view. World mm.

#include "core/Types.h"
#include "skeleton/Rig.h"

#include <string>
#include <vector>

namespace handvdb {

/// @brief Bounds of the posed bone surfaces (HRBF centres moved by worldFromBone, mm).
/// frame "all": every bone. frame "hand": the carpals, metacarpals and phalanges plus the part of
/// the forearm bones within forearmMm of the wrist (measured along rig.hand.distal from the
/// hand bones' most proximal point). Any other frame name is a handvdb::Error.
Aabb handViewBounds(const Rig& rig, const std::vector<Rigid>& worldFromBone,
                    const std::string& frame = "hand", double forearmMm = 30.0);

} // namespace handvdb

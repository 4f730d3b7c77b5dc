#pragma once
/// @file DefaultAnatomy.h
/// @brief Our own built-in tendons and muscles, placed on any rigged hand from its bones' shapes
/// and frames (docs/default-anatomy.md lists every path, size and source): per finger the deep and
/// superficial flexors through the annular pulleys A1-A5 and the extensor; for the thumb the long
/// flexor through its pulleys, the long and short extensors and the long abductor; lumbricals,
/// dorsal and palmar interossei, the thenar and hypothenar muscles.

#include "skeleton/Anatomy.h"
#include "skeleton/Rig.h"

namespace handvdb {

/// @brief The built-in anatomy for rig (world rest-pose positions, mm, ready for bindAnatomy).
/// Control points are put on the bone surfaces found by marching each bone's HRBF outward from its
/// axis, palmar (+y), dorsal (-y) or to the sides (+-z) of the bone frame, at fractions of the
/// bone's length, then offset by the structure's radius plus a small gap. Throws handvdb::Error
/// when the rig lacks a ray (metacarpal and phalanges of a digit) or the carpals the paths need.
AnatomyDescription buildDefaultAnatomy(const Rig& rig);

/// @brief How far (mm, along the hand's distal axis) the rig's forearm bones reach proximal of
/// where buildDefaultAnatomy starts the extrinsic tendons (5 mm short of the forearm's end, at
/// most 80 mm proximal to the capitate's centre): the part of the forearm the built-in anatomy
/// leaves without tendons or muscles. 5 mm for the built-in hand's short forearm, most of a
/// scanned one (203 mm of MyoHand's 266 mm ulna). Throws like buildDefaultAnatomy.
double defaultAnatomyBareForearmMm(const Rig& rig);

} // namespace handvdb

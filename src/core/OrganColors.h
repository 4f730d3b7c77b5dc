#pragma once
/// @file OrganColors.h
/// @brief Display colour of each organ, as in the paper: bone white (ivory), tendon yellow,
/// muscle red, skin a skin tone; anything else grey.

#include <cstdint>
#include <string>

namespace handvdb {

/// @brief An 8-bit sRGB colour.
struct Rgb {
    uint8_t r = 0, g = 0, b = 0;
};

inline bool operator==(const Rgb& a, const Rgb& b) {
    return a.r == b.r && a.g == b.g && a.b == b.b;
}
inline bool operator!=(const Rgb& a, const Rgb& b) {
    return !(a == b);
}

/// @brief Colour of an organ by its organ or grid name: `bone`, `tendon`, `muscle`, `skin`
/// (case-insensitive; a plural `s` or a suffix after `_`, `-`, `.` or a digit is accepted, so
/// `Bones` and `tendon_fdp2` match). Any other name gives neutral grey.
Rgb organColor(const std::string& organName);

} // namespace handvdb

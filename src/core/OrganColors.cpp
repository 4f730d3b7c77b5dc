#include "core/OrganColors.h"

#include <cctype>

namespace handvdb {

namespace {

/// True when `name` is `organ`, optionally followed by `s` and/or a separator-led suffix.
bool namesOrgan(const std::string& name, const std::string& organ) {
    if (name.size() < organ.size() || name.compare(0, organ.size(), organ) != 0) return false;
    size_t i = organ.size();
    if (i < name.size() && name[i] == 's') ++i;
    if (i == name.size()) return true;
    const char c = name[i];
    return c == '_' || c == '-' || c == '.' || std::isdigit(static_cast<unsigned char>(c));
}

} // namespace

Rgb organColor(const std::string& organName) {
    std::string name;
    for (char c : organName)
        name += char(std::tolower(static_cast<unsigned char>(c)));
    if (namesOrgan(name, "bone")) return {236, 229, 206};  // ivory
    if (namesOrgan(name, "tendon")) return {232, 196, 58}; // yellow
    if (namesOrgan(name, "muscle")) return {186, 38, 38};  // red
    if (namesOrgan(name, "skin")) return {226, 178, 146};  // light skin tone
    return {128, 128, 128};
}

} // namespace handvdb

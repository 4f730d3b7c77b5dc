#include "pipeline/OrganFields.h"

#include "core/Error.h"
#include "organs/BoneField.h"

#include <algorithm>

namespace handvdb {

std::vector<std::pair<std::string, OrganField>> organFields(const Rig& rig, const Pose& pose,
                                                            double marginMm) {
    std::vector<std::pair<std::string, OrganField>> organs;
    const std::vector<Rigid> world = worldFromBone(rig, pose);
    organs.emplace_back("bone", boneField(rig, world, marginMm));
    // tendon, muscle and skin go here as they are built.
    return organs;
}

std::vector<std::pair<std::string, OrganField>>
selectOrgans(const std::vector<std::pair<std::string, OrganField>>& organs,
             const std::vector<std::string>& wanted, const std::string& command) {
    if (wanted.empty()) return organs;
    std::vector<std::pair<std::string, OrganField>> picked;
    for (const std::string& name : wanted) {
        auto it = std::find_if(organs.begin(), organs.end(),
                               [&](const auto& o) { return o.first == name; });
        if (it == organs.end()) {
            std::string available;
            for (const auto& o : organs) available += (available.empty() ? "" : ", ") + o.first;
            throw Error(command + ": unknown organ '" + name + "'; this rig has: " + available);
        }
        bool dup = false;
        for (const auto& p : picked) dup = dup || p.first == name;
        if (!dup) picked.push_back(*it);
    }
    return picked;
}

} // namespace handvdb

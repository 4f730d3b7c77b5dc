#include "pipeline/HandBounds.h"

#include "core/Error.h"

#include <limits>

namespace handvdb {

Aabb handViewBounds(const Rig& rig, const std::vector<Rigid>& worldFromBone,
                    const std::string& frame, double forearmMm) {
    if (frame != "hand" && frame != "all")
        throw Error("unknown frame '" + frame + "'; use hand or all");
    if (worldFromBone.size() != rig.bones.size())
        throw Error("handViewBounds: " + std::to_string(worldFromBone.size()) + " transforms for " +
                    std::to_string(rig.bones.size()) + " bones");
    Aabb box;
    Vec3 distal = rig.hand.distal;
    const bool haveAxis = distal.norm() > 0.5;
    if (haveAxis) distal.normalize();
    double proximalMost = std::numeric_limits<double>::infinity();
    bool anyHandBone = false;
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        if (frame == "hand" && rig.bones[i].kind == BoneKind::Forearm) continue;
        anyHandBone = true;
        for (const Vec3& c : rig.bones[i].hrbf.centres()) {
            const Vec3 p = worldFromBone[i] * c;
            box.expand(p);
            if (haveAxis) proximalMost = std::min(proximalMost, p.dot(distal));
        }
    }
    if (frame == "all") return box;
    if (!anyHandBone || !haveAxis) return handViewBounds(rig, worldFromBone, "all");
    // The forearm's end at the wrist, cut at a plane across the hand's axis.
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        if (rig.bones[i].kind != BoneKind::Forearm) continue;
        for (const Vec3& c : rig.bones[i].hrbf.centres()) {
            const Vec3 p = worldFromBone[i] * c;
            if (p.dot(distal) >= proximalMost - forearmMm) box.expand(p);
        }
    }
    return box;
}

} // namespace handvdb

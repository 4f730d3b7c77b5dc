#include "skeleton/Anatomy.h"

#include <algorithm>

namespace handvdb {

const char* curveKindName(CurveKind kind) {
    return kind == CurveKind::Tendon ? "tendon" : "muscle";
}

const char* wrapTypeName(WrapType type) {
    return type == WrapType::Sphere ? "sphere" : "cylinder";
}

std::vector<std::pair<double, double>> spindleProfile(double maxMm, double endMm) {
    return {{0.0, endMm}, {0.25, 0.85 * maxMm}, {0.5, maxMm}, {0.75, 0.85 * maxMm}, {1.0, endMm}};
}

double AnatomyCurve::radiusAt(double t) const {
    if (kind == CurveKind::Tendon || radiusProfile.empty()) return radiusMm;
    t = std::clamp(t, 0.0, 1.0);
    if (t <= radiusProfile.front().first) return radiusProfile.front().second;
    for (size_t i = 1; i < radiusProfile.size(); ++i) {
        const auto& [t1, r1] = radiusProfile[i];
        if (t <= t1) {
            const auto& [t0, r0] = radiusProfile[i - 1];
            const double s = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0;
            return r0 + s * (r1 - r0);
        }
    }
    return radiusProfile.back().second;
}

} // namespace handvdb

#include "io/MyoHandTendons.h"

#include "io/JsonUtil.h"
#include "organs/CurvePath.h"

#include <algorithm>
#include <cmath>

namespace handvdb {

namespace {

bool startsWith(const std::string& s, const char* prefix) {
    return s.rfind(prefix, 0) == 0;
}

constexpr double kPi = 3.14159265358979323846;

// The extrinsic muscles' bellies (docs/anatomy-format.md, "Forearm bellies"). The data has paths
// only; MoBL-ARMS's peak isometric forces (N, as myo_sim's myohand_assets.xml has them) give
// each belly's cross-section over a specific tension, and the junction with its tendon lies a
// fraction of the forearm's length proximal of the wrist.
struct ForearmBelly {
    const char* name;
    double peakForceN;
    double junctionAboveWrist; // fraction of the forearm's length
};
constexpr ForearmBelly kForearmBellies[] = {
    {"FDS2", 162.5, 1.0 / 3}, {"FDS3", 258.8, 1.0 / 3}, {"FDS4", 171.2, 1.0 / 3},
    {"FDS5", 75.3, 1.0 / 3},  {"FDP2", 197.3, 1.0 / 3}, {"FDP3", 212.4, 1.0 / 3},
    {"FDP4", 172.9, 1.0 / 3}, {"FDP5", 236.8, 1.0 / 3}, {"FPL", 201.0, 1.0 / 5},
    {"FCR", 407.9, 1.0 / 2},  {"FCU", 479.8, 1.0 / 6},  {"PL", 101.0, 1.0 / 2},
    {"ECRL", 337.3, 1.0 / 2}, {"ECRB", 252.2, 1.0 / 2}, {"ECU", 192.9, 1.0 / 4},
    {"EDC2", 48.8, 1.0 / 3},  {"EDC3", 94.4, 1.0 / 3},  {"EDC4", 109.2, 1.0 / 3},
    {"EDC5", 139.4, 1.0 / 3}, {"EDM", 72.4, 1.0 / 3},   {"EIP", 47.3, 1.0 / 8},
    {"APL", 116.7, 1.0 / 4},  {"EPB", 46.0, 1.0 / 4},   {"EPL", 88.3, 1.0 / 4},
};
// N per mm^2 (100 N/cm^2): a model choice; with it the forearm is still slimmer than an adult's
// (docs/anatomy-format.md, "Forearm bellies").
constexpr double kSpecificTensionNPerMm2 = 1.0;
// MyoHand's forearm in its frame (the radius body's): the elbow at y = 0, the wrist at y = -235
// (where the hand begins, the data's README).
constexpr double kElbowYMm = 0.0;
constexpr double kWristYMm = -235.0;

const ForearmBelly* forearmBelly(const std::string& name) {
    for (const ForearmBelly& b : kForearmBellies)
        if (name == b.name) return &b;
    return nullptr;
}

// The fraction of the path's length (its control points joined by straight lines) from its
// origin to where it first crosses the junction's level; 0 when it starts distal of it.
double bellyFractionOf(const AnatomyCurve& c, double junctionAboveWrist) {
    const double junctionY = kWristYMm + junctionAboveWrist * (kElbowYMm - kWristYMm);
    std::vector<Vec3> points;
    for (const PathElement& e : c.path)
        if (!e.isWrap) points.push_back(e.position);
    double total = 0, atJunction = -1;
    for (size_t i = 1; i < points.size(); ++i) {
        const Vec3 &a = points[i - 1], &b = points[i];
        const double len = (b - a).norm();
        if (atJunction < 0 && a.y() > junctionY && b.y() <= junctionY)
            atJunction = total + len * (a.y() - junctionY) / (a.y() - b.y());
        total += len;
    }
    return atJunction > 0 && total > 0 ? atJunction / total : 0.0;
}

// The model ends at the elbow: the humerus is not in bones.obj, and the forearm muscles' origins
// on it lie up to 41 mm past the forearm bones' proximal ends, where the skin wrapped them in a
// tongue (docs/anatomy-format.md, "MyoHand import"). A path that starts past the elbow's level
// starts instead where its rest path (the control points with the wraps' arcs between them, as
// poseCurve builds it) first crosses that level. The points and wraps before the crossing are
// dropped; the part of a wrap's arc after it becomes via points, fixed to the wrap's bone, so the
// path distal of the elbow stays as it was. Paths wholly past the elbow are left as they are.
void cutAtElbow(const std::vector<WrapObject>& wraps, AnatomyCurve& c) {
    auto past = [](const Vec3& p) { return p.y() > kElbowYMm; };
    size_t firstKept = 0; // the first control point at or distal of the elbow
    while (firstKept < c.path.size() &&
           (c.path[firstKept].isWrap || past(c.path[firstKept].position)))
        ++firstKept;
    if (firstKept == c.path.size() || firstKept == 0) return;
    size_t lastPast = firstKept - 1; // the last control point past the elbow
    while (c.path[lastPast].isWrap)
        if (lastPast-- == 0) return; // only wraps before it: starts at the elbow
    // The rest path from the last point past the elbow to the first one kept, each point with the
    // bone it moves with.
    std::vector<PathElement> guide{c.path[lastPast]};
    const PathElement& kept = c.path[firstKept];
    for (size_t k = lastPast + 1; k < firstKept; ++k) {
        const auto w = std::find_if(wraps.begin(), wraps.end(), [&](const WrapObject& o) {
            return o.name == c.path[k].wrapName;
        });
        if (w == wraps.end()) continue; // binding names the unknown wrap
        // poseCurve's arc step (twice its curve step) at the default options.
        const double arcStepMm = 2.0 * CurvePathOptions{}.stepMm;
        for (const Vec3& q : wrapPath(*w, guide.back().position, kept.position, arcStepMm)) {
            PathElement e;
            e.boneName = w->boneName;
            e.position = q;
            e.site = "on " + w->name;
            guide.push_back(e);
        }
    }
    guide.push_back(kept);
    size_t m = 1;
    while (past(guide[m].position))
        ++m;
    const Vec3& a = guide[m - 1].position;
    const Vec3& b = guide[m].position;
    std::vector<PathElement> path;
    if (b.y() < kElbowYMm) {
        PathElement start = guide[m]; // fixed to the bone of the point after the crossing
        start.position = a + (b - a) * ((a.y() - kElbowYMm) / (a.y() - b.y()));
        start.pulley.clear();
        start.site = "cut at the elbow";
        path.push_back(start);
    }
    path.insert(path.end(), guide.begin() + long(m), guide.end() - 1);
    path.insert(path.end(), c.path.begin() + long(firstKept), c.path.end());
    c.path = std::move(path);
}

// Radii (mm) by muscle; docs/anatomy-format.md gives the sources.
void setSize(AnatomyCurve& c, bool forearmBellies) {
    const std::string& n = c.name;
    auto spindle = [&](double maxMm, double endMm) {
        c.kind = CurveKind::Muscle;
        c.radiusProfile = spindleProfile(maxMm, endMm);
    };
    if (startsWith(n, "RI")) return spindle(4.0, 0.8);    // interossei (radial)
    if (startsWith(n, "UI_UB")) return spindle(3.5, 0.8); // interossei (ulnar) + ulnar band
    if (startsWith(n, "LU_RB")) return spindle(2.0, 0.7); // lumbricals + radial band
    if (startsWith(n, "OP")) return spindle(4.5, 1.5);    // opponens pollicis
    if (startsWith(n, "PT")) return spindle(7.0, 2.0);    // pronator teres
    if (startsWith(n, "PQ")) return spindle(5.0, 2.0);    // pronator quadratus
    c.kind = CurveKind::Tendon;
    if (const ForearmBelly* belly = forearmBellies ? forearmBelly(n) : nullptr)
        c.bellyRadiusMm = std::sqrt(belly->peakForceN / (kSpecificTensionNPerMm2 * kPi));
    if (startsWith(n, "FDS") || startsWith(n, "FDP") || startsWith(n, "FPL"))
        c.radiusMm = 1.5;
    else if (startsWith(n, "FCU") || startsWith(n, "ECU"))
        c.radiusMm = 2.0;
    else if (startsWith(n, "FCR") || startsWith(n, "ECR"))
        c.radiusMm = 1.8;
    else if (startsWith(n, "APL"))
        c.radiusMm = 1.3;
    else
        c.radiusMm = 1.0; // EDC, EIP, EDM, EPL, EPB, PL
}

} // namespace

AnatomyDescription readMyoHandTendons(const std::string& path, const std::string& humerusBone,
                                      bool forearmBellies) {
    const nlohmann::json doc = readJsonFile(path);
    const JsonCursor top(doc, path);
    AnatomyDescription out;
    out.source = top.has("source") ? top["source"].string() : path;
    auto boneName = [&](const JsonCursor& c) {
        const std::string b = c.string();
        return b == "humerus" ? humerusBone : b;
    };
    const JsonCursor wraps = top["wraps"];
    wraps.requireObject();
    for (auto it = wraps.json().begin(); it != wraps.json().end(); ++it) {
        const JsonCursor jw = wraps[it.key()];
        WrapObject w;
        w.name = it.key();
        w.boneName = boneName(jw["bone"]);
        const std::string type = jw["type"].string();
        const std::vector<double> size = jw["size_mm"].numbers();
        if (type == "sphere") {
            w.type = WrapType::Sphere;
            if (size.size() < 1) jw["size_mm"].fail("a sphere needs [radius]");
        } else if (type == "cylinder") {
            w.type = WrapType::Cylinder;
            if (size.size() < 2) jw["size_mm"].fail("a cylinder needs [radius, half_length]");
            w.halfLengthMm = size[1];
        } else {
            jw["type"].fail("unknown wrap type '" + type + "' (sphere, cylinder)");
        }
        w.radiusMm = size[0];
        if (!(w.radiusMm > 0)) jw["size_mm"][0].fail("radius must be > 0");
        if (w.type == WrapType::Cylinder && !(w.halfLengthMm > 0))
            jw["size_mm"][1].fail("half length must be > 0");
        w.center = jw["center_mm"].vec3();
        const std::vector<double> q = jw["quat_wxyz"].numbers();
        if (q.size() != 4) jw["quat_wxyz"].fail("expected [w, x, y, z]");
        const Eigen::Quaterniond rot(q[0], q[1], q[2], q[3]);
        if (!(rot.norm() > 1e-9)) jw["quat_wxyz"].fail("zero quaternion");
        w.axis = rot.normalized() * Vec3::UnitZ();
        out.wraps.push_back(w);
    }
    const JsonCursor tendons = top["tendons"];
    for (size_t i = 0; i < tendons.size(); ++i) {
        const JsonCursor jt = tendons[i];
        AnatomyCurve c;
        c.name = jt["name"].string();
        const std::string suffix = "_tendon";
        if (c.name.size() > suffix.size() && c.name.substr(c.name.size() - suffix.size()) == suffix)
            c.name.resize(c.name.size() - suffix.size());
        setSize(c, forearmBellies);
        const JsonCursor jp = jt["path"];
        for (size_t k = 0; k < jp.size(); ++k) {
            const JsonCursor je = jp[k];
            PathElement e;
            if (je.has("wrap")) {
                e.isWrap = true;
                e.wrapName = je["wrap"].string();
            } else {
                e.boneName = boneName(je["bone"]);
                e.position = je["pos_mm"].vec3();
                if (je.has("site")) e.site = je["site"].string();
            }
            c.path.push_back(e);
        }
        cutAtElbow(out.wraps, c);
        if (c.bellyRadiusMm > 0) {
            c.bellyFraction = bellyFractionOf(c, forearmBelly(c.name)->junctionAboveWrist);
            c.bellyRadiusMm = std::max(c.bellyRadiusMm, c.radiusMm);
            if (!(c.bellyFraction > 0.05 && c.bellyFraction < 0.95)) c.bellyRadiusMm = 0;
        }
        out.curves.push_back(c);
    }
    return out;
}

} // namespace handvdb

#include "io/MyoHandTendons.h"

#include "io/JsonUtil.h"

namespace handvdb {

namespace {

bool startsWith(const std::string& s, const char* prefix) {
    return s.rfind(prefix, 0) == 0;
}

// Radii (mm) by muscle; docs/anatomy-format.md gives the sources.
void setSize(AnatomyCurve& c) {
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

AnatomyDescription readMyoHandTendons(const std::string& path, const std::string& humerusBone) {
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
        setSize(c);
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
        out.curves.push_back(c);
    }
    return out;
}

} // namespace handvdb

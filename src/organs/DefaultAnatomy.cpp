#include "organs/DefaultAnatomy.h"

#include "core/Error.h"

#include <cmath>

namespace handvdb {

namespace {

// Sizes (mm) and sources: docs/default-anatomy.md.
constexpr double kGapMm = 0.4;           // tendon sheath: tendon surface to bone surface
constexpr double kFdpRadiusMm = 1.5;     // FDS + FDP at A1: 3.3 x 7.3 mm (Klauser 2004)
constexpr double kFdsSlipRadiusMm = 1.0; // FDS, flatter, in two slips side by side
constexpr double kExtensorRadiusMm = 1.0;
constexpr double kFplRadiusMm = 1.5;
constexpr double kThumbExtensorRadiusMm = 1.0;
constexpr double kAplRadiusMm = 1.3;
// How far up the forearm the extrinsic tendons start at most. The built-in forearm ends 78 mm
// proximal of the capitate, so they run to 5 mm short of its cut end (at 55 mm they stopped 23 mm
// short: the skin closed round the radius and the ulna alone, a two-lobed stump with beads over
// the tendons' ends; docs/default-anatomy.md).
constexpr double kForearmReachMm = 80.0;

struct Ray {
    int mc = -1, pp = -1, mp = -1, dp = -1; // thumb: mp = -1
};

class Placer {
  public:
    explicit Placer(const Rig& rig) : rig_(rig) {}

    // Bone-frame directions: +y palmar, -y dorsal, +-z toward the thumb side.
    Vec3 palmar() const { return Vec3::UnitY(); }
    Vec3 dorsal() const { return -Vec3::UnitY(); }
    Vec3 radial(int bone) const {
        const double s = rig_.bones[size_t(bone)].restAxes.col(2).dot(rig_.hand.radial);
        return s >= 0 ? Vec3::UnitZ() : Vec3(-Vec3::UnitZ());
    }
    Vec3 ulnar(int bone) const { return -radial(bone); }

    /// World rest point offsetMm beyond the surface of `bone`, reached from its axis at fraction u
    /// of its length along dirBone (bone frame, perpendicular to x).
    Vec3 onBone(int bone, double u, const Vec3& dirBone, double offsetMm) const {
        const RigBone& b = rig_.bones[size_t(bone)];
        const Vec3 dir = dirBone.normalized();
        const Vec3 c(b.boundsBone.lo.x() + u * b.boundsBone.extent().x(), b.boundsBone.center().y(),
                     b.boundsBone.center().z());
        return b.worldFromBoneRest() * (c + (surfaceDepth(b, c, dir) + offsetMm) * dir);
    }

    /// Distance (mm) from the world point `fromWorld` (inside `bone`) to its surface along dirBone.
    double depthAlong(int bone, const Vec3& fromWorld, const Vec3& dirBone) const {
        const RigBone& b = rig_.bones[size_t(bone)];
        return surfaceDepth(b, b.worldFromBoneRest().inverse() * fromWorld, dirBone.normalized());
    }

    /// A cylinder around the joint where `child` turns on its parent: axis = the parent's flexion
    /// axis (z) through the child's rotation centre, radius = the parent's head (measured dorsally)
    /// plus clearanceMm. Extensors wrap over it, as over the joint's dorsal hood.
    WrapObject jointWrap(int child, const std::string& name, double clearanceMm) const {
        const RigBone& c = rig_.bones[size_t(child)];
        const int parent = c.parent;
        const RigBone& p = rig_.bones[size_t(parent)];
        WrapObject w;
        w.name = name;
        w.boneName = p.name;
        w.type = WrapType::Cylinder;
        w.center = c.rotationCenterMm;
        w.axis = p.restAxes.col(2);
        w.radiusMm = depthAlong(parent, c.rotationCenterMm, dorsal()) + clearanceMm;
        w.halfLengthMm = 8.0;
        w.side = -p.restAxes.col(1); // over the dorsal side, never through the joint
        return w;
    }

    PathElement point(int bone, double u, const Vec3& dirBone, double offsetMm,
                      const std::string& pulley = "") const {
        PathElement e;
        e.boneName = rig_.bones[size_t(bone)].name;
        e.position = onBone(bone, u, dirBone, offsetMm);
        e.pulley = pulley;
        return e;
    }

    PathElement fixedTo(int bone, const Vec3& world) const {
        PathElement e;
        e.boneName = rig_.bones[size_t(bone)].name;
        e.position = world;
        return e;
    }

    Vec3 centroid(int bone) const {
        const RigBone& b = rig_.bones[size_t(bone)];
        return b.worldFromBoneRest() * b.boundsBone.center();
    }

  private:
    // Distance from cBone (bone frame, inside the bone) along dir to the HRBF surface: march out
    // in quarter-millimetre steps, then bisect the crossing.
    static double surfaceDepth(const RigBone& b, const Vec3& cBone, const Vec3& dir) {
        double inside = 0, outside = 0;
        for (double t = 0; t < 40; t += 0.25) {
            if (b.hrbf.value(cBone + t * dir) > 0) {
                outside = t;
                break;
            }
            inside = t;
        }
        for (int i = 0; i < 30 && outside > inside; ++i) {
            const double mid = 0.5 * (inside + outside);
            (b.hrbf.value(cBone + mid * dir) > 0 ? outside : inside) = mid;
        }
        return outside;
    }

    const Rig& rig_;
};

Ray findRay(const Rig& rig, int digit) {
    Ray ray;
    for (size_t i = 0; i < rig.bones.size(); ++i)
        if (rig.bones[i].kind == BoneKind::Metacarpal && rig.bones[i].digit == digit)
            ray.mc = int(i);
    if (ray.mc < 0)
        throw Error("built-in anatomy: no metacarpal for digit " + std::to_string(digit));
    auto childOf = [&](int parent) {
        for (size_t i = 0; i < rig.bones.size(); ++i)
            if (rig.bones[i].parent == parent && rig.bones[i].kind == BoneKind::Phalanx)
                return int(i);
        return -1;
    };
    ray.pp = childOf(ray.mc);
    const int second = ray.pp >= 0 ? childOf(ray.pp) : -1;
    const int third = second >= 0 ? childOf(second) : -1;
    if (digit == 1) {
        ray.dp = second;
    } else {
        ray.mp = second;
        ray.dp = third;
    }
    if (ray.pp < 0 || ray.dp < 0 || (digit != 1 && ray.mp < 0))
        throw Error("built-in anatomy: digit " + std::to_string(digit) + " lacks a phalanx");
    return ray;
}

PathElement wrapElement(const WrapObject& w) {
    PathElement e;
    e.isWrap = true;
    e.wrapName = w.name;
    return e;
}

AnatomyCurve tendon(const std::string& name, double radiusMm, std::vector<PathElement> path) {
    AnatomyCurve c;
    c.name = name;
    c.kind = CurveKind::Tendon;
    c.radiusMm = radiusMm;
    c.path = std::move(path);
    return c;
}

AnatomyCurve muscle(const std::string& name, double maxMm, double endMm,
                    std::vector<PathElement> path) {
    AnatomyCurve c;
    c.name = name;
    c.kind = CurveKind::Muscle;
    c.radiusProfile = spindleProfile(maxMm, endMm);
    c.path = std::move(path);
    return c;
}

// How far (mm) bone's bounds reach proximal of `wrist` along the hand's distal axis.
double proximalExtentMm(const Rig& rig, int bone, const Vec3& wrist) {
    const RigBone& f = rig.bones[size_t(bone)];
    double extent = 0;
    for (int i = 0; i < 8; ++i)
        extent = std::max(
            extent, (wrist - f.worldFromBoneRest() * f.boundsBone.corner(i)).dot(rig.hand.distal));
    return extent;
}

// How far proximal of the capitate (`wrist`) the extrinsic tendons start on the root bone: 5 mm
// short of its end, between 10 mm and kForearmReachMm.
double tendonStartReachMm(const Rig& rig, const Vec3& wrist) {
    return std::min(kForearmReachMm, std::max(10.0, proximalExtentMm(rig, rig.root, wrist) - 5.0));
}

// The carpal a metacarpal sits on; `what` names it for the error.
int carpalUnder(const Rig& rig, int metacarpal, const char* what) {
    const int p = rig.bones[size_t(metacarpal)].parent;
    if (p < 0 || rig.bones[size_t(p)].kind != BoneKind::Carpal)
        throw Error(std::string("built-in anatomy: no carpal ") + what);
    return p;
}

int capitateUnder(const Rig& rig, const Ray& middle) {
    return carpalUnder(rig, middle.mc, "under the middle metacarpal");
}

} // namespace

double defaultAnatomyBareForearmMm(const Rig& rig) {
    const Vec3 wrist = Placer(rig).centroid(capitateUnder(rig, findRay(rig, 3)));
    double extent = 0;
    for (size_t i = 0; i < rig.bones.size(); ++i)
        if (rig.bones[i].kind == BoneKind::Forearm)
            extent = std::max(extent, proximalExtentMm(rig, int(i), wrist));
    return std::max(0.0, extent - tendonStartReachMm(rig, wrist));
}

AnatomyDescription buildDefaultAnatomy(const Rig& rig) {
    const Placer at(rig);
    Ray rays[6];
    for (int d = 1; d <= 5; ++d)
        rays[d] = findRay(rig, d);
    const int trapezium = carpalUnder(rig, rays[1].mc, "under the thumb metacarpal");
    const int capitate = capitateUnder(rig, rays[3]);
    const int hamate = carpalUnder(rig, rays[5].mc, "under the little-finger metacarpal");
    // Pisiform: the most palmar carpal on the ulnar side of the capitate.
    const HandAxes& hand = rig.hand;
    int pisiform = hamate;
    double mostPalmar = -1e9;
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        if (rig.bones[i].kind != BoneKind::Carpal) continue;
        const Vec3 c = at.centroid(int(i));
        if (c.dot(hand.radial) >= at.centroid(capitate).dot(hand.radial)) continue;
        if (c.dot(hand.palmar) > mostPalmar) {
            mostPalmar = c.dot(hand.palmar);
            pisiform = int(i);
        }
    }
    const int forearm = rig.root;
    // Extrinsic tendons start on the forearm, up to kForearmReachMm proximal to the capitate.
    const Vec3 wrist = at.centroid(capitate);
    const double reach = tendonStartReachMm(rig, wrist);
    // Tendons spread across the wrist like the rays they go to: a ray's radial offset (mm).
    auto sideOf = [&](int digit) { return (at.centroid(rays[digit].mc) - wrist).dot(hand.radial); };
    auto forearmPoint = [&](int digit, double palmarMm) {
        const double side = sideOf(digit);
        return at.fixedTo(forearm, wrist - reach * hand.distal + palmarMm * hand.palmar +
                                       0.5 * side * hand.radial);
    };
    auto tunnelPoint = [&](int digit, double palmarExtraMm) {
        // Carpal tunnel: palmar to the capitate, under the flexor retinaculum.
        const double side = sideOf(digit);
        return at.fixedTo(capitate, at.onBone(capitate, 0.5, at.palmar(), 3.0 + palmarExtraMm) +
                                        0.6 * side * hand.radial);
    };
    auto dorsalWristPoint = [&](int digit) {
        const double side = sideOf(digit);
        return at.fixedTo(capitate, at.onBone(capitate, 0.5, at.dorsal(), 2.0 + kExtensorRadiusMm) +
                                        0.7 * side * hand.radial);
    };

    AnatomyDescription out;
    out.source = "handvdb built-in anatomy (docs/default-anatomy.md)";
    std::vector<AnatomyCurve>& curves = out.curves;

    // --- Fingers: FDP, FDS (two slips), extensor. ------------------------------------------------
    for (int d = 2; d <= 5; ++d) {
        const Ray& r = rays[d];
        const std::string n = std::to_string(d);
        const double fdp = kGapMm + kFdpRadiusMm;
        curves.push_back(tendon("FDP" + n, kFdpRadiusMm,
                                {forearmPoint(d, 8.0), tunnelPoint(d, kFdpRadiusMm),
                                 at.point(r.mc, 0.5, at.palmar(), fdp),
                                 at.point(r.mc, 0.86, at.palmar(), fdp, "A1"),
                                 at.point(r.pp, 0.3, at.palmar(), fdp, "A2"),
                                 at.point(r.pp, 0.88, at.palmar(), fdp, "A3"),
                                 at.point(r.mp, 0.5, at.palmar(), fdp, "A4"),
                                 at.point(r.mp, 0.85, at.palmar(), fdp, "A5"),
                                 at.point(r.dp, 0.25, at.palmar(), kFdpRadiusMm)}));
        // FDS lies palmar to FDP, then splits (Camper's chiasm) around it to insert on both sides
        // of the middle phalanx.
        const double fds = kGapMm + 2 * kFdpRadiusMm + kFdsSlipRadiusMm;
        for (int side = 0; side < 2; ++side) {
            const Vec3 lateralMc = side == 0 ? at.radial(r.mc) : at.ulnar(r.mc);
            const Vec3 lateralPp = side == 0 ? at.radial(r.pp) : at.ulnar(r.pp);
            const Vec3 lateralMp = side == 0 ? at.radial(r.mp) : at.ulnar(r.mp);
            const double spread = 0.25; // slips side by side: about one slip radius apart
            curves.push_back(tendon(
                "FDS" + n + (side == 0 ? "_radial" : "_ulnar"), kFdsSlipRadiusMm,
                {forearmPoint(d, 8.0 + 2 * kFdpRadiusMm), tunnelPoint(d, 2 * kFdpRadiusMm + 1.0),
                 at.point(r.mc, 0.5, at.palmar() + spread * lateralMc, fds),
                 at.point(r.mc, 0.86, at.palmar() + spread * lateralMc, fds, "A1"),
                 at.point(r.pp, 0.3, at.palmar() + spread * lateralPp, fds, "A2"),
                 at.point(r.pp, 0.75, at.palmar() + 1.2 * lateralPp, kGapMm + kFdsSlipRadiusMm),
                 at.point(r.mp, 0.3, at.palmar() + 1.5 * lateralMp, kFdsSlipRadiusMm)}));
        }
        // The extensor goes over the dorsal side of each joint: wrap cylinders around the heads.
        const double ext = kGapMm + kExtensorRadiusMm;
        const WrapObject mcp = at.jointWrap(r.pp, "MCP" + n + "_extensor_hood", ext);
        const WrapObject pip = at.jointWrap(r.mp, "PIP" + n + "_extensor_hood", ext);
        const WrapObject dip = at.jointWrap(r.dp, "DIP" + n + "_extensor_hood", ext);
        out.wraps.insert(out.wraps.end(), {mcp, pip, dip});
        curves.push_back(tendon("EDC" + n, kExtensorRadiusMm,
                                {forearmPoint(d, -12.0), dorsalWristPoint(d),
                                 at.point(r.mc, 0.5, at.dorsal(), ext), wrapElement(mcp),
                                 at.point(r.pp, 0.5, at.dorsal(), ext), wrapElement(pip),
                                 at.point(r.mp, 0.5, at.dorsal(), ext), wrapElement(dip),
                                 at.point(r.dp, 0.4, at.dorsal(), kExtensorRadiusMm)}));
    }

    // --- Thumb: FPL through A1, oblique and A2 pulleys; EPL, EPB, APL.
    // ----------------------------
    {
        const Ray& r = rays[1];
        const double fpl = kGapMm + kFplRadiusMm;
        curves.push_back(tendon(
            "FPL", kFplRadiusMm,
            {forearmPoint(1, 6.0),
             at.fixedTo(trapezium, at.onBone(trapezium, 0.5, at.palmar(), 3.0 + kFplRadiusMm)),
             at.point(r.mc, 0.5, at.palmar(), fpl), at.point(r.mc, 0.86, at.palmar(), fpl, "A1"),
             at.point(r.pp, 0.5, at.palmar(), fpl, "Av"), // the oblique pulley
             at.point(r.pp, 0.85, at.palmar(), fpl, "A2"),
             at.point(r.dp, 0.3, at.palmar(), kFplRadiusMm)}));
        const double ext = kGapMm + kThumbExtensorRadiusMm;
        const WrapObject mp = at.jointWrap(r.pp, "MP1_extensor_hood", ext);
        const WrapObject ip = at.jointWrap(r.dp, "IP1_extensor_hood", ext);
        out.wraps.insert(out.wraps.end(), {mp, ip});
        curves.push_back(tendon("EPL", kThumbExtensorRadiusMm,
                                {forearmPoint(1, -12.0), dorsalWristPoint(2),
                                 at.point(r.mc, 0.5, at.dorsal(), ext), wrapElement(mp),
                                 at.point(r.pp, 0.5, at.dorsal(), ext), wrapElement(ip),
                                 at.point(r.dp, 0.4, at.dorsal(), kThumbExtensorRadiusMm)}));
        curves.push_back(
            tendon("EPB", kThumbExtensorRadiusMm,
                   {forearmPoint(1, -4.0), at.point(r.mc, 0.2, at.dorsal() + at.radial(r.mc), ext),
                    at.point(r.mc, 0.7, at.dorsal() + 0.5 * at.radial(r.mc), ext),
                    at.point(r.pp, 0.15, at.dorsal(), kThumbExtensorRadiusMm)}));
        curves.push_back(
            tendon("APL", kAplRadiusMm,
                   {forearmPoint(1, 0.0), at.point(r.mc, 0.08, at.radial(r.mc), kAplRadiusMm)}));
    }

    // --- Lumbricals: beside the FDP in the palm to the radial side of the extensor hood. ---------
    for (int d = 2; d <= 5; ++d) {
        const Ray& r = rays[d];
        const double beside = kGapMm + kFdpRadiusMm + 1.5;
        curves.push_back(muscle("LU" + std::to_string(d - 1), 2.0, 0.7,
                                {at.point(r.mc, 0.35, at.palmar() + 0.8 * at.radial(r.mc), beside),
                                 at.point(r.mc, 0.8, at.palmar() + 1.2 * at.radial(r.mc), beside),
                                 at.point(r.pp, 0.2, at.radial(r.pp) - 0.3 * at.palmar(), 0.7)}));
    }

    // --- Interossei: dorsal (4, abduct from the middle finger), palmar (3, adduct toward it).
    // -----
    struct Interosseus {
        const char* name;
        int digit;
        bool radialSide;
        double maxMm;
        bool dorsalMuscle;
    };
    const Interosseus interossei[] = {{"DI1", 2, true, 5.0, true},   {"DI2", 3, true, 3.5, true},
                                      {"DI3", 3, false, 3.5, true},  {"DI4", 4, false, 3.5, true},
                                      {"PI1", 2, false, 2.8, false}, {"PI2", 4, true, 2.8, false},
                                      {"PI3", 5, true, 2.8, false}};
    for (const Interosseus& m : interossei) {
        const Ray& r = rays[m.digit];
        const Vec3 sideMc = m.radialSide ? at.radial(r.mc) : at.ulnar(r.mc);
        const Vec3 sidePp = m.radialSide ? at.radial(r.pp) : at.ulnar(r.pp);
        const Vec3 lift = m.dorsalMuscle ? Vec3(0.4 * at.dorsal()) : Vec3(0.5 * at.palmar());
        curves.push_back(muscle(m.name, m.maxMm, 0.8,
                                {at.point(r.mc, 0.25, sideMc + lift, 1.0),
                                 at.point(r.mc, 0.6, sideMc + lift, 0.6 * m.maxMm),
                                 at.point(r.pp, 0.15, sidePp, 0.8)}));
    }
    // The first dorsal interosseus has a second, radial head from the thumb's metacarpal: it
    // fills the first web space between the two metacarpals, dorsal to the adductor. Without it
    // the adductor pollicis is a bar across an empty web and the skin gets a handle there.
    {
        const Ray& thumb = rays[1];
        const Ray& index = rays[2];
        const Vec3 lift = 0.4 * at.dorsal();
        curves.push_back(muscle("DI1_radial", 4.5, 0.8,
                                {at.point(thumb.mc, 0.3, at.ulnar(thumb.mc) + lift, 1.0),
                                 at.point(thumb.mc, 0.7, at.ulnar(thumb.mc) + lift, 2.5),
                                 at.point(index.pp, 0.15, at.radial(index.pp), 0.8)}));
    }

    // --- Thenar eminence.
    // --------------------------------------------------------------------------
    {
        const Ray& r = rays[1];
        curves.push_back(muscle("APB", 5.0, 1.5,
                                {at.fixedTo(trapezium, at.onBone(trapezium, 0.5, at.palmar(), 2.0)),
                                 at.point(r.mc, 0.5, at.palmar() + at.radial(r.mc), 4.5),
                                 at.point(r.pp, 0.1, at.radial(r.pp), 1.0)}));
        curves.push_back(
            muscle("FPB", 4.5, 1.5,
                   {at.fixedTo(trapezium, at.onBone(trapezium, 0.3, at.palmar(), 2.0)),
                    at.point(r.mc, 0.6, at.palmar(), 4.0), at.point(r.pp, 0.1, at.palmar(), 1.0)}));
        curves.push_back(muscle("OP", 4.5, 1.5,
                                {at.fixedTo(trapezium, at.onBone(trapezium, 0.7, at.palmar(), 1.5)),
                                 at.point(r.mc, 0.35, at.palmar() + at.radial(r.mc), 3.0),
                                 at.point(r.mc, 0.8, at.radial(r.mc), 1.5)}));
        curves.push_back(muscle("ADP", 5.0, 1.5,
                                {at.point(rays[3].mc, 0.55, at.palmar(), 2.0),
                                 at.point(rays[2].mc, 0.55, at.palmar(), 4.0),
                                 at.point(r.pp, 0.1, at.ulnar(r.pp), 1.0)}));
        // The oblique head, from the capitate and the bases of metacarpals 2-3, runs proximal to
        // the transverse head: with the thumb abducted (the spread pose) the web between the
        // transverse head and the thenar muscles was empty and the skin had a window there.
        curves.push_back(muscle("ADP_oblique", 4.5, 1.5,
                                {at.fixedTo(capitate, at.onBone(capitate, 0.6, at.palmar(), 2.0)),
                                 at.point(rays[2].mc, 0.2, at.palmar(), 4.0),
                                 at.point(r.pp, 0.05, at.ulnar(r.pp) + at.palmar(), 1.0)}));
    }

    // --- Hypothenar eminence.
    // ----------------------------------------------------------------------
    {
        const Ray& r = rays[5];
        curves.push_back(muscle("ADM", 4.5, 1.2,
                                {at.fixedTo(pisiform, at.onBone(pisiform, 0.5, at.palmar(), 1.0)),
                                 at.point(r.mc, 0.5, at.ulnar(r.mc) + 0.5 * at.palmar(), 4.0),
                                 at.point(r.pp, 0.1, at.ulnar(r.pp), 1.0)}));
        curves.push_back(muscle("FDMB", 3.5, 1.2,
                                {at.fixedTo(hamate, at.onBone(hamate, 0.5, at.palmar(), 2.0)),
                                 at.point(r.mc, 0.6, at.palmar() + at.ulnar(r.mc), 3.5),
                                 at.point(r.pp, 0.1, at.palmar(), 1.0)}));
        curves.push_back(muscle("ODM", 4.0, 1.2,
                                {at.fixedTo(hamate, at.onBone(hamate, 0.6, at.palmar(), 1.5)),
                                 at.point(r.mc, 0.45, at.ulnar(r.mc) + 0.3 * at.palmar(), 3.0),
                                 at.point(r.mc, 0.85, at.ulnar(r.mc), 1.5)}));
    }
    return out;
}

} // namespace handvdb

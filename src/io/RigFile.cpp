#include "io/RigFile.h"

#include "io/AnatomyFile.h"
#include "io/AtomicFile.h"
#include "io/JsonUtil.h"
#include "io/SkinLayoutJson.h"

namespace handvdb {

using nlohmann::json;

namespace {

constexpr double kMaxExtentMm = 1000.0;

BoneKind kindFromName(const JsonCursor& c) {
    const std::string s = c.string();
    for (BoneKind k :
         {BoneKind::Forearm, BoneKind::Carpal, BoneKind::Metacarpal, BoneKind::Phalanx})
        if (s == boneKindName(k)) return k;
    c.fail("unknown bone kind '" + s + "' (forearm, carpal, metacarpal, phalanx)");
}

} // namespace

json rigToJson(const Rig& rig) {
    json doc;
    doc["format"] = "handvdb-rig";
    doc["version"] = 1;
    doc["units"] = "mm";
    doc["source"] = rig.source;
    doc["root"] = rig.bones.at(rig.root).name;
    doc["hand"] = {{"handedness", rig.hand.handedness},
                   {"distal", toJson(rig.hand.distal)},
                   {"palmar", toJson(rig.hand.palmar)},
                   {"radial", toJson(rig.hand.radial)}};
    doc["conventions"] = {
        {"frame", "origin at the rotation centre; x proximal to distal, y palmar, z = x cross y"},
        {"flex", "degrees about +z, positive curls toward the palm"},
        {"abd", "degrees about -y (right hand) / +y (left hand), positive toward the thumb side"},
        {"twist", "degrees about +x"}};
    json bones = json::array();
    for (const RigBone& b : rig.bones) {
        json jb;
        jb["name"] = b.name;
        jb["parent"] = b.parent < 0 ? json(nullptr) : json(rig.bones[b.parent].name);
        jb["kind"] = boneKindName(b.kind);
        jb["digit"] = b.digit;
        jb["joint"] = b.joint.empty() ? json(nullptr) : json(b.joint);
        jb["rotation_center_mm"] = toJson(b.rotationCenterMm);
        jb["rotation_center_three_vertex_mm"] = toJson(b.rotationCenterThreeVertexMm);
        jb["rotation_center_sphere_mm"] = toJson(b.rotationCenterSphereMm);
        jb["sphere_radius_mm"] = b.sphereRadiusMm;
        jb["rotation_center_method"] = b.rotationCenterMethod;
        jb["axes"] = {{"x", toJson(b.restAxes.col(0))},
                      {"y", toJson(b.restAxes.col(1))},
                      {"z", toJson(b.restAxes.col(2))}};
        jb["length_mm"] = b.lengthMm;
        jb["bounds_bone_mm"] = {{"lo", toJson(b.boundsBone.lo)}, {"hi", toJson(b.boundsBone.hi)}};
        jb["fit"] = {{"centres", b.fit.centres},
                     {"vertices", b.fit.vertices},
                     {"mean_error_mm", b.fit.meanErrorMm},
                     {"p95_error_mm", b.fit.p95ErrorMm},
                     {"max_error_mm", b.fit.maxErrorMm}};
        json centres = json::array(), beta = json::array();
        for (const Vec3& c : b.hrbf.normalisedCentres())
            centres.push_back(toJson(c));
        for (const Vec3& v : b.hrbf.beta())
            beta.push_back(toJson(v));
        jb["hrbf"] = {{"kernel", "cubic |x|^3, linear polynomial"},
                      {"shift_mm", toJson(b.hrbf.shift())},
                      {"scale_mm", b.hrbf.scale()},
                      {"linear", toJson(b.hrbf.linear())},
                      {"constant", b.hrbf.constant()},
                      {"centres", centres},
                      {"alpha", b.hrbf.alpha()},
                      {"beta", beta}};
        bones.push_back(jb);
    }
    doc["bones"] = bones;
    if (!rig.anatomy.empty()) doc["anatomy"] = boundAnatomyToJson(rig.anatomy, rig);
    if (!rig.skin.empty()) doc["skin"] = skinLayoutToJson(rig.skin, rig);
    return doc;
}

Rig rigFromJson(const json& doc, const std::string& file) {
    const JsonCursor top(doc, file);
    if (top["format"].string() != "handvdb-rig") top["format"].fail("not a handvdb rig");
    if (top["version"].number() != 1) top["version"].fail("unsupported rig version");
    Rig rig;
    rig.source = top.has("source") ? top["source"].string() : "";
    const JsonCursor hand = top["hand"];
    rig.hand.handedness = hand["handedness"].string();
    if (rig.hand.handedness != "right" && rig.hand.handedness != "left")
        hand["handedness"].fail("must be \"right\" or \"left\"");
    rig.hand.distal = hand["distal"].vec3();
    rig.hand.palmar = hand["palmar"].vec3();
    rig.hand.radial = hand["radial"].vec3();
    const JsonCursor bones = top["bones"];
    std::vector<std::string> parentNames;
    for (size_t i = 0; i < bones.size(); ++i) {
        const JsonCursor jb = bones[i];
        RigBone b;
        b.name = jb["name"].string();
        parentNames.push_back(jb["parent"].isNull() ? "" : jb["parent"].string());
        b.kind = kindFromName(jb["kind"]);
        b.digit = int(jb["digit"].integer(0, 5));
        b.joint = jb["joint"].isNull() ? "" : jb["joint"].string();
        b.rotationCenterMm = jb["rotation_center_mm"].vec3();
        b.rotationCenterThreeVertexMm = jb["rotation_center_three_vertex_mm"].vec3();
        b.rotationCenterSphereMm = jb["rotation_center_sphere_mm"].vec3();
        b.sphereRadiusMm = jb["sphere_radius_mm"].number();
        b.rotationCenterMethod = jb["rotation_center_method"].string();
        const JsonCursor axes = jb["axes"];
        b.restAxes.col(0) = axes["x"].vec3();
        b.restAxes.col(1) = axes["y"].vec3();
        b.restAxes.col(2) = axes["z"].vec3();
        if (!(b.restAxes.transpose() * b.restAxes).isApprox(Mat3::Identity(), 1e-6) ||
            b.restAxes.determinant() < 0)
            axes.fail("axes are not a right-handed orthonormal frame");
        b.lengthMm = jb["length_mm"].number();
        b.boundsBone.lo = jb["bounds_bone_mm"]["lo"].vec3();
        b.boundsBone.hi = jb["bounds_bone_mm"]["hi"].vec3();
        if ((b.boundsBone.hi - b.boundsBone.lo).minCoeff() < 0)
            jb["bounds_bone_mm"].fail("lo must not exceed hi");
        if ((b.boundsBone.hi - b.boundsBone.lo).maxCoeff() > kMaxExtentMm)
            jb["bounds_bone_mm"].fail("a bone larger than 1 m: not a hand in mm");
        if (!(b.lengthMm >= 0)) jb["length_mm"].fail("must be >= 0");
        const JsonCursor fit = jb["fit"];
        b.fit.centres = size_t(fit["centres"].integer(0, 1LL << 40));
        b.fit.vertices = size_t(fit["vertices"].integer(0, 1LL << 40));
        b.fit.meanErrorMm = fit["mean_error_mm"].number();
        b.fit.p95ErrorMm = fit["p95_error_mm"].number();
        b.fit.maxErrorMm = fit["max_error_mm"].number();
        const JsonCursor h = jb["hrbf"];
        try {
            b.hrbf = Hrbf::fromCoefficients(
                h["centres"].vec3s(), h["alpha"].numbers(), h["beta"].vec3s(), h["linear"].vec3(),
                h["constant"].number(), h["shift_mm"].vec3(), h["scale_mm"].number());
        } catch (const Error& e) {
            if (std::string(e.what()).rfind(file, 0) == 0) throw;
            h.fail(e.what());
        }
        if (b.hrbf.size() < 4) h["centres"].fail("an HRBF needs at least 4 centres");
        for (const RigBone& other : rig.bones) {
            if (other.name == b.name) jb["name"].fail("a second bone named '" + b.name + "'");
            if (!b.joint.empty() && other.joint == b.joint)
                jb["joint"].fail("joint '" + b.joint + "' also moves bone '" + other.name + "'");
        }
        rig.bones.push_back(std::move(b));
    }
    rig.root = -1;
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        if (parentNames[i].empty()) {
            if (rig.root >= 0) bones[i]["parent"].fail("a second root bone (parent null)");
            rig.root = int(i);
            continue;
        }
        const int p = rig.find(parentNames[i]);
        if (p < 0) bones[i]["parent"].fail("unknown bone '" + parentNames[i] + "'");
        if (size_t(p) == i) bones[i]["parent"].fail("a bone cannot be its own parent");
        rig.bones[i].parent = p;
    }
    if (rig.root < 0) bones.fail("no root bone (parent null)");
    if (top.has("anatomy"))
        rig.anatomy = boundAnatomyFromJson(doc.at("anatomy"), rig, file + ": anatomy");
    if (top.has("skin")) rig.skin = skinLayoutFromJson(doc.at("skin"), rig, file);
    // Parents must form a tree: walking up from any bone reaches the root.
    for (size_t i = 0; i < rig.bones.size(); ++i) {
        int a = int(i);
        for (size_t hops = 0; a >= 0; ++hops, a = rig.bones[a].parent)
            if (hops > rig.bones.size()) bones[i]["parent"].fail("parents form a cycle");
    }
    return rig;
}

void writeRigFile(const Rig& rig, const std::string& path) {
    writeTextFileAtomically(path, rigToJson(rig).dump(1) + "\n");
}

Rig readRigFile(const std::string& path) {
    return rigFromJson(readJsonFile(path), path);
}

} // namespace handvdb

#include "io/SkinLayoutJson.h"

#include "io/JsonUtil.h"

#include <cmath>

namespace handvdb {

using nlohmann::json;

namespace {

SkinRegionKind regionKindFromName(const JsonCursor& c) {
    const std::string s = c.string();
    for (SkinRegionKind k :
         {SkinRegionKind::DistalPhalanx, SkinRegionKind::MiddlePhalanx,
          SkinRegionKind::ProximalPhalanx, SkinRegionKind::Metacarpal, SkinRegionKind::Thenar,
          SkinRegionKind::Hypothenar, SkinRegionKind::Wrist})
        if (s == skinRegionKindName(k)) return k;
    c.fail("unknown skin region kind '" + s + "'");
}

int boneIndex(const Rig& rig, const JsonCursor& c) {
    const std::string name = c.string();
    const int b = rig.find(name);
    if (b < 0) c.fail("unknown bone '" + name + "'");
    return b;
}

double positiveMm(const JsonCursor& c) {
    const double v = c.number();
    if (!(v > 0)) c.fail("must be a positive number of mm");
    return v;
}

} // namespace

json skinLayoutToJson(const SkinLayout& skin, const Rig& rig) {
    json regions = json::array();
    for (const SkinRegion& r : skin.regions)
        regions.push_back({{"name", r.name},
                           {"kind", skinRegionKindName(r.kind)},
                           {"bone", rig.bones[size_t(r.bone)].name},
                           {"chain", r.chain},
                           {"palmar_thickness_mm", r.palmarThicknessMm},
                           {"dorsal_thickness_mm", r.dorsalThicknessMm},
                           {"overlap_points", r.overlapPoints}});
    json region = json::array(), bone = json::array(), pos = json::array(), fill = json::array(),
         normal = json::array();
    for (const SkinControlPoint& p : skin.points) {
        region.push_back(p.region);
        bone.push_back(rig.bones[size_t(p.bone)].name);
        pos.push_back(toJson(p.posBoneMm));
        fill.push_back(p.levelFillMm);
        normal.push_back(toJson(p.levelledNormalBone));
    }
    return {{"min_thickness_mm", skin.minThicknessMm},
            {"regions", regions},
            {"points",
             {{"region", region},
              {"bone", bone},
              {"pos_bone_mm", pos},
              {"level_fill_mm", fill},
              {"levelled_normal_bone", normal}}}};
}

SkinLayout skinLayoutFromJson(const json& doc, const Rig& rig, const std::string& file) {
    const JsonCursor top(doc, file, "skin");
    top.allowOnly({"min_thickness_mm", "regions", "points"});
    SkinLayout skin;
    skin.minThicknessMm = positiveMm(top["min_thickness_mm"]);
    const JsonCursor points = top["points"];
    points.allowOnly({"region", "bone", "pos_bone_mm", "level_fill_mm", "levelled_normal_bone"});
    const JsonCursor region = points["region"], bone = points["bone"], pos = points["pos_bone_mm"];
    const size_t n = region.size();
    if (bone.size() != n || pos.size() != n)
        points.fail("region, bone and pos_bone_mm must have the same length");
    // Rigs from before the palm levelling (2026-12-24) have neither: no point is levelled.
    const bool levelled = points.has("level_fill_mm") || points.has("levelled_normal_bone");
    std::vector<double> fills(n, 0.0);
    std::vector<Vec3> levelledNormals(n, Vec3::Zero());
    if (levelled) {
        fills = points["level_fill_mm"].numbers();
        levelledNormals = points["levelled_normal_bone"].vec3s();
        if (fills.size() != n || levelledNormals.size() != n)
            points.fail("level_fill_mm and levelled_normal_bone must have one entry per point");
    }
    const JsonCursor regions = top["regions"];
    for (size_t i = 0; i < regions.size(); ++i) {
        const JsonCursor jr = regions[i];
        jr.allowOnly({"name", "kind", "bone", "chain", "palmar_thickness_mm", "dorsal_thickness_mm",
                      "overlap_points"});
        SkinRegion r;
        r.name = jr["name"].string();
        r.kind = regionKindFromName(jr["kind"]);
        r.bone = boneIndex(rig, jr["bone"]);
        const double chain = jr["chain"].number();
        if (chain != int(chain) || chain < 0 || chain > 5) jr["chain"].fail("must be 0..5");
        r.chain = int(chain);
        r.palmarThicknessMm = positiveMm(jr["palmar_thickness_mm"]);
        r.dorsalThicknessMm = positiveMm(jr["dorsal_thickness_mm"]);
        const JsonCursor overlap = jr["overlap_points"];
        for (size_t k = 0; k < overlap.size(); ++k) {
            const double v = overlap[k].number();
            if (v != double(uint32_t(v)) || v >= double(n))
                overlap[k].fail("not a control point index (0.." + std::to_string(n) + ")");
            r.overlapPoints.push_back(uint32_t(v));
        }
        skin.regions.push_back(std::move(r));
    }
    for (size_t i = 0; i < n; ++i) {
        const double r = region[i].number();
        if (r != double(uint32_t(r)) || r >= double(skin.regions.size()))
            region[i].fail("not a region index");
        SkinControlPoint p;
        p.region = uint32_t(r);
        p.bone = boneIndex(rig, bone[i]);
        p.posBoneMm = pos[i].vec3();
        if (fills[i] < 0) points["level_fill_mm"][i].fail("must be >= 0 mm");
        const double norm = levelledNormals[i].norm();
        if (norm != 0 && std::abs(norm - 1.0) > 1e-3)
            points["levelled_normal_bone"][i].fail("must be a unit vector or [0, 0, 0]");
        p.levelFillMm = fills[i];
        p.levelledNormalBone = levelledNormals[i];
        skin.points.push_back(p);
    }
    return skin;
}

} // namespace handvdb

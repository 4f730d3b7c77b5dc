// handvdb compare: the iso-surfaces of two level-set files, their symmetric surface distance,
// areas and volumes, and where they differ most (compare/SurfaceDistance.h, compare/HeatMap.h).
#include "Commands.h"

#include "compare/HeatMap.h"
#include "compare/SurfaceDistance.h"
#include "core/Error.h"
#include "io/AtomicFile.h"
#include "io/MeshWriter.h"
#include "io/VdbFile.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

namespace handvdb::cli {

namespace {

struct CompareArgs {
    std::string a, b, grid, gridB, outDir, views = "palmar,dorsal";
    bool json = false;
    double scale = 0, iso = 0;
    int width = 800, height = 800;
};

std::vector<openvdb::FloatGrid::Ptr> levelSets(const std::string& path) {
    if (!std::filesystem::is_regular_file(path)) throw Error(path + ": no such file");
    std::vector<openvdb::FloatGrid::Ptr> out;
    for (const auto& g : readVdbFile(path)) {
        auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
        if (fg && fg->getGridClass() == openvdb::GRID_LEVEL_SET) out.push_back(fg);
    }
    return out;
}

std::string names(const std::vector<openvdb::FloatGrid::Ptr>& grids) {
    std::string s;
    for (const auto& g : grids)
        s += (s.empty() ? "" : ", ") + g->getName();
    return s.empty() ? std::string("none") : s;
}

openvdb::FloatGrid::Ptr find(const std::vector<openvdb::FloatGrid::Ptr>& grids,
                             const std::string& name, const std::string& path) {
    for (const auto& g : grids)
        if (g->getName() == name) return g;
    throw Error(path + ": no float level-set grid named '" + name +
                "' (level sets: " + names(grids) + ")");
}

/// The pairs to compare: --grid (and --grid-b), else every name both files have, else the only
/// level set of each.
std::vector<std::pair<openvdb::FloatGrid::Ptr, openvdb::FloatGrid::Ptr>>
pairsToCompare(const CompareArgs& args) {
    const auto ga = levelSets(args.a), gb = levelSets(args.b);
    if (ga.empty()) throw Error(args.a + ": no float level-set grids in the file");
    if (gb.empty()) throw Error(args.b + ": no float level-set grids in the file");
    std::vector<std::pair<openvdb::FloatGrid::Ptr, openvdb::FloatGrid::Ptr>> pairs;
    if (!args.grid.empty() || !args.gridB.empty()) {
        const std::string nameA = args.grid.empty() ? args.gridB : args.grid;
        const std::string nameB = args.gridB.empty() ? args.grid : args.gridB;
        pairs.emplace_back(find(ga, nameA, args.a), find(gb, nameB, args.b));
        return pairs;
    }
    for (const auto& g : ga)
        for (const auto& h : gb)
            if (g->getName() == h->getName()) pairs.emplace_back(g, h);
    if (pairs.empty() && ga.size() == 1 && gb.size() == 1) pairs.emplace_back(ga[0], gb[0]);
    if (pairs.empty())
        throw Error("compare: no grid name in both files (" + args.a + ": " + names(ga) + "; " +
                    args.b + ": " + names(gb) + "): use --grid and --grid-b");
    return pairs;
}

std::string fileStem(const std::string& name) {
    std::string s = name.empty() ? std::string("grid") : name;
    for (char& c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
            c = '_';
    return s;
}

void printStats(const char* label, const DistanceStats& s) {
    std::printf("  %-9s %10.4f %10.4f %10.4f %10.4f %+12.4f\n", label, s.meanMm, s.rmsMm, s.p95Mm,
                s.maxMm, s.signedMeanMm);
}

void printComparison(const SurfaceComparison& c, const CompareArgs& args) {
    const SurfaceMeasures &a = c.measuresA, &b = c.measuresB;
    std::printf("grid %s: A %s (%g mm voxels, %zu triangles)  B %s (%s, %g mm voxels, %zu "
                "triangles)\n",
                a.grid.c_str(), args.a.c_str(), a.voxelSizeMm, a.triangles, args.b.c_str(),
                b.grid.c_str(), b.voxelSizeMm, b.triangles);
    std::printf("  %-9s %10s %10s %10s %10s %12s\n", "distance", "mean mm", "RMS mm", "p95 mm",
                "max mm", "signed mean");
    printStats("A to B", c.aToBStats);
    printStats("B to A", c.bToAStats);
    printStats("symmetric", c.symmetric);
    std::printf("  Hausdorff distance %.4f mm\n", c.symmetric.maxMm);
    std::printf("  area   A %.2f mm^2, B %.2f mm^2, B - A %+.3f mm^2 (%+.3f %%)\n", a.areaMm2,
                b.areaMm2, b.areaMm2 - a.areaMm2, 100.0 * (b.areaMm2 - a.areaMm2) / a.areaMm2);
    std::printf("  volume A %.2f mm^3, B %.2f mm^3, B - A %+.3f mm^3 (%+.3f %%)\n", a.volumeMm3,
                b.volumeMm3, b.volumeMm3 - a.volumeMm3,
                100.0 * (b.volumeMm3 - a.volumeMm3) / a.volumeMm3);
    std::printf("  largest differences (vertex of A or B, signed distance to the other, > 0 "
                "outside it):\n");
    for (const LargestDifference& l : c.largest)
        std::printf("    %c at (%.2f, %.2f, %.2f) mm: %+.4f mm\n", l.surface == 'a' ? 'A' : 'B',
                    l.position.x(), l.position.y(), l.position.z(), l.signedDistanceMm);
}

/// Heat-map meshes and images of both directions (A coloured by its distance to B and B by its
/// distance to A, each on its own scale), and the names of the files written.
nlohmann::json writeHeatMaps(const SurfaceComparison& c, const CompareArgs& args,
                             const std::vector<std::string>& views, double scaleAToB,
                             double scaleBToA) {
    namespace fs = std::filesystem;
    const std::string stem = fileStem(c.measuresA.grid);
    nlohmann::json files = nlohmann::json::array();
    const MeshDistanceQuery onA(c.a), onB(c.b);
    struct Direction {
        const char* tag;
        const MeshDistanceQuery& surface;
        const TriangleMesh& mesh;
        const std::vector<double>& values;
        double scale;
    };
    for (const Direction& d : {Direction{"a_to_b", onA, c.a, c.aToB, scaleAToB},
                               Direction{"b_to_a", onB, c.b, c.bToA, scaleBToA}}) {
        const std::string ply = (fs::path(args.outDir) / (stem + "_" + d.tag + ".ply")).string();
        writeMeshPlyVertexColors(d.mesh, divergingColors(d.values, d.scale), ply);
        files.push_back(ply);
        for (const std::string& view : views) {
            const Camera camera = cameraPreset(view, d.mesh.bounds(), args.width, args.height);
            const std::string png =
                (fs::path(args.outDir) / (stem + "_" + d.tag + "_" + view + ".png")).string();
            writePng(png, heatMapImage(d.surface, d.values, d.scale, camera));
            files.push_back(png);
        }
    }
    // Close-ups of the largest differences: seen along the surface's outward normal at the
    // spot, with everything more than half a (coarser) voxel in front of it cut away, so that
    // spots between bones are not hidden by the neighbouring bone.
    const double voxel = std::max(c.measuresA.voxelSizeMm, c.measuresB.voxelSizeMm);
    for (size_t k = 0; k < std::min<size_t>(3, c.largest.size()); ++k) {
        const LargestDifference& l = c.largest[k];
        const bool isA = l.surface == 'a';
        const TriangleMesh& mesh = isA ? c.a : c.b;
        const Vec3 normal = mesh.normals.size() == mesh.vertices.size()
                                ? mesh.normals[l.vertex]
                                : areaWeightedNormals(mesh)[l.vertex];
        const double radius = std::max(5.0, 10.0 * voxel);
        HeatMapImageOptions options;
        options.clip = true;
        options.clipNormal = normal.normalized();
        options.clipPoint = l.position + 0.5 * voxel * options.clipNormal;
        const Camera camera = closeUpCamera(l.position, normal, radius, args.width, args.height);
        const std::string png =
            (fs::path(args.outDir) / (stem + "_largest" + std::to_string(k + 1) + ".png")).string();
        writePng(png, heatMapImage(isA ? onA : onB, isA ? c.aToB : c.bToA,
                                   isA ? scaleAToB : scaleBToA, camera, options));
        files.push_back(png);
    }
    return files;
}

std::string markdownOf(const nlohmann::json& doc) {
    std::ostringstream md;
    char buf[512];
    md << "# Surface comparison\n\n- A: `" << doc["a_file"].get<std::string>() << "`\n- B: `"
       << doc["b_file"].get<std::string>() << "`\n\n"
       << "Distances in mm at mesh vertices (marching tetrahedra of each grid), weighted by vertex "
          "area; signed > 0 where a point is outside the other surface. symmetric = both "
          "directions pooled; its max is the Hausdorff distance.\n";
    for (const auto& g : doc["grids"]) {
        md << "\n## " << g["a"]["grid"].get<std::string>() << "\n\n";
        std::snprintf(
            buf, sizeof(buf),
            "| | A | B | B - A |\n|---|---:|---:|---:|\n"
            "| voxel mm | %g | %g | |\n| triangles | %zu | %zu | |\n"
            "| area mm^2 | %.2f | %.2f | %+.3f (%+.3f %%) |\n"
            "| volume mm^3 | %.2f | %.2f | %+.3f (%+.3f %%) |\n\n",
            g["a"]["voxel_size_mm"].get<double>(), g["b"]["voxel_size_mm"].get<double>(),
            g["a"]["triangles"].get<size_t>(), g["b"]["triangles"].get<size_t>(),
            g["a"]["area_mm2"].get<double>(), g["b"]["area_mm2"].get<double>(),
            g["area_difference_mm2"].get<double>(), g["area_difference_percent"].get<double>(),
            g["a"]["volume_mm3"].get<double>(), g["b"]["volume_mm3"].get<double>(),
            g["volume_difference_mm3"].get<double>(), g["volume_difference_percent"].get<double>());
        md << buf;
        md << "| distance | mean mm | RMS mm | p95 mm | max mm | signed mean mm |\n"
              "|---|---:|---:|---:|---:|---:|\n";
        for (const char* key : {"a_to_b", "b_to_a", "symmetric"}) {
            const auto& s = g[key];
            std::snprintf(buf, sizeof(buf), "| %s | %.4f | %.4f | %.4f | %.4f | %+.4f |\n", key,
                          s["mean_mm"].get<double>(), s["rms_mm"].get<double>(),
                          s["p95_mm"].get<double>(), s["max_mm"].get<double>(),
                          s["signed_mean_mm"].get<double>());
            md << buf;
        }
        md << "\nLargest differences:\n\n| surface | position mm | signed distance mm |\n"
              "|---|---|---:|\n";
        for (const auto& l : g["largest_differences"]) {
            std::snprintf(buf, sizeof(buf), "| %s | (%.2f, %.2f, %.2f) | %+.4f |\n",
                          l["surface"].get<std::string>() == "a" ? "A" : "B",
                          l["position"][0].get<double>(), l["position"][1].get<double>(),
                          l["position"][2].get<double>(), l["signed_distance_mm"].get<double>());
            md << buf;
        }
        if (g.contains("files")) {
            std::snprintf(buf, sizeof(buf),
                          "\nHeat maps: A coloured by its signed distance to B (blue -%.4g mm, "
                          "inside B .. grey 0 .. red +%.4g mm, outside B), B by its signed "
                          "distance to A (scale %.4g mm).\n\n",
                          g["heat_map_scale_a_to_b_mm"].get<double>(),
                          g["heat_map_scale_a_to_b_mm"].get<double>(),
                          g["heat_map_scale_b_to_a_mm"].get<double>());
            md << buf;
            for (const auto& f : g["files"]) {
                const std::string name = std::filesystem::path(f.get<std::string>()).filename();
                if (name.size() > 4 && name.substr(name.size() - 4) == ".png")
                    md << "![" << name << "](" << name << ")\n";
                else
                    md << "- `" << name << "`\n";
            }
        }
    }
    return md.str();
}

void runCompare(const CompareArgs& args) {
    if (args.width <= 0 || args.height <= 0 || args.width > 16384 || args.height > 16384)
        throw Error("compare: --width and --height must be in 1..16384");
    if (args.scale < 0 || !std::isfinite(args.scale))
        throw Error("compare: --scale must be a positive number of mm");
    const std::vector<std::string> views = splitList(args.views);
    if (!args.outDir.empty())
        for (const auto& v : views)
            cameraPresetDirection(v); // unknown view: fail before work

    CompareOptions options;
    options.isoValue = args.iso;
    nlohmann::json doc;
    doc["a_file"] = args.a;
    doc["b_file"] = args.b;
    doc["grids"] = nlohmann::json::array();
    for (const auto& [ga, gb] : pairsToCompare(args)) {
        SurfaceComparison c = compareSurfaces(*ga, *gb, options);
        c.measuresA.label = args.a;
        c.measuresB.label = args.b;
        nlohmann::json g = comparisonJson(c);
        if (!args.outDir.empty()) {
            const double scaleAToB =
                args.scale > 0 ? args.scale : std::max(c.aToBStats.maxMm, 1e-6);
            const double scaleBToA =
                args.scale > 0 ? args.scale : std::max(c.bToAStats.maxMm, 1e-6);
            g["heat_map_scale_a_to_b_mm"] = scaleAToB;
            g["heat_map_scale_b_to_a_mm"] = scaleBToA;
            g["files"] = writeHeatMaps(c, args, views, scaleAToB, scaleBToA);
        }
        if (!args.json) printComparison(c, args);
        doc["grids"].push_back(g);
    }
    if (!args.outDir.empty()) {
        namespace fs = std::filesystem;
        const std::string json = (fs::path(args.outDir) / "comparison.json").string();
        const std::string md = (fs::path(args.outDir) / "comparison.md").string();
        writeTextFileAtomically(json, doc.dump(2) + "\n");
        writeTextFileAtomically(md, markdownOf(doc));
        if (!args.json) std::printf("wrote %s, %s and the heat maps\n", json.c_str(), md.c_str());
    }
    if (args.json) std::cout << doc.dump(2) << "\n";
}

} // namespace

void addCompareCommand(CLI::App& app) {
    auto args = std::make_shared<CompareArgs>();
    auto* cmd = app.add_subcommand(
        "compare", "Compare the iso-surfaces of two level-set files (any voxel sizes): symmetric "
                   "surface distance (mean, RMS, p95, Hausdorff, mm), areas, volumes and where "
                   "they differ most; heat-map meshes and images with --out-dir");
    cmd->add_option("a", args->a, "first .vdb file (A)")->required();
    cmd->add_option("b", args->b, "second .vdb file (B)")->required();
    cmd->add_option("--grid", args->grid,
                    "grid to compare (default: every level-set name both files have)");
    cmd->add_option("--grid-b", args->gridB, "grid of B when its name differs from --grid");
    cmd->add_flag("--json", args->json, "print the results as JSON instead of a table");
    cmd->add_option(
        "--out-dir", args->outDir,
        "write comparison.json, comparison.md, GRID_a_to_b.ply / GRID_b_to_a.ply "
        "(vertex colours = signed distance to the other surface) and "
        "GRID_a_to_b_VIEW.png / GRID_b_to_a_VIEW.png / GRID_largestN.png (close-ups of the "
        "3 largest differences) here");
    cmd->add_option("--views", args->views, "views of the heat-map images (comma-separated)")
        ->capture_default_str();
    cmd->add_option("--scale", args->scale,
                    "distance (mm) shown fully red / blue in the heat maps (default: each "
                    "direction's maximum distance)");
    cmd->add_option("--iso", args->iso, "iso value of both surfaces (mm)")->capture_default_str();
    cmd->add_option("--width", args->width, "heat-map image width (pixels)")->capture_default_str();
    cmd->add_option("--height", args->height, "heat-map image height (pixels)")
        ->capture_default_str();
    cmd->callback([args] { runCompare(*args); });
}

} // namespace handvdb::cli

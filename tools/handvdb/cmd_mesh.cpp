// handvdb mesh: polygonise the level-set grids of a .vdb file into coloured PLY/OBJ meshes.
#include "Commands.h"

#include "core/Error.h"
#include "core/OrganColors.h"
#include "io/MeshWriter.h"
#include "io/VdbFile.h"
#include "polygonize/MarchingTetrahedra.h"

#include <openvdb/openvdb.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace handvdb::cli {

namespace {

struct MeshArgs {
    std::string input;
    std::string grid;
    std::string outDir;
    std::string format = "ply";
};

/// A grid name as a file name: anything but letters, digits, '-', '_' and '.' becomes '_'.
std::string indexedFileStem(const std::string& name, size_t index) {
    if (name.empty()) return "grid" + std::to_string(index);
    std::string s = name;
    for (char& c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
            c = '_';
    return s;
}

std::vector<openvdb::FloatGrid::Ptr> readLevelSets(const MeshArgs& args) {
    if (!std::filesystem::is_regular_file(args.input)) throw Error(args.input + ": no such file");
    checkVdbFile(args.input);
    openvdb::GridPtrVecPtr grids;
    std::vector<std::string> names;
    try {
        openvdb::io::File file(args.input);
        file.open();
        for (auto it = file.beginName(); it != file.endName(); ++it)
            names.push_back(it.gridName());
        if (!args.grid.empty()) {
            if (!file.hasGrid(args.grid)) {
                std::string list;
                for (const std::string& n : names)
                    list += (list.empty() ? "" : ", ") + n;
                throw Error(args.input + ": no grid named '" + args.grid +
                            "' (grids: " + (list.empty() ? std::string("none") : list) + ")");
            }
            grids = std::make_shared<openvdb::GridPtrVec>();
            grids->push_back(file.readGrid(args.grid));
        } else {
            grids = file.getGrids();
        }
        file.close();
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(args.input + ": cannot read OpenVDB file: " + e.what());
    }

    std::vector<openvdb::FloatGrid::Ptr> levelSets;
    for (const auto& g : *grids) {
        auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
        const bool isLevelSet = fg && fg->getGridClass() == openvdb::GRID_LEVEL_SET;
        if (isLevelSet)
            levelSets.push_back(fg);
        else if (!args.grid.empty())
            throw Error(args.input + ": grid '" + args.grid + "' is not a float level set (" +
                        g->valueType() + ", class " +
                        openvdb::GridBase::gridClassToString(g->getGridClass()) + ")");
    }
    if (levelSets.empty()) throw Error(args.input + ": no float level-set grids in the file");
    return levelSets;
}

void runMesh(const MeshArgs& args) {
    const auto levelSets = readLevelSets(args);
    std::vector<OrganMesh> organs;
    const bool ply = args.format == "ply";
    for (size_t i = 0; i < levelSets.size(); ++i) {
        const openvdb::FloatGrid& grid = *levelSets[i];
        OrganMesh organ{grid.getName(), marchingTetrahedra(grid)};
        const std::string path = (std::filesystem::path(args.outDir) /
                                  (indexedFileStem(grid.getName(), i) + (ply ? ".ply" : ".obj")))
                                     .string();
        if (ply)
            writeMeshPly(organ.mesh, organColor(organ.organ), path);
        else
            writeMeshObj(organ.mesh, indexedFileStem(grid.getName(), i), organColor(organ.organ),
                         path);
        char line[512];
        std::snprintf(line, sizeof(line),
                      "%s: %zu triangles, area %.2f mm^2, volume %.2f mm^3 -> %s",
                      grid.getName().c_str(), organ.mesh.triangles.size(), meshArea(organ.mesh),
                      meshVolume(organ.mesh), path.c_str());
        std::cout << line << "\n";
        if (organ.organ.empty()) organ.organ = indexedFileStem(organ.organ, i);
        organs.push_back(std::move(organ));
    }
    const std::string scene =
        (std::filesystem::path(args.outDir) / (ply ? "scene.ply" : "scene.obj")).string();
    if (ply)
        writeScenePly(organs, scene);
    else
        writeSceneObj(organs, scene);
    std::cout << "scene: " << organs.size() << " grid" << (organs.size() == 1 ? "" : "s") << " -> "
              << scene << "\n";
}

} // namespace

void addMeshCommand(CLI::App& app) {
    auto args = std::make_shared<MeshArgs>();
    auto* cmd = app.add_subcommand(
        "mesh", "Polygonise float level-set grids with marching tetrahedra into coloured meshes "
                "(one file per grid plus scene.ply / scene.obj; mm, outward normals)");
    cmd->add_option("file", args->input, "input .vdb file")->required();
    cmd->add_option("--grid", args->grid,
                    "mesh only the grid with this name (default: every float level set)");
    cmd->add_option("--out-dir", args->outDir, "folder for the mesh files (created if missing)")
        ->required();
    cmd->add_option("--format", args->format, "mesh file format")
        ->check(CLI::IsMember({"ply", "obj"}))
        ->capture_default_str();
    cmd->callback([args] { runMesh(*args); });
}

} // namespace handvdb::cli

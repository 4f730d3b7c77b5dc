#include "Commands.h"

#include "io/VdbFile.h"

#include <cstdio>

namespace handvdb::cli {

void addInfoCommand(CLI::App& app) {
    auto path = std::make_shared<std::string>();
    auto* cmd =
        app.add_subcommand("info", "Print the grids of a .vdb file: class, voxel counts, bounds");
    cmd->add_option("file", *path, ".vdb file")->required();
    cmd->callback([path] {
        VdbMetadata meta;
        const auto grids = readVdbFile(*path, &meta);
        std::printf("%s\n", path->c_str());
        for (const auto& [k, v] : meta.strings)
            std::printf("  %s: %s\n", k.c_str(),
                        v.size() > 120 ? (v.substr(0, 117) + "...").c_str() : v.c_str());
        for (const auto& [k, v] : meta.numbers)
            std::printf("  %s: %g\n", k.c_str(), v);
        for (const auto& g : grids) {
            const openvdb::CoordBBox box = g->evalActiveVoxelBoundingBox();
            const openvdb::BBoxd world = g->transform().indexToWorld(box);
            std::printf("grid %-8s %-6s %-10s voxel %.4g mm  %12llu active voxels  %8.2f MB\n",
                        g->getName().c_str(), g->valueType().c_str(),
                        openvdb::GridBase::gridClassToString(g->getGridClass()).c_str(),
                        g->voxelSize().x(), (unsigned long long)g->activeVoxelCount(),
                        double(g->memUsage()) / 1e6);
            std::printf("     bounds index [%d %d %d]..[%d %d %d]  world mm [%.1f %.1f "
                        "%.1f]..[%.1f %.1f %.1f]\n",
                        box.min().x(), box.min().y(), box.min().z(), box.max().x(), box.max().y(),
                        box.max().z(), world.min().x(), world.min().y(), world.min().z(),
                        world.max().x(), world.max().y(), world.max().z());
        }
    });
}

} // namespace handvdb::cli

#include "render/VdbScene.h"

#include "io/VdbFile.h"

#include "core/Error.h"
#include "polygonize/MarchingTetrahedra.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <filesystem>

namespace handvdb {

std::vector<std::string> standardOrganNames() {
    return {"bone", "tendon", "muscle", "skin"};
}

RenderScene loadVdbScene(const std::string& path, const std::vector<std::string>& organs,
                         double skinOpacity) {
    if (!(skinOpacity >= 0.0 && skinOpacity <= 1.0))
        throw Error("skin opacity must be in [0, 1], got " + std::to_string(skinOpacity));
    if (!std::filesystem::exists(path)) throw Error(path + ": no such file");
    checkVdbFile(path);
    openvdb::initialize();
    openvdb::io::File file(path);
    std::vector<std::string> present;
    std::vector<openvdb::GridBase::Ptr> grids;
    std::vector<std::string> wanted;
    try {
        file.open();
        for (auto it = file.beginName(); it != file.endName(); ++it)
            present.push_back(*it);
        wanted = organs;
        if (wanted.empty())
            for (const auto& name : standardOrganNames())
                if (file.hasGrid(name)) wanted.push_back(name);
        std::string list;
        for (const auto& n : present)
            list += (list.empty() ? "" : ", ") + n;
        if (wanted.empty())
            throw Error(path + ": no organ grid (bone, tendon, muscle, skin) in the file (has: " +
                        (list.empty() ? std::string("nothing") : list) + ")");
        for (const auto& name : wanted) {
            if (!file.hasGrid(name))
                throw Error(path + ": grid '" + name + "' not found (has: " +
                            (list.empty() ? std::string("nothing") : list) + ")");
            grids.push_back(file.readGrid(name));
        }
        file.close();
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path + ": cannot read VDB file: " + e.what());
    }
    RenderScene scene;
    for (size_t k = 0; k < grids.size(); ++k) {
        auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(grids[k]);
        if (!grid)
            throw Error(path + ": grid '" + wanted[k] + "' is not a float grid (" +
                        grids[k]->valueType() + ")");
        scene.organs.push_back(meshOrgan(wanted[k], marchingTetrahedra(*grid),
                                         wanted[k] == "skin" ? skinOpacity : 1.0));
    }
    return scene;
}

} // namespace handvdb

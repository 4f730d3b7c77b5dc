#pragma once
/// @file VdbScene.h
/// @brief Render scenes from a .vdb file of organ level sets (grids bone, tendon, muscle, skin):
/// each grid is polygonised with our marching tetrahedra and drawn as a mesh. World mm.

#include "render/RenderScene.h"

#include <string>
#include <vector>

namespace handvdb {

/// @brief Names of the organ grids in the order they are drawn: bone, tendon, muscle, skin.
std::vector<std::string> standardOrganNames();

/// @brief Reads the named float grids from path and meshes each (marchingTetrahedra at iso 0).
/// organs empty: every standard organ present in the file. skinOpacity applies to the organ
/// named "skin". Throws handvdb::Error (one line) when the file is missing or corrupt, a named
/// grid is absent or not a float grid, or nothing is left to draw.
RenderScene loadVdbScene(const std::string& path, const std::vector<std::string>& organs = {},
                         double skinOpacity = 1.0);

} // namespace handvdb

#pragma once
/// @file RenderScene.h
/// @brief What the renderer draws: organs, each either a triangle mesh (e.g. marching tetrahedra
/// output) or an OrganField traced directly, with a colour and an opacity. World mm.

#include "core/TriangleMesh.h"
#include "field/Field.h"

#include <memory>
#include <string>
#include <vector>

namespace handvdb {

struct SceneOrgan {
    std::string name; ///< "bone", "tendon", "muscle", "skin" or any label
    /// Exactly one of mesh and field is set. A mesh must be closed; its orientation is fixed at
    /// render time (flipped when its signed volume is negative), so either winding works.
    std::shared_ptr<const TriangleMesh> mesh;
    std::shared_ptr<const OrganField> field;
    Vec3 color = Vec3(0.8, 0.8, 0.8); ///< display RGB in [0, 1]
    double opacity = 1.0;             ///< in [0, 1]; below 1 inner organs show through
};

struct RenderScene {
    std::vector<SceneOrgan> organs;
    /// Union of the organs' bounds (mesh vertices or field bounds), mm.
    Aabb bounds() const;
};

/// @brief Default display colour of an organ by name (core/OrganColors.h organColor, as RGB in
/// [0, 1]): bone ivory, tendon yellow, muscle red, skin a skin tone; anything else grey.
Vec3 defaultOrganColor(const std::string& name);

/// @brief An organ drawn from a mesh, coloured by defaultOrganColor(name).
SceneOrgan meshOrgan(const std::string& name, TriangleMesh mesh, double opacity = 1.0);
/// @brief An organ traced from its scalar function, coloured by defaultOrganColor(name).
SceneOrgan fieldOrgan(const std::string& name, OrganField field, double opacity = 1.0);

} // namespace handvdb

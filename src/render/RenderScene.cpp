#include "render/RenderScene.h"

#include "core/OrganColors.h"

namespace handvdb {

Aabb RenderScene::bounds() const {
    Aabb b;
    for (const auto& organ : organs) {
        if (organ.mesh) b.expand(organ.mesh->bounds());
        if (organ.field) b.expand(organ.field->bounds());
    }
    return b;
}

Vec3 defaultOrganColor(const std::string& name) {
    const Rgb c = organColor(name);
    return Vec3(c.r, c.g, c.b) / 255.0;
}

SceneOrgan meshOrgan(const std::string& name, TriangleMesh mesh, double opacity) {
    SceneOrgan o;
    o.name = name;
    o.mesh = std::make_shared<const TriangleMesh>(std::move(mesh));
    o.color = defaultOrganColor(name);
    o.opacity = opacity;
    return o;
}

SceneOrgan fieldOrgan(const std::string& name, OrganField field, double opacity) {
    SceneOrgan o;
    o.name = name;
    o.field = std::make_shared<const OrganField>(std::move(field));
    o.color = defaultOrganColor(name);
    o.opacity = opacity;
    return o;
}

} // namespace handvdb

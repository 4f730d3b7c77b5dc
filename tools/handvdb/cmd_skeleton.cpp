// handvdb skeleton: write the built-in procedural right-hand skeleton as an OBJ.
#include "Commands.h"

#include "core/Error.h"
#include "io/SkeletonObj.h"
#include "skeleton/DefaultHand.h"

#include <iostream>
#include <memory>

namespace handvdb::cli {

void addSkeletonCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "skeleton",
        "Write the built-in adult right-hand skeleton (29 bones, MyoHand names and frame: mm, "
        "fingers -Y, palm -Z, thumb +X) as an OBJ with one group per bone");
    auto out = std::make_shared<std::string>();
    cmd->add_option("--out", *out, "output OBJ file (written atomically)")->required();
    cmd->callback([out] {
        const std::vector<NamedMesh> bones = buildDefaultHandSkeleton();
        writeSkeletonObj(bones, *out);
        size_t vertices = 0, triangles = 0;
        for (const NamedMesh& b : bones) {
            vertices += b.mesh.vertices.size();
            triangles += b.mesh.triangles.size();
        }
        std::cout << "wrote " << *out << ": " << bones.size() << " bones, " << vertices
                  << " vertices, " << triangles << " triangles\n";
    });
}

} // namespace handvdb::cli

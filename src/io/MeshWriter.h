#pragma once
/// @file MeshWriter.h
/// @brief Coloured triangle mesh files: PLY (binary little endian) and Wavefront OBJ with a
/// material library. Positions in mm (the mesh's world frame), triangles counter-clockwise seen
/// from outside. Every file is written atomically (io/AtomicFile.h): a failed write leaves the
/// previous file untouched.

#include "core/OrganColors.h"
#include "core/TriangleMesh.h"

#include <string>
#include <vector>

namespace handvdb {

/// @brief One organ's surface and the name that picks its colour (core/OrganColors.h).
struct OrganMesh {
    std::string organ;
    TriangleMesh mesh;
};

/// @brief Binary little-endian PLY: `vertex` with float x y z, float nx ny nz, uchar red green
/// blue (all vertices `color`), `face` with `list uchar int vertex_indices`. When the mesh has no
/// normals, area-weighted outward ones are written. Throws handvdb::Error for an index out of
/// range or a failed write.
void writeMeshPly(const TriangleMesh& mesh, const Rgb& color, const std::string& path);

/// @brief The same PLY layout with one colour per vertex (e.g. a heat map of distances);
/// vertexColors.size() must equal the vertex count (handvdb::Error otherwise).
void writeMeshPlyVertexColors(const TriangleMesh& mesh, const std::vector<Rgb>& vertexColors,
                              const std::string& path);

/// @brief Wavefront OBJ (`v`, `vn`, `f a//a b//b c//c`, one object and material named
/// `materialName`) plus its material library at `path` with the extension replaced by `.mtl`
/// (`newmtl materialName`, `Kd` = color / 255). Floats are written in their shortest exact form.
void writeMeshObj(const TriangleMesh& mesh, const std::string& materialName, const Rgb& color,
                  const std::string& path);

/// @brief All organs in one PLY, each organ's vertices in its organColor(); vertex and face blocks
/// follow the order of `organs` (header comments `organ NAME VERTICES TRIANGLES` list them).
void writeScenePly(const std::vector<OrganMesh>& organs, const std::string& path);

/// @brief All organs in one OBJ (one `o`/`usemtl` block per organ) with one `.mtl` holding each
/// organ's material (named after the organ, Kd = organColor()).
void writeSceneObj(const std::vector<OrganMesh>& organs, const std::string& path);

/// @brief The material library path for an OBJ path: the extension replaced by `.mtl`.
std::string mtlPathFor(const std::string& objPath);

} // namespace handvdb

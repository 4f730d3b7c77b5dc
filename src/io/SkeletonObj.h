#pragma once
/// @file SkeletonObj.h
/// @brief Skeleton meshes grouped per bone: Wavefront OBJ (one `o`/`g` group per bone) and folders
/// of per-bone STL files. Positions in mm in the file's own frame; normals outward.

#include "core/TriangleMesh.h"

#include <string>
#include <vector>

namespace handvdb {

/// @brief Reads an OBJ with one `g` or `o` group per bone (polygons are fan-triangulated; `v`,
/// `v//vn`, `v/vt/vn` and negative indices accepted). Each bone's mesh holds only the vertices its
/// faces use. When the file has no `vn`, normals are area-weighted and oriented outward.
/// Throws handvdb::Error "FILE:LINE: ..." for malformed input.
std::vector<NamedMesh> readSkeletonObj(const std::string& path);

/// @brief Writes bones as OBJ in the same layout as the MyoHand data (`o`/`g` name, `v`, `vn`,
/// `f a//a b//b c//c`, 1-based), with fixed decimals so the bytes are deterministic. Atomic write.
void writeSkeletonObj(const std::vector<NamedMesh>& bones, const std::string& path);

/// @brief Reads one STL file (binary or ASCII) as one mesh; coincident corners are welded so the
/// triangles share vertices; normals are area-weighted and oriented outward.
TriangleMesh readStl(const std::string& path);

/// @brief Reads a skeleton from an OBJ file, one STL file, or a folder of STL files (one bone per
/// file, named after the file without extension, sorted by name).
std::vector<NamedMesh> readSkeleton(const std::string& path);

/// @brief Merges vertices closer than toleranceMm (keeping the first), remaps triangles, drops
/// triangles that collapse, and averages the normals of merged vertices when present.
void weldVertices(TriangleMesh& mesh, double toleranceMm);

} // namespace handvdb

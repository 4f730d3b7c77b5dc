#pragma once
/// @file Validation.h
/// @brief Mesh-versus-function validation: the same organ and view rendered from its marching
/// tetrahedra mesh and from its scalar function, compared pixel by pixel (ImageCompare.h).

#include "render/ImageCompare.h"

#include <string>
#include <vector>

namespace handvdb {

struct OrganValidation {
    std::string organ;
    std::string view;
    ImageComparison comparison; ///< a = mesh render, b = function render
    RenderImage meshImage;
    RenderImage fieldImage;
};

/// @brief For every organ (fields[k] with its mesh meshes[k]) and every named view framed on
/// bounds (mm; usually the whole hand's), renders the organ alone both ways and compares.
/// Throws handvdb::Error when the sizes of fields and meshes differ or a view name is unknown.
std::vector<OrganValidation> validateRenders(const std::vector<OrganField>& fields,
                                             const std::vector<TriangleMesh>& meshes,
                                             const std::vector<std::string>& views,
                                             const Aabb& bounds, int width, int height,
                                             const RenderOptions& options = {});

/// @brief Writes ORGAN_VIEW_mesh.png, ORGAN_VIEW_field.png and ORGAN_VIEW_diff.png per result and
/// validation.json (all metrics; definitions in docs/rendering.md) into dir, atomically.
void writeValidation(const std::string& dir, const std::vector<OrganValidation>& results);

} // namespace handvdb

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

/// What a validation run was made from, written into its reports.
struct ValidationContext {
    std::string rig;        ///< rig file (or any label of the source)
    std::string pose;       ///< pose file; empty = rest pose
    double voxelSizeMm = 0; ///< grid the meshes were sampled at; 0 = unknown
    /// Depth difference (mm) at which the diff image turns black where both renders cover.
    double diffDepthScaleMm = 0.1;
};

/// @brief Writes ORGAN_VIEW_mesh.png, ORGAN_VIEW_field.png and ORGAN_VIEW_diff.png per result,
/// validation.json ({"context": ..., "results": [per organ and view: all metrics]}) and
/// validation.md (the same as a table) into dir, each file atomically. Metric definitions:
/// docs/rendering.md.
void writeValidation(const std::string& dir, const std::vector<OrganValidation>& results,
                     const ValidationContext& context = {});

/// @brief The results as a Markdown table (organ, view, covered pixels, silhouette mismatch %,
/// mean and max depth difference mm, mean depth difference in voxels when the voxel size is known).
std::string validationMarkdown(const std::vector<OrganValidation>& results,
                               const ValidationContext& context = {});

} // namespace handvdb

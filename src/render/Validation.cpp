#include "render/Validation.h"

#include "core/Error.h"
#include "io/AtomicFile.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>

namespace handvdb {

std::vector<OrganValidation> validateRenders(const std::vector<OrganField>& fields,
                                             const std::vector<TriangleMesh>& meshes,
                                             const std::vector<std::string>& views,
                                             const Aabb& bounds, int width, int height,
                                             const RenderOptions& options) {
    if (fields.size() != meshes.size())
        throw Error("validate: " + std::to_string(fields.size()) + " fields but " +
                    std::to_string(meshes.size()) + " meshes");
    std::vector<OrganValidation> results;
    for (const auto& view : views) {
        const Camera camera = cameraPreset(view, bounds, width, height);
        for (size_t k = 0; k < fields.size(); ++k) {
            RenderScene meshScene, fieldScene;
            meshScene.organs.push_back(meshOrgan(fields[k].name(), meshes[k]));
            fieldScene.organs.push_back(fieldOrgan(fields[k].name(), fields[k]));
            OrganValidation v;
            v.organ = fields[k].name();
            v.view = view;
            v.meshImage = renderScene(meshScene, camera, options);
            v.fieldImage = renderScene(fieldScene, camera, options);
            v.comparison = compareRenders(v.meshImage, v.fieldImage);
            results.push_back(std::move(v));
        }
    }
    return results;
}

std::string validationMarkdown(const std::vector<OrganValidation>& results,
                               const ValidationContext& context) {
    std::ostringstream md;
    md << "# Mesh vs function validation\n\n";
    if (!context.rig.empty()) md << "- rig: `" << context.rig << "`\n";
    md << "- pose: " << (context.pose.empty() ? std::string("rest") : "`" + context.pose + "`")
       << "\n";
    if (context.voxelSizeMm > 0) md << "- voxel: " << context.voxelSizeMm << " mm\n";
    if (!results.empty())
        md << "- image: " << results.front().meshImage.width << " x "
           << results.front().meshImage.height << "\n";
    md << "\nmesh = marching tetrahedra of the sampled grid, function = the organ's scalar "
          "function ray-traced directly. Silhouette mismatch: pixels covered by exactly one of "
          "the two, in % of those covered by either. Depth: |mesh - function| over pixels covered "
          "by both.\n\n";
    md << "| organ | view | covered (mesh / function) | silhouette mismatch % | mean depth diff mm "
          "| max depth diff mm |"
       << (context.voxelSizeMm > 0 ? " mean depth diff / voxel |" : "") << "\n";
    md << "| --- | --- | --- | --- | --- | --- |" << (context.voxelSizeMm > 0 ? " --- |" : "")
       << "\n";
    char buf[256];
    for (const auto& v : results) {
        const ImageComparison& c = v.comparison;
        std::snprintf(buf, sizeof buf, "| %s | %s | %zu / %zu | %.3f | %.4f | %.3f |",
                      v.organ.c_str(), v.view.c_str(), c.coveredA, c.coveredB,
                      c.silhouetteMismatchPercent, c.meanDepthDifference, c.maxDepthDifference);
        md << buf;
        if (context.voxelSizeMm > 0) {
            std::snprintf(buf, sizeof buf, " %.3f |", c.meanDepthDifference / context.voxelSizeMm);
            md << buf;
        }
        md << "\n";
    }
    return md.str();
}

void writeValidation(const std::string& dir, const std::vector<OrganValidation>& results,
                     const ValidationContext& context) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& v : results) {
        const std::string stem = dir + "/" + v.organ + "_" + v.view;
        writePng(stem + "_mesh.png", toPngImage(v.meshImage));
        writePng(stem + "_field.png", toPngImage(v.fieldImage));
        writePng(stem + "_diff.png",
                 diffImage(v.meshImage, v.fieldImage, context.diffDepthScaleMm));
        const ImageComparison& c = v.comparison;
        list.push_back(
            {{"organ", v.organ},
             {"view", v.view},
             {"width", v.meshImage.width},
             {"height", v.meshImage.height},
             {"covered_mesh", c.coveredA},
             {"covered_field", c.coveredB},
             {"covered_both", c.coveredBoth},
             {"only_mesh", c.coveredOnlyA},
             {"only_field", c.coveredOnlyB},
             {"organ_mismatch", c.organMismatch},
             {"silhouette_mismatch_percent_of_union", c.silhouetteMismatchPercent},
             {"silhouette_mismatch_percent_of_image", c.silhouetteMismatchPercentOfImage},
             {"mean_depth_difference_mm", c.meanDepthDifference},
             {"max_depth_difference_mm", c.maxDepthDifference}});
    }
    nlohmann::json ctx = {{"rig", context.rig},
                          {"pose", context.pose.empty() ? std::string("rest") : context.pose},
                          {"diff_depth_scale_mm", context.diffDepthScaleMm},
                          {"units", "mm"}};
    if (context.voxelSizeMm > 0) ctx["voxel_size_mm"] = context.voxelSizeMm;
    const nlohmann::json report = {{"context", ctx}, {"results", list}};
    writeTextFileAtomically(dir + "/validation.json", report.dump(2) + "\n");
    writeTextFileAtomically(dir + "/validation.md", validationMarkdown(results, context));
}

} // namespace handvdb

#include "render/Validation.h"

#include "core/Error.h"
#include "io/AtomicFile.h"

#include <nlohmann/json.hpp>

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

void writeValidation(const std::string& dir, const std::vector<OrganValidation>& results) {
    nlohmann::json report = nlohmann::json::array();
    for (const auto& v : results) {
        const std::string stem = dir + "/" + v.organ + "_" + v.view;
        writePng(stem + "_mesh.png", toPngImage(v.meshImage));
        writePng(stem + "_field.png", toPngImage(v.fieldImage));
        writePng(stem + "_diff.png", diffImage(v.meshImage, v.fieldImage));
        const ImageComparison& c = v.comparison;
        report.push_back({{"organ", v.organ},
                          {"view", v.view},
                          {"width", v.meshImage.width},
                          {"height", v.meshImage.height},
                          {"covered_mesh", c.coveredA},
                          {"covered_field", c.coveredB},
                          {"covered_both", c.coveredBoth},
                          {"only_mesh", c.coveredOnlyA},
                          {"only_field", c.coveredOnlyB},
                          {"silhouette_mismatch_percent_of_union", c.silhouetteMismatchPercent},
                          {"silhouette_mismatch_percent_of_image",
                           c.silhouetteMismatchPercentOfImage},
                          {"mean_depth_difference_mm", c.meanDepthDifference},
                          {"max_depth_difference_mm", c.maxDepthDifference}});
    }
    writeTextFileAtomically(dir + "/validation.json", report.dump(2) + "\n");
}

} // namespace handvdb

#include "pipeline/Demo.h"

#include "core/OrganColors.h"
#include "io/MeshWriter.h"
#include "io/PngIo.h"
#include "io/SkeletonObj.h"
#include "pipeline/Frame.h"
#include "polygonize/MarchingTetrahedra.h"
#include "render/Camera.h"
#include "render/Renderer.h"
#include "skeleton/DefaultHand.h"

#include <chrono>
#include <cstdio>

namespace handvdb {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string format(const char* fmt, double a, double b = 0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, fmt, a, b);
    return buf;
}

} // namespace

DemoReport runDemo(const std::string& outDir, const DemoOptions& options) {
    DemoReport report;
    auto t0 = std::chrono::steady_clock::now();
    // The built-in hand goes through exactly the steps real data does.
    const std::vector<NamedMesh> bones = buildDefaultHandSkeleton();
    const std::string skeletonPath = outDir + "/skeleton.obj";
    writeSkeletonObj(bones, skeletonPath);
    Rig rig = buildRig(readSkeleton(skeletonPath));
    rig.source = skeletonPath;
    const std::string rigPath = outDir + "/rig.json";
    writeRigFile(rig, rigPath);
    report.files.insert(report.files.end(), {skeletonPath, rigPath});
    report.lines.push_back(format("rigged %.0f bones in %.2f s", double(rig.bones.size()), secondsSince(t0)));

    t0 = std::chrono::steady_clock::now();
    FrameOptions frameOptions;
    frameOptions.voxelSizeMm = options.voxelSizeMm;
    const FrameResult frame = sampleFrame(rig, restPose(rig), frameOptions);
    const std::string vdbPath = outDir + "/hand_0001.vdb";
    writeFrameVdb(frame, vdbPath);
    report.files.push_back(vdbPath);
    report.lines.push_back(format("sampled the level sets at %.2f mm in %.2f s", options.voxelSizeMm,
                                  secondsSince(t0)));

    t0 = std::chrono::steady_clock::now();
    std::vector<OrganMesh> meshes;
    RenderScene scene;
    for (const auto& grid : frame.grids) {
        auto levelSet = openvdb::gridPtrCast<openvdb::FloatGrid>(grid);
        OrganMesh organ{grid->getName(), marchingTetrahedra(*levelSet)};
        const std::string path = outDir + "/meshes/" + organ.organ + ".ply";
        writeMeshPly(organ.mesh, organColor(organ.organ), path);
        report.files.push_back(path);
        scene.organs.push_back(meshOrgan(organ.organ, organ.mesh));
        meshes.push_back(std::move(organ));
    }
    const std::string scenePath = outDir + "/meshes/scene.ply";
    writeScenePly(meshes, scenePath);
    report.files.push_back(scenePath);
    report.lines.push_back(format("meshed with marching tetrahedra in %.2f s", secondsSince(t0)));

    t0 = std::chrono::steady_clock::now();
    for (const std::string view : {"palmar", "dorsal"}) {
        const Camera camera =
            cameraPreset(view, scene.bounds(), options.imageWidth, options.imageHeight);
        const std::string path = outDir + "/renders/" + view + ".png";
        writePng(path, toPngImage(renderScene(scene, camera)));
        report.files.push_back(path);
    }
    report.lines.push_back(format("rendered palmar and dorsal views in %.2f s", secondsSince(t0)));
    return report;
}

} // namespace handvdb

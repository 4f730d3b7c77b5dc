#include "pipeline/Animate.h"

#include "core/Clock.h"
#include "core/Error.h"
#include "core/OrganColors.h"
#include "io/AtomicFile.h"
#include "io/MeshWriter.h"
#include "io/PngIo.h"
#include "pipeline/Frame.h"
#include "pipeline/HandBounds.h"
#include "pipeline/ProgressBar.h"
#include "polygonize/MarchingTetrahedra.h"
#include "render/Camera.h"
#include "render/Renderer.h"

#include <openvdb/tools/Composite.h>
#include <openvdb/tools/LevelSetUtil.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace handvdb {

namespace {

/// Room around the posed bones' box for the soft tissue (skin lies within about 10 mm of bone,
/// docs/animation.md), so that renders framed on bones still hold the whole hand.
constexpr double kSoftTissuePaddingMm = 10.0;

/// OpenVDB's file header: magic (8 bytes), file version and library major/minor (3 x 4), the
/// grid-offsets flag (1), then the UUID as 36 characters.
constexpr size_t kUuidOffset = 21, kUuidLength = 36;

bool looksLikeUuid(const std::string& s) {
    if (s.size() != kUuidLength) return false;
    for (size_t i = 0; i < s.size(); ++i) {
        const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
        if (dash != (s[i] == '-')) return false;
        if (!dash && !std::isxdigit(static_cast<unsigned char>(s[i]))) return false;
    }
    return true;
}

uint64_t fnv1a(const std::string& bytes, size_t skipFrom, size_t skipTo, uint64_t h) {
    for (size_t i = 0; i < bytes.size(); ++i) {
        if (i >= skipFrom && i < skipTo) continue;
        h ^= static_cast<unsigned char>(bytes[i]);
        h *= 1099511628211ull;
    }
    return h;
}

/// Replaces the random UUID in the header of the .vdb at path by a content hash (a version 8,
/// "custom", RFC 9562 UUID), so equal grids and metadata give equal files.
void stampContentUuid(const std::string& path, const std::string& nameForErrors) {
    std::string bytes;
    {
        std::ifstream in(path, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    if (bytes.size() < kUuidOffset + kUuidLength ||
        !looksLikeUuid(bytes.substr(kUuidOffset, kUuidLength)))
        throw Error(nameForErrors + ": unexpected OpenVDB header (no UUID at byte 21)");
    const uint64_t hi =
        fnv1a(bytes, kUuidOffset, kUuidOffset + kUuidLength, 14695981039346656037ull);
    const uint64_t lo =
        fnv1a(bytes, kUuidOffset, kUuidOffset + kUuidLength, hi ^ 0x9e3779b97f4a7c15ull);
    unsigned char u[16];
    for (int i = 0; i < 8; ++i)
        u[i] = uint8_t(hi >> (56 - 8 * i)), u[8 + i] = uint8_t(lo >> (56 - 8 * i));
    u[6] = uint8_t((u[6] & 0x0f) | 0x80); // version 8
    u[8] = uint8_t((u[8] & 0x3f) | 0x80); // RFC variant
    char text[kUuidLength + 1];
    std::snprintf(text, sizeof text,
                  "%02x%02x%02x%02x-%02x%02x-%02x%02x-%02x%02x-%02x%02x%02x%02x%02x%02x", u[0],
                  u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8], u[9], u[10], u[11], u[12], u[13],
                  u[14], u[15]);
    std::fstream out(path, std::ios::binary | std::ios::in | std::ios::out);
    out.seekp(std::streamoff(kUuidOffset));
    out.write(text, std::streamsize(kUuidLength));
    out.close();
    if (!out) throw Error(nameForErrors + ": cannot write the file header");
}

std::string frameTag(int frame) {
    return "frame " + std::to_string(frame);
}

} // namespace

FrameSpan parseFrameSpan(const std::string& text, int frameCount) {
    if (text.empty()) return FrameSpan{1, frameCount};
    auto whole = [&](const std::string& s) {
        if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos)
            throw Error("--frames '" + text + "': expected A-B or A (frame numbers from 1)");
        return std::stoi(s);
    };
    const auto dash = text.find('-');
    FrameSpan span;
    span.first = whole(text.substr(0, dash));
    span.last = dash == std::string::npos ? span.first : whole(text.substr(dash + 1));
    if (span.first < 1 || span.last < span.first || span.last > frameCount)
        throw Error("--frames " + text + ": the animation has frames 1-" +
                    std::to_string(frameCount) +
                    " (A-B with 1 <= A <= B <= " + std::to_string(frameCount) + ")");
    return span;
}

std::string sequenceFileName(const std::string& stem, int frame, const std::string& extension) {
    char number[16];
    std::snprintf(number, sizeof number, "%04d", frame);
    return stem + "_" + number + "." + extension;
}

FrameOptions animationFrameOptions(const AnimateOptions& options) {
    FrameOptions frame;
    frame.voxelSizeMm = options.voxelSizeMm;
    frame.skinSmoothingMm = options.skinSmoothingMm;
    return frame;
}

AnimationPlan planAnimation(const Rig& rig, const Animation& animation,
                            const AnimateOptions& options) {
    checkFrameOptions(rig, animationFrameOptions(options));
    for (const std::string& view : options.renderViews)
        cameraPresetDirection(view);
    AnimationPlan plan;
    const int count = animation.frameCount();
    plan.frames = options.frames.count() > 0 ? options.frames : FrameSpan{1, count};
    if (plan.frames.first < 1 || plan.frames.last > count)
        throw Error(animation.source + ": frames " + std::to_string(plan.frames.first) + "-" +
                    std::to_string(plan.frames.last) + " asked, the animation has 1-" +
                    std::to_string(count));
    const std::vector<JointRange> ranges = jointRanges(rig);
    JointLimitLog log;
    for (int f = 1; f <= count; ++f) {
        Pose pose = poseAtFrame(rig, animation, f);
        if (clampToJointRanges(rig, ranges, f, pose, log) > 0 && options.strict) {
            // The first angle clamped at this frame.
            const LimitExcess* e = nullptr;
            for (const LimitExcess& x : log.excesses)
                if (!e && x.lastFrame == f) e = &x;
            const AngleRange& r = ranges[size_t(e->bone)].channel(e->channel);
            const Pose rawPose = poseAtFrame(rig, animation, f); // unclamped; kept alive
            const JointAngles& raw = rawPose.angles[size_t(e->bone)];
            const double v = e->channel == 0   ? raw.flexDeg
                             : e->channel == 1 ? raw.abdDeg
                                               : raw.twistDeg;
            char value[96];
            std::snprintf(value, sizeof value, "%.4g deg is outside %.4g..%.4g", v, r.minDeg,
                          r.maxDeg);
            throw Error(animation.source + ": frame " + std::to_string(f) + ": joint " +
                        jointLabel(rig, e->bone) + " " + angleName(e->channel) + " " + value +
                        " (" + ranges[size_t(e->bone)].source +
                        "); --strict rejects it (without --strict it is clamped)");
        }
        pose.source = poseToJson(rig, pose);
        plan.viewBounds.expand(
            handViewBounds(rig, worldFromBone(rig, pose), "hand").dilated(kSoftTissuePaddingMm));
        if (f >= plan.frames.first && f <= plan.frames.last) plan.poses.push_back(std::move(pose));
    }
    plan.warnings = limitWarnings(rig, ranges, log);
    return plan;
}

openvdb::GridPtrVec densityGrids(const openvdb::GridPtrVec& levelSets) {
    openvdb::GridPtrVec fogs;
    openvdb::FloatGrid::Ptr combined;
    for (const auto& base : levelSets) {
        auto levelSet = openvdb::gridConstPtrCast<openvdb::FloatGrid>(base);
        if (!levelSet || levelSet->getGridClass() != openvdb::GRID_LEVEL_SET) continue;
        openvdb::FloatGrid::Ptr fog = levelSet->deepCopy();
        openvdb::tools::sdfToFogVolume(*fog);
        fog->setName(levelSet->getName() + "_density");
        if (!combined) {
            combined = fog->deepCopy();
        } else {
            openvdb::FloatGrid::Ptr other = fog->deepCopy();
            openvdb::tools::compMax(*combined, *other);
        }
        fogs.push_back(fog);
    }
    if (combined) {
        combined->setName("density");
        combined->setGridClass(openvdb::GRID_FOG_VOLUME);
        fogs.push_back(combined);
    }
    return fogs;
}

void writeSequenceVdb(const openvdb::GridPtrVec& grids, const VdbMetadata& metadata,
                      const std::string& path, bool halfFloat) {
    writeFileAtomically(path, [&](const std::string& tmp) {
        writeVdbFile(grids, metadata, tmp, halfFloat);
        stampContentUuid(tmp, path);
    });
}

AnimateReport animate(const Rig& rig, const Animation& animation, const AnimationPlan& plan,
                      const std::string& outDir, const AnimateOptions& options) {
    namespace fs = std::filesystem;
    const fs::path dir(outDir);
    const FrameOptions frameOptions = animationFrameOptions(options);
    const bool needMeshes = options.meshes || !options.renderViews.empty();
    AnimateReport report;
    ProgressBar bar(plan.frames.count(), options.progress);
    // What a frame leaves for the next (skin fits, raw samples): same frames, less work.
    FrameCache cache;
    for (int i = 0; i < plan.frames.count(); ++i) {
        const int f = plan.frames.first + i;
        const auto t0 = std::chrono::steady_clock::now();
        const std::string vdbPath = (dir / sequenceFileName(options.prefix, f, "vdb")).string();
        try {
            bar.update(i, frameTag(f) + ": sampling");
            const FrameResult frame = sampleFrame(rig, plan.poses[size_t(i)], frameOptions, &cache);
            openvdb::GridPtrVec grids = frame.grids;
            if (report.organs.empty())
                for (const auto& g : frame.grids)
                    report.organs.push_back(g->getName());
            if (options.density) {
                const openvdb::GridPtrVec fogs = densityGrids(frame.grids);
                grids.insert(grids.end(), fogs.begin(), fogs.end());
            }
            VdbMetadata meta;
            meta.strings["pose"] = plan.poses[size_t(i)].source.dump();
            meta.strings["animation"] = fs::path(animation.source).filename().string();
            meta.strings["interpolation"] = interpolationName(animation.interpolation);
            meta.numbers["voxel_size_mm"] = options.voxelSizeMm;
            meta.numbers["frame"] = f;
            meta.numbers["frame_count"] = animation.frameCount();
            meta.numbers["fps"] = animation.fps;

            std::vector<OrganMesh> meshes;
            if (needMeshes) {
                bar.update(i, frameTag(f) + ": meshing");
                for (const auto& g : frame.grids)
                    meshes.push_back(OrganMesh{
                        g->getName(),
                        marchingTetrahedra(*openvdb::gridConstPtrCast<openvdb::FloatGrid>(g))});
            }
            std::vector<std::pair<std::string, PngImage>> images;
            if (!options.renderViews.empty()) {
                RenderScene scene;
                for (const OrganMesh& m : meshes)
                    scene.organs.push_back(
                        meshOrgan(m.organ, m.mesh, m.organ == "skin" ? options.skinOpacity : 1.0));
                for (const std::string& view : options.renderViews) {
                    bar.update(i, frameTag(f) + ": rendering " + view);
                    const Camera camera = cameraPreset(view, plan.viewBounds, options.imageWidth,
                                                       options.imageHeight);
                    images.emplace_back(view, toPngImage(renderScene(scene, camera)));
                }
            }
            // Everything is in memory: only now write the frame's files.
            bar.update(i, frameTag(f) + ": writing");
            writeSequenceVdb(grids, meta, vdbPath, options.halfFloat);
            report.files.push_back(vdbPath);
            if (options.meshes) {
                for (const OrganMesh& m : meshes) {
                    const std::string path =
                        (dir / "meshes" / sequenceFileName(m.organ, f, "ply")).string();
                    writeMeshPly(m.mesh, organColor(m.organ), path);
                    report.files.push_back(path);
                }
            }
            for (const auto& [view, image] : images) {
                const std::string path =
                    (dir / "renders" / sequenceFileName(view, f, "png")).string();
                writePng(path, image);
                report.files.push_back(path);
            }
        } catch (const std::exception& e) {
            bar.finish();
            throw Error(frameTag(f) + " (" + vdbPath + "): " + e.what());
        }
        report.frameSeconds.push_back(secondsSince(t0));
    }
    bar.finish();
    return report;
}

} // namespace handvdb

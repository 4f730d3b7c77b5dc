#pragma once
/// @file Animate.h
/// @brief The main job: an animation (animation/Animation.h) in, a frame sequence out. Per frame
/// one .vdb with a level-set grid per organ (whatever organFields() lists) and, on request, fog
/// density grids, marching-tetrahedra meshes and renders. Files follow Blender's sequence
/// convention: DIR/hand_0001.vdb, DIR/meshes/bone_0001.ply, DIR/renders/palmar_0001.png (4-digit,
/// 1-based frame numbers). World mm. Frames are independent: any sub-range (--frames) gives the
/// same files as the whole run, and the bytes do not depend on the thread count.

#include "animation/Animation.h"
#include "animation/JointLimits.h"
#include "core/Types.h"
#include "io/VdbFile.h"
#include "pipeline/Frame.h"

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace handvdb {

/// Frames first..last, inclusive, 1-based.
struct FrameSpan {
    int first = 1, last = 0;
    int count() const { return last >= first ? last - first + 1 : 0; }
};

/// @brief "A-B" or "A" (1-based, inclusive) within 1..frameCount; empty text: every frame.
/// Anything else, or a span outside the animation, is a one-line handvdb::Error.
FrameSpan parseFrameSpan(const std::string& text, int frameCount);

struct AnimateOptions {
    double voxelSizeMm = 0.5;
    double skinSmoothingMm = 0.0; ///< FrameOptions::skinSmoothingMm
    FrameSpan frames{1, 0};       ///< empty span (the default): every frame of the animation
    bool strict = false;          ///< reject angles outside the joint ranges instead of clamping
    bool halfFloat = false;       ///< store the .vdb grids as 16-bit floats
    bool density = false;         ///< add fog grids "<organ>_density" and "density" (union)
    /// write DIR/meshes/ORGAN_NNNN.ply (marching tetrahedra, coloured PLY) per organ and frame
    bool meshes = false;
    std::vector<std::string> renderViews; ///< camera presets (render/Camera.h) to render per frame
    int imageWidth = 480, imageHeight = 720;
    double skinOpacity = 0.35;   ///< opacity of the organ named "skin" in renders
    bool progress = false;       ///< progress bar on stderr (only drawn on a terminal)
    std::string prefix = "hand"; ///< .vdb file stem: PREFIX_0001.vdb
};

/// @brief The options each frame of the animation is sampled with.
FrameOptions animationFrameOptions(const AnimateOptions& options);

/// What will be done, found before any file is written.
struct AnimationPlan {
    FrameSpan frames;                  ///< the frames to write
    std::vector<Pose> poses;           ///< one per frame of `frames`, clamped to the joint ranges
    std::vector<std::string> warnings; ///< one line per joint that left its range (whole animation)
    Aabb viewBounds;                   ///< renders are framed on this box (mm) for every frame
};

/// @brief Interpolates every frame of the animation, checks and clamps the angles against the
/// joint ranges (animation/JointLimits.h) over the whole animation (so that every --frames split
/// warns alike), and frames the camera on the union over all frames of the posed hand's bounds
/// (pipeline/HandBounds.h, frame "hand") dilated by 10 mm for soft tissue. With options.strict an
/// angle outside its range is a handvdb::Error naming the file, frame, joint and range. Unknown
/// render views are an error here too, before any work.
AnimationPlan planAnimation(const Rig& rig, const Animation& animation,
                            const AnimateOptions& options);

/// @brief "STEM_0007.EXT": 4-digit (more when needed) 1-based frame number, Blender's and
/// Houdini's sequence convention.
std::string sequenceFileName(const std::string& stem, int frame, const std::string& extension);

/// @brief Fog volumes (GRID_FOG_VOLUME, 0 outside, rising across the inner half of the band to 1
/// inside; openvdb::tools::sdfToFogVolume) of each level set, named "<grid>_density", followed by
/// their union (maximum) named "density", the attribute Blender's Principled Volume reads by
/// default. The level sets are not changed.
openvdb::GridPtrVec densityGrids(const openvdb::GridPtrVec& levelSets);

/// @brief writeVdbFile (atomic, Blosc), with the file header's UUID (random in OpenVDB) replaced
/// by one derived from a hash of the rest of the file, so that equal grids give equal bytes.
void writeSequenceVdb(const openvdb::GridPtrVec& grids, const VdbMetadata& metadata,
                      const std::string& path, bool halfFloat);

struct AnimateReport {
    std::vector<std::string> files;   ///< everything written, in order
    std::vector<double> frameSeconds; ///< wall time per frame written
    std::vector<std::string> organs;  ///< grid names of the first frame's organs
};

/// @brief Writes plan.frames into outDir (created if missing), frame by frame: samples the organs
/// (pipeline/Frame.h), adds density grids, meshes and renders as asked, and only then writes the
/// frame's files, each atomically, so a frame that fails leaves none of its files. A failure is a
/// handvdb::Error "frame N: ..."; frames written before it stay complete.
AnimateReport animate(const Rig& rig, const Animation& animation, const AnimationPlan& plan,
                      const std::string& outDir, const AnimateOptions& options);

} // namespace handvdb

#pragma once
/// @file Rig.h
/// @brief The rig: every bone's parent, rotation centre, rest frame and HRBF shape, found from a
/// skeleton mesh grouped per bone (paper 3.1, "bone parameters").
///
/// Frames. World space is the skeleton file's (mm). Each bone has a rest frame worldFromBoneRest:
/// origin at its rotation centre, x along the bone from proximal to distal, y toward the palm
/// (palmar), z = x cross y (for a right hand it points to the thumb side). Flexion is a rotation
/// about +z (x turns toward the palm), abduction a rotation about -y (x turns toward +z, the thumb
/// side of a right hand), twist a rotation about +x. The thumb's y is turned halfway toward the
/// ulnar side, so that its flexion curls it across the palm.

#include "core/TriangleMesh.h"
#include "field/Hrbf.h"
#include "skeleton/Anatomy.h"
#include "skeleton/SkinLayout.h"

#include <string>
#include <vector>

namespace handvdb {

enum class BoneKind { Forearm, Carpal, Metacarpal, Phalanx };
const char* boneKindName(BoneKind kind);

struct RigBone {
    std::string name;
    int parent = -1; ///< index into Rig::bones, -1 for the root
    BoneKind kind = BoneKind::Phalanx;
    int digit = 0;     ///< 1 = thumb .. 5 = little finger; 0 for forearm and carpals
    std::string joint; ///< pose key of the joint that moves this bone; empty when rigid
    Vec3 rotationCenterMm = Vec3::Zero();            ///< world, rest pose: the estimate used
    Vec3 rotationCenterThreeVertexMm = Vec3::Zero(); ///< the paper's three-vertex estimate
    Vec3 rotationCenterSphereMm = Vec3::Zero();      ///< least-squares sphere fit of the joint
    double sphereRadiusMm = 0.0;                     ///< 0 when the sphere fit was rejected
    std::string rotationCenterMethod;                ///< "sphere-fit" or "three-vertex"
    Mat3 restAxes = Mat3::Identity();                ///< columns x, y, z in world
    double lengthMm = 0.0;                           ///< extent along the principal axis
    Aabb boundsBone;  ///< bounds of the bone's vertices in its own frame (mm)
    Hrbf hrbf;        ///< shape in the bone's own frame
    HrbfFitStats fit; ///< HRBF surface vs the input vertices

    /// Rest transform from the bone's frame to world.
    Rigid worldFromBoneRest() const {
        Rigid t = Rigid::Identity();
        t.linear() = restAxes;
        t.translation() = rotationCenterMm;
        return t;
    }
};

/// @brief The hand's own axes, found from the metacarpals (world, unit vectors).
struct HandAxes {
    Vec3 distal = Vec3::Zero(); ///< wrist toward fingertips
    Vec3 palmar = Vec3::Zero(); ///< out of the palm
    Vec3 radial = Vec3::Zero(); ///< toward the thumb side
    std::string handedness;     ///< "right" or "left"
};

struct Rig {
    std::string source; ///< the skeleton file it was built from
    HandAxes hand;
    std::vector<RigBone> bones;
    int root = 0;
    Anatomy anatomy; ///< tendons and muscles fixed to the bones (may be empty)
    SkinLayout skin; ///< skin regions and control points (may be empty: no skin)

    /// Index of the bone with this name, -1 when absent.
    int find(const std::string& name) const;
    /// Index of the bone a pose key (joint or bone name) moves, -1 when none.
    int findJoint(const std::string& jointName) const;
};

struct RigOptions {
    double contactDistanceMm = 6.0;  ///< bones closer than this are candidate neighbours
    double closeContactMm = 3.0;     ///< bones closer than this touch (articulate)
    double maxCarpalLengthMm = 30.0; ///< carpals are shorter than this along their longest axis
    double longBoneElongation = 1.8; ///< short round bones (pisiform) are less elongated
    HrbfSurfaceFitOptions hrbf;
};

/// @brief Builds the rig from bones (mm, any frame with one mesh per bone, outward normals).
/// Parents come from the geometry: the wrist block is the short bones packed together, the
/// forearm what lies beyond it away from the fingertips (bones touching just one other), digits
/// chains of bones found by breadth-first search from the wrist over bone contacts. HRBFs are
/// fitted in parallel. Throws handvdb::Error when the skeleton is not a hand this method
/// understands (no forearm, a bone touching nothing, ...).
Rig buildRig(const std::vector<NamedMesh>& bones, const RigOptions& options = {});

} // namespace handvdb

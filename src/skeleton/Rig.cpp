#include "skeleton/Rig.h"

#include "core/Error.h"
#include "skeleton/BoneGeometry.h"
#include "skeleton/RotationCenter.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>
#include <set>

namespace handvdb {

const char* boneKindName(BoneKind kind) {
    switch (kind) {
    case BoneKind::Forearm:
        return "forearm";
    case BoneKind::Carpal:
        return "carpal";
    case BoneKind::Metacarpal:
        return "metacarpal";
    case BoneKind::Phalanx:
        return "phalanx";
    }
    return "?";
}

int Rig::find(const std::string& name) const {
    for (size_t i = 0; i < bones.size(); ++i)
        if (bones[i].name == name) return int(i);
    return -1;
}

int Rig::findJoint(const std::string& jointName) const {
    for (size_t i = 0; i < bones.size(); ++i)
        if (!bones[i].joint.empty() && bones[i].joint == jointName) return int(i);
    return -1;
}

namespace {

constexpr double kNoContact = 1e300;

struct Analysis {
    std::vector<PrincipalAxes> axes;
    std::vector<std::vector<double>> gap;    // contact distance, kNoContact when apart
    std::vector<std::vector<Vec3>> gapPoint; // midpoint of the closest vertex pair
};

Analysis analyse(const std::vector<NamedMesh>& bones, double contactDistanceMm) {
    Analysis an;
    const size_t n = bones.size();
    an.gap.assign(n, std::vector<double>(n, kNoContact));
    an.gapPoint.assign(n, std::vector<Vec3>(n, Vec3::Zero()));
    for (const NamedMesh& b : bones)
        an.axes.push_back(principalAxes(b.mesh.vertices));
    for (const BoneContact& c : findBoneContacts(bones, contactDistanceMm)) {
        an.gap[c.a][c.b] = an.gap[c.b][c.a] = c.distanceMm;
        an.gapPoint[c.a][c.b] = an.gapPoint[c.b][c.a] = c.pointMm;
    }
    return an;
}

// Breadth-first search over contacts inside `members`, from `starts` (depth 1, parent given).
// Each newly reached bone takes as parent its closest neighbour one level up.
void growTree(const Analysis& an, const std::vector<int>& members, std::map<int, int>& depth,
              std::vector<int>& parent) {
    for (int level = 1;; ++level) {
        bool grew = false;
        for (int m : members) {
            if (depth.count(m)) continue;
            double best = kNoContact;
            int arg = -1;
            for (auto [b, d] : depth)
                if (d == level && an.gap[m][b] < best) {
                    best = an.gap[m][b];
                    arg = b;
                }
            if (arg >= 0) {
                parent[m] = arg;
                depth[m] = level + 1;
                grew = true;
            }
        }
        if (!grew) break;
    }
}

Mat3 frameFrom(const Vec3& x, const Vec3& towardY) {
    Vec3 y = towardY - towardY.dot(x) * x;
    if (y.norm() < 1e-6) y = x.unitOrthogonal();
    y.normalize();
    Mat3 m;
    m.col(0) = x;
    m.col(1) = y;
    m.col(2) = x.cross(y);
    return m;
}

} // namespace

Rig buildRig(const std::vector<NamedMesh>& bones, const RigOptions& options) {
    const int n = int(bones.size());
    if (n < 2) throw Error("skeleton: needs at least 2 bones, got " + std::to_string(n));
    std::set<std::string> names;
    for (const NamedMesh& b : bones) {
        if (!names.insert(b.name).second) throw Error("skeleton: bone name '" + b.name + "' twice");
        if (b.mesh.vertices.size() < 8)
            throw Error("skeleton: bone '" + b.name + "' has " +
                        std::to_string(b.mesh.vertices.size()) +
                        " vertices, too few to fit its shape (need 8)");
        if (b.mesh.normals.size() != b.mesh.vertices.size())
            throw Error("skeleton: bone '" + b.name + "' has no normals");
    }
    const Analysis an = analyse(bones, options.contactDistanceMm);

    // Classify. The wrist block: short bones (carpals are under ~30 mm) packed against at least
    // three others, plus short round bones hanging on them (the pisiform). Distal phalanges are
    // short too but touch one bone only and are elongated. The forearm: what lies on the far side
    // of the wrist from the fingertips. The rest are the digits' long bones.
    std::vector<int> closeDegree(n, 0);
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b)
            if (a != b && an.gap[a][b] <= options.closeContactMm) ++closeDegree[a];
    std::vector<char> inBlock(n, 0);
    for (int i = 0; i < n; ++i)
        inBlock[i] = an.axes[i].extents[0] < options.maxCarpalLengthMm && closeDegree[i] >= 3;
    for (int i = 0; i < n; ++i) {
        if (inBlock[i] || an.axes[i].extents[0] >= options.maxCarpalLengthMm ||
            an.axes[i].elongation() >= options.longBoneElongation)
            continue;
        for (int b = 0; b < n; ++b)
            if (inBlock[b] && an.gap[i][b] <= options.closeContactMm) inBlock[i] = 1;
    }
    std::vector<int> shortBones, leaves;
    Vec3 blockCentre = Vec3::Zero(), leafCentre = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
        if (inBlock[i]) {
            shortBones.push_back(i);
            blockCentre += an.axes[i].centroid;
        } else if (closeDegree[i] == 1 && an.axes[i].extents[0] < options.maxCarpalLengthMm) {
            // Fingertips: short, and touching one bone (a forearm piece may touch one too).
            leaves.push_back(i);
            leafCentre += an.axes[i].centroid;
        }
    }
    if (shortBones.empty()) throw Error("skeleton: no carpal bones found (the wrist block)");
    if (leaves.empty()) throw Error("skeleton: no fingertips found (bones touching one other)");
    blockCentre /= double(shortBones.size());
    leafCentre /= double(leaves.size());
    const Vec3 towardTips = (leafCentre - blockCentre).normalized();
    std::vector<int> forearm, digitBones;
    for (int i = 0; i < n; ++i)
        if (!inBlock[i])
            ((an.axes[i].centroid - blockCentre).dot(towardTips) < 0 ? forearm : digitBones)
                .push_back(i);

    std::vector<int> parent(n, -1);
    std::vector<BoneKind> kind(n, BoneKind::Phalanx);
    // Root: the forearm bone closest to the wrist block (or the wrist block itself).
    auto closestPair = [&](const std::vector<int>& as, const std::vector<int>& bs) {
        std::pair<int, int> arg{-1, -1};
        double best = kNoContact;
        for (int a : as)
            for (int b : bs)
                if (an.gap[a][b] < best) {
                    best = an.gap[a][b];
                    arg = {a, b};
                }
        return arg;
    };
    int root = -1, blockRoot = -1;
    if (!forearm.empty()) {
        auto [f, c] = closestPair(forearm, shortBones);
        if (f < 0)
            throw Error("skeleton: the forearm bones touch no carpal bone (closer than " +
                        std::to_string(options.contactDistanceMm) + " mm)");
        root = f;
        blockRoot = c;
        parent[blockRoot] = root;
    } else {
        // No forearm: the carpal with the most neighbours anchors the hand.
        size_t most = 0;
        for (int c : shortBones) {
            size_t k = 0;
            for (int o : shortBones)
                k += (o != c && an.gap[c][o] < kNoContact);
            if (root < 0 || k > most) root = c, most = k;
        }
        blockRoot = root;
    }
    {
        std::map<int, int> depth{{root, 0}};
        if (blockRoot != root) depth[blockRoot] = 1;
        for (int f : forearm)
            if (f != root) parent[f] = root, depth[f] = 1;
        std::vector<int> members = shortBones;
        growTree(an, members, depth, parent);
        for (int f : forearm)
            kind[f] = BoneKind::Forearm;
        for (int c : shortBones) {
            kind[c] = BoneKind::Carpal;
            if (!depth.count(c))
                throw Error("skeleton: carpal '" + bones[c].name +
                            "' touches no other carpal (within " +
                            std::to_string(options.contactDistanceMm) + " mm)");
        }
        // Digits: depth 1 are the long bones touching the wrist block (metacarpals).
        std::map<int, int> digitDepth;
        for (int d : digitBones) {
            double best = kNoContact;
            for (int c : shortBones)
                if (an.gap[d][c] < best) best = an.gap[d][c], parent[d] = c;
            if (best < kNoContact) digitDepth[d] = 1;
        }
        std::map<int, int> grown = digitDepth;
        growTree(an, digitBones, grown, parent);
        for (int d : digitBones) {
            if (!grown.count(d))
                throw Error("skeleton: bone '" + bones[d].name +
                            "' is not connected to the hand (no bone within " +
                            std::to_string(options.contactDistanceMm) +
                            " mm of it leads to the wrist)");
            kind[d] = grown[d] == 1 ? BoneKind::Metacarpal : BoneKind::Phalanx;
        }
    }

    // Digits: the thumb is the chain with the fewest phalanges.
    std::vector<int> metacarpals;
    for (int i = 0; i < n; ++i)
        if (kind[i] == BoneKind::Metacarpal) metacarpals.push_back(i);
    std::vector<int> chainLength(n, 0), digitOf(n, 0), mcOf(n, -1);
    for (int i = 0; i < n; ++i) {
        if (kind[i] != BoneKind::Phalanx) continue;
        int a = i, hops = 0;
        while (a >= 0 && kind[a] == BoneKind::Phalanx)
            a = parent[a], ++hops;
        mcOf[i] = a;
        if (a >= 0) chainLength[a] = std::max(chainLength[a], hops);
    }
    if (metacarpals.size() != 5)
        throw Error("skeleton: found " + std::to_string(metacarpals.size()) +
                    " metacarpals (long bones against the wrist), a hand needs 5");
    std::vector<int> byChain = metacarpals;
    std::stable_sort(byChain.begin(), byChain.end(),
                     [&](int a, int b) { return chainLength[a] < chainLength[b]; });
    if (chainLength[byChain[0]] == chainLength[byChain[1]])
        throw Error("skeleton: cannot tell the thumb (several digits have " +
                    std::to_string(chainLength[byChain[0]]) + " phalanges)");
    const int thumbMc = byChain[0];
    std::vector<int> fingers(byChain.begin() + 1, byChain.end());
    std::sort(fingers.begin(), fingers.end(), [&](int a, int b) {
        return (an.axes[a].centroid - an.axes[thumbMc].centroid).norm() <
               (an.axes[b].centroid - an.axes[thumbMc].centroid).norm();
    });
    digitOf[thumbMc] = 1;
    for (int k = 0; k < 4; ++k)
        digitOf[fingers[k]] = k + 2;
    for (int i = 0; i < n; ++i)
        if (kind[i] == BoneKind::Phalanx && mcOf[i] >= 0) digitOf[i] = digitOf[mcOf[i]];

    // The hand's axes from the four finger metacarpals and the thumb's side.
    HandAxes hand;
    Vec3 distal = Vec3::Zero(), palmCentre = Vec3::Zero();
    for (int m : fingers) {
        Vec3 ax = an.axes[m].axes.col(0);
        if ((an.axes[m].centroid - an.gapPoint[m][parent[m]]).dot(ax) < 0) ax = -ax;
        distal += ax;
        palmCentre += an.axes[m].centroid / 4.0;
    }
    hand.distal = distal.normalized();
    const Vec3 radialGuess = an.axes[fingers.front()].centroid - an.axes[fingers.back()].centroid;
    Vec3 normal = hand.distal.cross(radialGuess).normalized();
    Vec3 thumbCentre = Vec3::Zero();
    int thumbBones = 0;
    for (int i = 0; i < n; ++i)
        if (digitOf[i] == 1) thumbCentre += an.axes[i].centroid, ++thumbBones;
    thumbCentre /= double(thumbBones);
    // The thumb stands in front of the palm: that side is palmar.
    if ((thumbCentre - palmCentre).dot(normal) < 0) normal = -normal;
    hand.palmar = normal;
    Vec3 radial = radialGuess - radialGuess.dot(hand.distal) * hand.distal;
    radial -= radial.dot(hand.palmar) * hand.palmar;
    hand.radial = radial.normalized();
    hand.handedness = hand.distal.cross(hand.palmar).dot(hand.radial) > 0 ? "right" : "left";

    Rig rig;
    rig.hand = hand;
    rig.root = root;
    rig.bones.resize(n);
    for (int i = 0; i < n; ++i) {
        RigBone& b = rig.bones[i];
        b.name = bones[i].name;
        b.parent = parent[i];
        b.kind = kind[i];
        b.digit = digitOf[i];
        b.lengthMm = an.axes[i].extents[0];
        if (kind[i] == BoneKind::Metacarpal || kind[i] == BoneKind::Phalanx) b.joint = b.name;
        if (i == blockRoot && i != root) b.joint = "wrist";
    }

    // Rotation centres and frames.
    for (int i = 0; i < n; ++i) {
        RigBone& b = rig.bones[i];
        const PrincipalAxes& pa = an.axes[i];
        if (b.parent < 0) {
            b.rotationCenterMm = b.rotationCenterThreeVertexMm = b.rotationCenterSphereMm =
                pa.centroid;
            b.rotationCenterMethod = "root-centroid";
        } else {
            const int p = b.parent;
            const Vec3 contact = an.gapPoint[i][p];
            b.rotationCenterThreeVertexMm =
                threeVertexRotationCenter(bones[p].mesh.vertices, contact - an.axes[p].centroid);
            const double rho = std::clamp(0.6 * pa.extents[1], 4.0, 10.0);
            // The parent's articular head alone: mixing in the child's concave base pulls the
            // fit toward a small sphere around the contact point.
            const Vec3 outward = (contact - an.axes[p].centroid).normalized();
            std::vector<Vec3> joint;
            const TriangleMesh& head = bones[p].mesh;
            for (size_t v = 0; v < head.vertices.size(); ++v)
                if ((head.vertices[v] - contact).norm() < rho && head.normals[v].dot(outward) > 0)
                    joint.push_back(head.vertices[v]);
            Vec3 c;
            double r = 0;
            if (fitSphere(joint, c, r) && r > 1.0 && r < 3.0 * rho &&
                (c - contact).norm() < 1.5 * rho) {
                b.rotationCenterSphereMm = c;
                b.sphereRadiusMm = r;
                b.rotationCenterMm = c;
                b.rotationCenterMethod = "sphere-fit";
            } else {
                b.rotationCenterSphereMm = b.rotationCenterThreeVertexMm;
                b.rotationCenterMm = b.rotationCenterThreeVertexMm;
                b.rotationCenterMethod = "three-vertex";
            }
        }
        if (b.kind == BoneKind::Forearm || b.kind == BoneKind::Carpal) {
            b.restAxes = frameFrom(hand.distal, hand.palmar);
        } else {
            Vec3 x = pa.axes.col(0);
            if ((pa.centroid - b.rotationCenterMm).dot(x) < 0) x = -x;
            // The thumb is turned about its own axis: its pad faces across the palm.
            const Vec3 towardPad =
                b.digit == 1 ? Vec3((hand.palmar - hand.radial).normalized()) : hand.palmar;
            b.restAxes = frameFrom(x, towardPad);
        }
    }

    // HRBF per bone, in the bone's own frame; bones are independent, so fit them in parallel.
    tbb::parallel_for(0, n, [&](int i) {
        RigBone& b = rig.bones[i];
        const Rigid boneFromWorld = b.worldFromBoneRest().inverse();
        std::vector<Vec3> local, localNormals;
        for (size_t v = 0; v < bones[i].mesh.vertices.size(); ++v) {
            local.push_back(boneFromWorld * bones[i].mesh.vertices[v]);
            localNormals.push_back(b.restAxes.transpose() * bones[i].mesh.normals[v]);
            b.boundsBone.expand(local.back());
        }
        try {
            b.hrbf = fitHrbfToSurface(local, localNormals, options.hrbf, &b.fit);
        } catch (const Error& e) {
            throw Error("skeleton: bone '" + b.name + "': " + e.what());
        }
    });
    return rig;
}

} // namespace handvdb

#include "render/DemoScene.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace handvdb {

SpherePrimitive::SpherePrimitive(const Vec3& center, double radius, double margin)
    : center_(center), radius_(radius), margin_(margin) {}

Aabb SpherePrimitive::bounds() const {
    Aabb b;
    b.expand(center_);
    return b.dilated(radius_ + margin_);
}

double SpherePrimitive::value(const Vec3& p) const {
    return (p - center_).norm() - radius_;
}

Vec3 SpherePrimitive::gradient(const Vec3& p) const {
    const Vec3 d = p - center_;
    const double n = d.norm();
    return n > 0.0 ? Vec3(d / n) : Vec3(0, 0, 1);
}

CapsulePrimitive::CapsulePrimitive(const Vec3& a, const Vec3& b, double radius, double margin)
    : a_(a), b_(b), radius_(radius), margin_(margin) {}

Aabb CapsulePrimitive::bounds() const {
    Aabb b;
    b.expand(a_);
    b.expand(b_);
    return b.dilated(radius_ + margin_);
}

namespace {
Vec3 closestPointOnSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return a + t * ab;
}
} // namespace

double CapsulePrimitive::value(const Vec3& p) const {
    return (p - closestPointOnSegment(p, a_, b_)).norm() - radius_;
}

Vec3 CapsulePrimitive::gradient(const Vec3& p) const {
    const Vec3 d = p - closestPointOnSegment(p, a_, b_);
    const double n = d.norm();
    return n > 0.0 ? Vec3(d / n) : Vec3(0, 0, 1);
}

std::vector<OrganField> fingerDemoOrgans() {
    const auto capsule = [](Vec3 a, Vec3 b, double r) {
        return std::make_shared<const CapsulePrimitive>(a, b, r);
    };
    // Joints along -Y, slightly flexed towards the palm (-Z).
    const Vec3 j0(0, 0, 0), j1(0, -38, -2), j2(0, -62, -5), j3(0, -80, -9);
    const double gap = 1.5; // joint space between phalanges
    const auto inset = [&](Vec3 a, Vec3 b) {
        const Vec3 d = (b - a).normalized();
        return std::make_pair(Vec3(a + gap * d), Vec3(b - gap * d));
    };
    std::vector<FieldPrimitivePtr> bones, tendons, muscles, skin;
    const Vec3 joints[4] = {j0, j1, j2, j3};
    const double boneRadius[3] = {5.0, 4.0, 3.2};
    for (int k = 0; k < 3; ++k) {
        auto [a, b] = inset(joints[k], joints[k + 1]);
        bones.push_back(capsule(a, b, boneRadius[k]));
    }
    // Flexor tendon on the palmar side (-Z), extensor on the dorsal side (+Z): one capsule per
    // segment, like the curve segments of the real tendons.
    for (int k = 0; k < 3; ++k) {
        const double r = boneRadius[k];
        tendons.push_back(
            capsule(joints[k] + Vec3(0, 0, -(r + 1.6)),
                    joints[k + 1] + Vec3(0, 0, -(boneRadius[std::min(k + 1, 2)] + 1.6)), 0.8));
        tendons.push_back(capsule(joints[k] + Vec3(0, 0, r + 1.4),
                                  joints[k + 1] + Vec3(0, 0, boneRadius[std::min(k + 1, 2)] + 1.4),
                                  0.8));
    }
    // A lumbrical-like muscle belly beside the proximal phalanx (radial side, +X).
    muscles.push_back(capsule(Vec3(5.5, -4, -3), Vec3(5.0, -26, -4), 2.6));
    // Skin: one region per phalanx plus a tip ball.
    const double skinRadius[3] = {9.5, 8.0, 6.8};
    for (int k = 0; k < 3; ++k)
        skin.push_back(
            capsule(joints[k] + Vec3(0, 2.0 * (k == 0), 0), joints[k + 1], skinRadius[k]));
    return {OrganField("bone", bones), OrganField("tendon", tendons), OrganField("muscle", muscles),
            OrganField("skin", skin)};
}

openvdb::FloatGrid::Ptr denseLevelSet(const OrganField& field, double voxelSize,
                                      double halfWidthVoxels) {
    const float background = float(halfWidthVoxels * voxelSize);
    auto grid = openvdb::FloatGrid::create(background);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxelSize));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName(field.name());
    if (field.empty()) return grid;
    const Aabb b = field.bounds();
    const openvdb::Coord lo(int(std::floor(b.lo.x() / voxelSize)) - 1,
                            int(std::floor(b.lo.y() / voxelSize)) - 1,
                            int(std::floor(b.lo.z() / voxelSize)) - 1);
    const openvdb::Coord hi(int(std::ceil(b.hi.x() / voxelSize)) + 1,
                            int(std::ceil(b.hi.y() / voxelSize)) + 1,
                            int(std::ceil(b.hi.z() / voxelSize)) + 1);
    // One z-slab of voxels per task, each into its own grid, merged afterwards.
    std::vector<openvdb::FloatGrid::Ptr> slabs(size_t(hi.z() - lo.z() + 1));
    tbb::parallel_for(lo.z(), hi.z() + 1, [&](int z) {
        auto slab = openvdb::FloatGrid::create(background);
        auto acc = slab->getAccessor();
        for (int y = lo.y(); y <= hi.y(); ++y)
            for (int x = lo.x(); x <= hi.x(); ++x) {
                const double v = field.value(Vec3(x, y, z) * voxelSize);
                if (std::abs(v) < background) acc.setValue(openvdb::Coord(x, y, z), float(v));
            }
        slabs[size_t(z - lo.z())] = slab;
    });
    for (auto& slab : slabs)
        grid->tree().merge(slab->tree());
    // Inside voxels off the band get -background from the band's signs.
    openvdb::tools::signedFloodFill(grid->tree());
    openvdb::tools::pruneLevelSet(grid->tree());
    return grid;
}

} // namespace handvdb

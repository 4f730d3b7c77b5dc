#pragma once
// Level sets of analytic shapes for the tests: a narrow band sampled from a signed distance.
#include "core/Types.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <cmath>

namespace handvdb::test {

/// Narrow band (3 voxels) of an analytic signed distance, then flood-filled signs outside it.
template <typename Sdf>
openvdb::FloatGrid::Ptr sampledLevelSet(const Sdf& sdf, const Aabb& bounds, double voxel,
                                        openvdb::math::Transform::Ptr xf = nullptr) {
    const float band = float(3.0 * voxel);
    auto grid = openvdb::FloatGrid::create(band);
    grid->setTransform(xf ? xf : openvdb::math::Transform::createLinearTransform(voxel));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    auto acc = grid->getAccessor();
    const openvdb::Coord lo = grid->transform().worldToIndexCellCentered(
        openvdb::Vec3d(bounds.lo.x(), bounds.lo.y(), bounds.lo.z()));
    const openvdb::Coord hi = grid->transform().worldToIndexCellCentered(
        openvdb::Vec3d(bounds.hi.x(), bounds.hi.y(), bounds.hi.z()));
    // Corners sorted per axis (a mirroring transform swaps them), plus the band.
    const openvdb::CoordBBox full(openvdb::Coord::minComponent(lo, hi) - openvdb::Coord(4),
                                  openvdb::Coord::maxComponent(lo, hi) + openvdb::Coord(4));
    for (auto it = full.begin(); it; ++it) {
        const openvdb::Vec3d w = grid->transform().indexToWorld(*it);
        const double d = sdf(Vec3(w.x(), w.y(), w.z()));
        if (std::abs(d) < band) acc.setValue(*it, float(d));
    }
    openvdb::tools::signedFloodFill(grid->tree());
    return grid;
}

inline double torusSdf(const Vec3& p, const Vec3& c, double R, double r) {
    const Vec3 q = p - c;
    const double rho = std::hypot(q.x(), q.y()) - R;
    return std::hypot(rho, q.z()) - r;
}

} // namespace handvdb::test

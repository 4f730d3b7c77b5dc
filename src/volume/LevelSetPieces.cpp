// Debian's libopenvdb is built with GCC and declares extractActiveVoxelSegmentMasks<BoolGrid> as
// explicitly instantiated there; clang mangles that instantiation's name differently (a
// ValueConverter<bool>::Type::Ptr in its signature), so clang builds (the sanitizer suite) fail
// to link it. This file instantiates OpenVDB's templates itself, and stays out of the unity
// batches (CMakeLists.txt) so that no other file includes LevelSetUtil.h before this #undef.
#include <openvdb/version.h>
#undef OPENVDB_USE_EXPLICIT_INSTANTIATION
#include <openvdb/tools/LevelSetUtil.h>

#include "volume/LevelSetPieces.h"
#include "volume/VoxelCube.h"

#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <cmath>

namespace handvdb {

using openvdb::Coord;

std::vector<openvdb::BoolGrid::Ptr> connectedPieces(const openvdb::BoolGrid& mask) {
    std::vector<openvdb::BoolGrid::Ptr> pieces;
    openvdb::tools::extractActiveVoxelSegmentMasks(mask, pieces);
    return pieces;
}

std::vector<openvdb::BoolGrid::Ptr> insidePieces(const openvdb::FloatGrid& grid) {
    return connectedPieces(*openvdb::tools::sdfInteriorMask(grid));
}

void keepLargestPiece(openvdb::FloatGrid& grid, const std::vector<Coord>& keepInsideIndex) {
    using openvdb::BoolGrid;
    const float background = grid.background();
    std::vector<Coord> flipped;
    // Moves every voxel and tile of mask to the side `sign` (+1 outside, -1 inside). Band voxels
    // keep their magnitude and stay active, so that a sign change next to them stays next to an
    // active voxel (marching tetrahedra needs that); the renormalisation then fixes the values.
    auto assign = [&](const BoolGrid& mask, float sign) {
        auto acc = grid.getAccessor();
        for (auto it = mask.cbeginValueOn(); it; ++it) {
            if (!it.isVoxelValue()) {
                grid.tree().fill(it.getBoundingBox(), sign * background, /*active=*/false);
                continue;
            }
            const Coord c = it.getCoord();
            if (acc.isValueOn(c)) {
                // Inside is < 0: a voxel at 0 moved inside must not stay at -0.
                const float magnitude = std::abs(acc.getValue(c));
                acc.setValue(c, sign > 0 ? magnitude : -std::max(magnitude, 1e-4f * background));
            } else {
                acc.setValueOff(c, sign * background);
                flipped.push_back(c);
            }
        }
    };
    // An inactive voxel moved to the other side may now face an inactive neighbour across a sign
    // change (along an edge or a diagonal): both join the band, just inside it.
    auto activateSignChanges = [&]() {
        auto acc = grid.getAccessor();
        const float edge = 0.999f * background;
        for (const Coord& c : flipped)
            forEachInCube(c, [&](const Coord& n) {
                const float vc = acc.getValue(c), vn = acc.getValue(n);
                if ((vc < 0) == (vn < 0)) return;
                if (!acc.isValueOn(c)) acc.setValueOn(c, std::copysign(edge, vc));
                if (!acc.isValueOn(n)) acc.setValueOn(n, std::copysign(edge, vn));
            });
    };
    // The inside's connected pieces (face neighbours; inside tiles count): all but the largest go.
    const std::vector<BoolGrid::Ptr> pieces = insidePieces(grid);
    if (pieces.empty()) return;
    for (size_t i = 1; i < pieces.size(); ++i) {
        const auto& tree = pieces[i]->tree();
        if (std::none_of(keepInsideIndex.begin(), keepInsideIndex.end(),
                         [&](const Coord& c) { return tree.isValueOn(c); }))
            assign(*pieces[i], 1.0f);
    }
    // The outside within the largest piece's box grown by two voxels: its pieces other than the
    // one around the box's corner are cavities, filled.
    openvdb::CoordBBox box = pieces[0]->evalActiveVoxelBoundingBox();
    box.expand(2);
    BoolGrid outside(false);
    outside.tree().fill(box, true, /*active=*/true);
    outside.tree().topologyDifference(pieces[0]->tree());
    const std::vector<BoolGrid::Ptr> outsidePieces = connectedPieces(outside);
    for (const BoolGrid::Ptr& piece : outsidePieces)
        if (!piece->tree().isValueOn(box.min())) assign(*piece, -1.0f);
    activateSignChanges();
    openvdb::tools::pruneLevelSet(grid.tree());
}

} // namespace handvdb

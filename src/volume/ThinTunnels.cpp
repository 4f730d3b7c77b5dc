#include "volume/ThinTunnels.h"

#include <openvdb/tools/Morphology.h>

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace handvdb {

using openvdb::Coord;

namespace {

// Marching tetrahedra splits each cube into the six tetrahedra {0, e_a, e_a + e_b, 7}: their
// edges join a lattice point to the 14 points that differ from it by a non-zero vector of 0s and
// 1s, or of 0s and -1s. That triangulation is a flag complex (points pairwise joined by edges
// span a simplex), so a voxel's link is the graph of its 14 neighbours, two of them adjacent
// when they differ by one of these 14 offsets.
constexpr int kNeighbours = 14;
constexpr std::array<std::array<int, 3>, kNeighbours> kOffsets = {{{1, 0, 0},
                                                                   {0, 1, 0},
                                                                   {0, 0, 1},
                                                                   {1, 1, 0},
                                                                   {1, 0, 1},
                                                                   {0, 1, 1},
                                                                   {1, 1, 1},
                                                                   {-1, 0, 0},
                                                                   {0, -1, 0},
                                                                   {0, 0, -1},
                                                                   {-1, -1, 0},
                                                                   {-1, 0, -1},
                                                                   {0, -1, -1},
                                                                   {-1, -1, -1}}};

// The face neighbours among kOffsets: +-x, +-y, +-z.
constexpr uint16_t kFaceNeighbours =
    (1u << 0) | (1u << 1) | (1u << 2) | (1u << 7) | (1u << 8) | (1u << 9);

bool isEdgeOffset(int dx, int dy, int dz) {
    const bool allNonNegative = dx >= 0 && dy >= 0 && dz >= 0;
    const bool allNonPositive = dx <= 0 && dy <= 0 && dz <= 0;
    const bool unit = std::abs(dx) <= 1 && std::abs(dy) <= 1 && std::abs(dz) <= 1;
    return unit && (dx || dy || dz) && (allNonNegative || allNonPositive);
}

constexpr uint8_t kInsideConnected = 1;  // the inside neighbours: non-empty and connected
constexpr uint8_t kOutsideConnected = 2; // the outside neighbours: non-empty and connected

// For every subset of the 14 neighbours that is inside, whether it and its complement are
// connected in the link. Adding a voxel whose inside neighbours are connected keeps the topology
// when its outside neighbours are connected too (the inside part of the link is then a disc, by
// Alexander duality on the link's sphere), and otherwise closes a tunnel or fills a cavity.
class LinkTable {
  public:
    LinkTable() {
        std::array<uint16_t, kNeighbours> adjacent{};
        for (int a = 0; a < kNeighbours; ++a)
            for (int b = 0; b < kNeighbours; ++b)
                if (isEdgeOffset(kOffsets[a][0] - kOffsets[b][0], kOffsets[a][1] - kOffsets[b][1],
                                 kOffsets[a][2] - kOffsets[b][2]))
                    adjacent[size_t(a)] |= uint16_t(1u << b);
        auto connected = [&](uint16_t set) {
            if (!set) return false;
            uint16_t reached = uint16_t(set & -set), frontier = reached;
            while (frontier) {
                uint16_t next = 0;
                for (int a = 0; a < kNeighbours; ++a)
                    if (frontier & (1u << a)) next |= adjacent[size_t(a)];
                frontier = uint16_t(next & set & ~reached);
                reached |= frontier;
            }
            return reached == set;
        };
        constexpr uint16_t kAll = (1u << kNeighbours) - 1;
        for (uint32_t in = 0; in <= kAll; ++in)
            classes_[in] = uint8_t((connected(uint16_t(in)) ? kInsideConnected : 0) |
                                   (connected(uint16_t(kAll & ~in)) ? kOutsideConnected : 0));
    }
    uint8_t operator[](uint16_t insideNeighbours) const { return classes_[insideNeighbours]; }

  private:
    std::array<uint8_t, 1u << kNeighbours> classes_{};
};

struct Growth {
    std::vector<Coord> added;                                       // in the order they were added
    openvdb::MaskGrid::Ptr addedMask = openvdb::MaskGrid::create(); // the same voxels
    std::vector<Coord> tunnels; // the added voxels that closed a tunnel or filled a cavity
};

// Adds candidates (shallowest first) to the inside while their inside neighbours are connected,
// pass after pass until none is added.
Growth grow(const openvdb::FloatGrid& grid, const std::vector<Coord>& candidates,
            const LinkTable& link) {
    auto values = grid.getConstAccessor();
    Growth growth;
    auto addedAcc = growth.addedMask->getAccessor();
    auto inside = [&](const Coord& c) { return values.getValue(c) < 0 || addedAcc.isValueOn(c); };
    std::vector<char> done(candidates.size(), 0);
    for (bool changed = true; changed;) {
        changed = false;
        for (size_t i = 0; i < candidates.size(); ++i) {
            if (done[i]) continue;
            const Coord& c = candidates[i];
            uint16_t insideNeighbours = 0;
            for (int k = 0; k < kNeighbours; ++k)
                if (inside(c.offsetBy(kOffsets[size_t(k)][0], kOffsets[size_t(k)][1],
                                      kOffsets[size_t(k)][2])))
                    insideNeighbours |= uint16_t(1u << k);
            const uint8_t cls = link[insideNeighbours];
            // Also a face neighbour inside: the inside stays one piece of face neighbours too
            // (keepLargestPiece's and OpenVDB's segmentation), not joined only along an edge.
            if (!(cls & kInsideConnected) || !(insideNeighbours & kFaceNeighbours)) continue;
            done[i] = 1;
            changed = true;
            addedAcc.setValueOn(c);
            growth.added.push_back(c);
            if (!(cls & kOutsideConnected)) growth.tunnels.push_back(c);
        }
    }
    return growth;
}

// The outside voxels enclosed by the inside next to the added voxels (cavities a closing
// membrane made, say one at each end of a tunnel), found by flooding the outside from each added
// voxel's outside neighbours along the triangulation's edges; a flood that grows past maxVoxels
// reaches the open outside.
std::vector<Coord> enclosedNear(const openvdb::FloatGrid& grid, const openvdb::MaskGrid& added,
                                size_t maxVoxels) {
    auto values = grid.getConstAccessor();
    auto addedAcc = added.getConstAccessor();
    auto outside = [&](const Coord& c) {
        return !(values.getValue(c) < 0) && !addedAcc.isValueOn(c);
    };
    // visited: every flood's voxels; open: those of floods that reached the open outside (grew
    // past maxVoxels, or met an earlier open flood, whose voxels left on its stack were never
    // expanded and would otherwise wall a later flood in).
    openvdb::MaskGrid visited, open;
    auto visitedAcc = visited.getAccessor();
    auto openAcc = open.getAccessor();
    std::vector<Coord> enclosed;
    for (auto seed = added.cbeginValueOn(); seed; ++seed)
        for (const auto& o : kOffsets) {
            const Coord start = seed.getCoord().offsetBy(o[0], o[1], o[2]);
            if (!outside(start) || visitedAcc.isValueOn(start)) continue;
            std::vector<Coord> piece{start}, stack{start};
            visitedAcc.setValueOn(start);
            bool reachesOpen = false;
            while (!stack.empty() && !reachesOpen) {
                const Coord c = stack.back();
                stack.pop_back();
                for (const auto& d : kOffsets) {
                    const Coord n = c.offsetBy(d[0], d[1], d[2]);
                    if (!outside(n)) continue;
                    if (visitedAcc.isValueOn(n)) {
                        reachesOpen = reachesOpen || openAcc.isValueOn(n);
                        continue;
                    }
                    visitedAcc.setValueOn(n);
                    piece.push_back(n);
                    stack.push_back(n);
                }
                reachesOpen = reachesOpen || piece.size() > maxVoxels;
            }
            if (reachesOpen)
                for (const Coord& c : piece)
                    openAcc.setValueOn(c);
            else
                enclosed.insert(enclosed.end(), piece.begin(), piece.end());
        }
    return enclosed;
}

} // namespace

void closeThinTunnels(openvdb::FloatGrid& grid, double maxValueMm, ThinTunnelStats* statsOut) {
    ThinTunnelStats stats;
    // Outside band voxels near the surface, shallowest first (ties by coordinate: deterministic).
    std::vector<std::pair<float, Coord>> near;
    for (auto it = grid.cbeginValueOn(); it; ++it)
        if (it.isVoxelValue() && *it >= 0 && *it < maxValueMm)
            near.emplace_back(*it, it.getCoord());
    std::sort(near.begin(), near.end());
    std::vector<Coord> candidates;
    candidates.reserve(near.size());
    for (const auto& [value, c] : near)
        candidates.push_back(c);
    stats.candidates = candidates.size();

    static const LinkTable link;
    // Everywhere first, which also moves the whole surface out; that only shows where a tunnel
    // closes. Then again from the original inside, only near those places.
    const Growth everywhere = grow(grid, candidates, link);
    if (!everywhere.tunnels.empty()) {
        openvdb::MaskGrid nearTunnel;
        {
            auto acc = nearTunnel.getAccessor();
            for (const Coord& c : everywhere.tunnels)
                acc.setValueOn(c);
        }
        constexpr int kNeighbourhoodVoxels = 3;
        openvdb::tools::dilateActiveValues(nearTunnel.tree(), kNeighbourhoodVoxels,
                                           openvdb::tools::NN_FACE_EDGE_VERTEX,
                                           openvdb::tools::IGNORE_TILES);
        auto nearAcc = nearTunnel.getConstAccessor();
        auto addedAcc = everywhere.addedMask->getConstAccessor();
        std::vector<Coord> local;
        for (const Coord& c : candidates)
            if (nearAcc.isValueOn(c) && addedAcc.isValueOn(c)) local.push_back(c);
        const Growth closing = grow(grid, local, link);
        // A membrane can enclose a cavity (two across one tunnel); the inside stays one piece.
        constexpr size_t kMaxCavityVoxels = 4096;
        const std::vector<Coord> cavities =
            enclosedNear(grid, *closing.addedMask, kMaxCavityVoxels);
        stats.tunnels = closing.tunnels.size();
        stats.voxelsMoved = closing.added.size() + cavities.size();
        const float insideValue = -0.05f * float(grid.voxelSize()[0]);
        auto acc = grid.getAccessor();
        for (const std::vector<Coord>* voxels : {&closing.added, &cavities})
            for (const Coord& c : *voxels)
                acc.setValue(c, insideValue);
    }
    if (statsOut) *statsOut = stats;
}

} // namespace handvdb

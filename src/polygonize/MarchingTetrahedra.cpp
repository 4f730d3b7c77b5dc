#include "polygonize/MarchingTetrahedra.h"

#include "core/Error.h"

#include <openvdb/tools/Morphology.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <tuple>

namespace handvdb {

namespace {

// ---------------------------------------------------------------------------------------------
// Lookup tables for one voxel cube. Corner b (0..7) sits at (b&1, (b>>1)&1, (b>>2)&1). The Kuhn
// split uses the 6 tetrahedra {0, e_a, e_a+e_b, 7} for the permutations (a,b,c) of the axes; their
// edges are exactly the 19 corner pairs u -> w with u a proper subset of w (as bit sets), i.e. the
// lattice edges p -> p + e_S for a non-empty axis set S. That is what makes a vertex identifiable
// by (lower lattice point, S) in every cube that uses its edge.

struct CubeEdge {
    uint8_t lower;   ///< corner id of the lower end
    uint8_t axisSet; ///< S: bit a set when the edge moves along axis a (1..7)
};

struct CasePolygon {
    uint8_t size;          ///< 3 (triangle) or 4 (quad, split at run time)
    std::array<uint8_t, 4> edges; ///< cube edge ids, counter-clockwise seen from outside
};

struct CubeCase {
    uint8_t count = 0;
    std::array<CasePolygon, 6> polygons{}; ///< at most one per tetrahedron
};

struct Tables {
    std::array<CubeEdge, 19> edges{};
    std::array<std::array<int8_t, 8>, 8> edgeOf{}; ///< (u, w) -> edge id, -1 if not an edge
    std::array<CubeCase, 256> cases{};

    Tables() {
        for (auto& row : edgeOf) row.fill(-1);
        int n = 0;
        for (int u = 0; u < 8; ++u)
            for (int s = 1; s < 8; ++s)
                if ((u & s) == 0) {
                    edges[n] = {uint8_t(u), uint8_t(s)};
                    edgeOf[u][u | s] = edgeOf[u | s][u] = int8_t(n);
                    ++n;
                }

        const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
        auto corner = [](int b) { return Vec3(b & 1, (b >> 1) & 1, (b >> 2) & 1); };
        auto midpoint = [&](int e) -> Vec3 {
            const CubeEdge& ce = edges[e];
            return 0.5 * (corner(ce.lower) + corner(ce.lower | ce.axisSet));
        };
        for (int c = 0; c < 256; ++c) {
            CubeCase& cc = cases[c];
            for (const auto& p : perms) {
                const int tet[4] = {0, 1 << p[0], (1 << p[0]) | (1 << p[1]), 7};
                int in[4], out[4], nIn = 0, nOut = 0;
                for (int v : tet) ((c >> v) & 1 ? in[nIn++] : out[nOut++]) = v;
                if (nIn == 0 || nOut == 0) continue;
                CasePolygon poly{};
                if (nIn == 1 || nOut == 1) {
                    const int apex = nIn == 1 ? in[0] : out[0];
                    const int* others = nIn == 1 ? out : in;
                    poly.size = 3;
                    for (int k = 0; k < 3; ++k) poly.edges[k] = uint8_t(edgeOf[apex][others[k]]);
                } else {
                    // Inside a, b and outside c, d: the crossed edges form the cycle ac ad bd bc.
                    poly.size = 4;
                    poly.edges = {uint8_t(edgeOf[in[0]][out[0]]), uint8_t(edgeOf[in[0]][out[1]]),
                                  uint8_t(edgeOf[in[1]][out[1]]), uint8_t(edgeOf[in[1]][out[0]])};
                }
                // Orientation from the midpoint configuration. Any placement of the vertices
                // strictly inside their edges is a continuous deformation of it that never makes
                // these polygons degenerate, so the winding found here holds for all of them.
                Vec3 normal = Vec3::Zero();
                for (int k = 0; k < poly.size; ++k)
                    normal += midpoint(poly.edges[k]).cross(midpoint(poly.edges[(k + 1) % poly.size]));
                Vec3 inC = Vec3::Zero(), outC = Vec3::Zero();
                for (int k = 0; k < nIn; ++k) inC += corner(in[k]) / nIn;
                for (int k = 0; k < nOut; ++k) outC += corner(out[k]) / nOut;
                if (normal.dot(outC - inC) < 0.0) std::reverse(poly.edges.begin(), poly.edges.begin() + poly.size);
                cc.polygons[cc.count++] = poly;
            }
        }
    }
};

const Tables& tables() {
    static const Tables t;
    return t;
}

// ---------------------------------------------------------------------------------------------

constexpr int kLeafDim = 8;                  // openvdb::FloatTree leaf nodes are 8^3
constexpr int kBlockDim = kLeafDim + 3;      // values at leaf-local -1..9 (gradients need +-1)
constexpr int kLatticeDim = kLeafDim + 1;    // edge lower ends at leaf-local 0..8
constexpr double kEdgeMargin = 1e-3;         // vertices stay this fraction away from edge ends

/// A vertex on an edge that cubes of other leaves may use too.
struct SharedVertex {
    int32_t x, y, z; ///< global lattice coordinate of the edge's lower end
    uint32_t axisSet;
    uint32_t leaf;
    uint32_t local;
    bool operator<(const SharedVertex& o) const {
        return std::tie(x, y, z, axisSet, leaf) < std::tie(o.x, o.y, o.z, o.axisSet, o.leaf);
    }
    bool sameEdge(const SharedVertex& o) const {
        return x == o.x && y == o.y && z == o.z && axisSet == o.axisSet;
    }
};

struct LeafMesh {
    std::vector<Vec3> vertices;
    std::vector<Vec3> normals;
    std::vector<std::array<uint32_t, 3>> triangles; // leaf-local vertex indices
    std::vector<SharedVertex> shared;
    std::vector<uint32_t> global; // leaf-local -> output index (filled by the merge)
    std::vector<char> isAlias;    // another leaf owns this vertex
};

inline int blockIndex(int x, int y, int z) {
    return ((x + 1) * kBlockDim + (y + 1)) * kBlockDim + (z + 1);
}

class LeafPolygonizer {
  public:
    LeafPolygonizer(const openvdb::FloatGrid& grid, const MarchingTetrahedraOptions& options)
        : acc_(grid.getConstAccessor()), map_(grid.transform().baseMap()), options_(options),
          iso_(float(options.isoValue)) {}

    void run(const openvdb::MaskTree::LeafNodeType& maskLeaf, uint32_t leafId, LeafMesh& out) {
        origin_ = maskLeaf.origin();
        leafId_ = leafId;
        out_ = &out;
        fillBlock();
        vertexOf_.fill(-1);
        const Tables& tab = tables();
        for (auto it = maskLeaf.cbeginValueOn(); it; ++it) {
            const openvdb::Index off = it.pos();
            const int x = int(off >> 6), y = int((off >> 3) & 7), z = int(off & 7);
            int caseId = 0;
            for (int b = 0; b < 8; ++b)
                if (block_[blockIndex(x + (b & 1), y + ((b >> 1) & 1), z + ((b >> 2) & 1))] < iso_)
                    caseId |= 1 << b;
            if (caseId == 0 || caseId == 255) continue;
            const CubeCase& cc = tab.cases[caseId];
            for (int k = 0; k < cc.count; ++k) {
                const CasePolygon& poly = cc.polygons[k];
                uint32_t v[4];
                for (int i = 0; i < poly.size; ++i) v[i] = vertex(x, y, z, tab.edges[poly.edges[i]]);
                if (poly.size == 3) {
                    out.triangles.push_back({v[0], v[1], v[2]});
                } else {
                    // Split the quad along its shorter diagonal (better-shaped triangles).
                    const auto& P = out.vertices;
                    if ((P[v[0]] - P[v[2]]).squaredNorm() <= (P[v[1]] - P[v[3]]).squaredNorm()) {
                        out.triangles.push_back({v[0], v[1], v[2]});
                        out.triangles.push_back({v[0], v[2], v[3]});
                    } else {
                        out.triangles.push_back({v[1], v[2], v[3]});
                        out.triangles.push_back({v[1], v[3], v[0]});
                    }
                }
            }
        }
    }

  private:
    /// Copies the values at leaf-local -1..9 from the up to 27 leaves around, or their tiles.
    void fillBlock() {
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    const int d[3] = {dx, dy, dz};
                    int lo[3], hi[3]; // block range (leaf-local) covered by this neighbour
                    for (int a = 0; a < 3; ++a) {
                        lo[a] = d[a] < 0 ? -1 : d[a] == 0 ? 0 : kLeafDim;
                        hi[a] = d[a] < 0 ? -1 : d[a] == 0 ? kLeafDim - 1 : kLeafDim + 1;
                    }
                    const openvdb::Coord nOrigin =
                        origin_ + openvdb::Coord(dx * kLeafDim, dy * kLeafDim, dz * kLeafDim);
                    const auto* leaf = acc_.probeConstLeaf(nOrigin);
                    const float tile = leaf ? 0.0f : acc_.getValue(nOrigin);
                    for (int x = lo[0]; x <= hi[0]; ++x)
                        for (int y = lo[1]; y <= hi[1]; ++y)
                            for (int z = lo[2]; z <= hi[2]; ++z) {
                                float v = tile;
                                if (leaf) {
                                    const int lx = x - dx * kLeafDim, ly = y - dy * kLeafDim,
                                              lz = z - dz * kLeafDim;
                                    v = leaf->getValue(openvdb::Index((lx << 6) | (ly << 3) | lz));
                                }
                                block_[blockIndex(x, y, z)] = v;
                            }
                }
    }

    Vec3 indexGradient(int x, int y, int z) const {
        return 0.5 * Vec3(block_[blockIndex(x + 1, y, z)] - block_[blockIndex(x - 1, y, z)],
                          block_[blockIndex(x, y + 1, z)] - block_[blockIndex(x, y - 1, z)],
                          block_[blockIndex(x, y, z + 1)] - block_[blockIndex(x, y, z - 1)]);
    }

    /// Index of the vertex on the cube edge `e` of the cube at leaf-local (cx, cy, cz).
    uint32_t vertex(int cx, int cy, int cz, const CubeEdge& e) {
        const int x = cx + (e.lower & 1), y = cy + ((e.lower >> 1) & 1), z = cz + ((e.lower >> 2) & 1);
        const int slot = ((x * kLatticeDim + y) * kLatticeDim + z) * 7 + (e.axisSet - 1);
        if (vertexOf_[slot] >= 0) return uint32_t(vertexOf_[slot]);

        const int sx = e.axisSet & 1, sy = (e.axisSet >> 1) & 1, sz = (e.axisSet >> 2) & 1;
        const double v0 = block_[blockIndex(x, y, z)], v1 = block_[blockIndex(x + sx, y + sy, z + sz)];
        double t = (double(iso_) - v0) / (v1 - v0);
        // Values equal to the iso value are outside, so t may reach 1: keep the vertex inside the
        // edge so that vertices of different edges never coincide.
        if (!(t > kEdgeMargin)) t = kEdgeMargin;
        if (!(t < 1.0 - kEdgeMargin)) t = 1.0 - kEdgeMargin;
        const openvdb::Vec3d pIndex(origin_.x() + x + t * sx, origin_.y() + y + t * sy,
                                    origin_.z() + z + t * sz);
        const openvdb::Vec3d pWorld = map_->applyMap(pIndex);
        const uint32_t id = uint32_t(out_->vertices.size());
        out_->vertices.emplace_back(pWorld.x(), pWorld.y(), pWorld.z());
        if (options_.computeNormals) {
            const Vec3 g = (1.0 - t) * indexGradient(x, y, z) + t * indexGradient(x + sx, y + sy, z + sz);
            const openvdb::Vec3d gw = map_->applyIJT(openvdb::Vec3d(g.x(), g.y(), g.z()), pIndex);
            Vec3 n(gw.x(), gw.y(), gw.z());
            const double len = n.norm();
            if (len > 0.0 && std::isfinite(len)) {
                n /= len;
            } else {
                // Flat gradient: the edge direction from the inside end to the outside end.
                const openvdb::Vec3d d = map_->applyMap(openvdb::Vec3d(pIndex.x() + sx, pIndex.y() + sy,
                                                                       pIndex.z() + sz)) - pWorld;
                n = Vec3(d.x(), d.y(), d.z()).normalized() * (v1 > v0 ? 1.0 : -1.0);
            }
            out_->normals.push_back(n);
        }
        vertexOf_[slot] = int32_t(id);

        // The cubes around the edge have origins o with o_a = p_a on the axes in S and
        // o_a in {p_a - 1, p_a} on the others; the vertex is private to this leaf only when all
        // of them lie in it.
        const int p[3] = {x, y, z}, s[3] = {sx, sy, sz};
        bool local = true;
        for (int a = 0; a < 3; ++a) local = local && p[a] >= 1 - s[a] && p[a] <= kLeafDim - 1;
        if (!local)
            out_->shared.push_back({origin_.x() + x, origin_.y() + y, origin_.z() + z,
                                    uint32_t(e.axisSet), leafId_, id});
        return id;
    }

    openvdb::FloatGrid::ConstAccessor acc_;
    openvdb::math::MapBase::ConstPtr map_;
    MarchingTetrahedraOptions options_;
    float iso_;
    openvdb::Coord origin_;
    uint32_t leafId_ = 0;
    LeafMesh* out_ = nullptr;
    std::array<float, kBlockDim * kBlockDim * kBlockDim> block_{};
    std::array<int32_t, kLatticeDim * kLatticeDim * kLatticeDim * 7> vertexOf_{};
};

} // namespace

TriangleMesh marchingTetrahedra(const openvdb::FloatGrid& grid,
                                const MarchingTetrahedraOptions& options) {
    TriangleMesh mesh;

    // Cubes to visit: every cube with an active corner, i.e. the active voxels dilated by one
    // (26 neighbours; the dilation also adds a few cubes on the upper side that are rejected fast).
    openvdb::MaskTree mask(grid.tree(), false, openvdb::TopologyCopy());
    mask.voxelizeActiveTiles();
    openvdb::tools::dilateActiveValues(mask, 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    openvdb::tree::LeafManager<const openvdb::MaskTree> leafManager(mask);
    const size_t leafCount = leafManager.leafCount();
    if (leafCount == 0) return mesh;

    std::vector<LeafMesh> leaves(leafCount);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leafCount, 4), [&](const tbb::blocked_range<size_t>& r) {
        LeafPolygonizer polygonizer(grid, options);
        for (size_t i = r.begin(); i != r.end(); ++i)
            polygonizer.run(leafManager.leaf(i), uint32_t(i), leaves[i]);
    });

    // Merge. Vertices on leaf-boundary edges exist in several leaves: sort them by edge (ties by
    // leaf index), the first of each run owns the vertex, the rest become aliases. Output order:
    // leaf by leaf, each leaf's own vertices in creation order; independent of the thread count.
    size_t sharedCount = 0;
    for (const LeafMesh& l : leaves) sharedCount += l.shared.size();
    std::vector<SharedVertex> shared;
    shared.reserve(sharedCount);
    for (LeafMesh& l : leaves) {
        shared.insert(shared.end(), l.shared.begin(), l.shared.end());
        l.shared = {};
        l.isAlias.assign(l.vertices.size(), 0);
        l.global.assign(l.vertices.size(), 0);
    }
    tbb::parallel_sort(shared.begin(), shared.end());
    std::vector<std::pair<size_t, size_t>> aliases; // (alias entry, owner entry) in `shared`
    for (size_t i = 0, owner = 0; i < shared.size(); ++i) {
        if (i > 0 && shared[i].sameEdge(shared[owner])) {
            leaves[shared[i].leaf].isAlias[shared[i].local] = 1;
            aliases.emplace_back(i, owner);
        } else {
            owner = i;
        }
    }

    std::vector<size_t> vertexOffset(leafCount + 1, 0), triangleOffset(leafCount + 1, 0);
    for (size_t i = 0; i < leafCount; ++i) {
        const LeafMesh& l = leaves[i];
        vertexOffset[i + 1] =
            vertexOffset[i] + size_t(std::count(l.isAlias.begin(), l.isAlias.end(), 0));
        triangleOffset[i + 1] = triangleOffset[i] + l.triangles.size();
    }
    if (vertexOffset[leafCount] >= std::numeric_limits<uint32_t>::max())
        throw Error("marchingTetrahedra: more than 2^32 vertices");

    mesh.vertices.resize(vertexOffset[leafCount]);
    if (options.computeNormals) mesh.normals.resize(vertexOffset[leafCount]);
    mesh.triangles.resize(triangleOffset[leafCount]);

    tbb::parallel_for(size_t(0), leafCount, [&](size_t i) {
        LeafMesh& l = leaves[i];
        size_t next = vertexOffset[i];
        for (size_t v = 0; v < l.vertices.size(); ++v) {
            if (l.isAlias[v]) continue;
            l.global[v] = uint32_t(next);
            mesh.vertices[next] = l.vertices[v];
            if (options.computeNormals) mesh.normals[next] = l.normals[v];
            ++next;
        }
    });
    tbb::parallel_for(size_t(0), aliases.size(), [&](size_t k) {
        const SharedVertex& a = shared[aliases[k].first];
        const SharedVertex& o = shared[aliases[k].second];
        leaves[a.leaf].global[a.local] = leaves[o.leaf].global[o.local];
    });

    // A mirroring index-to-world map turns the windings inside out.
    const openvdb::math::Transform& xf = grid.transform();
    const openvdb::Vec3d w0 = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
    const openvdb::Vec3d jx = xf.indexToWorld(openvdb::Vec3d(1, 0, 0)) - w0,
                         jy = xf.indexToWorld(openvdb::Vec3d(0, 1, 0)) - w0,
                         jz = xf.indexToWorld(openvdb::Vec3d(0, 0, 1)) - w0;
    const bool mirrored = jx.dot(jy.cross(jz)) < 0.0;

    tbb::parallel_for(size_t(0), leafCount, [&](size_t i) {
        const LeafMesh& l = leaves[i];
        size_t next = triangleOffset[i];
        for (const auto& t : l.triangles) {
            auto& o = mesh.triangles[next++];
            o = {l.global[t[0]], l.global[t[1]], l.global[t[2]]};
            if (mirrored) std::swap(o[1], o[2]);
        }
    });
    return mesh;
}

} // namespace handvdb

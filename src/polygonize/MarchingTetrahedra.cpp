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

#ifdef __linux__
#include <sys/mman.h>
#include <unistd.h>
#endif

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

constexpr int kLeafDim = 8;               // openvdb::FloatTree leaf nodes are 8^3
constexpr int kBlockDim = kLeafDim + 3;   // values at leaf-local -1..9 (gradients need +-1)
constexpr int kLatticeDim = kLeafDim + 1; // edge lower ends at leaf-local 0..8
constexpr double kEdgeMargin = 1e-3;      // vertices stay this fraction away from edge ends
constexpr int kKeyBits = 20;              // per axis in a packed edge key

/// A vertex on an edge that cubes of other leaves may use too.
struct SharedVertex {
    uint64_t edge; ///< packed (lower lattice point - key origin, axis set)
    uint32_t leaf;
    uint32_t local; ///< the leaf's vertex number, in creation order
    bool operator<(const SharedVertex& o) const {
        return edge < o.edge || (edge == o.edge && leaf < o.leaf);
    }
};

/// Pass 1 result of one leaf: how much it makes, and its vertices that others may share.
struct LeafCount {
    uint32_t vertices = 0;
    size_t triangles = 0;
    std::vector<SharedVertex> shared;
    std::vector<uint16_t> cubes; ///< leaf offsets of the cubes the surface crosses, for pass 2
};

/// Pass 2 input of one leaf: where its output goes.
struct LeafPlan {
    size_t firstVertex = 0;   ///< output index of the leaf's first own vertex
    size_t firstTriangle = 0;
    std::vector<std::pair<uint32_t, uint32_t>> aliases; ///< (local, output index of the owner), by local
};

/// Reserves `count` elements and, on Linux, asks for transparent huge pages before the memory is
/// first touched: the output arrays are tens of MB, and with 4 KiB pages their page faults took
/// about a third of the run time (measured, see docs/meshing.md).
template <typename T> void reserveLarge(std::vector<T>& v, size_t count) {
    v.reserve(count);
#ifdef __linux__
    const size_t bytes = count * sizeof(T);
    if (bytes < (size_t(4) << 20)) return;
    const uintptr_t page = uintptr_t(sysconf(_SC_PAGESIZE));
    const uintptr_t lo = (reinterpret_cast<uintptr_t>(v.data()) + page - 1) / page * page;
    const uintptr_t hi = (reinterpret_cast<uintptr_t>(v.data()) + bytes) / page * page;
    if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE); // a hint only
#endif
}

inline int blockIndex(int x, int y, int z) {
    return ((x + 1) * kBlockDim + (y + 1)) * kBlockDim + (z + 1);
}

/// Marches the cubes of one mask leaf. Both passes visit cubes, polygons and new vertices in the
/// same order, so pass 1's vertex numbers are pass 2's.
class LeafPolygonizer {
  public:
    LeafPolygonizer(const openvdb::FloatGrid& grid, const MarchingTetrahedraOptions& options,
                    const openvdb::Coord& keyOrigin, bool mirrored, TriangleMesh* mesh)
        : acc_(grid.getConstAccessor()), map_(grid.transform().baseMap()), options_(options),
          iso_(float(options.isoValue)), keyOrigin_(keyOrigin), mirrored_(mirrored), mesh_(mesh) {
        // Linear maps (all the pipeline makes) skip the virtual calls: world = A * index + b, and
        // world gradients are A^-T times index gradients.
        linear_ = map_->isLinear();
        if (linear_) {
            const openvdb::Vec3d o = map_->applyMap(openvdb::Vec3d(0, 0, 0));
            offset_ = Vec3(o.x(), o.y(), o.z());
            for (int a = 0; a < 3; ++a) {
                openvdb::Vec3d e(0, 0, 0);
                e[a] = 1;
                const openvdb::Vec3d c = map_->applyMap(e) - o;
                indexToWorld_.col(a) = Vec3(c.x(), c.y(), c.z());
            }
            gradientToWorld_ = indexToWorld_.inverse().transpose();
        }
    }

    /// Pass 1: counts vertices and triangles and lists the leaf's shared vertices.
    void count(const openvdb::MaskTree::LeafNodeType& leaf, uint32_t leafId, LeafCount& out) {
        count_ = &out;
        plan_ = nullptr;
        leafId_ = leafId;
        march(leaf);
    }

    /// Pass 2: writes the leaf's own vertices and all its triangles into the mesh.
    void emit(const openvdb::MaskTree::LeafNodeType& leaf, const LeafCount& count, const LeafPlan& plan) {
        count_ = nullptr;
        plan_ = &plan;
        nextOwn_ = plan.firstVertex;
        nextTriangle_ = plan.firstTriangle;
        nextAlias_ = 0;
        origin_ = leaf.origin();
        fillBlock(true);
        ++stamp_;
        localCount_ = 0;
        for (uint16_t off : count.cubes) cube(off);
    }

  private:
    void march(const openvdb::MaskTree::LeafNodeType& leaf) {
        origin_ = leaf.origin();
        fillBlock(false);
        ++stamp_;
        localCount_ = 0;
        for (auto it = leaf.cbeginValueOn(); it; ++it) cube(uint16_t(it.pos()));
        count_->vertices = localCount_;
    }

    /// The polygons of the cube at leaf offset `off` (x * 64 + y * 8 + z).
    void cube(uint16_t off) {
        const int x = off >> 6, y = (off >> 3) & 7, z = off & 7;
        int caseId = 0;
        for (int b = 0; b < 8; ++b)
            if (block_[blockIndex(x + (b & 1), y + ((b >> 1) & 1), z + ((b >> 2) & 1))] < iso_)
                caseId |= 1 << b;
        if (caseId == 0 || caseId == 255) return;
        if (count_) count_->cubes.push_back(off);
        {
            const Tables& tab = tables();
            const CubeCase& cc = tab.cases[caseId];
            for (int k = 0; k < cc.count; ++k) {
                const CasePolygon& poly = cc.polygons[k];
                uint32_t v[4];
                for (int i = 0; i < poly.size; ++i) v[i] = vertex(x, y, z, tab.edges[poly.edges[i]]);
                if (count_) {
                    count_->triangles += poly.size - 2;
                } else if (poly.size == 3) {
                    addTriangle(v[0], v[1], v[2]);
                } else {
                    // Split the quad along its shorter diagonal (better-shaped triangles).
                    const auto& P = positions_;
                    if ((P[v[0]] - P[v[2]]).squaredNorm() <= (P[v[1]] - P[v[3]]).squaredNorm()) {
                        addTriangle(v[0], v[1], v[2]);
                        addTriangle(v[0], v[2], v[3]);
                    } else {
                        addTriangle(v[1], v[2], v[3]);
                        addTriangle(v[1], v[3], v[0]);
                    }
                }
            }
        }
    }

    void addTriangle(uint32_t a, uint32_t b, uint32_t c) {
        auto& t = mesh_->triangles[nextTriangle_++];
        t = {global_[a], global_[b], global_[c]};
        if (mirrored_) std::swap(t[1], t[2]);
    }

    /// Copies the values at leaf-local -1..9 (pass 2: gradients) or 0..8 (pass 1: cube corners
    /// only) from the leaves around, or their tiles.
    void fillBlock(bool withGradientMargin) {
        const int dMin = withGradientMargin ? -1 : 0;
        const int rangeHi = withGradientMargin ? kLeafDim + 1 : kLeafDim;
        for (int dx = dMin; dx <= 1; ++dx)
            for (int dy = dMin; dy <= 1; ++dy)
                for (int dz = dMin; dz <= 1; ++dz) {
                    const int d[3] = {dx, dy, dz};
                    int lo[3], hi[3]; // block range (leaf-local) covered by this neighbour
                    for (int a = 0; a < 3; ++a) {
                        lo[a] = d[a] < 0 ? -1 : d[a] == 0 ? 0 : kLeafDim;
                        hi[a] = d[a] < 0 ? -1 : d[a] == 0 ? kLeafDim - 1 : rangeHi;
                    }
                    const openvdb::Coord nOrigin =
                        origin_ + openvdb::Coord(dx * kLeafDim, dy * kLeafDim, dz * kLeafDim);
                    const auto* leaf = acc_.probeConstLeaf(nOrigin);
                    const int run = hi[2] - lo[2] + 1;
                    if (!leaf) {
                        const float tile = acc_.getValue(nOrigin);
                        for (int x = lo[0]; x <= hi[0]; ++x)
                            for (int y = lo[1]; y <= hi[1]; ++y)
                                std::fill_n(&block_[blockIndex(x, y, lo[2])], run, tile);
                        continue;
                    }
                    const float* values = leaf->buffer().data();
                    for (int x = lo[0]; x <= hi[0]; ++x)
                        for (int y = lo[1]; y <= hi[1]; ++y)
                            std::copy_n(values + (((x - dx * kLeafDim) << 6) | ((y - dy * kLeafDim) << 3) |
                                                  (lo[2] - dz * kLeafDim)),
                                        run, &block_[blockIndex(x, y, lo[2])]);
                }
    }

    openvdb::Vec3d toWorld(const openvdb::Vec3d& pIndex) const {
        if (!linear_) return map_->applyMap(pIndex);
        const Vec3 w = indexToWorld_ * Vec3(pIndex.x(), pIndex.y(), pIndex.z()) + offset_;
        return openvdb::Vec3d(w.x(), w.y(), w.z());
    }

    Vec3 indexGradient(int x, int y, int z) const {
        return 0.5 * Vec3(block_[blockIndex(x + 1, y, z)] - block_[blockIndex(x - 1, y, z)],
                          block_[blockIndex(x, y + 1, z)] - block_[blockIndex(x, y - 1, z)],
                          block_[blockIndex(x, y, z + 1)] - block_[blockIndex(x, y, z - 1)]);
    }

    /// Leaf-local number of the vertex on cube edge `e` of the cube at leaf-local (cx, cy, cz).
    uint32_t vertex(int cx, int cy, int cz, const CubeEdge& e) {
        const int x = cx + (e.lower & 1), y = cy + ((e.lower >> 1) & 1), z = cz + ((e.lower >> 2) & 1);
        const int slot = ((x * kLatticeDim + y) * kLatticeDim + z) * 7 + (e.axisSet - 1);
        if (slotStamp_[slot] == stamp_) return vertexOf_[slot];
        const uint32_t local = localCount_++;
        slotStamp_[slot] = stamp_;
        vertexOf_[slot] = local;
        const int sx = e.axisSet & 1, sy = (e.axisSet >> 1) & 1, sz = (e.axisSet >> 2) & 1;

        if (count_) {
            // The cubes around the edge have origins o with o_a = p_a on the axes in S and
            // o_a in {p_a - 1, p_a} on the others; the vertex is private to this leaf only when
            // all of them lie in it.
            const int p[3] = {x, y, z}, s[3] = {sx, sy, sz};
            bool own = true;
            for (int a = 0; a < 3; ++a) own = own && p[a] >= 1 - s[a] && p[a] <= kLeafDim - 1;
            if (!own) {
                const uint64_t gx = uint64_t(origin_.x() + x - keyOrigin_.x()),
                               gy = uint64_t(origin_.y() + y - keyOrigin_.y()),
                               gz = uint64_t(origin_.z() + z - keyOrigin_.z());
                const uint64_t key =
                    (((gx << kKeyBits | gy) << kKeyBits | gz) << 3) | uint64_t(e.axisSet);
                count_->shared.push_back({key, leafId_, local});
            }
            return local;
        }

        const double v0 = block_[blockIndex(x, y, z)], v1 = block_[blockIndex(x + sx, y + sy, z + sz)];
        double t = (double(iso_) - v0) / (v1 - v0);
        // Values equal to the iso value are outside, so t may reach 1: keep the vertex inside the
        // edge so that vertices of different edges never coincide.
        if (!(t > kEdgeMargin)) t = kEdgeMargin;
        if (!(t < 1.0 - kEdgeMargin)) t = 1.0 - kEdgeMargin;
        const openvdb::Vec3d pIndex(origin_.x() + x + t * sx, origin_.y() + y + t * sy,
                                    origin_.z() + z + t * sz);
        const openvdb::Vec3d pWorld = toWorld(pIndex);
        if (positions_.size() <= local) {
            positions_.resize(2 * local + 64);
            global_.resize(2 * local + 64);
        }
        positions_[local] = Vec3(pWorld.x(), pWorld.y(), pWorld.z());

        const auto& aliases = plan_->aliases;
        if (nextAlias_ < aliases.size() && aliases[nextAlias_].first == local) {
            global_[local] = aliases[nextAlias_++].second; // another leaf writes it
            return local;
        }
        const size_t id = nextOwn_++;
        global_[local] = uint32_t(id);
        mesh_->vertices[id] = positions_[local];
        if (options_.computeNormals) {
            const Vec3 g = (1.0 - t) * indexGradient(x, y, z) + t * indexGradient(x + sx, y + sy, z + sz);
            Vec3 n;
            if (linear_) {
                n = gradientToWorld_ * g;
            } else {
                const openvdb::Vec3d gw = map_->applyIJT(openvdb::Vec3d(g.x(), g.y(), g.z()), pIndex);
                n = Vec3(gw.x(), gw.y(), gw.z());
            }
            const double len = n.norm();
            if (len > 0.0 && std::isfinite(len)) {
                n /= len;
            } else {
                // Flat gradient: the edge direction from the inside end to the outside end.
                const openvdb::Vec3d d =
                    toWorld(openvdb::Vec3d(origin_.x() + x + sx, origin_.y() + y + sy, origin_.z() + z + sz)) -
                    toWorld(openvdb::Vec3d(origin_.x() + x, origin_.y() + y, origin_.z() + z));
                n = Vec3(d.x(), d.y(), d.z()).normalized() * (v1 > v0 ? 1.0 : -1.0);
            }
            mesh_->normals[id] = n;
        }
        return local;
    }

    openvdb::FloatGrid::ConstAccessor acc_;
    openvdb::math::MapBase::ConstPtr map_;
    MarchingTetrahedraOptions options_;
    float iso_;
    openvdb::Coord keyOrigin_;
    bool mirrored_;
    TriangleMesh* mesh_;
    bool linear_ = false;
    Mat3 indexToWorld_ = Mat3::Identity(), gradientToWorld_ = Mat3::Identity();
    Vec3 offset_ = Vec3::Zero();

    openvdb::Coord origin_;
    uint32_t leafId_ = 0;
    uint32_t localCount_ = 0;
    LeafCount* count_ = nullptr;
    const LeafPlan* plan_ = nullptr;
    size_t nextOwn_ = 0, nextTriangle_ = 0, nextAlias_ = 0;
    std::vector<Vec3> positions_;   // by local number (pass 2)
    std::vector<uint32_t> global_;  // local number -> output index (pass 2)
    std::array<float, kBlockDim * kBlockDim * kBlockDim> block_{};
    // Slot (lattice point, axis set) -> local vertex number, valid where the stamp is the leaf's.
    std::array<uint32_t, kLatticeDim * kLatticeDim * kLatticeDim * 7> vertexOf_{};
    std::array<uint32_t, kLatticeDim * kLatticeDim * kLatticeDim * 7> slotStamp_{};
    uint32_t stamp_ = 0;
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

    openvdb::CoordBBox bbox;
    mask.evalLeafBoundingBox(bbox);
    const openvdb::Coord extent = bbox.dim() + openvdb::Coord(2);
    if (std::max({extent.x(), extent.y(), extent.z()}) >= (1 << kKeyBits))
        throw Error("marchingTetrahedra: grid spans more than 2^20 voxels along an axis");
    const openvdb::Coord keyOrigin = bbox.min();

    // A mirroring index-to-world map turns the windings inside out.
    const openvdb::math::Transform& xf = grid.transform();
    const openvdb::Vec3d w0 = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
    const openvdb::Vec3d jx = xf.indexToWorld(openvdb::Vec3d(1, 0, 0)) - w0,
                         jy = xf.indexToWorld(openvdb::Vec3d(0, 1, 0)) - w0,
                         jz = xf.indexToWorld(openvdb::Vec3d(0, 0, 1)) - w0;
    const bool mirrored = jx.dot(jy.cross(jz)) < 0.0;

    // Pass 1: counts per leaf, and the vertices on edges that several leaves' cubes share.
    std::vector<LeafCount> counts(leafCount);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leafCount, 8), [&](const tbb::blocked_range<size_t>& r) {
        LeafPolygonizer polygonizer(grid, options, keyOrigin, mirrored, &mesh);
        for (size_t i = r.begin(); i != r.end(); ++i)
            polygonizer.count(leafManager.leaf(i), uint32_t(i), counts[i]);
    });

    // Each shared vertex belongs to the lowest-numbered leaf that makes it (sorted by edge, ties
    // by leaf); the others alias it. Output order: leaf by leaf, each leaf's own vertices in
    // creation order. Nothing here depends on the thread count.
    size_t sharedCount = 0;
    for (const LeafCount& c : counts) sharedCount += c.shared.size();
    std::vector<SharedVertex> shared;
    shared.reserve(sharedCount);
    for (LeafCount& c : counts) {
        shared.insert(shared.end(), c.shared.begin(), c.shared.end());
        c.shared = {};
    }
    tbb::parallel_sort(shared.begin(), shared.end());

    std::vector<std::vector<uint32_t>> aliasLocals(leafCount); // per leaf, ascending after sort
    std::vector<std::pair<size_t, size_t>> aliasOf;            // (alias entry, owner entry)
    for (size_t i = 0, owner = 0; i < shared.size(); ++i) {
        if (i > 0 && shared[i].edge == shared[owner].edge) {
            aliasLocals[shared[i].leaf].push_back(shared[i].local);
            aliasOf.emplace_back(i, owner);
        } else {
            owner = i;
        }
    }
    std::vector<LeafPlan> plans(leafCount);
    size_t vertexCount = 0, triangleCount = 0;
    for (size_t i = 0; i < leafCount; ++i) {
        std::sort(aliasLocals[i].begin(), aliasLocals[i].end());
        plans[i].firstVertex = vertexCount;
        plans[i].firstTriangle = triangleCount;
        vertexCount += counts[i].vertices - aliasLocals[i].size();
        triangleCount += counts[i].triangles;
    }
    if (vertexCount >= std::numeric_limits<uint32_t>::max())
        throw Error("marchingTetrahedra: more than 2^32 vertices");
    for (const auto& [aliasEntry, ownerEntry] : aliasOf) {
        const SharedVertex& a = shared[aliasEntry];
        const SharedVertex& o = shared[ownerEntry];
        const auto& skipped = aliasLocals[o.leaf];
        const size_t before = size_t(std::lower_bound(skipped.begin(), skipped.end(), o.local) - skipped.begin());
        plans[a.leaf].aliases.emplace_back(a.local, uint32_t(plans[o.leaf].firstVertex + o.local - before));
    }
    for (LeafPlan& p : plans) std::sort(p.aliases.begin(), p.aliases.end());

    // Pass 2: every leaf writes its own vertices and its triangles in place.
    reserveLarge(mesh.vertices, vertexCount);
    mesh.vertices.resize(vertexCount); // Eigen vectors: not initialised, touched in pass 2
    if (options.computeNormals) {
        reserveLarge(mesh.normals, vertexCount);
        mesh.normals.resize(vertexCount);
    }
    reserveLarge(mesh.triangles, triangleCount);
    mesh.triangles.resize(triangleCount);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leafCount, 8), [&](const tbb::blocked_range<size_t>& r) {
        LeafPolygonizer polygonizer(grid, options, keyOrigin, mirrored, &mesh);
        for (size_t i = r.begin(); i != r.end(); ++i)
            polygonizer.emit(leafManager.leaf(i), counts[i], plans[i]);
    });
    return mesh;
}

} // namespace handvdb

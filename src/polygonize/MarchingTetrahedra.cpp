#include "polygonize/MarchingTetrahedra.h"

#include "core/Error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <type_traits>

#if defined(__SSE2__)
#include <immintrin.h>
#endif
#ifdef __linux__
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace handvdb {

namespace {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;

inline int lowestBit(uint64_t w) {
    return __builtin_ctzll(w);
}
inline int bitCount(uint64_t w) {
    return __builtin_popcountll(w);
}

// ---------------------------------------------------------------------------------------------
// Lookup tables for one voxel cube. Corner b (0..7) sits at (b&1, (b>>1)&1, (b>>2)&1). The Kuhn
// split uses the 6 tetrahedra {0, e_a, e_a+e_b, 7} for the permutations (a,b,c) of the axes; their
// edges are exactly the 19 corner pairs u -> w with u a proper subset of w (as bit sets), i.e. the
// lattice edges p -> p + e_S for a non-empty axis set S. That is what makes a vertex identifiable
// by (lower lattice point p, S) in every cube that uses its edge.

struct CubeEdge {
    uint8_t lower;   ///< corner id of the lower end
    uint8_t axisSet; ///< S: bit a set when the edge moves along axis a (1..7)
};

struct CasePolygon {
    uint8_t size;                 ///< 3 (triangle) or 4 (quad, split at run time)
    std::array<uint8_t, 4> edges; ///< cube edge ids, counter-clockwise seen from outside (a
                                  ///< triangle repeats its first)
    uint8_t insideCorners;        ///< the tetrahedron's inside corners (bit per cube corner)
    uint8_t outsideCorners;       ///< and its outside corners
};

struct CubeCase {
    uint8_t count = 0;
    uint8_t triangles = 0;                 ///< sum of (size - 2) over the polygons
    uint32_t crossedEdges = 0;             ///< bit e: cube edge e carries a vertex
    std::array<CasePolygon, 6> polygons{}; ///< at most one per tetrahedron
};

struct Tables {
    std::array<CubeEdge, 19> edges{};
    std::array<CubeCase, 256> cases{};

    Tables() {
        std::array<std::array<int8_t, 8>, 8> edgeOf{}; // (u, w) -> edge id, -1 if not an edge
        for (auto& row : edgeOf)
            row.fill(-1);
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
                for (int v : tet)
                    ((c >> v) & 1 ? in[nIn++] : out[nOut++]) = v;
                if (nIn == 0 || nOut == 0) continue;
                CasePolygon poly{};
                for (int k = 0; k < nIn; ++k)
                    poly.insideCorners |= uint8_t(1 << in[k]);
                for (int k = 0; k < nOut; ++k)
                    poly.outsideCorners |= uint8_t(1 << out[k]);
                if (nIn == 1 || nOut == 1) {
                    const int apex = nIn == 1 ? in[0] : out[0];
                    const int* others = nIn == 1 ? out : in;
                    poly.size = 3;
                    for (int k = 0; k < 3; ++k)
                        poly.edges[k] = uint8_t(edgeOf[apex][others[k]]);
                    poly.edges[3] = poly.edges[0];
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
                    normal +=
                        midpoint(poly.edges[k]).cross(midpoint(poly.edges[(k + 1) % poly.size]));
                Vec3 inC = Vec3::Zero(), outC = Vec3::Zero();
                for (int k = 0; k < nIn; ++k)
                    inC += corner(in[k]) / nIn;
                for (int k = 0; k < nOut; ++k)
                    outC += corner(out[k]) / nOut;
                if (normal.dot(outC - inC) < 0.0)
                    std::reverse(poly.edges.begin(), poly.edges.begin() + poly.size);
                if (poly.size == 3) poly.edges[3] = poly.edges[0];
                cc.triangles = uint8_t(cc.triangles + poly.size - 2);
                for (int k = 0; k < poly.size; ++k)
                    cc.crossedEdges |= 1u << poly.edges[k];
                cc.polygons[cc.count++] = poly;
            }
        }
    }
};

const Tables& tables() {
    static const Tables t;
    return t;
}

/// Whether a tetrahedron's polygon is made: each of its crossed edges (inside corner, outside
/// corner) needs an active end. Always true for valid level sets, whose sign changes only next
/// to active voxels; for invalid ones this keeps every vertex owned by a unit (see below).
inline bool polygonAllowed(const CasePolygon& poly, unsigned activeCorners) {
    return (poly.insideCorners & ~activeCorners) == 0 ||
           (poly.outsideCorners & ~activeCorners) == 0;
}

// ---------------------------------------------------------------------------------------------
// Work is split into units: 8^3 blocks of lattice points aligned with the grid's leaf nodes. A
// unit marches the cubes whose lower corner it holds and owns the vertices on the edges whose
// lower end p it holds; a vertex exists on the edge p -> p + e_S exactly when its ends are on
// different sides and at least one of them is active (so its owner can decide it alone). Units
// are the grid's leaves plus the empty leaf positions below them (-x, -y, -z and diagonals) that
// hold a cube or edge lower end next to an active voxel. Unit-local lattice coordinates are
// 0..7 inside; 8 is the next unit up.
//
// Passes, each parallel over the units (in key order, which is (x, y, z) order of the origins):
//   0. inside / active bits of the unit's 512 lattice points as 2 x 8 words (UnitMasks), and the
//      units above it;
//   1. from those bits alone (no grid values): the edges that carry vertices, as bit words, and
//      the triangle count (UnitEdges). Then, serially, prefix sums give every unit its output
//      ranges, so vertex i of unit u is firstVertex + its rank among the unit's edge bits;
//   2. vertex positions and normals from an 11^3 block of values copied from the leaves around;
//   3. triangles: own vertices by rank, vertices on edges of the units above by their rank there.
// Nothing depends on the thread count.

constexpr int kLeafDim = 8;
constexpr int kBlockDim = kLeafDim + 3; // values at unit-local -1..9 (gradients need +-1)
constexpr double kEdgeMargin = 1e-3;    // vertices stay this fraction away from edge ends
constexpr int32_t kKeyBias = 1 << 20;   // unit keys: origin / 8 + 2^20 in 21 bits per axis

/// Sorts like the origin's (x, y, z).
inline uint64_t unitKey(const openvdb::Coord& origin) {
    return uint64_t(uint32_t((origin.x() >> 3) + kKeyBias)) << 42 |
           uint64_t(uint32_t((origin.y() >> 3) + kKeyBias)) << 21 |
           uint64_t(uint32_t((origin.z() >> 3) + kKeyBias));
}

inline openvdb::Coord leafOffset(int dx, int dy, int dz) {
    return openvdb::Coord(dx * kLeafDim, dy * kLeafDim, dz * kLeafDim);
}

struct Unit {
    uint64_t key;
    const FloatLeaf* leaf; ///< null for an empty position below a leaf

    openvdb::Coord origin() const {
        return openvdb::Coord((int32_t(key >> 42 & 0x1FFFFF) - kKeyBias) * kLeafDim,
                              (int32_t(key >> 21 & 0x1FFFFF) - kKeyBias) * kLeafDim,
                              (int32_t(key & 0x1FFFFF) - kKeyBias) * kLeafDim);
    }
};

/// Pass 0 result of one unit: its sides and neighbours.
struct UnitMasks {
    /// Word x, bit y * 8 + z (like a leaf's value mask): the lattice point is inside (value
    /// below the iso value) / active.
    std::array<uint64_t, 8> inside, active;
    std::array<int32_t, 8> upper;   ///< unit at origin + 8 * (d&1, d>>1&1, d>>2&1), -1 if a tile
    uint8_t tileInside, tileActive; ///< bit d: the tile at upper d (if no unit) is inside / active
};

/// Pass 1 result of one unit.
struct UnitEdges {
    /// Word x * 7 + S - 1: bit y * 8 + z is set when the edge (x,y,z) -> + e_S has a vertex.
    /// The unit's vertices are numbered in bit order, word by word.
    std::array<uint64_t, 56> words;
    std::array<uint16_t, 56> before; ///< vertices of the unit in the words before this one
    uint32_t vertices;
    uint32_t triangles;
    size_t firstVertex;   ///< output index of the unit's first vertex (set after pass 1)
    size_t firstTriangle; ///< and of its first triangle
};

/// Inside and active bits of a unit's lattice points 0..8 on each axis, and its cubes to march.
/// Words hold y, z = 0..7 as bit y * 8 + z.
struct UnitBits {
    /// [x][dy | dz << 1], x = 0..8: the lattice point (x, y + dy, z + dz) is inside / active.
    std::array<std::array<uint64_t, 4>, 9> inside, active;
    /// [x]: the cube at (x, y, z) has a corner inside, one outside and an active one.
    std::array<uint64_t, 8> cubes;
};

/// A leaf (values) or a tile (one value) of the grid.
struct Neighbour {
    const float* values = nullptr; ///< the leaf's 512 values, null for a tile
    float tile = 0.0f;
};

constexpr size_t kHugePage = size_t(2) << 20; // x86-64 and AArch64 transparent huge pages

#ifdef __linux__
/// Asks for transparent huge pages on [lo, hi) (huge-page aligned), given on first touch. The first
/// and last huge page may already hold small pages (malloc's chunk header, neighbouring heap
/// blocks), which keep them from becoming huge on a fault: those two are collapsed now.
void adviseHugePages(uintptr_t lo, uintptr_t hi) {
    madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#if defined(__x86_64__) || defined(__aarch64__)
    constexpr int kMadvCollapse = 25; // MADV_COLLAPSE (Linux 6.1), not in older C library headers
    madvise(reinterpret_cast<void*>(lo), kHugePage, kMadvCollapse);
    if (hi - lo > kHugePage)
        madvise(reinterpret_cast<void*>(hi - kHugePage), kHugePage, kMadvCollapse);
#endif
}
#endif

/// Reserves at least `count` elements of a large output array and, on Linux, asks for it to be
/// backed by transparent huge pages before it is first touched. On the shared VM first touching
/// a fresh 4 KiB page costs tens of microseconds, about 100x more per byte than a 2 MiB page
/// (docs/meshing.md), and the output arrays are tens of MB. The hint covers the whole huge pages
/// the array overlaps; the first and last of them may already hold small pages (malloc's chunk
/// header, neighbouring heap blocks), so they are collapsed into huge pages. The capacity reaches
/// at least to the end of the last huge page the elements touch and is rounded so that a fresh
/// mmap'ed chunk is a whole number of huge pages (Linux places those on a huge-page boundary).
/// All of this is a hint: without it only speed changes.
template <typename T> void reserveLarge(std::vector<T>& v, size_t count) {
    const size_t bytes = count * sizeof(T);
    if (bytes < 2 * kHugePage) {
        v.reserve(count);
        return;
    }
    // Room up to the end of the last huge page the elements touch, wherever malloc puts them.
    const size_t mapped = (bytes + 4096 + kHugePage - 1) / kHugePage * kHugePage + kHugePage;
    v.reserve((mapped - 4096) / sizeof(T));
#ifdef __linux__
    const uintptr_t start = reinterpret_cast<uintptr_t>(v.data());
    const uintptr_t lo = start / kHugePage * kHugePage;
    const uintptr_t hi = (start + bytes + kHugePage - 1) / kHugePage * kHugePage;
    adviseHugePages(lo, hi);
#endif
}

/// Uninitialised array of trivial T in whole transparent huge pages where the OS has them: the
/// per-unit tables are MBs, and first touching 4 KiB pages is slow (see reserveLarge).
template <typename T> class LargeArray {
  public:
    explicit LargeArray(size_t count) {
        static_assert(std::is_trivially_default_constructible_v<T> &&
                      std::is_trivially_destructible_v<T>);
        constexpr size_t kHuge = kHugePage;
        const size_t bytes = std::max<size_t>(count * sizeof(T), 1);
        if (bytes >= kHuge) {
            const size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
            data_ = static_cast<T*>(std::aligned_alloc(kHuge, rounded));
#ifdef __linux__
            if (data_)
                adviseHugePages(reinterpret_cast<uintptr_t>(data_),
                                reinterpret_cast<uintptr_t>(data_) + rounded);
#endif
        } else {
            data_ = static_cast<T*>(std::malloc(bytes));
        }
        if (!data_) throw std::bad_alloc();
        std::uninitialized_default_construct_n(data_, count);
    }
    ~LargeArray() {
        std::free(data_);
    }
    LargeArray(const LargeArray&) = delete;
    LargeArray& operator=(const LargeArray&) = delete;
    T& operator[](size_t i) const {
        return data_[i];
    }

  private:
    T* data_ = nullptr;
};

/// Bit k set when v[k] < iso (false for NaN), k = 0..7.
inline unsigned insideBits8(const float* v, float iso) {
#if defined(__AVX__)
    return unsigned(
        _mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(v), _mm256_set1_ps(iso), _CMP_LT_OQ)));
#elif defined(__SSE2__)
    const __m128 i = _mm_set1_ps(iso);
    return unsigned(_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(v), i)) |
                    (_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(v + 4), i)) << 4));
#else
    unsigned m = 0;
    for (int k = 0; k < 8; ++k)
        m |= unsigned(v[k] < iso) << k;
    return m;
#endif
}

inline int blockIndex(int x, int y, int z) {
    return ((x + 1) * kBlockDim + (y + 1)) * kBlockDim + (z + 1);
}

/// Slot of the edge (x,y,z) -> + e_S, unit-local 0..8.
inline int slotIndex(int x, int y, int z, int s) {
    return ((x * 9 + y) * 9 + z) * 7 + (s - 1);
}

/// Everything the passes share; read-only except the per-unit results each pass writes.
struct Shared {
    const openvdb::FloatGrid& grid;
    float iso;
    bool computeNormals;
    bool mirrored;
    std::vector<Unit> units;
    std::vector<int32_t> unitTable; ///< open addressing on the unit keys: unit index, -1 = free
    std::unique_ptr<LargeArray<UnitMasks>> masks;
    std::unique_ptr<LargeArray<UnitEdges>> edges;
    TriangleMesh* mesh;

    static size_t hashKey(uint64_t key) { return size_t((key * 0x9E3779B97F4A7C15ull) >> 20); }

    void buildUnitTable() {
        size_t size = 16;
        while (size < 2 * units.size())
            size *= 2;
        unitTable.assign(size, -1);
        for (size_t i = 0; i < units.size(); ++i) {
            size_t h = hashKey(units[i].key) & (size - 1);
            while (unitTable[h] >= 0)
                h = (h + 1) & (size - 1);
            unitTable[h] = int32_t(i);
        }
    }

    /// Index of the unit at `origin`, -1 if none.
    int32_t findUnit(const openvdb::Coord& origin) const {
        const uint64_t key = unitKey(origin);
        const size_t mask = unitTable.size() - 1;
        for (size_t h = hashKey(key) & mask;; h = (h + 1) & mask) {
            const int32_t i = unitTable[h];
            if (i < 0 || units[size_t(i)].key == key) return i;
        }
    }
};

/// One thread's marcher.
class UnitMesher {
  public:
    explicit UnitMesher(Shared& shared)
        : sh_(shared), acc_(shared.grid.getConstAccessor()),
          map_(shared.grid.transform().baseMap()), iso_(shared.iso), tables_(tables()) {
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
        for (int e = 0; e < 19; ++e) {
            const CubeEdge& ce = tables_.edges[e];
            slotOffset_[e] =
                slotIndex(ce.lower & 1, (ce.lower >> 1) & 1, (ce.lower >> 2) & 1, ce.axisSet) -
                slotIndex(0, 0, 0, 1);
        }
    }

    /// Pass 0: the unit's inside / active bits and its neighbours above.
    void masks(size_t u) {
        const Unit& unit = sh_.units[u];
        UnitMasks& m = (*sh_.masks)[u];
        if (unit.leaf) {
            const float* v = unit.leaf->buffer().data();
            const auto& on = unit.leaf->getValueMask();
            for (int x = 0; x < kLeafDim; ++x) {
                uint64_t w = 0;
                for (int y = 0; y < kLeafDim; ++y)
                    w |= uint64_t(insideBits8(v + x * 64 + y * 8, iso_)) << (y * 8);
                m.inside[size_t(x)] = w;
                m.active[size_t(x)] = on.getWord<uint64_t>(Index(x));
            }
        } else {
            const bool in = acc_.getValue(unit.origin()) < iso_,
                       active = acc_.isValueOn(unit.origin());
            m.inside.fill(in ? ~uint64_t(0) : 0);
            m.active.fill(active ? ~uint64_t(0) : 0);
        }
        m.upper[0] = int32_t(u);
        m.tileInside = m.tileActive = 0;
        for (int d = 1; d < 8; ++d) {
            const openvdb::Coord o = unit.origin() + leafOffset(d & 1, (d >> 1) & 1, (d >> 2) & 1);
            m.upper[size_t(d)] = sh_.findUnit(o);
            if (m.upper[size_t(d)] < 0) {
                m.tileInside = uint8_t(m.tileInside | unsigned(acc_.getValue(o) < iso_) << d);
                m.tileActive = uint8_t(m.tileActive | unsigned(acc_.isValueOn(o)) << d);
            }
        }
    }

    /// Pass 1: which edges of unit `u` carry vertices, and how many triangles it makes.
    void count(size_t u) {
        UnitEdges& out = (*sh_.edges)[u];
        classify(u);
        uint32_t vertices = 0;
        for (int x = 0; x < kLeafDim; ++x)
            for (int s = 1; s < 8; ++s) {
                const int far = (s & 1), shifted = (s >> 1) & 3; // x + sx, and (dy, dz) = (sy, sz)
                const uint64_t w =
                    (bits_.inside[size_t(x)][0] ^ bits_.inside[size_t(x + far)][size_t(shifted)]) &
                    (bits_.active[size_t(x)][0] | bits_.active[size_t(x + far)][size_t(shifted)]);
                out.words[size_t(x * 7 + s - 1)] = w;
                out.before[size_t(x * 7 + s - 1)] = uint16_t(vertices);
                vertices += uint32_t(bitCount(w));
            }
        out.vertices = vertices;

        uint32_t triangles = 0;
        for (int x = 0; x < kLeafDim; ++x)
            for (uint64_t m = bits_.cubes[size_t(x)]; m; m &= m - 1) {
                unsigned on;
                const CubeCase& cc = tables_.cases[cubeCase(x, lowestBit(m), on)];
                if (on == 0xFFu) {
                    triangles += cc.triangles;
                } else {
                    for (int k = 0; k < cc.count; ++k)
                        if (polygonAllowed(cc.polygons[size_t(k)], on))
                            triangles += cc.polygons[size_t(k)].size - 2u;
                }
            }
        out.triangles = triangles;
    }

    /// Pass 2: writes the unit's own vertices (positions and normals) at its output range.
    void emitVertices(size_t u) {
        const UnitEdges& own = (*sh_.edges)[u];
        if (own.vertices == 0) return;
        origin_ = sh_.units[u].origin();
        for (int d = 0; d < 27; ++d) {
            const openvdb::Coord o = origin_ + leafOffset(d / 9 - 1, (d / 3) % 3 - 1, d % 3 - 1);
            Neighbour& n = around_[size_t(d)];
            const FloatLeaf* leaf = acc_.probeConstLeaf(o);
            n.values = leaf ? leaf->buffer().data() : nullptr;
            n.tile = leaf ? 0.0f : acc_.getValue(o);
        }
        fillBlock();
        size_t id = own.firstVertex;
        for (int k = 0; k < 56; ++k)
            for (uint64_t w = own.words[size_t(k)]; w; w &= w - 1) {
                const int bit = lowestBit(w);
                writeVertex(k / 7, bit >> 3, bit & 7, k % 7 + 1, id++);
            }
    }

    /// Pass 3: writes the unit's triangles at its output range (all vertices are written).
    void emitTriangles(size_t u) {
        const UnitEdges& own = (*sh_.edges)[u];
        if (own.triangles == 0) return;
        classify(u);
        const TriangleMesh& mesh = *sh_.mesh;

        // Slots of the own vertices, in their numbering order.
        ++stamp_;
        size_t id = own.firstVertex;
        for (int k = 0; k < 56; ++k)
            for (uint64_t w = own.words[size_t(k)]; w; w &= w - 1) {
                const int bit = lowestBit(w);
                const int slot = slotIndex(k / 7, bit >> 3, bit & 7, k % 7 + 1);
                slotStamp_[size_t(slot)] = stamp_;
                slotVertex_[size_t(slot)] = uint32_t(id++);
            }

        size_t next = own.firstTriangle;
        for (int x = 0; x < kLeafDim; ++x)
            for (uint64_t m = bits_.cubes[size_t(x)]; m; m &= m - 1) {
                const int bit = lowestBit(m), y = bit >> 3, z = bit & 7;
                const int cubeSlot = slotIndex(x, y, z, 1);
                unsigned on;
                const CubeCase& cc = tables_.cases[cubeCase(x, bit, on)];
                auto vertexOf = [&](int edge) {
                    const int slot = cubeSlot + slotOffset_[size_t(edge)];
                    if (slotStamp_[size_t(slot)] == stamp_) return slotVertex_[size_t(slot)];
                    const CubeEdge& e = tables_.edges[size_t(edge)];
                    return foreignVertex(u, x + (e.lower & 1), y + ((e.lower >> 1) & 1),
                                         z + ((e.lower >> 2) & 1), e.axisSet);
                };
                // All corners active (always, for valid level sets): every crossed edge has a
                // vertex, looked up once per cube.
                std::array<uint32_t, 19> edgeVertex;
                if (on == 0xFFu)
                    for (uint32_t e = cc.crossedEdges; e; e &= e - 1)
                        edgeVertex[size_t(lowestBit(e))] = vertexOf(lowestBit(e));
                for (int k = 0; k < cc.count; ++k) {
                    const CasePolygon& poly = cc.polygons[size_t(k)];
                    uint32_t v[4];
                    if (on == 0xFFu) {
                        for (int i = 0; i < 4; ++i)
                            v[i] = edgeVertex[poly.edges[size_t(i)]];
                    } else {
                        if (!polygonAllowed(poly, on)) continue;
                        for (int i = 0; i < 4; ++i)
                            v[i] = vertexOf(poly.edges[size_t(i)]);
                    }
                    if (poly.size == 3) {
                        addTriangle(next++, v[0], v[1], v[2]);
                        continue;
                    }
                    // Split the quad along its shorter diagonal (better-shaped triangles).
                    const Vec3 &p0 = mesh.vertices[v[0]], &p1 = mesh.vertices[v[1]],
                               &p2 = mesh.vertices[v[2]], &p3 = mesh.vertices[v[3]];
                    if ((p0 - p2).squaredNorm() <= (p1 - p3).squaredNorm()) {
                        addTriangle(next++, v[0], v[1], v[2]);
                        addTriangle(next++, v[0], v[2], v[3]);
                    } else {
                        addTriangle(next++, v[1], v[2], v[3]);
                        addTriangle(next++, v[1], v[3], v[0]);
                    }
                }
            }
        if (id != own.firstVertex + own.vertices || next != own.firstTriangle + own.triangles)
            throw Error("marchingTetrahedra: internal error (pass counts differ)");
    }

  private:
    using Index = openvdb::Index;

    /// Word xl of the inside (or active) bits of the unit at upper position d of unit u.
    uint64_t word(size_t u, int d, int xl, bool active) const {
        const UnitMasks& m = (*sh_.masks)[u];
        const int32_t n = m.upper[size_t(d)];
        if (n >= 0)
            return active ? (*sh_.masks)[size_t(n)].active[size_t(xl)]
                          : (*sh_.masks)[size_t(n)].inside[size_t(xl)];
        return ((active ? m.tileActive : m.tileInside) >> d) & 1u ? ~uint64_t(0) : 0;
    }

    /// bits_ for unit u from the pass 0 masks of it and the units above.
    void classify(size_t u) {
        constexpr uint64_t kLowBits = 0x0101010101010101ull, kNotTop = 0x7F7F7F7F7F7F7F7Full;
        for (int x = 0; x <= kLeafDim; ++x)
            for (int active = 0; active < 2; ++active) {
                const int dx = x >> 3, xl = x & 7;
                const uint64_t w = word(u, dx, xl, active), wy = word(u, dx | 2, xl, active),
                               wz = word(u, dx | 4, xl, active), wyz = word(u, dx | 6, xl, active);
                const uint64_t zNext = wz & kLowBits; // z = 8 of each y, at bit y * 8
                auto& out = active ? bits_.active[size_t(x)] : bits_.inside[size_t(x)];
                out[0] = w;
                out[1] = (w >> 8) | (wy & 0xFFu) << 56;     // y + 1
                out[2] = ((w >> 1) & kNotTop) | zNext << 7; // z + 1
                out[3] = ((out[1] >> 1) & kNotTop) | ((zNext >> 8) | (wyz & 1u) << 56) << 7; // both
            }
        for (int x = 0; x < kLeafDim; ++x) {
            const auto &a = bits_.inside[size_t(x)], &b = bits_.inside[size_t(x + 1)];
            const auto &p = bits_.active[size_t(x)], &q = bits_.active[size_t(x + 1)];
            const uint64_t any = a[0] | a[1] | a[2] | a[3] | b[0] | b[1] | b[2] | b[3];
            const uint64_t all = a[0] & a[1] & a[2] & a[3] & b[0] & b[1] & b[2] & b[3];
            const uint64_t on = p[0] | p[1] | p[2] | p[3] | q[0] | q[1] | q[2] | q[3];
            bits_.cubes[size_t(x)] = any & ~all & on;
        }
    }

    /// Case id (bit b: corner b inside) of the cube at unit-local (x, y, z), bit = y * 8 + z;
    /// `on` gets the active corners.
    unsigned cubeCase(int x, int bit, unsigned& on) const {
        // Corner b = bx + 2 by + 4 bz is word (by | bz << 1) of slab x + bx.
        const auto &a = bits_.inside[size_t(x)], &b = bits_.inside[size_t(x + 1)];
        const auto &p = bits_.active[size_t(x)], &q = bits_.active[size_t(x + 1)];
        on = unsigned((p[0] >> bit) & 1) | unsigned((q[0] >> bit) & 1) << 1 |
             unsigned((p[1] >> bit) & 1) << 2 | unsigned((q[1] >> bit) & 1) << 3 |
             unsigned((p[2] >> bit) & 1) << 4 | unsigned((q[2] >> bit) & 1) << 5 |
             unsigned((p[3] >> bit) & 1) << 6 | unsigned((q[3] >> bit) & 1) << 7;
        return unsigned((a[0] >> bit) & 1) | unsigned((b[0] >> bit) & 1) << 1 |
               unsigned((a[1] >> bit) & 1) << 2 | unsigned((b[1] >> bit) & 1) << 3 |
               unsigned((a[2] >> bit) & 1) << 4 | unsigned((b[2] >> bit) & 1) << 5 |
               unsigned((a[3] >> bit) & 1) << 6 | unsigned((b[3] >> bit) & 1) << 7;
    }

    /// Output index of the vertex on the edge (x,y,z) -> + e_S (unit-local, some coordinate 8),
    /// which a unit above owns.
    uint32_t foreignVertex(size_t u, int x, int y, int z, int s) const {
        const int d = (x >> 3) | ((y >> 3) << 1) | ((z >> 3) << 2);
        const int32_t owner = (*sh_.masks)[u].upper[size_t(d)];
        if (owner < 0 || d == 0)
            throw Error("marchingTetrahedra: internal error (vertex without owner)");
        const UnitEdges& oe = (*sh_.edges)[size_t(owner)];
        const size_t k = size_t((x & 7) * 7 + s - 1);
        const int bit = (y & 7) * 8 + (z & 7);
        const uint64_t w = oe.words[k];
        if (!((w >> bit) & 1u)) throw Error("marchingTetrahedra: internal error (missing vertex)");
        return uint32_t(oe.firstVertex + oe.before[k] +
                        size_t(bitCount(w & ((uint64_t(1) << bit) - 1))));
    }

    void addTriangle(size_t at, uint32_t a, uint32_t b, uint32_t c) const {
        uint32_t* t = sh_.mesh->triangles[at].data();
        t[0] = a;
        t[1] = sh_.mirrored ? c : b;
        t[2] = sh_.mirrored ? b : c;
    }

    /// Copies the values at unit-local -1..9 from the leaves around, or their tiles.
    void fillBlock() {
        float* dst = block_.data(); // row (x, y) at blockIndex(x, y, -1), rows in (x, y) order
        for (int x = -1; x <= kLeafDim + 1; ++x)
            for (int y = -1; y <= kLeafDim + 1; ++y, dst += kBlockDim) {
                const int dx = x < 0          ? 0
                               : x < kLeafDim ? 1
                                              : 2,
                          dy = y < 0          ? 0
                               : y < kLeafDim ? 1
                                              : 2;
                const int off = ((x & 7) << 6) | ((y & 7) << 3);
                const size_t n = size_t(dx * 9 + dy * 3);
                const Neighbour &lo = around_[n], &mid = around_[n + 1], &hi = around_[n + 2];
                dst[0] = lo.values ? lo.values[off + 7] : lo.tile;
                if (mid.values) {
                    std::memcpy(dst + 1, mid.values + off, 8 * sizeof(float));
                } else {
                    std::fill_n(dst + 1, 8, mid.tile);
                }
                dst[9] = hi.values ? hi.values[off] : hi.tile;
                dst[10] = hi.values ? hi.values[off + 1] : hi.tile;
            }
    }

    openvdb::Vec3d toWorld(const openvdb::Vec3d& pIndex) const {
        if (!linear_) return map_->applyMap(pIndex);
        const Vec3 w = indexToWorld_ * Vec3(pIndex.x(), pIndex.y(), pIndex.z()) + offset_;
        return openvdb::Vec3d(w.x(), w.y(), w.z());
    }

    static constexpr int kStrideX = kBlockDim * kBlockDim, kStrideY = kBlockDim;

    /// Central differences at the block value *c.
    static Vec3 indexGradient(const float* c) {
        return 0.5 * Vec3(c[kStrideX] - c[-kStrideX], c[kStrideY] - c[-kStrideY], c[1] - c[-1]);
    }

    /// World position of the vertex on the edge (x,y,z) -> + e_S (unit-local), and its edge
    /// parameter t.
    Vec3 position(int x, int y, int z, int s, double& t) const {
        const int sx = s & 1, sy = (s >> 1) & 1, sz = (s >> 2) & 1;
        const float* c = &block_[size_t(blockIndex(x, y, z))];
        const double v0 = c[0], v1 = c[sx * kStrideX + sy * kStrideY + sz];
        t = (double(iso_) - v0) / (v1 - v0);
        // Values equal to the iso value are outside, so t may reach 1: keep the vertex inside the
        // edge so that vertices of different edges never coincide.
        if (!(t > kEdgeMargin)) t = kEdgeMargin;
        if (!(t < 1.0 - kEdgeMargin)) t = 1.0 - kEdgeMargin;
        const openvdb::Vec3d pWorld = toWorld(openvdb::Vec3d(
            origin_.x() + x + t * sx, origin_.y() + y + t * sy, origin_.z() + z + t * sz));
        return Vec3(pWorld.x(), pWorld.y(), pWorld.z());
    }

    void writeVertex(int x, int y, int z, int s, size_t id) {
        double t;
        sh_.mesh->vertices[id] = position(x, y, z, s, t);
        if (!sh_.computeNormals) return;
        const int sx = s & 1, sy = (s >> 1) & 1, sz = (s >> 2) & 1;
        const float* c = &block_[size_t(blockIndex(x, y, z))];
        const Vec3 g = (1.0 - t) * indexGradient(c) +
                       t * indexGradient(c + sx * kStrideX + sy * kStrideY + sz);
        Vec3 n;
        if (linear_) {
            n = gradientToWorld_ * g;
        } else {
            const openvdb::Vec3d pIndex(origin_.x() + x + t * sx, origin_.y() + y + t * sy,
                                        origin_.z() + z + t * sz);
            const openvdb::Vec3d gw = map_->applyIJT(openvdb::Vec3d(g.x(), g.y(), g.z()), pIndex);
            n = Vec3(gw.x(), gw.y(), gw.z());
        }
        const double len = n.norm();
        if (len > 0.0 && std::isfinite(len)) {
            n /= len;
        } else {
            // Flat gradient: the edge direction from the inside end to the outside end.
            const double v0 = c[0], v1 = c[sx * kStrideX + sy * kStrideY + sz];
            const openvdb::Vec3d d =
                toWorld(openvdb::Vec3d(origin_.x() + x + sx, origin_.y() + y + sy,
                                       origin_.z() + z + sz)) -
                toWorld(openvdb::Vec3d(origin_.x() + x, origin_.y() + y, origin_.z() + z));
            n = Vec3(d.x(), d.y(), d.z()).normalized() * (v1 > v0 ? 1.0 : -1.0);
        }
        sh_.mesh->normals[id] = n;
    }

    Shared& sh_;
    openvdb::FloatGrid::ConstAccessor acc_;
    openvdb::math::MapBase::ConstPtr map_;
    float iso_;
    const Tables& tables_;
    bool linear_ = false;
    Mat3 indexToWorld_ = Mat3::Identity(), gradientToWorld_ = Mat3::Identity();
    Vec3 offset_ = Vec3::Zero();

    openvdb::Coord origin_;
    std::array<Neighbour, 27> around_{}; ///< the 27 leaves around, (dx+1)*9 + (dy+1)*3 + dz+1
    UnitBits bits_{};
    std::array<float, kBlockDim * kBlockDim * kBlockDim> block_; // filled before it is read
    // Slot (lattice point 0..8, axis set) -> output index of an own vertex, valid where the
    // stamp is the unit's.
    std::array<int, 19> slotOffset_{};
    std::array<uint32_t, 9 * 9 * 9 * 7> slotVertex_,
        slotStamp_{}; // slotVertex_: read where stamped
    uint32_t stamp_ = 0;
};

/// The units, sorted by origin: every leaf, and every empty leaf position below a leaf (offset by
/// -8 along a non-empty axis set D) where that leaf has an active voxel at local coordinate 0 on
/// all axes of D.
std::vector<Unit> collectUnits(const openvdb::FloatTree& tree) {
    std::vector<const FloatLeaf*> leaves;
    leaves.reserve(tree.leafCount());
    for (auto it = tree.cbeginLeaf(); it; ++it) {
        const openvdb::Coord o = it->origin();
        for (int a = 0; a < 3; ++a)
            if (std::abs(o[a] >> 3) >= kKeyBias - 2)
                throw Error("marchingTetrahedra: grid reaches beyond +-2^23 voxels along an axis");
        leaves.push_back(&*it);
    }
    std::vector<Unit> units(leaves.size());
    std::vector<uint8_t> below(
        leaves.size()); // bit d: the position at -8 * d has no leaf and is a unit
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, leaves.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
            openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(tree);
            constexpr uint64_t kY0 = 0xFFull, kZ0 = 0x0101010101010101ull;
            for (size_t i = r.begin(); i != r.end(); ++i) {
                const FloatLeaf& leaf = *leaves[i];
                units[i] = {unitKey(leaf.origin()), &leaf};
                const auto& mask = leaf.getValueMask();
                uint64_t any = 0;
                for (openvdb::Index x = 0; x < 8; ++x)
                    any |= mask.getWord<uint64_t>(x);
                const uint64_t x0 = mask.getWord<uint64_t>(0);
                below[i] = 0;
                for (int d = 1; d < 8; ++d) {
                    const uint64_t words = d & 1 ? x0 : any;
                    const uint64_t bits = ((d & 2) ? kY0 : ~0ull) & ((d & 4) ? kZ0 : ~0ull);
                    if (!(words & bits)) continue;
                    const openvdb::Coord o =
                        leaf.origin() - leafOffset(d & 1, (d >> 1) & 1, (d >> 2) & 1);
                    if (!acc.probeConstLeaf(o)) below[i] = uint8_t(below[i] | 1u << d);
                }
            }
        });
    std::vector<uint64_t> empty;
    for (size_t i = 0; i < leaves.size(); ++i)
        for (int d = 1; d < 8; ++d)
            if ((below[i] >> d) & 1u)
                empty.push_back(
                    unitKey(leaves[i]->origin() - leafOffset(d & 1, (d >> 1) & 1, (d >> 2) & 1)));
    std::sort(empty.begin(), empty.end());
    empty.erase(std::unique(empty.begin(), empty.end()), empty.end());
    for (uint64_t k : empty)
        units.push_back({k, nullptr});
    std::sort(units.begin(), units.end(),
              [](const Unit& a, const Unit& b) { return a.key < b.key; });
    return units;
}

template <typename Body> void forEachUnit(Shared& sh, const Body& body) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, sh.units.size(), 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                          UnitMesher mesher(sh);
                          for (size_t i = r.begin(); i != r.end(); ++i)
                              body(mesher, i);
                      });
}

TriangleMesh march(const openvdb::FloatGrid& grid, const MarchingTetrahedraOptions& options) {
    TriangleMesh mesh;
    // A mirroring index-to-world map turns the windings inside out.
    const openvdb::math::Transform& xf = grid.transform();
    const openvdb::Vec3d w0 = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
    const openvdb::Vec3d jx = xf.indexToWorld(openvdb::Vec3d(1, 0, 0)) - w0,
                         jy = xf.indexToWorld(openvdb::Vec3d(0, 1, 0)) - w0,
                         jz = xf.indexToWorld(openvdb::Vec3d(0, 0, 1)) - w0;
    Shared sh{grid,
              float(options.isoValue),
              options.computeNormals,
              jx.dot(jy.cross(jz)) < 0.0,
              collectUnits(grid.tree()),
              {},
              nullptr,
              nullptr,
              &mesh};
    const size_t n = sh.units.size();
    if (n == 0) return mesh;
    sh.buildUnitTable();

    // Pass 0: sides of every lattice point, packed per unit. Pass 1: per unit, the edges that
    // carry vertices and the triangle count. Every field is set in these passes.
    sh.masks = std::make_unique<LargeArray<UnitMasks>>(n);
    sh.edges = std::make_unique<LargeArray<UnitEdges>>(n);
    forEachUnit(sh, [](UnitMesher& m, size_t i) { m.masks(i); });
    forEachUnit(sh, [](UnitMesher& m, size_t i) { m.count(i); });

    // Output ranges in unit order: nothing depends on the thread count.
    size_t vertexCount = 0, triangleCount = 0;
    for (size_t i = 0; i < n; ++i) {
        UnitEdges& e = (*sh.edges)[i];
        e.firstVertex = vertexCount;
        e.firstTriangle = triangleCount;
        vertexCount += e.vertices;
        triangleCount += e.triangles;
    }
    if (vertexCount >= std::numeric_limits<uint32_t>::max())
        throw Error("marchingTetrahedra: more than 2^32 vertices");

    // Pass 2: every unit writes its own vertices and its triangles in place.
    reserveLarge(mesh.vertices, vertexCount);
    mesh.vertices.resize(vertexCount); // Eigen vectors: not initialised, touched in pass 2
    if (options.computeNormals) {
        reserveLarge(mesh.normals, vertexCount);
        mesh.normals.resize(vertexCount);
    }
    reserveLarge(mesh.triangles, triangleCount);
    // Zero-filling the triangles (std::vector has no uninitialised resize) overlaps pass 2.
    tbb::task_group resizing;
    resizing.run([&] { mesh.triangles.resize(triangleCount); });
    try {
        forEachUnit(sh, [](UnitMesher& m, size_t i) { m.emitVertices(i); });
    } catch (...) {
        resizing.wait();
        throw;
    }
    resizing.wait();
    // Pass 3: triangles; quads read their vertices' positions, so after pass 2.
    forEachUnit(sh, [](UnitMesher& m, size_t i) { m.emitTriangles(i); });
    return mesh;
}

} // namespace

TriangleMesh marchingTetrahedra(const openvdb::FloatGrid& grid,
                                const MarchingTetrahedraOptions& options) {
    if (!grid.tree().hasActiveTiles()) return march(grid, options);
    // Active tiles (level sets have none): march a copy with them turned into active voxels.
    openvdb::FloatGrid voxelized(grid);
    voxelized.tree().voxelizeActiveTiles();
    return march(voxelized, options);
}

} // namespace handvdb

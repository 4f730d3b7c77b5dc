#include "core/TriangleMesh.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <unordered_map>

namespace handvdb {

double meshArea(const TriangleMesh& mesh) {
    double area = 0.0;
    for (const auto& t : mesh.triangles) {
        const Vec3& a = mesh.vertices[t[0]];
        area += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    }
    return area;
}

double meshVolume(const TriangleMesh& mesh) {
    // Sum of signed tetrahedra against a point near the mesh keeps round-off small.
    const Vec3 o = mesh.vertices.empty() ? Vec3::Zero() : mesh.bounds().center();
    double six = 0.0;
    for (const auto& t : mesh.triangles) {
        const Vec3 a = mesh.vertices[t[0]] - o, b = mesh.vertices[t[1]] - o,
                   c = mesh.vertices[t[2]] - o;
        six += a.dot(b.cross(c));
    }
    return six / 6.0;
}

std::vector<Vec3> areaWeightedNormals(const TriangleMesh& mesh) {
    std::vector<Vec3> n(mesh.vertices.size(), Vec3::Zero());
    for (const auto& t : mesh.triangles) {
        const Vec3& a = mesh.vertices[t[0]];
        // The cross product's length is twice the area: it is the area weight.
        const Vec3 w = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a);
        for (uint32_t i : t)
            n[i] += w;
    }
    const double sign = meshVolume(mesh) < 0.0 ? -1.0 : 1.0;
    for (Vec3& v : n) {
        const double len = v.norm();
        v = len > 0.0 ? Vec3(sign * v / len) : Vec3(Vec3::UnitZ());
    }
    return n;
}

MeshTopology meshTopology(const TriangleMesh& mesh) {
    MeshTopology topo;
    // Undirected edge -> (uses, net direction). Net direction is +1 for (a<b), -1 for (a>b).
    struct EdgeUse {
        int count = 0;
        int forward = 0;
        int backward = 0;
    };
    std::unordered_map<uint64_t, EdgeUse> edges;
    edges.reserve(mesh.triangles.size() * 2);
    std::vector<char> used(mesh.vertices.size(), 0);
    for (const auto& t : mesh.triangles) {
        const Vec3& a = mesh.vertices[t[0]];
        const double twiceArea = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || twiceArea == 0.0)
            ++topo.degenerateTriangles;
        for (int k = 0; k < 3; ++k) {
            uint32_t u = t[k], v = t[(k + 1) % 3];
            used[u] = 1;
            const bool fwd = u < v;
            if (!fwd) std::swap(u, v);
            EdgeUse& e = edges[(uint64_t(u) << 32) | v];
            ++e.count;
            (fwd ? e.forward : e.backward)++;
        }
    }
    for (const auto& [key, e] : edges) {
        (void)key;
        if (e.count == 1)
            ++topo.boundaryEdges;
        else if (e.count > 2)
            ++topo.nonManifoldEdges;
        else if (e.forward != 1)
            ++topo.misorientedEdges;
    }
    const long long v = std::count(used.begin(), used.end(), 1);
    topo.eulerCharacteristic = v - (long long)edges.size() + (long long)mesh.triangles.size();

    // Components by union-find over triangle vertices.
    std::vector<uint32_t> parent(mesh.vertices.size());
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](uint32_t x) {
        while (parent[x] != x)
            x = parent[x] = parent[parent[x]];
        return x;
    };
    for (const auto& t : mesh.triangles) {
        parent[find(t[1])] = find(t[0]);
        parent[find(t[2])] = find(t[0]);
    }
    for (uint32_t i = 0; i < parent.size(); ++i)
        if (used[i] && find(i) == i) ++topo.components;
    return topo;
}

} // namespace handvdb

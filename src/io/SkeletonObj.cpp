#include "io/SkeletonObj.h"

#include "core/Error.h"
#include "io/AtomicFile.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

namespace handvdb {

namespace fs = std::filesystem;

namespace {

std::string where(const std::string& path, size_t line) {
    return path + ":" + std::to_string(line) + ": ";
}

double parseFinite(const std::string& token, const std::string& path, size_t line) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (token.empty() || end != token.c_str() + token.size())
        throw Error(where(path, line) + "bad number '" + token + "'");
    if (!std::isfinite(v)) throw Error(where(path, line) + "number is not finite: '" + token + "'");
    return v;
}

double parseCoordinate(const std::string& token, const std::string& path, size_t line) {
    const double v = parseFinite(token, path, line);
    if (std::abs(v) > kMaxCoordinateMm)
        throw Error(where(path, line) + "coordinate " + token +
                    " is beyond 1e6 mm (not a hand in mm)");
    return v;
}

// Resolves a 1-based (or negative, relative) OBJ index against the count defined so far.
size_t resolveIndex(const std::string& token, size_t count, const std::string& path, size_t line,
                    const char* what) {
    char* end = nullptr;
    const long long i = std::strtoll(token.c_str(), &end, 10);
    if (token.empty() || end != token.c_str() + token.size())
        throw Error(where(path, line) + "bad " + what + " index '" + token + "'");
    const long long resolved = i < 0 ? (long long)count + i : i - 1;
    if (i == 0 || resolved < 0 || resolved >= (long long)count)
        throw Error(where(path, line) + what + " index " + token + " out of range (" +
                    std::to_string(count) + " defined)");
    return size_t(resolved);
}

struct BoneBuilder {
    std::string name;
    TriangleMesh mesh;
    std::unordered_map<size_t, uint32_t> localFromGlobal;
    std::vector<long long> normalIndex; // per local vertex, -1 when none
};

} // namespace

std::vector<NamedMesh> readSkeletonObj(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(path + ": cannot open");
    std::vector<Vec3> positions, normals;
    std::vector<BoneBuilder> bones;
    std::map<std::string, size_t> boneByName;
    std::string group = "default";
    std::string lineText;
    size_t lineNo = 0;
    bool anyNormalsMissing = false;
    std::map<std::string, size_t> declaredAt; // group name -> line of its first 'o'/'g'
    while (std::getline(in, lineText)) {
        ++lineNo;
        if (!lineText.empty() && lineText.back() == '\r') lineText.pop_back();
        std::istringstream ls(lineText);
        std::string tag;
        if (!(ls >> tag) || tag[0] == '#') continue;
        if (tag == "v" || tag == "vn") {
            std::string a, b, c;
            if (!(ls >> a >> b >> c))
                throw Error(where(path, lineNo) + "'" + tag + "' needs three numbers");
            Vec3 p(parseCoordinate(a, path, lineNo), parseCoordinate(b, path, lineNo),
                   parseCoordinate(c, path, lineNo));
            (tag == "v" ? positions : normals).push_back(p);
        } else if (tag == "o" || tag == "g") {
            std::string name;
            std::getline(ls >> std::ws, name);
            while (!name.empty() && std::isspace((unsigned char)name.back()))
                name.pop_back();
            if (name.empty()) throw Error(where(path, lineNo) + "'" + tag + "' without a name");
            group = name;
            declaredAt.emplace(name, lineNo);
        } else if (tag == "f") {
            std::vector<std::pair<size_t, long long>> corners;
            std::string tok;
            while (ls >> tok) {
                const size_t s1 = tok.find('/');
                const std::string vs = tok.substr(0, s1);
                long long ni = -1;
                if (s1 != std::string::npos) {
                    const size_t s2 = tok.find('/', s1 + 1);
                    if (s2 != std::string::npos && s2 + 1 < tok.size())
                        ni = (long long)resolveIndex(tok.substr(s2 + 1), normals.size(), path,
                                                     lineNo, "normal");
                }
                corners.emplace_back(resolveIndex(vs, positions.size(), path, lineNo, "vertex"),
                                     ni);
            }
            if (corners.size() < 3)
                throw Error(where(path, lineNo) + "face with fewer than 3 vertices");
            auto it = boneByName.find(group);
            if (it == boneByName.end()) {
                it = boneByName.emplace(group, bones.size()).first;
                bones.push_back(BoneBuilder{group, {}, {}, {}});
            }
            BoneBuilder& bone = bones[it->second];
            std::vector<uint32_t> local;
            for (auto [vi, ni] : corners) {
                auto [slot, inserted] =
                    bone.localFromGlobal.emplace(vi, (uint32_t)bone.mesh.vertices.size());
                if (inserted) {
                    bone.mesh.vertices.push_back(positions[vi]);
                    bone.normalIndex.push_back(ni);
                } else if (bone.normalIndex[slot->second] < 0) {
                    bone.normalIndex[slot->second] = ni;
                }
                if (ni < 0) anyNormalsMissing = true;
                local.push_back(slot->second);
            }
            for (size_t k = 1; k + 1 < local.size(); ++k)
                bone.mesh.triangles.push_back({local[0], local[k], local[k + 1]});
        }
        // vt, s, usemtl, mtllib and the like carry nothing we need.
    }
    if (bones.empty()) throw Error(path + ": no faces found (expected one group per bone)");
    for (const auto& [name, line] : declaredAt)
        if (!boneByName.count(name))
            throw Error(where(path, line) + "group '" + name +
                        "' has no faces (every group is a bone)");
    std::vector<NamedMesh> out;
    for (BoneBuilder& b : bones) {
        bool haveAll = !anyNormalsMissing;
        if (haveAll) {
            b.mesh.normals.resize(b.mesh.vertices.size());
            for (size_t i = 0; i < b.normalIndex.size(); ++i) {
                const Vec3 n = normals[b.normalIndex[i]];
                const double len = n.norm();
                if (!(len > 1e-12)) {
                    haveAll = false;
                    break;
                }
                b.mesh.normals[i] = n / len;
            }
        }
        if (!haveAll) {
            b.mesh.normals = areaWeightedNormals(b.mesh);
        } else {
            // Where the winding is consistent, a file normal pointing into the bone (a broken
            // export) is replaced by the outward area-weighted one at that vertex.
            if (meshTopology(b.mesh).misorientedEdges == 0) {
                const std::vector<Vec3> outward = areaWeightedNormals(b.mesh);
                for (size_t i = 0; i < outward.size(); ++i)
                    if (b.mesh.normals[i].dot(outward[i]) < 0) b.mesh.normals[i] = outward[i];
            }
        }
        out.push_back({b.name, std::move(b.mesh)});
    }
    return out;
}

void writeSkeletonObj(const std::vector<NamedMesh>& bones, const std::string& path) {
    std::string text = "# handvdb skeleton: one group per bone, mm\n";
    char buf[160];
    size_t base = 1;
    for (const NamedMesh& bone : bones) {
        const TriangleMesh& m = bone.mesh;
        const std::vector<Vec3> normals =
            m.normals.size() == m.vertices.size() ? m.normals : areaWeightedNormals(m);
        text += "o " + bone.name + "\ng " + bone.name + "\n";
        for (const Vec3& v : m.vertices) {
            std::snprintf(buf, sizeof buf, "v %.4f %.4f %.4f\n", v.x(), v.y(), v.z());
            text += buf;
        }
        for (const Vec3& n : normals) {
            std::snprintf(buf, sizeof buf, "vn %.5f %.5f %.5f\n", n.x(), n.y(), n.z());
            text += buf;
        }
        for (const auto& t : m.triangles) {
            const size_t a = t[0] + base, b = t[1] + base, c = t[2] + base;
            std::snprintf(buf, sizeof buf, "f %zu//%zu %zu//%zu %zu//%zu\n", a, a, b, b, c, c);
            text += buf;
        }
        base += m.vertices.size();
    }
    writeTextFileAtomically(path, text);
}

namespace {

bool looksBinaryStl(const std::string& bytes) {
    if (bytes.size() < 84) return false;
    uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    return 84ull + 50ull * count == bytes.size();
}

} // namespace

TriangleMesh readStl(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path + ": cannot open");
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    TriangleMesh mesh;
    auto addCorner = [&](const Vec3& p) {
        mesh.vertices.push_back(p);
        return uint32_t(mesh.vertices.size() - 1);
    };
    if (looksBinaryStl(bytes)) {
        uint32_t count = 0;
        std::memcpy(&count, bytes.data() + 80, 4);
        for (uint32_t t = 0; t < count; ++t) {
            const char* rec = bytes.data() + 84 + 50ull * t;
            std::array<uint32_t, 3> tri;
            for (int c = 0; c < 3; ++c) {
                float xyz[3];
                std::memcpy(xyz, rec + 12 + 12 * c, 12);
                if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
                    throw Error(path + ": triangle " + std::to_string(t) +
                                ": coordinate is not finite");
                if (std::max({std::abs(xyz[0]), std::abs(xyz[1]), std::abs(xyz[2])}) >
                    kMaxCoordinateMm)
                    throw Error(path + ": triangle " + std::to_string(t) +
                                ": coordinate beyond 1e6 mm (not a hand in mm)");
                tri[c] = addCorner(Vec3(xyz[0], xyz[1], xyz[2]));
            }
            mesh.triangles.push_back(tri);
        }
    } else {
        std::istringstream text(bytes);
        std::string line;
        size_t lineNo = 0;
        std::vector<uint32_t> facet;
        bool sawSolid = false;
        while (std::getline(text, line)) {
            ++lineNo;
            std::istringstream ls(line);
            std::string tag;
            if (!(ls >> tag)) continue;
            if (tag == "solid")
                sawSolid = true;
            else if (tag == "vertex") {
                std::string a, b, c;
                if (!(ls >> a >> b >> c))
                    throw Error(where(path, lineNo) + "'vertex' needs three numbers");
                facet.push_back(addCorner(Vec3(parseCoordinate(a, path, lineNo),
                                               parseCoordinate(b, path, lineNo),
                                               parseCoordinate(c, path, lineNo))));
            } else if (tag == "endloop") {
                if (facet.size() != 3)
                    throw Error(where(path, lineNo) + "facet with " + std::to_string(facet.size()) +
                                " vertices (STL needs 3)");
                mesh.triangles.push_back({facet[0], facet[1], facet[2]});
                facet.clear();
            }
        }
        if (!sawSolid)
            throw Error(path + ": neither a binary STL (size does not match its triangle count) "
                               "nor an ASCII STL (no 'solid')");
    }
    if (mesh.triangles.empty()) throw Error(path + ": no triangles");
    // STL repeats every corner: weld coincident corners so the triangles share vertices.
    weldVertices(mesh, 1e-6);
    mesh.normals = areaWeightedNormals(mesh);
    return mesh;
}

std::vector<NamedMesh> readSkeleton(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        std::vector<fs::path> files;
        for (const auto& entry : fs::directory_iterator(path)) {
            std::string ext = entry.path().extension().string();
            std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
            if (entry.is_regular_file() && ext == ".stl") files.push_back(entry.path());
        }
        if (files.empty()) throw Error(path + ": folder holds no .stl files");
        std::sort(files.begin(), files.end());
        std::vector<NamedMesh> bones;
        for (const fs::path& f : files)
            bones.push_back({f.stem().string(), readStl(f.string())});
        return bones;
    }
    if (!fs::exists(path, ec)) throw Error(path + ": no such file or folder");
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".stl") return {{fs::path(path).stem().string(), readStl(path)}};
    if (ext == ".obj") return readSkeletonObj(path);
    throw Error(path + ": unknown skeleton format (expected .obj, .stl or a folder of .stl)");
}

void weldVertices(TriangleMesh& mesh, double toleranceMm) {
    // Hash positions on a grid of the tolerance; compare against the 27 neighbouring cells.
    const double cell = std::max(toleranceMm, 1e-12);
    auto key = [&](const Eigen::Vector3i& c) {
        return (uint64_t(uint32_t(c.x()) & 0x1FFFFF) << 42) |
               (uint64_t(uint32_t(c.y()) & 0x1FFFFF) << 21) | uint64_t(uint32_t(c.z()) & 0x1FFFFF);
    };
    std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
    std::vector<uint32_t> remap(mesh.vertices.size());
    std::vector<Vec3> kept;
    std::vector<Vec3> keptNormals;
    const bool haveNormals = mesh.normals.size() == mesh.vertices.size();
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        const Vec3& p = mesh.vertices[i];
        // Cells wrap around in the 21-bit key; clamping first keeps the cast defined.
        const Eigen::Vector3i c = (p / cell).array().floor().max(-1e9).min(1e9).cast<int>();
        long found = -1;
        for (int dx = -1; dx <= 1 && found < 0; ++dx)
            for (int dy = -1; dy <= 1 && found < 0; ++dy)
                for (int dz = -1; dz <= 1 && found < 0; ++dz) {
                    auto it = cells.find(key(c + Eigen::Vector3i(dx, dy, dz)));
                    if (it == cells.end()) continue;
                    for (uint32_t k : it->second)
                        if ((kept[k] - p).norm() <= toleranceMm) {
                            found = k;
                            break;
                        }
                }
        if (found < 0) {
            found = (long)kept.size();
            kept.push_back(p);
            if (haveNormals) keptNormals.push_back(mesh.normals[i]);
            cells[key(c)].push_back((uint32_t)found);
        } else if (haveNormals) {
            keptNormals[found] += mesh.normals[i];
        }
        remap[i] = (uint32_t)found;
    }
    std::vector<std::array<uint32_t, 3>> tris;
    tris.reserve(mesh.triangles.size());
    for (const auto& t : mesh.triangles) {
        const std::array<uint32_t, 3> r{remap[t[0]], remap[t[1]], remap[t[2]]};
        if (r[0] != r[1] && r[1] != r[2] && r[0] != r[2]) tris.push_back(r);
    }
    mesh.vertices = std::move(kept);
    mesh.triangles = std::move(tris);
    if (haveNormals) {
        for (Vec3& n : keptNormals) {
            const double len = n.norm();
            n = len > 0 ? Vec3(n / len) : Vec3(Vec3::UnitZ());
        }
        mesh.normals = std::move(keptNormals);
    }
}

} // namespace handvdb

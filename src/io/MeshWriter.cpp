#include "io/MeshWriter.h"

#include "core/Error.h"
#include "io/AtomicFile.h"

#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the PLY writer copies floats and ints in host order, which must be little endian");

namespace handvdb {

namespace {

/// What the writers need of one part: borrowed, so single meshes are not copied.
struct Part {
    std::string name;
    const TriangleMesh* mesh;
    Rgb color;
    const std::vector<Rgb>* vertexColors = nullptr; ///< per vertex; overrides color when set
};

/// Names go into OBJ/MTL statements and PLY comments, which end at white space.
std::string tokenName(const std::string& name) {
    std::string s = name.empty() ? std::string("unnamed") : name;
    for (char& c : s)
        if (static_cast<unsigned char>(c) <= ' ') c = '_';
    return s;
}

void checkIndices(const TriangleMesh& mesh, const std::string& path) {
    for (const auto& t : mesh.triangles)
        for (uint32_t i : t)
            if (i >= mesh.vertices.size())
                throw Error(path + ": triangle index " + std::to_string(i) + " out of range (" +
                            std::to_string(mesh.vertices.size()) + " vertices)");
}

const std::vector<Vec3>& normalsOf(const TriangleMesh& mesh, std::vector<Vec3>& storage,
                                   const std::string& path) {
    if (mesh.normals.size() == mesh.vertices.size()) return mesh.normals;
    checkIndices(mesh, path); // areaWeightedNormals reads every triangle's vertices
    storage = areaWeightedNormals(mesh);
    return storage;
}

class OutFile {
  public:
    OutFile(const std::string& tmpPath, const std::string& finalPath)
        : out_(tmpPath, std::ios::binary), path_(finalPath) {
        if (!out_) throw Error(path_ + ": cannot open for writing");
    }
    void write(const std::string& s) { write(s.data(), s.size()); }
    void write(const char* data, size_t n) {
        out_.write(data, std::streamsize(n));
        if (!out_) throw Error(path_ + ": write failed (disk full?)");
    }
    void close() {
        out_.close();
        if (!out_) throw Error(path_ + ": write failed (disk full?)");
    }

  private:
    std::ofstream out_;
    std::string path_;
};

template <typename T> void put(std::string& buf, T value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    buf.append(bytes, sizeof(T));
}

void appendPlyVertices(const TriangleMesh& mesh, const Rgb& uniformColor,
                       const std::vector<Rgb>* vertexColors, const std::string& path,
                       std::string& buf) {
    std::vector<Vec3> storage;
    const std::vector<Vec3>& normals = normalsOf(mesh, storage, path);
    buf.reserve(buf.size() + mesh.vertices.size() * 27);
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        for (int a = 0; a < 3; ++a)
            put(buf, float(mesh.vertices[i][a]));
        for (int a = 0; a < 3; ++a)
            put(buf, float(normals[i][a]));
        const Rgb& color = vertexColors ? (*vertexColors)[i] : uniformColor;
        put(buf, color.r);
        put(buf, color.g);
        put(buf, color.b);
    }
}

void appendPlyFaces(const TriangleMesh& mesh, size_t indexOffset, std::string& buf) {
    buf.reserve(buf.size() + mesh.triangles.size() * 13);
    for (const auto& t : mesh.triangles) {
        put(buf, uint8_t(3));
        for (uint32_t i : t)
            put(buf, int32_t(i + indexOffset));
    }
}

std::string plyHeader(size_t vertices, size_t faces, const std::vector<std::string>& comments) {
    std::string h = "ply\nformat binary_little_endian 1.0\ncomment handvdb mesh, units mm\n";
    for (const std::string& c : comments)
        h += "comment " + c + "\n";
    h += "element vertex " + std::to_string(vertices) + "\n";
    h += "property float x\nproperty float y\nproperty float z\n";
    h += "property float nx\nproperty float ny\nproperty float nz\n";
    h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    h += "element face " + std::to_string(faces) + "\n";
    h += "property list uchar int vertex_indices\nend_header\n";
    return h;
}

void writePly(const std::vector<Part>& organs, bool withOrganComments, const std::string& path) {
    size_t vertices = 0, faces = 0;
    std::vector<std::string> comments;
    for (const Part& o : organs) {
        vertices += o.mesh->vertices.size();
        faces += o.mesh->triangles.size();
        if (withOrganComments)
            comments.push_back("organ " + tokenName(o.name) + " " +
                               std::to_string(o.mesh->vertices.size()) + " " +
                               std::to_string(o.mesh->triangles.size()));
    }
    if (vertices > size_t(std::numeric_limits<int32_t>::max()))
        throw Error(path + ": too many vertices for PLY int indices");
    writeFileAtomically(path, [&](const std::string& tmp) {
        OutFile out(tmp, path);
        out.write(plyHeader(vertices, faces, comments));
        std::string buf;
        for (const Part& o : organs) {
            buf.clear();
            appendPlyVertices(*o.mesh, o.color, o.vertexColors, path, buf);
            out.write(buf);
        }
        size_t offset = 0;
        for (const Part& o : organs) {
            // Checked here, mid-file, so that a bad mesh never replaces a good file.
            checkIndices(*o.mesh, path);
            buf.clear();
            appendPlyFaces(*o.mesh, offset, buf);
            out.write(buf);
            offset += o.mesh->vertices.size();
        }
        out.close();
    });
}

void appendFloat(std::string& s, double value) {
    char tmp[32];
    const auto r = std::to_chars(tmp, tmp + sizeof(tmp), float(value));
    s.append(tmp, r.ptr);
}

void appendUint(std::string& s, size_t value) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof(tmp), value);
    s.append(tmp, r.ptr);
}

std::string mtlText(const std::vector<std::pair<std::string, Rgb>>& materials) {
    std::string s = "# handvdb materials\n";
    for (const auto& [name, c] : materials) {
        s += "newmtl " + tokenName(name) + "\n";
        s += "Ka 0 0 0\nKd ";
        appendFloat(s, c.r / 255.0);
        s += " ";
        appendFloat(s, c.g / 255.0);
        s += " ";
        appendFloat(s, c.b / 255.0);
        s += "\nKs 0 0 0\nd 1\nillum 1\n";
    }
    return s;
}

void writeObj(const std::vector<Part>& organs, const std::string& path) {
    const std::string mtlPath = mtlPathFor(path);
    std::vector<std::pair<std::string, Rgb>> materials;
    for (const Part& o : organs)
        materials.emplace_back(o.name, o.color);
    // The library first: an OBJ never names a library that is not there.
    writeTextFileAtomically(mtlPath, mtlText(materials));
    writeFileAtomically(path, [&](const std::string& tmp) {
        OutFile out(tmp, path);
        std::string s = "# handvdb mesh, units mm\nmtllib " +
                        std::filesystem::path(mtlPath).filename().string() + "\n";
        size_t base = 1; // OBJ indices are 1-based and global over the file
        for (const Part& part : organs) {
            const TriangleMesh& mesh = *part.mesh;
            std::vector<Vec3> storage;
            const std::vector<Vec3>& normals = normalsOf(mesh, storage, path);
            s += "o " + tokenName(part.name) + "\nusemtl " + tokenName(part.name) + "\n";
            for (const Vec3& v : mesh.vertices) {
                s += "v ";
                appendFloat(s, v.x());
                s += ' ';
                appendFloat(s, v.y());
                s += ' ';
                appendFloat(s, v.z());
                s += '\n';
            }
            for (const Vec3& n : normals) {
                s += "vn ";
                appendFloat(s, n.x());
                s += ' ';
                appendFloat(s, n.y());
                s += ' ';
                appendFloat(s, n.z());
                s += '\n';
            }
            out.write(s);
            s.clear();
            for (const auto& t : mesh.triangles) {
                s += 'f';
                for (uint32_t i : t) {
                    if (i >= mesh.vertices.size()) {
                        out.write(s); // the partial file goes to the temporary only
                        checkIndices(mesh, path);
                    }
                    s += ' ';
                    appendUint(s, base + i);
                    s += "//";
                    appendUint(s, base + i);
                }
                s += '\n';
                if (s.size() > (1u << 20)) {
                    out.write(s);
                    s.clear();
                }
            }
            out.write(s);
            s.clear();
            base += mesh.vertices.size();
        }
        out.close();
    });
}

} // namespace

std::string mtlPathFor(const std::string& objPath) {
    return std::filesystem::path(objPath).replace_extension(".mtl").string();
}

namespace {
std::vector<Part> partsOf(const std::vector<OrganMesh>& organs) {
    std::vector<Part> parts;
    for (const OrganMesh& o : organs)
        parts.push_back({o.organ, &o.mesh, organColor(o.organ)});
    return parts;
}
} // namespace

void writeMeshPly(const TriangleMesh& mesh, const Rgb& color, const std::string& path) {
    writePly({Part{"", &mesh, color}}, false, path);
}

void writeMeshPlyVertexColors(const TriangleMesh& mesh, const std::vector<Rgb>& vertexColors,
                              const std::string& path) {
    if (vertexColors.size() != mesh.vertices.size())
        throw Error(path + ": " + std::to_string(vertexColors.size()) + " vertex colours for " +
                    std::to_string(mesh.vertices.size()) + " vertices");
    writePly({Part{"", &mesh, Rgb{}, &vertexColors}}, false, path);
}

void writeScenePly(const std::vector<OrganMesh>& organs, const std::string& path) {
    writePly(partsOf(organs), true, path);
}

void writeMeshObj(const TriangleMesh& mesh, const std::string& materialName, const Rgb& color,
                  const std::string& path) {
    writeObj({Part{materialName, &mesh, color}}, path);
}

void writeSceneObj(const std::vector<OrganMesh>& organs, const std::string& path) {
    writeObj(partsOf(organs), path);
}

} // namespace handvdb

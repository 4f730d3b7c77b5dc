#include "io/VdbFile.h"

#include "core/Error.h"
#include "io/AtomicFile.h"

#include <cstdint>
#include <cstring>
#include <fstream>

namespace handvdb {

namespace {

/// Little-endian reader over the whole file that fails with a one-line message on overruns.
class VdbBytes {
  public:
    VdbBytes(std::string bytes, std::string path)
        : bytes_(std::move(bytes)), path_(std::move(path)) {}
    size_t size() const { return bytes_.size(); }
    size_t pos() const { return pos_; }
    void seek(uint64_t to, const std::string& what) {
        if (to > bytes_.size())
            fail(what + " ends at byte " + std::to_string(to) + ", the file has " +
                 std::to_string(bytes_.size()));
        pos_ = size_t(to);
    }
    template <class T> T read(const std::string& what) {
        T v;
        need(sizeof(T), what);
        std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
        return v;
    }
    std::string string(const std::string& what) {
        const uint32_t n = read<uint32_t>(what);
        need(n, what);
        std::string s = bytes_.substr(pos_, n);
        pos_ += n;
        return s;
    }
    void skip(uint64_t n, const std::string& what) { seek(pos_ + n, what); }
    [[noreturn]] void fail(const std::string& what) const {
        throw Error(path_ + ": truncated or corrupt .vdb file (" + what + ")");
    }

  private:
    void need(uint64_t n, const std::string& what) const {
        if (pos_ + n > bytes_.size())
            fail(what + " runs past the end of the file at byte " + std::to_string(bytes_.size()));
    }
    std::string bytes_, path_;
    size_t pos_ = 0;
};

} // namespace

void checkVdbFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path + ": cannot open");
    VdbBytes f(std::string((std::istreambuf_iterator<char>(in)), {}), path);
    if (f.size() < 8 || f.read<int64_t>("header") != 0x56444220)
        throw Error(path + ": not a .vdb file (no OpenVDB magic number)");
    const uint32_t version = f.read<uint32_t>("header");
    f.skip(8, "header"); // library major and minor version
    const bool hasGridOffsets = f.read<char>("header") != 0;
    // OpenVDB reads a newer version as a file without grids (with a warning): refuse it here.
    if (version > openvdb::OPENVDB_FILE_VERSION)
        throw Error(path + ": .vdb file version " + std::to_string(version) +
                    " is newer than this OpenVDB reads (" +
                    std::to_string(openvdb::OPENVDB_FILE_VERSION) + "), or the file is corrupt");
    // Versions 222..224 (OpenVDB 3 to 10) share this layout; leave older ones to OpenVDB.
    if (version < 222 || !hasGridOffsets) return;
    f.skip(36, "header"); // UUID
    const int32_t metaCount = f.read<int32_t>("file metadata");
    if (metaCount < 0 || metaCount > 100000)
        f.fail("bad metadata count " + std::to_string(metaCount));
    for (int32_t i = 0; i < metaCount; ++i) {
        f.string("file metadata name");
        f.string("file metadata type");
        f.string("file metadata value");
    }
    const int32_t gridCount = f.read<int32_t>("grid count");
    if (gridCount < 0 || gridCount > 100000) f.fail("bad grid count " + std::to_string(gridCount));
    for (int32_t g = 0; g < gridCount; ++g) {
        const std::string where =
            "grid " + std::to_string(g + 1) + " of " + std::to_string(gridCount);
        const std::string name = f.string(where + " name");
        f.string(where + " type");
        f.string(where + " parent");
        const int64_t gridPos = f.read<int64_t>(where + " offsets");
        const int64_t blockPos = f.read<int64_t>(where + " offsets");
        const int64_t endPos = f.read<int64_t>(where + " offsets");
        if (gridPos < int64_t(f.pos()) || blockPos < gridPos || endPos < blockPos)
            f.fail("grid '" + name + "' has inconsistent offsets");
        f.seek(uint64_t(endPos), "grid '" + name + "'");
    }
}

void writeVdbFile(const openvdb::GridPtrVec& grids, const VdbMetadata& metadata,
                  const std::string& path, bool halfFloat) {
    openvdb::MetaMap meta;
    // Never a creator starting with "Houdini": tools read that as Houdini's own files.
    meta.insertMeta("creator", openvdb::StringMetadata(std::string("handvdb ") + HANDVDB_VERSION));
    meta.insertMeta("units", openvdb::StringMetadata("mm"));
    for (const auto& [k, v] : metadata.strings)
        meta.insertMeta(k, openvdb::StringMetadata(v));
    for (const auto& [k, v] : metadata.numbers)
        meta.insertMeta(k, openvdb::DoubleMetadata(v));
    for (const auto& g : grids)
        g->setSaveFloatAsHalf(halfFloat);
    writeFileAtomically(path, [&](const std::string& tmp) {
        openvdb::io::File file(tmp);
        file.setCompression(openvdb::io::COMPRESS_BLOSC);
        try {
            file.write(grids, meta);
        } catch (const openvdb::Exception& e) {
            throw Error(path + ": cannot write: " + e.what());
        }
        file.close();
    });
}

openvdb::GridPtrVec readVdbFile(const std::string& path, VdbMetadata* metadataOut) {
    checkVdbFile(path);
    openvdb::io::File file(path);
    openvdb::GridPtrVecPtr grids;
    try {
        file.open();
        grids = file.getGrids();
        if (metadataOut) {
            auto meta = file.getMetadata();
            for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it) {
                if (it->second->typeName() == "string")
                    metadataOut->strings[it->first] = it->second->str();
                else if (it->second->typeName() == "double" || it->second->typeName() == "float")
                    metadataOut->numbers[it->first] = std::stod(it->second->str());
            }
        }
        file.close();
    } catch (const openvdb::Exception& e) {
        std::string what = e.what();
        throw Error(path + ": not a readable .vdb file (" + what + ")");
    } catch (const std::exception& e) {
        throw Error(path + ": not a readable .vdb file (" + std::string(e.what()) + ")");
    }
    return *grids;
}

openvdb::FloatGrid::Ptr readFloatGrid(const std::string& path, const std::string& gridName) {
    std::string present;
    for (const auto& g : readVdbFile(path)) {
        if (g->getName() == gridName) {
            auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
            if (!f) throw Error(path + ": grid '" + gridName + "' is not a float grid");
            return f;
        }
        present += (present.empty() ? "" : ", ") + g->getName();
    }
    throw Error(path + ": no grid named '" + gridName +
                "' (grids: " + (present.empty() ? "none" : present) + ")");
}

} // namespace handvdb

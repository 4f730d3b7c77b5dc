#include "io/VdbFile.h"

#include "core/Error.h"
#include "io/AtomicFile.h"

namespace handvdb {

void writeVdbFile(const openvdb::GridPtrVec& grids, const VdbMetadata& metadata,
                  const std::string& path, bool halfFloat) {
    openvdb::MetaMap meta;
    // Never a creator starting with "Houdini": tools read that as Houdini's own files.
    meta.insertMeta("creator", openvdb::StringMetadata(std::string("handvdb ") + HANDVDB_VERSION));
    meta.insertMeta("units", openvdb::StringMetadata("mm"));
    for (const auto& [k, v] : metadata.strings) meta.insertMeta(k, openvdb::StringMetadata(v));
    for (const auto& [k, v] : metadata.numbers) meta.insertMeta(k, openvdb::DoubleMetadata(v));
    for (const auto& g : grids) g->setSaveFloatAsHalf(halfFloat);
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
    throw Error(path + ": no grid named '" + gridName + "' (grids: " +
                (present.empty() ? "none" : present) + ")");
}

} // namespace handvdb

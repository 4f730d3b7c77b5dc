#include "volume/MoveLevelSet.h"

#include "core/Error.h"
#include "volume/NarrowBandSampler.h"

#include <openvdb/tools/Activate.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Merge.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace handvdb {

namespace {

openvdb::FloatGrid::Ptr levelSetOf(openvdb::FloatTree::Ptr tree, const openvdb::FloatGrid& like,
                                   float background) {
    auto grid = openvdb::FloatGrid::create(tree);
    grid->setTransform(like.transform().copy());
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName(like.getName());
    trimLevelSetBand(*grid, int(std::lround(background / like.voxelSize()[0])));
    return grid;
}

} // namespace

openvdb::FloatGrid::Ptr moveLevelSet(const openvdb::FloatGrid& source, const Rigid& movedFromSource,
                                     float background) {
    if (!(background > 0) || background > source.background())
        throw Error("moveLevelSet: the background must be positive and at most the source's");
    const double h = source.voxelSize()[0];
    if (movedFromSource.matrix() == Rigid::Identity().matrix()) {
        auto tree = std::make_shared<openvdb::FloatTree>(source.tree());
        openvdb::tools::changeLevelSetBackground(*tree, background);
        return levelSetOf(tree, source, background);
    }
    // Index space to index space, both ways.
    const Eigen::Matrix3d rotation = movedFromSource.linear();
    const Vec3 shiftVoxels = movedFromSource.translation() / h;
    const Rigid sourceFromMoved = movedFromSource.inverse();
    const Vec3 backShiftVoxels = sourceFromMoved.translation() / h;

    // Where the band goes: each active voxel's centre carried over, rounded to the lattice, then
    // one face neighbour more, because a rotated lattice lands on some voxels twice and on
    // others never.
    std::vector<const openvdb::FloatTree::LeafNodeType*> leaves;
    for (auto leaf = source.tree().cbeginLeaf(); leaf; ++leaf)
        leaves.push_back(leaf.getLeaf());
    tbb::enumerable_thread_specific<openvdb::MaskTree> perThread;
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
            openvdb::tree::ValueAccessor<openvdb::MaskTree> mask(perThread.local());
            for (size_t l = r.begin(); l != r.end(); ++l)
                for (auto it = leaves[l]->cbeginValueOn(); it; ++it) {
                    const openvdb::Coord c = it.getCoord();
                    const Vec3 q = rotation * Vec3(c.x(), c.y(), c.z()) + shiftVoxels;
                    mask.setValueOn(openvdb::Coord(int(std::lround(q.x())), int(std::lround(q.y())),
                                                   int(std::lround(q.z()))));
                }
        });
    openvdb::MaskTree band;
    for (openvdb::MaskTree& t : perThread)
        band.topologyUnion(t);
    openvdb::tools::dilateActiveValues(band, 1, openvdb::tools::NN_FACE,
                                       openvdb::tools::IGNORE_TILES);

    // Each voxel of it reads the source at its preimage.
    auto tree =
        std::make_shared<openvdb::FloatTree>(band, background, background, openvdb::TopologyCopy());
    openvdb::tree::LeafManager<openvdb::FloatTree> movedLeaves(*tree);
    movedLeaves.foreach ([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        auto sourceAcc = source.getConstAccessor();
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Coord c = it.getCoord();
            const Vec3 s = sourceFromMoved.linear() * Vec3(c.x(), c.y(), c.z()) + backShiftVoxels;
            const float v =
                openvdb::tools::BoxSampler::sample(sourceAcc, openvdb::Vec3d(s.x(), s.y(), s.z()));
            if (std::abs(v) < background) {
                it.setValue(v);
            } else {
                leaf.setValueOff(it.pos(), v < 0 ? -background : background);
            }
        }
    });
    openvdb::tools::signedFloodFill(*tree);
    return levelSetOf(tree, source, background);
}

openvdb::FloatGrid::Ptr unionOfLevelSets(const std::vector<openvdb::FloatGrid::ConstPtr>& sources,
                                         const std::string& name) {
    if (sources.empty()) throw Error("unionOfLevelSets: no level set");
    const float background = sources.front()->background();
    std::vector<openvdb::tools::TreeToMerge<openvdb::FloatTree>> trees;
    for (const openvdb::FloatGrid::ConstPtr& s : sources) {
        if (s->background() != background || s->voxelSize() != sources.front()->voxelSize())
            throw Error("unionOfLevelSets: the level sets differ in background or voxel size");
        trees.emplace_back(s->tree(), openvdb::DeepCopy());
    }
    auto joined = openvdb::FloatGrid::create(background);
    openvdb::tools::CsgUnionOp<openvdb::FloatTree> join(trees);
    openvdb::tree::DynamicNodeManager<openvdb::FloatTree> nodes(joined->tree());
    nodes.foreachTopDown(join);
    // Where one body's band lies inside another, the minimum is the other's -background.
    openvdb::tools::deactivate(joined->tree(), -background, 0.0f);
    openvdb::tools::deactivate(joined->tree(), background, 0.0f);
    openvdb::tools::pruneLevelSet(joined->tree());
    joined->setTransform(sources.front()->transform().copy());
    joined->setGridClass(openvdb::GRID_LEVEL_SET);
    joined->setName(name);
    return joined;
}

} // namespace handvdb

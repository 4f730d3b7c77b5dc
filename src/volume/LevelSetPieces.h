#pragma once
/// @file LevelSetPieces.h
/// @brief Connected pieces of a level set's inside (OpenVDB's segmentation), and keeping one
/// closed surface: the skin is one per hand. Index space, negative inside.

#include <openvdb/openvdb.h>

#include <vector>

namespace handvdb {

/// @brief Connected pieces (face neighbours) of mask's active voxels and tiles, largest first
/// (openvdb::tools::extractActiveVoxelSegmentMasks).
std::vector<openvdb::BoolGrid::Ptr> connectedPieces(const openvdb::BoolGrid& mask);

/// @brief Connected pieces of a level set's inside (values < 0, inside tiles included), largest
/// first.
std::vector<openvdb::BoolGrid::Ptr> insidePieces(const openvdb::FloatGrid& grid);

/// @brief Keeps only the largest connected piece of a level set's inside (face neighbours, by
/// voxel count) and the pieces holding a voxel of keepInsideIndex, and fills the cavities of the
/// largest (pieces of outside it encloses). Dropped band voxels keep their magnitude with the new
/// sign and stay active, others become inactive +-background, so that every sign change stays
/// next to an active voxel (renormalise afterwards to give the band true distances).
void keepLargestPiece(openvdb::FloatGrid& grid,
                      const std::vector<openvdb::Coord>& keepInsideIndex = {});

} // namespace handvdb

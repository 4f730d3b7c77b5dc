#pragma once
/// @file ThinTunnels.h
/// @brief Closing the tunnels through a level set's inside that are thinner than a gap: where two
/// parts of one surface come within a voxel of each other across a narrow channel, whether the
/// sampled surface shows the channel as a hole (a handle) depends on where the lattice points
/// fall, not on the shape. Closing such channels makes the topology a property of the shape.

#include <openvdb/openvdb.h>

#include <cstddef>

namespace handvdb {

struct ThinTunnelStats {
    size_t candidates = 0;  ///< outside voxels within the gap's value of the surface
    size_t tunnels = 0;     ///< voxels whose addition closed a tunnel or filled a cavity
    size_t voxelsMoved = 0; ///< outside voxels made inside (the tunnels' and their neighbours')
};

/// @brief Closes every tunnel through the inside of `grid` (a level set, values in world mm,
/// negative inside) that a membrane of outside voxels with values below maxValueMm can close,
/// and nothing else: no two parts of the inside are joined (no handle is made), no surface is
/// moved but next to a closed tunnel. The topology is that of marching tetrahedra on the grid
/// (polygonize/MarchingTetrahedra: the cube split along its main diagonal, 14 neighbours per
/// voxel, inside = value < 0). Outside voxels are added to the inside one at a time, shallowest
/// first, when their inside neighbours are connected among themselves (the voxel's link in that
/// triangulation) and one of them is a face neighbour: such an addition either keeps the
/// topology or closes a tunnel or a cavity, and the inside stays one piece of face neighbours
/// (insidePieces); one that would join two parts is skipped. Done once over every candidate to find
/// where a tunnel closes, then again only within a few voxels of those places. Added voxels take
/// the value -0.05 voxel, so that the surface moves out past them and no farther. Deterministic;
/// single-threaded (a frame's skin has a few hundred thousand candidates).
void closeThinTunnels(openvdb::FloatGrid& grid, double maxValueMm,
                      ThinTunnelStats* statsOut = nullptr);

} // namespace handvdb

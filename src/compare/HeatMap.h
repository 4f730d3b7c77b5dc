#pragma once
/// @file HeatMap.h
/// @brief Where two surfaces differ: per-vertex signed distances (mm) shown as colours, on the
/// mesh itself (vertex colours, for PLY) and as a ray-traced image of the mesh (Embree rays on
/// MeshDistanceQuery's BVH) with a colour bar.

#include "compare/MeshDistance.h"
#include "core/OrganColors.h"
#include "io/PngIo.h"
#include "render/Camera.h"

#include <vector>

namespace handvdb {

/// @brief Diverging colour of a signed value: -scale and below blue, 0 light grey, +scale and
/// above red (linear in between through light blue / light orange). scale > 0.
Rgb divergingColor(double value, double scale);

/// @brief divergingColor of every value.
std::vector<Rgb> divergingColors(const std::vector<double>& values, double scale);

struct HeatMapImageOptions {
    Vec3 background = Vec3(0.45, 0.45, 0.46); ///< display RGB in [0, 1], as the renderer's
    bool colorBar = true; ///< a bar from -scale to +scale along the bottom, labelled in mm
    /// Cut-away: when set, surface points on the positive side of the plane through clipPoint
    /// with normal clipNormal are not drawn (what lies in front of a spot is removed).
    bool clip = false;
    Vec3 clipPoint = Vec3::Zero();
    Vec3 clipNormal = Vec3::UnitZ();
};

/// @brief A camera looking at spot (world mm) against the unit direction normal (from
/// spot + normal * distance), framed on the box of half-size radiusMm around it; image up is
/// world -Y unless that is nearly parallel to normal.
Camera closeUpCamera(const Vec3& spot, const Vec3& normal, double radiusMm, int width, int height);

/// @brief Ray-traced image of surface.mesh() (outward-oriented) seen through camera, each
/// visible point coloured by divergingColor of vertexValues interpolated (barycentric) over its
/// triangle, shaded with the renderer's camera lights (render/Shading; no shadows or occlusion).
/// Only front faces are drawn. vertexValues has one value
/// per mesh vertex; throws handvdb::Error otherwise. Deterministic; TBB over rows.
PngImage heatMapImage(const MeshDistanceQuery& surface, const std::vector<double>& vertexValues,
                      double scale, const Camera& camera, const HeatMapImageOptions& options = {});

} // namespace handvdb

#include "skeleton/DefaultHand.h"

#include "core/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace handvdb {

namespace {

constexpr double kJointGapMm = 0.6; ///< cartilage stand-in between articulating bones

double radians(double degrees) {
    return degrees * kPi / 180.0;
}
double lerp(double a, double b, double t) {
    return a + (b - a) * t;
}

/// Right-handed-free bone frame: origin at the base (s = 0), axis towards the distal end,
/// dorsal = local +z, lateral = dorsal x axis (radial for a finger ray seen in the MyoHand frame).
struct BoneFrame {
    Vec3 origin = Vec3::Zero();
    Vec3 axis = -Vec3::UnitY();
    Vec3 lateral = Vec3::UnitX();
    Vec3 dorsal = Vec3::UnitZ();

    Vec3 toWorld(double s, double x, double z) const {
        return origin + s * axis + x * lateral + z * dorsal;
    }
};

BoneFrame makeFrame(const Vec3& origin, const Vec3& axis, const Vec3& dorsalHint) {
    BoneFrame f;
    f.origin = origin;
    f.axis = axis.normalized();
    f.dorsal = (dorsalHint - dorsalHint.dot(f.axis) * f.axis).normalized();
    f.lateral = f.dorsal.cross(f.axis);
    return f;
}

/// Rotates a frame's directions by r (its origin is set by the caller).
BoneFrame rotatedFrame(const BoneFrame& f, const Mat3& r) {
    BoneFrame g = f;
    g.axis = r * f.axis;
    g.lateral = r * f.lateral;
    g.dorsal = r * f.dorsal;
    return g;
}

// ---------------------------------------------------------------------------------------------
// Long bones: a sweep of elliptical rings along the bone axis. The meridian (s along the axis,
// r = palmar-dorsal half-depth) is built from arcs and a shaft profile; each ring is an ellipse of
// half-width kx * r and half-depth r, shifted dorsally by dz (shaft bow).

/// Shape of one long bone, all in mm in its own frame (s = 0 at the most proximal point).
struct LongBoneSpec {
    double length = 40.0;      ///< axial extent, base to tip
    double socketRadius = 0.0; ///< sagittal radius of the concave base; 0: flat base
    double socketKx = 1.0;     ///< width/depth of the socket (matches the parent's head)
    double rimRadius = 0.0;    ///< half-depth at the socket rim
    double baseRadius = 5.0;   ///< half-depth of the flared base
    double baseKx = 1.3;       ///< half-width / half-depth at the base
    double baseCorner = 1.2;   ///< fillet radius of the base edge
    double waistRadius = 3.0;  ///< half-depth at the narrowest point of the shaft
    double waistKx = 1.4;
    double waistAt = 0.55;   ///< waist position as a fraction of the shaft (base corner to neck)
    double bow = 0.5;        ///< dorsal bow of the shaft midpoint (palmar concavity)
    double headRadius = 3.5; ///< sagittal radius of the distal condyle (or tuft half-depth)
    double headKx = 1.35;    ///< width/depth of the head (or tuft)
    bool tuft = false;       ///< distal phalanx: a flattened tuft instead of a condylar head
};

struct MeridianPoint {
    double s, r, kx, dz;
    bool locked; // exact articular surface: kept out of the smoothing
};

/// Dense meridian polyline from the proximal pole (r = 0) to the distal pole (r = 0).
std::vector<MeridianPoint> buildMeridian(const LongBoneSpec& b) {
    const double step = 0.05;
    std::vector<MeridianPoint> m;
    auto arc = [&](double cs, double cr, double radius, double a0, double a1, double kx0,
                   double kx1, bool locked) {
        // Points (cs + R cos a, cr + R sin a) for a from a0 to a1, excluding a0.
        const int n = std::max(2, int(std::ceil(std::abs(a1 - a0) * radius / step)));
        for (int i = 1; i <= n; ++i) {
            const double t = double(i) / n, a = lerp(a0, a1, t);
            m.push_back({cs + radius * std::cos(a), cr + radius * std::sin(a), lerp(kx0, kx1, t),
                         0.0, locked});
        }
    };
    auto line = [&](double s0, double r0, double s1, double r1, double kx0, double kx1) {
        const int n = std::max(2, int(std::ceil(std::hypot(s1 - s0, r1 - r0) / step)));
        for (int i = 1; i <= n; ++i) {
            const double t = double(i) / n;
            m.push_back({lerp(s0, s1, t), lerp(r0, r1, t), lerp(kx0, kx1, t), 0.0, false});
        }
    };

    // Base: a shallow spherical cup around the parent's head, or a flat face.
    double depth = 0.0;
    if (b.socketRadius > 0.0) {
        const double rs = b.socketRadius;
        depth = rs - std::sqrt(rs * rs - b.rimRadius * b.rimRadius);
        m.push_back({depth, 0.0, b.socketKx, 0.0, true});
        arc(depth - rs, 0.0, rs, 0.0, std::asin(b.rimRadius / rs), b.socketKx, b.socketKx, true);
    } else {
        m.push_back({0.0, 0.0, b.baseKx, 0.0, true});
    }
    const double rim = b.socketRadius > 0.0 ? b.rimRadius : 0.0;
    if (rim > b.baseRadius - b.baseCorner - 0.1)
        throw Error("default hand: socket rim wider than the base face");
    const double kxRim = b.socketRadius > 0.0 ? b.socketKx : b.baseKx;
    line(0.0, rim, 0.0, b.baseRadius - b.baseCorner, kxRim, b.baseKx);
    // Quarter-circle fillet from the base face to the side of the base.
    {
        const int n = std::max(2, int(std::ceil(kPi / 2 * b.baseCorner / step)));
        for (int i = 1; i <= n; ++i) {
            const double a = kPi / 2 * double(i) / n;
            m.push_back({b.baseCorner - b.baseCorner * std::cos(a),
                         b.baseRadius - b.baseCorner + b.baseCorner * std::sin(a), b.baseKx, 0.0,
                         false});
        }
    }

    // Distal end: condylar head (sphere/ellipsoid arc) or the tuft of a distal phalanx.
    const double hr = b.headRadius;
    const double headCentre = b.length - hr;
    const double neckAngle = b.tuft ? kPi / 2 : radians(105.0);
    const double sNeck = headCentre + hr * std::cos(neckAngle);
    const double rNeck = hr * std::sin(neckAngle);
    const double s0 = b.baseCorner, s1 = sNeck;
    if (s1 <= s0 + 2.0) throw Error("default hand: bone too short for its base and head");
    const double sWaist = lerp(s0, s1, b.waistAt);
    const int nShaft = int(std::ceil((s1 - s0) / step));
    for (int i = 1; i < nShaft; ++i) {
        const double s = lerp(s0, s1, double(i) / nShaft);
        double r, kx;
        if (s < sWaist) {
            const double t = (s - s0) / (sWaist - s0);
            r = b.waistRadius + (b.baseRadius - b.waistRadius) * (1 - t) * (1 - t);
            kx = lerp(b.baseKx, b.waistKx, smoothStep(t));
        } else {
            const double t = (s - sWaist) / (s1 - sWaist);
            r = b.waistRadius + (rNeck - b.waistRadius) * t * t;
            kx = lerp(b.waistKx, b.headKx, smoothStep(t));
        }
        const double u = (s - s0) / (s1 - s0);
        const double dz = b.bow * std::sin(kPi * u) * smoothStep(u * 5) * smoothStep((1 - u) * 5);
        m.push_back({s, r, kx, dz, false});
    }
    // Head arc from the neck to the tip; the articular part (up to 75 deg) is exact.
    const int nHead = std::max(8, int(std::ceil(neckAngle * hr / step)));
    for (int i = 0; i < nHead; ++i) {
        const double a = neckAngle * (1.0 - double(i) / nHead);
        const bool locked = !b.tuft && a <= radians(75.0);
        m.push_back({headCentre + hr * std::cos(a), hr * std::sin(a), b.headKx, 0.0, locked});
    }
    m.push_back({b.length, 0.0, b.headKx, 0.0, true});

    // Fillet the kinks between the pieces (base lip, corner, neck) without moving the articular
    // surfaces: a few hundred Laplacian steps over unlocked points (diffusion length ~1 mm).
    for (int it = 0; it < 300; ++it) {
        std::vector<MeridianPoint> next = m;
        for (size_t i = 1; i + 1 < m.size(); ++i) {
            if (m[i].locked) continue;
            next[i].s = 0.5 * m[i].s + 0.25 * (m[i - 1].s + m[i + 1].s);
            next[i].r = 0.5 * m[i].r + 0.25 * (m[i - 1].r + m[i + 1].r);
            next[i].kx = 0.5 * m[i].kx + 0.25 * (m[i - 1].kx + m[i + 1].kx);
            next[i].dz = 0.5 * m[i].dz + 0.25 * (m[i - 1].dz + m[i + 1].dz);
        }
        m.swap(next);
    }
    return m;
}

/// Resamples the meridian uniformly in arc length: rings + 2 points (the two poles).
std::vector<MeridianPoint> resampleMeridian(const std::vector<MeridianPoint>& m, int rings) {
    std::vector<double> acc(m.size(), 0.0);
    for (size_t i = 1; i < m.size(); ++i)
        acc[i] = acc[i - 1] + std::hypot(m[i].s - m[i - 1].s, m[i].r - m[i - 1].r);
    std::vector<MeridianPoint> out;
    size_t j = 0;
    for (int k = 0; k <= rings + 1; ++k) {
        const double target = acc.back() * double(k) / (rings + 1);
        while (j + 2 < m.size() && acc[j + 1] < target)
            ++j;
        const double span = acc[j + 1] - acc[j];
        const double t = span > 0.0 ? std::clamp((target - acc[j]) / span, 0.0, 1.0) : 0.0;
        out.push_back({lerp(m[j].s, m[j + 1].s, t), lerp(m[j].r, m[j + 1].r, t),
                       lerp(m[j].kx, m[j + 1].kx, t), lerp(m[j].dz, m[j + 1].dz, t), false});
    }
    out.front().r = 0.0;
    out.back().r = 0.0;
    return out;
}

double meridianLength(const std::vector<MeridianPoint>& m) {
    double len = 0.0;
    for (size_t i = 1; i < m.size(); ++i)
        len += std::hypot(m[i].s - m[i - 1].s, m[i].r - m[i - 1].r);
    return len;
}

/// Flips every triangle when the mesh is inside out, numbers the vertices in the order the
/// triangles first use them (the order an OBJ reader rebuilds, so a written file reads back
/// identically), then sets outward area-weighted normals.
void finishMesh(TriangleMesh& mesh) {
    if (meshVolume(mesh) < 0.0)
        for (auto& t : mesh.triangles)
            std::swap(t[1], t[2]);
    const uint32_t unset = std::numeric_limits<uint32_t>::max();
    std::vector<uint32_t> newIndex(mesh.vertices.size(), unset);
    std::vector<Vec3> vertices;
    vertices.reserve(mesh.vertices.size());
    for (auto& t : mesh.triangles)
        for (uint32_t& i : t) {
            if (newIndex[i] == unset) {
                newIndex[i] = uint32_t(vertices.size());
                vertices.push_back(mesh.vertices[i]);
            }
            i = newIndex[i];
        }
    mesh.vertices.swap(vertices);
    mesh.normals = areaWeightedNormals(mesh);
}

/// Sweeps a meridian into a closed mesh: two pole vertices and `rings` rings of `segments`.
TriangleMesh sweepMesh(const std::vector<MeridianPoint>& ringsAndPoles, int segments,
                       const BoneFrame& frame) {
    TriangleMesh mesh;
    const int rings = int(ringsAndPoles.size()) - 2;
    const MeridianPoint& p0 = ringsAndPoles.front();
    mesh.vertices.push_back(frame.toWorld(p0.s, 0.0, p0.dz));
    for (int i = 1; i <= rings; ++i) {
        const MeridianPoint& p = ringsAndPoles[size_t(i)];
        for (int j = 0; j < segments; ++j) {
            const double a = 2.0 * kPi * j / segments;
            mesh.vertices.push_back(
                frame.toWorld(p.s, p.kx * p.r * std::cos(a), p.r * std::sin(a) + p.dz));
        }
    }
    const MeridianPoint& p1 = ringsAndPoles.back();
    mesh.vertices.push_back(frame.toWorld(p1.s, 0.0, p1.dz));
    const uint32_t last = uint32_t(mesh.vertices.size() - 1);
    auto ringVertex = [&](int ring, int seg) {
        return uint32_t(1 + (ring - 1) * segments + ((seg % segments) + segments) % segments);
    };
    for (int j = 0; j < segments; ++j)
        mesh.triangles.push_back({0u, ringVertex(1, j + 1), ringVertex(1, j)});
    for (int i = 1; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const uint32_t a = ringVertex(i, j), b = ringVertex(i, j + 1),
                           c = ringVertex(i + 1, j + 1), d = ringVertex(i + 1, j);
            mesh.triangles.push_back({a, b, c});
            mesh.triangles.push_back({a, c, d});
        }
    for (int j = 0; j < segments; ++j)
        mesh.triangles.push_back({last, ringVertex(rings, j), ringVertex(rings, j + 1)});
    finishMesh(mesh);
    return mesh;
}

/// A long bone's mesh; ring count follows the meridian length (about 1 mm spacing).
TriangleMesh longBoneMesh(const LongBoneSpec& spec, const BoneFrame& frame, int segments,
                          double spacingMm, int minRings, int maxRings) {
    const std::vector<MeridianPoint> dense = buildMeridian(spec);
    const int rings =
        std::clamp(int(std::lround(meridianLength(dense) / spacingMm)), minRings, maxRings);
    return sweepMesh(resampleMeridian(dense, rings), segments, frame);
}

// ---------------------------------------------------------------------------------------------
// Carpals: superellipsoids on a cube-sphere grid, with radial bumps and dents, a bend and a taper.

struct RadialBump {
    Vec3 direction; ///< local, towards the bump
    double width;   ///< angular width (radians)
    double height;  ///< relative radial change (negative: a dent)
};

struct CarpalSpec {
    Vec3 halfAxes;             ///< local x, y, z half-axes in mm
    double e1 = 0.8, e2 = 0.8; ///< superellipsoid exponents (< 1: boxier)
    double bend = 0.0;         ///< local z offset per (x / a)^2, mm (banana shape)
    double taper = 0.0;        ///< x/z scale change per unit y / b
    std::vector<RadialBump> bumps;
    int grid = 15; ///< cube-sphere subdivisions per face edge
};

TriangleMesh carpalMesh(const CarpalSpec& c, const Vec3& centre, const Mat3& rotation) {
    const int n = c.grid;
    TriangleMesh mesh;
    std::map<std::array<int, 3>, uint32_t> index;
    auto vertexAt = [&](int i, int j, int k) {
        const std::array<int, 3> key{i, j, k};
        auto it = index.find(key);
        if (it != index.end()) return it->second;
        // Equal-angle cube warp for an even spread, then an ellipsoid, then pushed radially
        // onto the superellipsoid F = 1.
        Vec3 q(std::tan(kPi / 4 * (2.0 * i / n - 1)), std::tan(kPi / 4 * (2.0 * j / n - 1)),
               std::tan(kPi / 4 * (2.0 * k / n - 1)));
        const Vec3 dir = q.normalized();
        q = dir.cwiseProduct(c.halfAxes);
        const double fx = std::pow(std::abs(q.x() / c.halfAxes.x()), 2.0 / c.e2);
        const double fy = std::pow(std::abs(q.y() / c.halfAxes.y()), 2.0 / c.e2);
        const double fz = std::pow(std::abs(q.z() / c.halfAxes.z()), 2.0 / c.e1);
        const double f = std::pow(fx + fy, c.e2 / c.e1) + fz;
        Vec3 p = q * std::pow(f, -c.e1 / 2.0);
        double scale = 1.0;
        for (const RadialBump& b : c.bumps) {
            const double cosAngle = dir.dot(b.direction.normalized());
            const double angle = std::acos(std::clamp(cosAngle, -1.0, 1.0));
            scale += b.height * std::exp(-(angle * angle) / (b.width * b.width));
        }
        p *= scale;
        const double ty = 1.0 + c.taper * p.y() / c.halfAxes.y();
        p.x() *= ty;
        p.z() *= ty;
        p.z() += c.bend * (p.x() / c.halfAxes.x()) * (p.x() / c.halfAxes.x());
        mesh.vertices.push_back(centre + rotation * p);
        const uint32_t id = uint32_t(mesh.vertices.size() - 1);
        index.emplace(key, id);
        return id;
    };
    // Six faces; each quad split in two. Orientation is fixed afterwards by finishMesh.
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side <= n; side += n)
            for (int u = 0; u < n; ++u)
                for (int v = 0; v < n; ++v) {
                    auto at = [&](int uu, int vv) {
                        std::array<int, 3> ijk{};
                        ijk[size_t(axis)] = side;
                        ijk[size_t((axis + 1) % 3)] = uu;
                        ijk[size_t((axis + 2) % 3)] = vv;
                        return vertexAt(ijk[0], ijk[1], ijk[2]);
                    };
                    const uint32_t a = at(u, v), b = at(u + 1, v), cc = at(u + 1, v + 1),
                                   d = at(u, v + 1);
                    if (side == n) {
                        mesh.triangles.push_back({a, b, cc});
                        mesh.triangles.push_back({a, cc, d});
                    } else {
                        mesh.triangles.push_back({a, cc, b});
                        mesh.triangles.push_back({a, d, cc});
                    }
                }
    finishMesh(mesh);
    return mesh;
}

Mat3 rotationBetween(const Vec3& from, const Vec3& to) {
    return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
}

// ---------------------------------------------------------------------------------------------
// Packing: slide a bone along a direction until it comes within the joint gap of any placed bone.

/// Triangles projected onto the plane perpendicular to a direction, bucketed in a 2D grid, for
/// ray casts along that direction.
class DirectionalRayCaster {
  public:
    DirectionalRayCaster(const std::vector<const TriangleMesh*>& meshes, const Vec3& direction)
        : d_(direction.normalized()) {
        u_ = d_.unitOrthogonal();
        v_ = d_.cross(u_);
        for (const TriangleMesh* m : meshes)
            for (const auto& t : m->triangles)
                tris_.push_back({m->vertices[t[0]], m->vertices[t[1]], m->vertices[t[2]]});
        lo_ = Eigen::Vector2d::Constant(1e300);
        Eigen::Vector2d hi = Eigen::Vector2d::Constant(-1e300);
        for (const auto& t : tris_)
            for (const Vec3& p : t) {
                lo_ = lo_.cwiseMin(project(p));
                hi = hi.cwiseMax(project(p));
            }
        nu_ = std::max(1, int((hi.x() - lo_.x()) / kCell) + 1);
        nv_ = std::max(1, int((hi.y() - lo_.y()) / kCell) + 1);
        cells_.assign(size_t(nu_) * size_t(nv_), {});
        for (size_t i = 0; i < tris_.size(); ++i) {
            Eigen::Vector2d a = project(tris_[i][0]), b = a;
            for (const Vec3& p : tris_[i]) {
                a = a.cwiseMin(project(p));
                b = b.cwiseMax(project(p));
            }
            for (int cu = cellU(a.x()); cu <= cellU(b.x()); ++cu)
                for (int cv = cellV(a.y()); cv <= cellV(b.y()); ++cv)
                    cells_[size_t(cu) * size_t(nv_) + size_t(cv)].push_back(uint32_t(i));
        }
    }

    /// Distance along sign * direction from p to the first triangle facing the ray (front face),
    /// or infinity. Back faces are ignored so that a point inside a bone sees only other bones.
    double firstHit(const Vec3& p, double sign) const {
        const Eigen::Vector2d q = project(p);
        const int cu = int(std::floor((q.x() - lo_.x()) / kCell));
        const int cv = int(std::floor((q.y() - lo_.y()) / kCell));
        if (cu < 0 || cv < 0 || cu >= nu_ || cv >= nv_) return kInf;
        const Vec3 dir = sign * d_;
        double best = kInf;
        for (uint32_t i : cells_[size_t(cu) * size_t(nv_) + size_t(cv)]) {
            const auto& t = tris_[i];
            const Vec3 e1 = t[1] - t[0], e2 = t[2] - t[0];
            const Vec3 n = e1.cross(e2);
            if (n.dot(dir) >= 0.0) continue; // back face
            const Vec3 h = dir.cross(e2);
            const double det = e1.dot(h);
            if (std::abs(det) < 1e-14) continue;
            const Vec3 s = p - t[0];
            const double bu = s.dot(h) / det;
            if (bu < 0.0 || bu > 1.0) continue;
            const Vec3 qq = s.cross(e1);
            const double bv = dir.dot(qq) / det;
            if (bv < 0.0 || bu + bv > 1.0) continue;
            const double dist = e2.dot(qq) / det;
            if (dist > 0.0) best = std::min(best, dist);
        }
        return best;
    }

  private:
    static constexpr double kCell = 1.5;
    static constexpr double kInf = std::numeric_limits<double>::infinity();
    Eigen::Vector2d project(const Vec3& p) const { return {p.dot(u_), p.dot(v_)}; }
    int cellU(double x) const { return std::clamp(int((x - lo_.x()) / kCell), 0, nu_ - 1); }
    int cellV(double y) const { return std::clamp(int((y - lo_.y()) / kCell), 0, nv_ - 1); }

    Vec3 d_, u_, v_;
    std::vector<std::array<Vec3, 3>> tris_;
    Eigen::Vector2d lo_;
    int nu_ = 1, nv_ = 1;
    std::vector<std::vector<uint32_t>> cells_;
};

void translateMesh(TriangleMesh& mesh, const Vec3& t) {
    for (Vec3& v : mesh.vertices)
        v += t;
}

/// Moves `moving` along `direction` until its gap (measured along the direction) to the nearest
/// of `obstacles` is `gap`; returns the translation applied. Throws when nothing is in the way.
Vec3 slideUntilContact(TriangleMesh& moving, const Vec3& direction,
                       const std::vector<const TriangleMesh*>& obstacles, double gap) {
    const Vec3 d = direction.normalized();
    double travel = std::numeric_limits<double>::infinity();
    {
        const DirectionalRayCaster caster(obstacles, d);
        for (const Vec3& p : moving.vertices)
            travel = std::min(travel, caster.firstHit(p, 1.0));
    }
    {
        const DirectionalRayCaster caster({&moving}, d);
        for (const TriangleMesh* m : obstacles)
            for (const Vec3& p : m->vertices)
                travel = std::min(travel, caster.firstHit(p, -1.0));
    }
    if (!std::isfinite(travel)) throw Error("default hand: a bone slid past its neighbours");
    Vec3 t = (travel - gap) * d;
    translateMesh(moving, t);
    // Sloped contacts come closer than the gap along d: back off until the closest vertices are
    // at least 3/4 of the gap apart.
    for (int it = 0; it < 10; ++it) {
        const Aabb box = moving.bounds().dilated(2.0 * gap);
        double closest = std::numeric_limits<double>::infinity();
        for (const TriangleMesh* m : obstacles)
            for (const Vec3& q : m->vertices) {
                if (!box.contains(q)) continue;
                for (const Vec3& p : moving.vertices)
                    closest = std::min(closest, (p - q).squaredNorm());
            }
        closest = std::sqrt(closest);
        if (closest >= 0.75 * gap) break;
        const Vec3 back = -(0.75 * gap - closest + 0.05) * d;
        translateMesh(moving, back);
        t += back;
    }
    return t;
}

/// The closest pair of vertices (a's, b's) of two meshes that are within 5 mm of each other.
std::pair<Vec3, Vec3> closestVertexPair(const TriangleMesh& a, const TriangleMesh& b) {
    double best = std::numeric_limits<double>::infinity();
    std::pair<Vec3, Vec3> pair(Vec3::Zero(), Vec3::Zero());
    const Aabb bb = b.bounds().dilated(5.0);
    for (const Vec3& p : a.vertices) {
        if (!bb.contains(p)) continue;
        for (const Vec3& q : b.vertices) {
            const double d2 = (p - q).squaredNorm();
            if (d2 < best) {
                best = d2;
                pair = {p, q};
            }
        }
    }
    if (!std::isfinite(best)) throw Error("default hand: joint surfaces are far apart");
    return pair;
}

Vec3 closestApproachMidpoint(const TriangleMesh& a, const TriangleMesh& b) {
    const auto [p, q] = closestVertexPair(a, b);
    return 0.5 * (p + q);
}

/// Slides `moving`, which already touches `contact`, along the tangent plane of that contact
/// towards `towards`, so that it ends against a second bone while keeping the first contact.
Vec3 slideAlongContact(TriangleMesh& moving, const TriangleMesh& contact, const Vec3& towards,
                       const std::vector<const TriangleMesh*>& obstacles, double gap) {
    const auto [p, q] = closestVertexPair(moving, contact);
    const Vec3 normal = (p - q).normalized();
    const Vec3 d = towards - towards.dot(normal) * normal;
    return slideUntilContact(moving, d, obstacles, gap);
}

// ---------------------------------------------------------------------------------------------
// Proportions (see docs/default-hand.md for the sources and assumptions).

/// Principal-axis lengths in mm (anatomy-facts.md table). Rays: 0 thumb .. 4 little.
constexpr double kMetacarpalLength[5] = {45.8, 66.1, 64.3, 60.7, 54.6};
constexpr double kProximalLength[5] = {30.1, 40.8, 42.7, 38.1, 34.3};
constexpr double kMiddleLength[5] = {0.0, 23.8, 28.3, 24.0, 20.0};
constexpr double kDistalLength[5] = {18.9, 15.7, 16.9, 17.0, 14.8};
/// Width scale of each ray relative to the middle finger (assumption).
constexpr double kRayWidth[5] = {1.0, 0.98, 1.0, 0.94, 0.86};

LongBoneSpec metacarpalSpec(int ray) {
    const double w = kRayWidth[ray];
    LongBoneSpec b;
    b.length = kMetacarpalLength[ray];
    b.socketRadius = 0.0;
    b.baseRadius = 6.2 * w;
    b.baseKx = 0.68;
    b.baseCorner = 2.0 * w;
    b.waistRadius = 3.9 * w;
    b.waistKx = 1.15;
    b.waistAt = 0.5;
    b.bow = 1.2;
    b.headRadius = 6.6 * w;
    b.headKx = 1.0;
    if (ray == 0) { // thumb: broad saddle base, head wider than deep
        b.baseRadius = 6.4;
        b.baseKx = 1.1;
        b.baseCorner = 2.2;
        b.waistRadius = 3.9;
        b.waistKx = 1.15;
        b.bow = 0.8;
        b.headRadius = 6.0;
        b.headKx = 1.15;
    }
    return b;
}

/// Base of a phalanx fitted to its parent's head: socket radius and width ratio offset by the gap.
void fitSocket(LongBoneSpec& child, const LongBoneSpec& parent, double rimRadius) {
    child.socketRadius = parent.headRadius + kJointGapMm;
    child.socketKx = (parent.headKx * parent.headRadius + kJointGapMm) / child.socketRadius;
    child.rimRadius = rimRadius;
}

LongBoneSpec proximalSpec(int ray, const LongBoneSpec& mc) {
    const double w = kRayWidth[ray] * (ray == 0 ? 1.02 : 1.0);
    LongBoneSpec b;
    b.length = kProximalLength[ray];
    fitSocket(b, mc, 3.2 * w);
    b.baseRadius = 5.2 * w;
    b.baseKx = 1.3;
    b.baseCorner = 1.2 * w;
    b.waistRadius = 3.1 * w;
    b.waistKx = 1.5;
    b.waistAt = 0.6;
    b.bow = 0.5;
    b.headRadius = 3.8 * w;
    b.headKx = 1.35;
    return b;
}

LongBoneSpec middleSpec(int ray, const LongBoneSpec& pp) {
    const double w = kRayWidth[ray];
    LongBoneSpec b;
    b.length = kMiddleLength[ray];
    fitSocket(b, pp, 3.0 * w);
    b.baseRadius = 4.2 * w;
    b.baseKx = 1.35;
    b.baseCorner = 0.8 * w;
    b.waistRadius = 2.6 * w;
    b.waistKx = 1.5;
    b.waistAt = 0.55;
    b.bow = 0.3;
    b.headRadius = 3.1 * w;
    b.headKx = 1.35;
    return b;
}

LongBoneSpec distalSpec(int ray, const LongBoneSpec& parent) {
    const double w = kRayWidth[ray] * (ray == 0 ? 1.12 : 1.0);
    LongBoneSpec b;
    b.length = kDistalLength[ray];
    fitSocket(b, parent, 2.4 * w);
    b.baseRadius = 3.4 * w;
    b.baseKx = 1.4;
    b.baseCorner = 0.6 * w;
    b.waistRadius = 1.9 * w;
    b.waistKx = 1.5;
    b.waistAt = 0.5;
    b.bow = 0.15;
    b.headRadius = 2.0 * w; // tuft half-depth
    b.headKx = 1.85;
    b.tuft = true;
    return b;
}

/// Rotation at a joint: flexion about the parent's lateral axis (positive flexes palmarly), then
/// abduction about its dorsal axis (positive towards the radial side of the hand).
Mat3 anatomicalJointRotation(const BoneFrame& parent, double flexionDeg, double abductionDeg) {
    const Mat3 flex = Eigen::AngleAxisd(radians(flexionDeg), parent.lateral).toRotationMatrix();
    const Mat3 abd = Eigen::AngleAxisd(radians(abductionDeg), parent.dorsal).toRotationMatrix();
    return abd * flex;
}

struct Builder {
    std::map<std::string, TriangleMesh> meshes;
    std::vector<DefaultHandJoint> joints;

    std::vector<const TriangleMesh*> placed(const std::vector<std::string>& names) const {
        std::vector<const TriangleMesh*> out;
        for (const std::string& n : names)
            out.push_back(&meshes.at(n));
        return out;
    }
    void addContactJoint(const std::string& bone, const std::string& parent) {
        try {
            joints.push_back(
                {bone, parent, closestApproachMidpoint(meshes.at(bone), meshes.at(parent))});
        } catch (const Error& e) {
            throw Error(std::string(e.what()) + " (" + bone + ", " + parent + ")");
        }
    }
};

/// Radius-like forearm bone: a sweep along +Y from its distal face (s = 0) to the proximal cut.
TriangleMesh forearmBone(const LongBoneSpec& spec, const Vec3& distalCentre) {
    const BoneFrame f = makeFrame(distalCentre, Vec3::UnitY(), Vec3::UnitZ());
    return longBoneMesh(spec, f, 28, 2.0, 18, 26);
}

} // namespace

void buildDefaultHand(std::vector<NamedMesh>& bones, std::vector<DefaultHandJoint>& joints) {
    Builder hb;
    const double gap = kJointGapMm;

    // --- Forearm: distal 50 mm of radius and 45 mm of ulna. -----------------------------------
    // Radius: broad distal end (32 x 20 mm) tapering to the shaft; articular face tilted by the
    // radial inclination (22 deg) and palmar tilt (11 deg).
    const Vec3 radiusFace(27.0, -237.0, 25.0);
    const double inclination = std::tan(radians(22.0)), palmarTilt = std::tan(radians(11.0));
    {
        LongBoneSpec r;
        r.length = 50.0;
        r.baseRadius = 10.0;
        r.baseKx = 1.6;
        r.baseCorner = 3.0;
        r.waistRadius = 6.0;
        r.waistKx = 1.3;
        r.waistAt = 0.75;
        r.bow = 0.0;
        r.headRadius = 6.0;
        r.headKx = 1.3;
        r.tuft = true; // a plain rounded cap at the proximal cut
        TriangleMesh m = forearmBone(r, radiusFace);
        for (Vec3& v : m.vertices) {
            const double s = v.y() - radiusFace.y();
            const double w = 1.0 - smoothStep(s / 22.0);
            v.y() -= w * (inclination * (v.x() - radiusFace.x()) +
                          palmarTilt * (v.z() - radiusFace.z()));
        }
        finishMesh(m);
        hb.meshes["radius"] = std::move(m);
    }
    // Unit normal of the radius' articular face, pointing proximally into the radius.
    const Vec3 intoRadius = Vec3(inclination, 1.0, palmarTilt).normalized();
    // Tangent of the face running from the ulnar to the radial side.
    const Vec3 alongFace = Vec3(1.0, 0.0, 0.0) - Vec3(1.0, 0.0, 0.0).dot(intoRadius) * intoRadius;
    {
        LongBoneSpec u;
        u.length = 45.0;
        u.baseRadius = 8.0; // rounded ulnar head
        u.baseKx = 1.0;
        u.baseCorner = 6.5;
        u.waistRadius = 5.5;
        u.waistKx = 1.1;
        u.waistAt = 0.7;
        u.bow = 0.0;
        u.headRadius = 5.5;
        u.headKx = 1.1;
        u.tuft = true;
        TriangleMesh m = forearmBone(u, Vec3(0.0, -233.0, 23.0));
        slideUntilContact(m, Vec3::UnitX(), hb.placed({"radius"}), gap);
        hb.meshes["ulna"] = std::move(m);
        hb.addContactJoint("ulna", "radius");
    }

    // --- Carpals. -----------------------------------------------------------------------------
    const Mat3 identity = Mat3::Identity();
    auto carpal = [&](const std::string& name, const CarpalSpec& spec, const Vec3& centre,
                      const Mat3& rotation) {
        hb.meshes[name] = carpalMesh(spec, centre, rotation);
    };
    auto slide = [&](const std::string& name, const Vec3& dir,
                     const std::vector<std::string>& against) {
        slideUntilContact(hb.meshes.at(name), dir, hb.placed(against), gap);
    };
    auto centreOf = [&](const std::string& name) { return hb.meshes.at(name).bounds().center(); };
    // Keeps touching `contact` and slides towards the centre of `target`.
    auto slideOn = [&](const std::string& name, const std::string& contact,
                       const std::string& target, const std::vector<std::string>& against) {
        try {
            slideAlongContact(hb.meshes.at(name), hb.meshes.at(contact),
                              (centreOf(target) - centreOf(name)).normalized(), hb.placed(against),
                              gap);
        } catch (const Error& e) {
            throw Error(std::string(e.what()) + " (" + name + " on " + contact + ")");
        }
    };

    // Proximal row on the radius face (lunate, scaphoid), triquetrum over the ulnar
    // (TFCC) side, pisiform on the palmar face of the triquetrum.
    {
        CarpalSpec c;
        c.halfAxes = Vec3(7.0, 7.0, 8.5);
        c.e1 = 0.8;
        c.e2 = 0.75;
        c.bumps = {{Vec3(0, -1, 0), 0.55, -0.16}, {Vec3(0, 1, 0), 0.8, 0.06}};
        c.grid = 15;
        carpal("lunate", c, Vec3(18.0, -248.0, 25.0), identity);
        slide("lunate", intoRadius, {"radius", "ulna"});
    }
    {
        CarpalSpec c;
        c.halfAxes = Vec3(12.5, 6.3, 5.6); // long axis = local x
        c.e1 = 0.85;
        c.e2 = 0.8;
        c.bend = -2.2;
        c.bumps = {{Vec3(1, -0.2, -0.4), 0.4, 0.12}}; // tubercle at the distal pole
        c.grid = 16;
        const Vec3 longAxis = Vec3(0.55, -0.55, -0.62).normalized();
        Mat3 r = rotationBetween(Vec3::UnitX(), longAxis);
        carpal("scaphoid", c, Vec3(36.0, -254.0, 22.0), r);
        slide("scaphoid", intoRadius, {"radius", "ulna", "lunate"});
        slide("scaphoid", -alongFace, {"radius", "ulna", "lunate"});
    }
    {
        CarpalSpec c;
        c.halfAxes = Vec3(5.8, 6.2, 6.5);
        c.e1 = 0.75;
        c.e2 = 0.7;
        c.taper = -0.25;
        c.grid = 14;
        const Mat3 r = Eigen::AngleAxisd(radians(35.0), Vec3::UnitZ()).toRotationMatrix();
        carpal("triquetrum", c, Vec3(2.0, -249.0, 23.0), r);
        slide("triquetrum", alongFace, {"radius", "ulna", "lunate", "scaphoid"});
    }
    {
        CarpalSpec c;
        c.halfAxes = Vec3(4.3, 5.6, 4.0);
        c.e1 = 0.95;
        c.e2 = 0.9;
        c.grid = 13;
        carpal("pisiform", c, Vec3(4.0, -252.0, 6.0), identity);
        slide("pisiform", Vec3::UnitZ(), {"triquetrum", "lunate", "ulna", "radius"});
    }
    const std::vector<std::string> proximalRow = {"radius",   "ulna",       "lunate",
                                                  "scaphoid", "triquetrum", "pisiform"};
    auto withRow = [&](std::vector<std::string> extra) {
        std::vector<std::string> all = proximalRow;
        all.insert(all.end(), extra.begin(), extra.end());
        return all;
    };
    // Distal row: capitate first (into the lunate's distal concavity), then its neighbours.
    {
        CarpalSpec c;
        c.halfAxes = Vec3(6.6, 9.5, 8.0);
        c.e1 = 0.95;
        c.e2 = 0.6;
        c.taper = -0.15; // rounded head (+y, proximal) narrower than the body
        c.bumps = {{Vec3(0, 1, 0), 0.6, 0.06}};
        c.grid = 17;
        carpal("capitate", c, Vec3(22.5, -270.0, 26.0), identity);
        slide("capitate", (centreOf("lunate") - Vec3(22.5, -270.0, 26.0)).normalized(),
              proximalRow);
    }
    {
        CarpalSpec c;
        c.halfAxes = Vec3(7.2, 9.0, 7.6);
        c.e1 = 0.75;
        c.e2 = 0.65;
        c.taper = 0.2;
        c.bumps = {{Vec3(-0.3, -0.4, -1), 0.32, 0.6}}; // hook of the hamate
        c.grid = 16;
        carpal("hamate", c, Vec3(7.0, -268.0, 24.0), identity);
        slide("hamate", (centreOf("triquetrum") - centreOf("hamate")).normalized(),
              withRow({"capitate"}));
        slideOn("hamate", "triquetrum", "capitate", withRow({"capitate"}));
    }
    {
        CarpalSpec c;
        c.halfAxes = Vec3(6.4, 7.8, 6.6);
        c.e1 = 0.75;
        c.e2 = 0.7;
        c.bumps = {{Vec3(0, -0.3, -1), 0.35, 0.2}}; // trapezial ridge (palmar tubercle)
        c.grid = 15;
        const Mat3 r = Eigen::AngleAxisd(radians(-30.0), Vec3::UnitY()).toRotationMatrix();
        carpal("trapezium", c, Vec3(45.0, -278.0, 16.0), r);
        slide("trapezium", Vec3::UnitY(), withRow({"capitate", "hamate"}));
    }
    {
        CarpalSpec c;
        c.halfAxes = Vec3(4.8, 7.0, 7.4);
        c.e1 = 0.7;
        c.e2 = 0.65;
        c.taper = -0.15;
        c.bumps = {{Vec3(0.3, 1, 0), 0.6, 0.28}}; // proximal facet reaching up to the scaphoid
        c.grid = 14;
        carpal("trapezoid", c, Vec3(38.0, -273.0, 26.0), identity);
        slide("trapezoid", -Vec3::UnitX(), withRow({"capitate", "hamate", "trapezium"}));
        slideOn("trapezoid", "capitate", "scaphoid", withRow({"capitate", "hamate", "trapezium"}));
    }
    const std::vector<std::string> carpals = {"scaphoid",  "lunate",    "triquetrum", "pisiform",
                                              "trapezium", "trapezoid", "capitate",   "hamate"};
    hb.addContactJoint("scaphoid", "radius");
    hb.addContactJoint("lunate", "radius");
    hb.addContactJoint("triquetrum", "lunate");
    hb.addContactJoint("pisiform", "triquetrum");
    hb.addContactJoint("trapezium", "scaphoid");
    hb.addContactJoint("trapezoid", "scaphoid");
    hb.addContactJoint("capitate", "lunate");
    hb.addContactJoint("hamate", "triquetrum");

    // --- Rays.
    // ------------------------------------------------------------------------------------
    struct RayLayout {
        std::string carpal;
        Vec3 baseCentre; // metacarpal base centre before it is slid onto its carpal
        double spreadDeg, palmarTilt;
        double mcpFlexion, pipFlexion, dipFlexion;
    };
    const RayLayout layout[5] = {
        {"trapezium", Vec3(0, 0, 0), 0, 0, 8.0, 0.0, 8.0}, // thumb: placed separately below
        {"trapezoid", Vec3(32.0, -281.0, 27.0), 8.0, 0.0, 3.0, 5.0, 3.0},
        {"capitate", Vec3(22.0, -281.0, 27.5), 1.0, 0.0, 3.0, 5.0, 3.0},
        {"hamate", Vec3(11.5, -281.0, 26.0), -6.0, -0.04, 3.0, 6.0, 3.0},
        {"hamate", Vec3(2.5, -281.0, 22.5), -11.0, -0.09, 4.0, 7.0, 4.0},
    };
    std::vector<std::string> obstacles = carpals;
    obstacles.push_back("radius");
    obstacles.push_back("ulna");
    const std::string mcName[5] = {"1mc", "2mc", "3mc", "4mc", "5mc"};
    const std::string ppName[5] = {"thumbprox", "2proxph", "3proxph", "4proxph", "5proxph"};
    const std::string mpName[5] = {"", "2midph", "3midph", "4midph", "5midph"};
    const std::string dpName[5] = {"thumbdist", "2distph", "3distph", "4distph", "5distph"};

    auto placeChain = [&](int ray, const BoneFrame& mcFrame, const LongBoneSpec& mc) {
        // Each phalanx's socket is centred on its parent's head centre.
        const RayLayout& L = layout[ray];
        BoneFrame parentFrame = mcFrame;
        LongBoneSpec parent = mc;
        std::string parentName = mcName[ray];
        const bool thumb = ray == 0;
        const int count = thumb ? 2 : 3;
        for (int k = 0; k < count; ++k) {
            LongBoneSpec spec = k == 0               ? proximalSpec(ray, parent)
                                : (k == 1 && !thumb) ? middleSpec(ray, parent)
                                                     : distalSpec(ray, parent);
            const std::string name = k == 0               ? ppName[ray]
                                     : (k == 1 && !thumb) ? mpName[ray]
                                                          : dpName[ray];
            const double flexion = k == 0               ? L.mcpFlexion
                                   : (k == 1 && !thumb) ? L.pipFlexion
                                                        : L.dipFlexion;
            const Vec3 centre = parentFrame.toWorld(parent.length - parent.headRadius, 0.0, 0.0);
            BoneFrame f =
                rotatedFrame(parentFrame, anatomicalJointRotation(parentFrame, flexion, 0.0));
            const double depth =
                spec.socketRadius -
                std::sqrt(spec.socketRadius * spec.socketRadius - spec.rimRadius * spec.rimRadius);
            f.origin = centre + (spec.socketRadius - depth) * f.axis;
            hb.meshes[name] = longBoneMesh(spec, f, 36, 1.0, 24, 78);
            hb.joints.push_back({name, parentName, centre});
            parentFrame = f;
            parent = spec;
            parentName = name;
        }
    };

    // Finger metacarpals: slid proximally along their axes onto the distal carpal row.
    const int order[4] = {2, 1, 3, 4};
    for (int ray : order) {
        const RayLayout& L = layout[ray];
        const Vec3 axis =
            Vec3(std::sin(radians(L.spreadDeg)), -std::cos(radians(L.spreadDeg)), L.palmarTilt)
                .normalized();
        BoneFrame f = makeFrame(L.baseCentre, axis, Vec3::UnitZ());
        const LongBoneSpec spec = metacarpalSpec(ray);
        TriangleMesh m = longBoneMesh(spec, f, 36, 1.0, 24, 78);
        f.origin += slideUntilContact(m, -axis, hb.placed(obstacles), gap);
        hb.meshes[mcName[ray]] = std::move(m);
        hb.addContactJoint(mcName[ray], L.carpal);
        obstacles.push_back(mcName[ray]);
        placeChain(ray, f, spec);
    }
    // Thumb: metacarpal pointing distally, radially and palmarly, pronated about 90 deg about its
    // long axis (its dorsal side faces radially), slid onto the trapezium's distal saddle.
    {
        const Vec3 axis = Vec3(0.5, -0.78, -0.38).normalized();
        const Vec3 start = hb.meshes.at("trapezium").bounds().center() + 22.0 * axis;
        // The fingers' dorsal direction turned 90 deg about the thumb axis, to the radial side.
        const Vec3 fingerDorsal = makeFrame(start, axis, Vec3::UnitZ()).dorsal;
        Vec3 thumbDorsal = Eigen::AngleAxisd(radians(90.0), axis) * fingerDorsal;
        if (thumbDorsal.x() < 0.0) thumbDorsal = -thumbDorsal;
        BoneFrame f = makeFrame(start, axis, thumbDorsal);
        const LongBoneSpec spec = metacarpalSpec(0);
        TriangleMesh m = longBoneMesh(spec, f, 36, 1.0, 24, 78);
        f.origin += slideUntilContact(m, -axis, hb.placed(obstacles), gap);
        hb.meshes["1mc"] = std::move(m);
        hb.addContactJoint("1mc", "trapezium");
        placeChain(0, f, spec);
    }

    // --- Output in the MyoHand order. -------------------------------------------------------
    const std::vector<std::string> names = {
        "radius",    "ulna",      "scaphoid", "lunate",    "triquetrum", "pisiform",
        "trapezium", "trapezoid", "capitate", "hamate",    "1mc",        "2mc",
        "3mc",       "4mc",       "5mc",      "thumbprox", "thumbdist",  "2proxph",
        "3proxph",   "4proxph",   "5proxph",  "2midph",    "3midph",     "4midph",
        "5midph",    "2distph",   "3distph",  "4distph",   "5distph"};
    bones.clear();
    joints.clear();
    for (const std::string& n : names)
        bones.push_back({n, std::move(hb.meshes.at(n))});
    for (const std::string& n : names)
        for (const DefaultHandJoint& j : hb.joints)
            if (j.bone == n) joints.push_back(j);
}

std::vector<NamedMesh> buildDefaultHandSkeleton() {
    std::vector<NamedMesh> bones;
    std::vector<DefaultHandJoint> joints;
    buildDefaultHand(bones, joints);
    return bones;
}

std::vector<DefaultHandJoint> defaultHandJoints() {
    std::vector<NamedMesh> bones;
    std::vector<DefaultHandJoint> joints;
    buildDefaultHand(bones, joints);
    return joints;
}

} // namespace handvdb

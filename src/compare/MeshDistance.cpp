#include "compare/MeshDistance.h"

#include "core/Error.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace handvdb {

namespace {

/// Nearest point of segment s0-s1 to p, as the parameter t in [0, 1] along it.
double closestSegmentParameter(const Vec3& p, const Vec3& s0, const Vec3& s1) {
    const Vec3 d = s1 - s0;
    const double dd = d.squaredNorm();
    if (!(dd > 0)) return 0.0;
    return std::clamp((p - s0).dot(d) / dd, 0.0, 1.0);
}

} // namespace

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            Vec3* barycentricOut) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const Vec3 n = ab.cross(ac);
    const double nn = n.squaredNorm();
    const double scale = std::max(ab.squaredNorm(), ac.squaredNorm());
    if (nn > 1e-24 * scale * scale) {
        // Barycentric coordinates of p's projection onto the triangle's plane:
        // p' - a = v ab + w ac with v = ((p - a) x ac).n / |n|^2, w = (ab x (p - a)).n / |n|^2.
        const double v = ap.cross(ac).dot(n) / nn;
        const double w = ab.cross(ap).dot(n) / nn;
        const double u = 1.0 - v - w;
        if (u >= 0 && v >= 0 && w >= 0) {
            if (barycentricOut) *barycentricOut = Vec3(u, v, w);
            return a + v * ab + w * ac;
        }
    }
    // The projection is outside (or the triangle is degenerate): the nearest point is on an edge.
    const Vec3* corner[3] = {&a, &b, &c};
    double best = std::numeric_limits<double>::infinity();
    Vec3 bestPoint = a, bestBary(1, 0, 0);
    for (int e = 0; e < 3; ++e) {
        const Vec3& s0 = *corner[e];
        const Vec3& s1 = *corner[(e + 1) % 3];
        const double t = closestSegmentParameter(p, s0, s1);
        const Vec3 q = s0 + t * (s1 - s0);
        const double d = (p - q).squaredNorm();
        if (d < best) {
            best = d;
            bestPoint = q;
            bestBary = Vec3::Zero();
            bestBary[e] = 1.0 - t;
            bestBary[(e + 1) % 3] = t;
        }
    }
    if (barycentricOut) *barycentricOut = bestBary;
    return bestPoint;
}

struct MeshDistanceQuery::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::string error;
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

namespace {

void recordFirstEmbreeError(void* userPtr, RTCError, const char* str) {
    auto* error = static_cast<std::string*>(userPtr);
    if (error->empty()) *error = str ? str : "unknown Embree error";
}

/// What the point-query callback reads and updates: the query point in double precision and the
/// best triangle so far.
struct QueryState {
    const TriangleMesh* mesh;
    Vec3 p;
    ClosestPoint best;
    double pad; ///< float rounding allowance on the search radius
};

bool pointQueryCallback(RTCPointQueryFunctionArguments* args) {
    auto* s = static_cast<QueryState*>(args->userPtr);
    const auto& t = s->mesh->triangles[args->primID];
    Vec3 bary;
    const Vec3 q = closestPointOnTriangle(s->p, s->mesh->vertices[t[0]], s->mesh->vertices[t[1]],
                                          s->mesh->vertices[t[2]], &bary);
    const double d = (s->p - q).norm();
    if (d < s->best.distance) {
        s->best.distance = d;
        s->best.point = q;
        s->best.triangle = args->primID;
        s->best.barycentric = bary;
        // Embree tests its float boxes against this radius: keep a little slack so that rounding
        // never culls a triangle that is nearer in double precision.
        args->query->radius = float(d + s->pad);
        return true;
    }
    return false;
}

} // namespace

MeshDistanceQuery::MeshDistanceQuery(const TriangleMesh& mesh)
    : mesh_(&mesh), impl_(std::make_unique<Impl>()) {
    for (const auto& t : mesh.triangles)
        for (uint32_t i : t)
            if (i >= mesh.vertices.size())
                throw Error("mesh distance: triangle index " + std::to_string(i) +
                            " out of range (" + std::to_string(mesh.vertices.size()) +
                            " vertices)");
    Impl& im = *impl_;
    im.device = rtcNewDevice(nullptr);
    if (!im.device) throw Error("mesh distance: cannot create the Embree device");
    rtcSetDeviceErrorFunction(im.device, recordFirstEmbreeError, &im.error);
    im.scene = rtcNewScene(im.device);
    rtcSetSceneFlags(im.scene, RTC_SCENE_FLAG_ROBUST); // watertight rays for the images
    if (!mesh.triangles.empty()) {
        RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
        auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               mesh.vertices.size()));
        auto* ib = static_cast<unsigned*>(
            rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                    3 * sizeof(unsigned), mesh.triangles.size()));
        if (!vb || !ib) {
            rtcReleaseGeometry(geom);
            throw Error("mesh distance: Embree cannot allocate buffers: " + im.error);
        }
        for (size_t i = 0; i < mesh.vertices.size(); ++i)
            for (int a = 0; a < 3; ++a)
                vb[3 * i + a] = float(mesh.vertices[i][a]);
        for (size_t i = 0; i < mesh.triangles.size(); ++i)
            for (int a = 0; a < 3; ++a)
                ib[3 * i + a] = mesh.triangles[i][a];
        rtcCommitGeometry(geom);
        rtcAttachGeometry(im.scene, geom);
        rtcReleaseGeometry(geom);
    }
    rtcCommitScene(im.scene);
    if (!im.error.empty()) throw Error("mesh distance: Embree: " + im.error);
}

MeshDistanceQuery::~MeshDistanceQuery() = default;

ClosestPoint MeshDistanceQuery::closest(const Vec3& p) const {
    QueryState s;
    s.mesh = mesh_;
    s.p = p;
    s.best.distance = std::numeric_limits<double>::infinity();
    s.pad = 1e-6 * (1.0 + p.cwiseAbs().maxCoeff());
    if (mesh_->triangles.empty()) return s.best;
    RTCPointQuery query;
    query.x = float(p.x());
    query.y = float(p.y());
    query.z = float(p.z());
    query.time = 0.0f;
    query.radius = std::numeric_limits<float>::infinity();
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(impl_->scene, &query, &context, pointQueryCallback, &s);
    return s.best;
}

MeshRayHit MeshDistanceQuery::intersect(const Vec3& origin, const Vec3& dir, double tNear,
                                        double tFar) const {
    MeshRayHit out;
    out.t = std::numeric_limits<double>::infinity();
    if (mesh_->triangles.empty()) return out;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    rh.ray.org_x = float(origin.x());
    rh.ray.org_y = float(origin.y());
    rh.ray.org_z = float(origin.z());
    rh.ray.dir_x = float(dir.x());
    rh.ray.dir_y = float(dir.y());
    rh.ray.dir_z = float(dir.z());
    rh.ray.tnear = float(tNear);
    rh.ray.tfar = float(std::min(tFar, double(std::numeric_limits<float>::max())));
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
    out.t = rh.ray.tfar;
    out.triangle = rh.hit.primID;
    out.barycentric = Vec3(1.0 - rh.hit.u - rh.hit.v, rh.hit.u, rh.hit.v);
    return out;
}

} // namespace handvdb

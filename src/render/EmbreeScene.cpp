#include "render/EmbreeScene.h"

#include "core/Error.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <string>

namespace handvdb {

// Named rather than anonymous: EmbreeScene::Impl holds these types, and a class with external
// linkage must not hold members of an anonymous namespace (GCC -Wsubobject-linkage in unity
// builds).
namespace embree_detail {

/// A mesh organ, referenced (not copied) from the scene, plus what the renderer needs on top:
/// whether its winding is flipped to face outward, and outward normals when it has none.
struct MeshData {
    int organ = -1;
    const TriangleMesh* mesh = nullptr;
    bool flipped = false;         ///< triangles are used as (0, 2, 1)
    std::vector<Vec3> ownNormals; ///< computed when the mesh has no normals
    const Vec3& normal(uint32_t v) const {
        return ownNormals.empty() ? mesh->normals[v] : ownNormals[v];
    }
    std::array<uint32_t, 3> triangle(size_t t) const {
        const auto& tri = mesh->triangles[t];
        return flipped ? std::array<uint32_t, 3>{tri[0], tri[2], tri[1]} : tri;
    }
};

struct FieldData {
    int organ = -1;
    const OrganField* field = nullptr;
    FieldMarchOptions march;
    unsigned mask = 0;
};

/// Embree passes the context pointer to the callbacks: extending it carries the ray in double
/// precision and the exact parameter of the nearest field hit.
struct RayContext {
    RTCIntersectContext context;
    double org[3];
    double dir[3];
    double bestT;
};

// The double-precision ray the field callbacks march along (Embree's own ray is float).
void initRayContext(const Vec3& origin, const Vec3& dir, double tFar, RayContext& rc) {
    rtcInitIntersectContext(&rc.context);
    for (int a = 0; a < 3; ++a) {
        rc.org[a] = origin[a];
        rc.dir[a] = dir[a];
    }
    rc.bestT = tFar;
}

RTCRay makeRay(const Vec3& origin, const Vec3& dir, double tNear, double tFar, unsigned mask) {
    RTCRay ray;
    ray.org_x = float(origin.x());
    ray.org_y = float(origin.y());
    ray.org_z = float(origin.z());
    ray.dir_x = float(dir.x());
    ray.dir_y = float(dir.y());
    ray.dir_z = float(dir.z());
    ray.tnear = float(tNear);
    ray.tfar = float(tFar);
    ray.time = 0.0f;
    ray.mask = mask; // Debian's Embree is built with ray masks: 0 would hide everything
    ray.id = 0;
    ray.flags = 0;
    return ray;
}

void fieldBounds(const RTCBoundsFunctionArguments* args) {
    const auto* data = static_cast<const FieldData*>(args->geometryUserPtr);
    // Pad by a few float ulps so that rounding never cuts the primitive's box.
    const Aabb b = data->field->primitives()[args->primID]->bounds();
    const double pad = 1e-6 * (1.0 + b.hi.cwiseAbs().maxCoeff() + b.lo.cwiseAbs().maxCoeff());
    args->bounds_o->lower_x = float(b.lo.x() - pad);
    args->bounds_o->lower_y = float(b.lo.y() - pad);
    args->bounds_o->lower_z = float(b.lo.z() - pad);
    args->bounds_o->upper_x = float(b.hi.x() + pad);
    args->bounds_o->upper_y = float(b.hi.y() + pad);
    args->bounds_o->upper_z = float(b.hi.z() + pad);
}

/// Shared by the intersect and occluded callbacks: ray i of the packet in double precision.
void rayOf(const RayContext* rc, RTCRayN* ray, unsigned N, unsigned i, Vec3& o, Vec3& d) {
    if (N == 1) {
        o = Vec3(rc->org[0], rc->org[1], rc->org[2]);
        d = Vec3(rc->dir[0], rc->dir[1], rc->dir[2]);
    } else {
        o = Vec3(RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i), RTCRayN_org_z(ray, N, i));
        d = Vec3(RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i), RTCRayN_dir_z(ray, N, i))
                .normalized();
    }
}

void fieldIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto* data = static_cast<const FieldData*>(args->geometryUserPtr);
    auto* rc = reinterpret_cast<RayContext*>(args->context);
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
    RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
    const FieldPrimitive& prim = *data->field->primitives()[args->primID];
    for (unsigned i = 0; i < args->N; ++i) {
        if (!args->valid[i]) continue;
        if ((RTCRayN_mask(ray, args->N, i) & data->mask) == 0) continue;
        Vec3 o, d;
        rayOf(rc, ray, args->N, i, o, d);
        double tFar = RTCRayN_tfar(ray, args->N, i);
        if (args->N == 1) tFar = std::min(tFar, rc->bestT);
        const auto t = firstFieldCrossing(prim, o, d, RTCRayN_tnear(ray, args->N, i), tFar,
                                          data->march, data->field);
        if (!t) continue;
        RTCRayN_tfar(ray, args->N, i) = float(*t);
        if (args->N == 1) rc->bestT = *t;
        // The normal is computed once for the final hit; Ng is only a placeholder here.
        RTCHitN_Ng_x(hit, args->N, i) = -float(d.x());
        RTCHitN_Ng_y(hit, args->N, i) = -float(d.y());
        RTCHitN_Ng_z(hit, args->N, i) = -float(d.z());
        RTCHitN_u(hit, args->N, i) = 0.0f;
        RTCHitN_v(hit, args->N, i) = 0.0f;
        RTCHitN_primID(hit, args->N, i) = args->primID;
        RTCHitN_geomID(hit, args->N, i) = args->geomID;
        RTCHitN_instID(hit, args->N, i, 0) = args->context->instID[0];
    }
}

void fieldOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto* data = static_cast<const FieldData*>(args->geometryUserPtr);
    auto* rc = reinterpret_cast<RayContext*>(args->context);
    RTCRayN* ray = args->ray;
    const FieldPrimitive& prim = *data->field->primitives()[args->primID];
    for (unsigned i = 0; i < args->N; ++i) {
        if (!args->valid[i]) continue;
        if ((RTCRayN_mask(ray, args->N, i) & data->mask) == 0) continue;
        const float tFar = RTCRayN_tfar(ray, args->N, i);
        if (!(tFar >= 0.0f)) continue; // already occluded
        Vec3 o, d;
        rayOf(rc, ray, args->N, i, o, d);
        // Any entering crossing occludes: inner surfaces of the union cannot be reached without
        // first crossing its outer one, so the union test is skipped here (blended organs march
        // their smooth union instead, whose surface no single primitive has).
        const OrganField* blended = data->field->blendRadiusMm() > 0 ? data->field : nullptr;
        if (firstFieldCrossing(prim, o, d, RTCRayN_tnear(ray, args->N, i), tFar, data->march,
                               blended))
            RTCRayN_tfar(ray, args->N, i) = -std::numeric_limits<float>::infinity();
    }
}

void recordEmbreeError(void* userPtr, RTCError code, const char* str) {
    auto* message = static_cast<std::string*>(userPtr);
    if (message->empty())
        message->assign("Embree error " + std::to_string(int(code)) + ": " + (str ? str : ""));
}

} // namespace embree_detail

struct EmbreeScene::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::string error;
    std::vector<embree_detail::MeshData> meshes;
    std::vector<embree_detail::FieldData> fields;
    /// Per Embree geometry id: index into meshes (>= 0) or -(1 + index into fields).
    std::vector<int> geometry;

    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
    void check(const std::string& what) {
        if (!error.empty()) throw Error("render: " + what + ": " + error);
    }
};

EmbreeScene::EmbreeScene(const RenderScene& scene, const FieldMarchOptions& march)
    : impl_(std::make_unique<Impl>()) {
    Impl& im = *impl_;
    im.device = rtcNewDevice(nullptr);
    if (!im.device) throw Error("render: cannot create the Embree device");
    rtcSetDeviceErrorFunction(im.device, embree_detail::recordEmbreeError, &im.error);
    im.scene = rtcNewScene(im.device);
    rtcSetSceneFlags(im.scene, RTC_SCENE_FLAG_ROBUST);

    // Reserve first: the callbacks keep pointers into these vectors.
    size_t nMesh = 0, nField = 0;
    for (size_t k = 0; k < scene.organs.size(); ++k) {
        const SceneOrgan& organ = scene.organs[k];
        if (bool(organ.mesh) == bool(organ.field))
            throw Error("render: organ '" + organ.name +
                        "' must have exactly one of a mesh and a field");
        if (!(organ.opacity >= 0.0 && organ.opacity <= 1.0))
            throw Error("render: organ '" + organ.name + "' has opacity " +
                        std::to_string(organ.opacity) + " outside [0, 1]");
        (organ.mesh ? nMesh : nField)++;
    }
    im.meshes.reserve(nMesh);
    im.fields.reserve(nField);

    for (size_t k = 0; k < scene.organs.size(); ++k) {
        const SceneOrgan& organ = scene.organs[k];
        const unsigned mask = organ.opacity >= 1.0 ? (kPrimaryMask | kShadowMask) : kPrimaryMask;
        if (organ.mesh) {
            const TriangleMesh& src = *organ.mesh;
            if (src.triangles.empty()) continue;
            for (const auto& tri : src.triangles)
                for (uint32_t v : tri)
                    if (v >= src.vertices.size())
                        throw Error("render: organ '" + organ.name +
                                    "' has a triangle index out of range");
            embree_detail::MeshData m;
            m.organ = int(k);
            m.mesh = &src;
            m.flipped = meshVolume(src) < 0.0;
            if (src.normals.size() == src.vertices.size()) {
                // Trust given normals only when they agree with the (outward) winding overall.
                double agree = 0.0;
                for (size_t t = 0; t < src.triangles.size(); ++t) {
                    const auto tri = m.triangle(t);
                    const Vec3 face = (src.vertices[tri[1]] - src.vertices[tri[0]])
                                          .cross(src.vertices[tri[2]] - src.vertices[tri[0]]);
                    agree += face.dot(src.normals[tri[0]]);
                }
                if (agree < 0.0) {
                    m.ownNormals.resize(src.normals.size());
                    for (size_t v = 0; v < src.normals.size(); ++v)
                        m.ownNormals[v] = -src.normals[v];
                }
            } else {
                TriangleMesh oriented;
                oriented.vertices = src.vertices;
                oriented.triangles.resize(src.triangles.size());
                for (size_t t = 0; t < src.triangles.size(); ++t)
                    oriented.triangles[t] = m.triangle(t);
                m.ownNormals = areaWeightedNormals(oriented);
            }
            RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
            auto* vb = static_cast<float*>(
                rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), src.vertices.size()));
            auto* ib = static_cast<unsigned*>(
                rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                        3 * sizeof(unsigned), src.triangles.size()));
            im.check("mesh buffers of '" + organ.name + "'");
            for (size_t v = 0; v < src.vertices.size(); ++v)
                for (int a = 0; a < 3; ++a)
                    vb[3 * v + a] = float(src.vertices[v][a]);
            for (size_t t = 0; t < src.triangles.size(); ++t) {
                const auto tri = m.triangle(t);
                for (int a = 0; a < 3; ++a)
                    ib[3 * t + a] = tri[a];
            }
            rtcSetGeometryMask(geom, mask);
            rtcCommitGeometry(geom);
            const unsigned id = rtcAttachGeometry(im.scene, geom);
            rtcReleaseGeometry(geom);
            if (im.geometry.size() <= id) im.geometry.resize(id + 1, 0);
            im.geometry[id] = int(im.meshes.size());
            im.meshes.push_back(std::move(m));
        } else {
            if (organ.field->empty()) continue;
            embree_detail::FieldData f;
            f.organ = int(k);
            f.field = organ.field.get();
            f.march = march;
            f.mask = mask;
            im.fields.push_back(f);
            embree_detail::FieldData* data = &im.fields.back();
            RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_USER);
            rtcSetGeometryUserPrimitiveCount(geom, unsigned(organ.field->primitives().size()));
            rtcSetGeometryUserData(geom, data);
            rtcSetGeometryBoundsFunction(geom, embree_detail::fieldBounds, data);
            rtcSetGeometryIntersectFunction(geom, embree_detail::fieldIntersect);
            rtcSetGeometryOccludedFunction(geom, embree_detail::fieldOccluded);
            rtcSetGeometryMask(geom, mask);
            rtcCommitGeometry(geom);
            const unsigned id = rtcAttachGeometry(im.scene, geom);
            rtcReleaseGeometry(geom);
            if (im.geometry.size() <= id) im.geometry.resize(id + 1, 0);
            im.geometry[id] = -int(im.fields.size());
        }
    }
    rtcCommitScene(im.scene);
    im.check("building the scene");
}

EmbreeScene::~EmbreeScene() = default;

SurfaceHit EmbreeScene::intersect(const Vec3& origin, const Vec3& dir, double tNear, double tFar,
                                  unsigned mask) const {
    embree_detail::RayContext rc;
    embree_detail::initRayContext(origin, dir, tFar, rc);
    RTCRayHit rh;
    rh.ray = embree_detail::makeRay(origin, dir, tNear, tFar, mask);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &rc.context, &rh);

    SurfaceHit hit;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
    const int g = impl_->geometry[rh.hit.geomID];
    if (g >= 0) {
        const embree_detail::MeshData& m = impl_->meshes[size_t(g)];
        const auto tri = m.triangle(rh.hit.primID);
        const Vec3& a = m.mesh->vertices[tri[0]];
        const Vec3& b = m.mesh->vertices[tri[1]];
        const Vec3& c = m.mesh->vertices[tri[2]];
        hit.t = rh.ray.tfar;
        hit.organ = m.organ;
        hit.faceNormal = (b - a).cross(c - a).normalized();
        const double u = rh.hit.u, v = rh.hit.v;
        const Vec3 n =
            (1.0 - u - v) * m.normal(tri[0]) + u * m.normal(tri[1]) + v * m.normal(tri[2]);
        hit.normal = n.norm() > 1e-12 ? n.normalized() : hit.faceNormal;
        hit.frontFacing = hit.faceNormal.dot(dir) < 0.0;
    } else {
        const embree_detail::FieldData& f = impl_->fields[size_t(-g - 1)];
        hit.t = rc.bestT;
        hit.organ = f.organ;
        const Vec3 p = origin + hit.t * dir;
        // A blended organ's surface is its smooth union's: near where two primitives meet it
        // belongs to neither alone, and the primitive whose zone the march crossed in may lie
        // behind another (a tendon in a bundle), so the normal is the union's.
        const Vec3 grad = f.field->blendRadiusMm() > 0
                              ? f.field->gradient(p)
                              : f.field->primitives()[rh.hit.primID]->gradient(p);
        hit.normal = grad.norm() > 1e-12 ? grad.normalized() : Vec3(-dir);
        hit.faceNormal = hit.normal;
        hit.frontFacing = true; // the march only reports entering crossings
    }
    return hit;
}

bool EmbreeScene::occluded(const Vec3& origin, const Vec3& dir, double tNear, double tFar,
                           unsigned mask) const {
    embree_detail::RayContext rc;
    embree_detail::initRayContext(origin, dir, tFar, rc);
    RTCRay ray = embree_detail::makeRay(origin, dir, tNear, tFar, mask);
    rtcOccluded1(impl_->scene, &rc.context, &ray);
    return ray.tfar < 0.0f;
}

} // namespace handvdb

// The built-in procedural hand: names, mesh validity, proportions, joints, packing, determinism
// and the committed sample file.
#include "TestUtil.h"

#include "core/TriangleMesh.h"
#include "io/SkeletonObj.h"
#include "skeleton/DefaultHand.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

using namespace handvdb;

namespace {

const std::vector<std::string> kNames = {
    "radius",    "ulna",      "scaphoid", "lunate",    "triquetrum", "pisiform",
    "trapezium", "trapezoid", "capitate", "hamate",    "1mc",        "2mc",
    "3mc",       "4mc",       "5mc",      "thumbprox", "thumbdist",  "2proxph",
    "3proxph",   "4proxph",   "5proxph",  "2midph",    "3midph",     "4midph",
    "5midph",    "2distph",   "3distph",  "4distph",   "5distph"};

// Principal-axis lengths of /work/shared/anatomy-facts.md (MyoHand measurements), mm.
const std::map<std::string, double> kLengths = {
    {"1mc", 45.8},     {"2mc", 66.1},       {"3mc", 64.3},       {"4mc", 60.7},
    {"5mc", 54.6},     {"thumbprox", 30.1}, {"2proxph", 40.8},   {"3proxph", 42.7},
    {"4proxph", 38.1}, {"5proxph", 34.3},   {"2midph", 23.8},    {"3midph", 28.3},
    {"4midph", 24.0},  {"5midph", 20.0},    {"thumbdist", 18.9}, {"2distph", 15.7},
    {"3distph", 16.9}, {"4distph", 17.0},   {"5distph", 14.8}};

const std::set<std::string> kCarpals = {"scaphoid",  "lunate",    "triquetrum", "pisiform",
                                        "trapezium", "trapezoid", "capitate",   "hamate"};

struct Hand {
    std::vector<NamedMesh> bones;
    std::vector<DefaultHandJoint> joints;
    std::map<std::string, const TriangleMesh*> byName;
};

const Hand& hand() {
    static const Hand h = [] {
        Hand out;
        buildDefaultHand(out.bones, out.joints);
        for (const NamedMesh& b : out.bones)
            out.byName[b.name] = &b.mesh;
        return out;
    }();
    return h;
}

struct Principal {
    Vec3 centre, axis;
    double lo, hi;
};

Principal principalAxis(const TriangleMesh& m) {
    Vec3 c = Vec3::Zero();
    for (const Vec3& v : m.vertices)
        c += v;
    c /= double(m.vertices.size());
    Mat3 cov = Mat3::Zero();
    for (const Vec3& v : m.vertices)
        cov += (v - c) * (v - c).transpose();
    Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
    Principal p{c, es.eigenvectors().col(2), 1e300, -1e300};
    for (const Vec3& v : m.vertices) {
        p.lo = std::min(p.lo, (v - c).dot(p.axis));
        p.hi = std::max(p.hi, (v - c).dot(p.axis));
    }
    return p;
}

double minVertexDistance(const std::vector<Vec3>& pts, const TriangleMesh& b) {
    double best = 1e300;
    for (const Vec3& p : pts)
        for (const Vec3& q : b.vertices)
            best = std::min(best, (p - q).squaredNorm());
    return std::sqrt(best);
}

// Generalised winding number (van Oosterom-Strackee solid angles): ~1 inside, ~0 outside.
double windingNumber(const TriangleMesh& m, const Vec3& p) {
    double total = 0.0;
    for (const auto& t : m.triangles) {
        const Vec3 a = m.vertices[t[0]] - p, b = m.vertices[t[1]] - p, c = m.vertices[t[2]] - p;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        const double num = a.dot(b.cross(c));
        const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * std::atan2(num, den);
    }
    return total / (4.0 * M_PI);
}

// Distance from p to triangle abc (closest-point regions).
double pointTriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return ap.norm();
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return bp.norm();
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return cp.norm();
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
    const double denom = 1.0 / (va + vb + vc);
    return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

double distanceToMesh(const TriangleMesh& m, const Vec3& p) {
    double best = 1e300;
    for (const auto& t : m.triangles)
        best = std::min(
            best, pointTriangleDistance(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]));
    return best;
}

// True when two OBJ texts are the same file. The Release build (GCC, which wrote the sample) must
// reproduce it byte for byte; the sanitizer build (clang) rounds a few last printed digits
// differently, so there every line must match except that `v`/`vn` numbers may differ by 1e-4.
bool sameObj(const std::string& a, const std::string& b) {
    if (!test::sanitizedRun()) return a == b;
    std::istringstream ia(a), ib(b);
    std::string la, lb;
    while (true) {
        const bool moreA = bool(std::getline(ia, la)), moreB = bool(std::getline(ib, lb));
        if (moreA != moreB) return false;
        if (!moreA) return true;
        if (la == lb) continue;
        std::istringstream ta(la), tb(lb);
        std::string keyA, keyB;
        ta >> keyA;
        tb >> keyB;
        if (keyA != keyB || (keyA != "v" && keyA != "vn")) return false;
        for (int i = 0; i < 3; ++i) {
            double x = 0, y = 0;
            if (!(ta >> x) || !(tb >> y) || std::abs(x - y) > 1e-4) return false;
        }
    }
}

const std::string kSamplePath = "/samples/default_hand/bones.obj";

} // namespace

TEST(DefaultHand, HasTheMyoHandBoneNames) {
    const Hand& h = hand();
    ASSERT_EQ(h.bones.size(), 29u);
    for (size_t i = 0; i < kNames.size(); ++i)
        EXPECT_EQ(h.bones[i].name, kNames[i]);
    ASSERT_EQ(h.joints.size(), 28u);
    std::set<std::string> children;
    for (const DefaultHandJoint& j : h.joints) {
        EXPECT_TRUE(h.byName.count(j.bone)) << j.bone;
        EXPECT_TRUE(h.byName.count(j.parent)) << j.parent;
        EXPECT_NE(j.bone, "radius");
        children.insert(j.bone);
    }
    EXPECT_EQ(children.size(), 28u);
}

TEST(DefaultHand, MeshesAreClosedManifoldAndOutward) {
    for (const NamedMesh& b : hand().bones) {
        SCOPED_TRACE(b.name);
        const TriangleMesh& m = b.mesh;
        const MeshTopology topo = meshTopology(m);
        EXPECT_EQ(topo.boundaryEdges, 0u);
        EXPECT_EQ(topo.nonManifoldEdges, 0u);
        EXPECT_EQ(topo.misorientedEdges, 0u);
        EXPECT_EQ(topo.degenerateTriangles, 0u);
        EXPECT_EQ(topo.eulerCharacteristic, 2);
        EXPECT_EQ(topo.components, 1u);
        EXPECT_GT(meshVolume(m), 0.0);
        ASSERT_EQ(m.normals.size(), m.vertices.size());
        const std::vector<Vec3> ref = areaWeightedNormals(m);
        double worst = 1.0;
        for (size_t i = 0; i < m.normals.size(); ++i) {
            EXPECT_NEAR(m.normals[i].norm(), 1.0, 1e-9);
            worst = std::min(worst, m.normals[i].dot(ref[i]));
        }
        EXPECT_GT(worst, 0.99);
        // Outward: a step along the normal leaves the solid, a step against it enters.
        for (size_t i = 0; i < m.vertices.size(); i += 37) {
            EXPECT_LT(windingNumber(m, m.vertices[i] + 0.2 * m.normals[i]), 0.5) << i;
            EXPECT_GT(windingNumber(m, m.vertices[i] - 0.2 * m.normals[i]), 0.5) << i;
        }
    }
}

TEST(DefaultHand, VertexCountsAndNoDuplicates) {
    for (const NamedMesh& b : hand().bones) {
        SCOPED_TRACE(b.name);
        const size_t n = b.mesh.vertices.size();
        if (b.name == "radius" || b.name == "ulna") {
            EXPECT_GE(n, 300u);
            EXPECT_LE(n, 800u);
        } else {
            EXPECT_GE(n, 800u);
            EXPECT_LE(n, 3000u);
        }
        // Distinct even at the OBJ's 4 decimals.
        std::set<std::tuple<long long, long long, long long>> seen;
        for (const Vec3& v : b.mesh.vertices)
            seen.insert(
                {std::llround(v.x() * 1e4), std::llround(v.y() * 1e4), std::llround(v.z() * 1e4)});
        EXPECT_EQ(seen.size(), n);
    }
}

TEST(DefaultHand, LengthsFollowTheAnatomyTable) {
    for (const auto& [name, length] : kLengths) {
        const Principal p = principalAxis(*hand().byName.at(name));
        EXPECT_NEAR(p.hi - p.lo, length, 0.05 * length) << name;
    }
}

TEST(DefaultHand, SitsWhereMyoHandSits) {
    // Same frame: fingers -Y, palm -Z, thumb +X; hand between about y = -235 and -420.
    const Hand& h = hand();
    const Aabb tip = h.byName.at("3distph")->bounds();
    EXPECT_LT(tip.lo.y(), -405.0);
    EXPECT_GT(tip.lo.y(), -425.0);
    const Aabb lunate = h.byName.at("lunate")->bounds();
    EXPECT_LT(lunate.hi.y(), -230.0);
    EXPECT_GT(lunate.hi.y(), -250.0);
    // The thumb is radial and palmar to the index metacarpal; the radius radial to the ulna.
    const Vec3 thumb = h.byName.at("thumbprox")->bounds().center();
    const Vec3 index = h.byName.at("2mc")->bounds().center();
    EXPECT_GT(thumb.x(), index.x() + 10.0);
    EXPECT_LT(thumb.z(), index.z() - 10.0);
    EXPECT_GT(h.byName.at("radius")->bounds().center().x(),
              h.byName.at("ulna")->bounds().center().x());
    // Fingers point -Y: each distal phalanx is distal to its proximal phalanx.
    for (const char* ray : {"2", "3", "4", "5"})
        EXPECT_LT(h.byName.at(std::string(ray) + "distph")->bounds().center().y(),
                  h.byName.at(std::string(ray) + "proxph")->bounds().center().y() - 30.0);
    // Cross-sections of the finger phalanges are wider side to side than palmar-dorsally.
    for (const NamedMesh& b : h.bones) {
        if (b.name.size() < 3 || b.name.compare(b.name.size() - 2, 2, "ph") != 0) continue;
        const TriangleMesh& m = b.mesh;
        Vec3 c = Vec3::Zero();
        for (const Vec3& v : m.vertices)
            c += v;
        c /= double(m.vertices.size());
        Mat3 cov = Mat3::Zero();
        for (const Vec3& v : m.vertices)
            cov += (v - c) * (v - c).transpose();
        Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
        double width = 0.0, depth = 0.0;
        for (const Vec3& v : m.vertices) {
            width = std::max(width, 2.0 * std::abs((v - c).dot(es.eigenvectors().col(1))));
            depth = std::max(depth, 2.0 * std::abs((v - c).dot(es.eigenvectors().col(0))));
        }
        EXPECT_GT(std::abs(es.eigenvectors().col(1).x()), 0.9) << b.name; // wide along X
        EXPECT_GT(width, 1.15 * depth) << b.name;
    }
}

TEST(DefaultHand, EachBoneSitsAgainstItsParent) {
    const Hand& h = hand();
    for (const DefaultHandJoint& j : h.joints) {
        SCOPED_TRACE(j.bone + " on " + j.parent);
        const TriangleMesh& child = *h.byName.at(j.bone);
        const TriangleMesh& parent = *h.byName.at(j.parent);
        const double gap = minVertexDistance(child.vertices, parent);
        EXPECT_GE(gap, 0.2);
        EXPECT_LE(gap, 1.5);
        // The joint centre is at the joint: close to both bones' surfaces, or inside the
        // parent's head (a few mm from the child's base).
        const double toChild = minVertexDistance({j.rotationCenterMm}, child);
        EXPECT_LT(toChild, 9.0);
        EXPECT_LT(minVertexDistance({j.rotationCenterMm}, parent), 9.0);
        if (kCarpals.count(j.bone) || j.bone == "ulna" || j.bone.find("mc") != std::string::npos)
            continue;
        // Long bones: the parent is the nearest bone to the base (the end nearer the joint).
        EXPECT_GT(windingNumber(parent, j.rotationCenterMm), 0.5);
        const Principal p = principalAxis(child);
        const double sign = (j.rotationCenterMm - p.centre).dot(p.axis) > 0.0 ? 1.0 : -1.0;
        std::vector<Vec3> base;
        for (const Vec3& v : child.vertices) {
            const double along = sign * (v - p.centre).dot(p.axis);
            if (along > (sign > 0 ? p.hi : -p.lo) - 4.0) base.push_back(v);
        }
        ASSERT_FALSE(base.empty());
        std::string nearest;
        double best = 1e300;
        for (const NamedMesh& other : h.bones) {
            if (other.name == j.bone) continue;
            const double d = minVertexDistance(base, other.mesh);
            if (d < best) {
                best = d;
                nearest = other.name;
            }
        }
        EXPECT_EQ(nearest, j.parent);
    }
}

TEST(DefaultHand, MetacarpalBasesTouchTheirCarpals) {
    const Hand& h = hand();
    const std::map<std::string, std::string> carpalOf = {{"1mc", "trapezium"},
                                                         {"2mc", "trapezoid"},
                                                         {"3mc", "capitate"},
                                                         {"4mc", "hamate"},
                                                         {"5mc", "hamate"}};
    for (const auto& [mc, carpal] : carpalOf) {
        SCOPED_TRACE(mc);
        const TriangleMesh& m = *h.byName.at(mc);
        // The base: vertices within 10 mm of the proximal end (the end nearer the carpal).
        const Principal p = principalAxis(m);
        const Vec3 carpalCentre = h.byName.at(carpal)->bounds().center();
        const double sign = (carpalCentre - p.centre).dot(p.axis) > 0.0 ? 1.0 : -1.0;
        std::vector<Vec3> base;
        for (const Vec3& v : m.vertices)
            if (sign * (v - p.centre).dot(p.axis) > (sign > 0 ? p.hi : -p.lo) - 10.0)
                base.push_back(v);
        const double toCarpal = minVertexDistance(base, *h.byName.at(carpal));
        EXPECT_GE(toCarpal, 0.2);
        EXPECT_LE(toCarpal, 1.5);
        // No other bone is closer to the base than its carpal.
        for (const NamedMesh& other : h.bones) {
            if (other.name == mc || other.name == carpal) continue;
            EXPECT_GT(minVertexDistance(base, other.mesh), toCarpal) << other.name;
        }
    }
}

TEST(DefaultHand, BonesDoNotOverlap) {
    const Hand& h = hand();
    for (size_t a = 0; a < h.bones.size(); ++a)
        for (size_t b = 0; b < h.bones.size(); ++b) {
            if (a == b) continue;
            const TriangleMesh& ma = h.bones[a].mesh;
            const TriangleMesh& mb = h.bones[b].mesh;
            const Aabb box = mb.bounds();
            if (!ma.bounds().overlaps(box)) continue;
            double deepest = 0.0;
            for (size_t i = 0; i < ma.vertices.size(); i += 2) {
                const Vec3& p = ma.vertices[i];
                if (!box.contains(p)) continue;
                if (windingNumber(mb, p) > 0.5) deepest = std::max(deepest, distanceToMesh(mb, p));
            }
            EXPECT_LE(deepest, 0.5) << h.bones[a].name << " inside " << h.bones[b].name;
        }
}

TEST(DefaultHand, Deterministic) {
    const std::vector<NamedMesh> a = buildDefaultHandSkeleton();
    const std::vector<NamedMesh> b = buildDefaultHandSkeleton();
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].name, b[i].name);
        EXPECT_TRUE(a[i].mesh.vertices == b[i].mesh.vertices) << a[i].name;
        EXPECT_TRUE(a[i].mesh.normals == b[i].mesh.normals) << a[i].name;
        EXPECT_TRUE(a[i].mesh.triangles == b[i].mesh.triangles) << a[i].name;
    }
    const std::vector<DefaultHandJoint> ja = defaultHandJoints();
    ASSERT_EQ(ja.size(), hand().joints.size());
    for (size_t i = 0; i < ja.size(); ++i) {
        EXPECT_EQ(ja[i].bone, hand().joints[i].bone);
        EXPECT_EQ(ja[i].parent, hand().joints[i].parent);
        EXPECT_TRUE(ja[i].rotationCenterMm == hand().joints[i].rotationCenterMm);
    }
}

TEST(DefaultHand, RegeneratedObjMatchesTheCommittedSample) {
    const std::string dir = test::scratchDir("default_hand");
    const std::string path = dir + "/bones.obj";
    writeSkeletonObj(hand().bones, path);
    const std::string sample = test::slurp(test::sourceDir() + kSamplePath);
    ASSERT_FALSE(sample.empty()) << "missing " << kSamplePath;
    EXPECT_TRUE(sameObj(test::slurp(path), sample))
        << "samples/default_hand/bones.obj is stale: regenerate it with "
           "`handvdb skeleton --out samples/default_hand/bones.obj`";
}

TEST(DefaultHand, ObjRoundTripKeepsTheBones) {
    const std::vector<NamedMesh> back = readSkeletonObj(test::sourceDir() + kSamplePath);
    ASSERT_EQ(back.size(), hand().bones.size());
    for (size_t i = 0; i < back.size(); ++i) {
        SCOPED_TRACE(back[i].name);
        EXPECT_EQ(back[i].name, hand().bones[i].name);
        ASSERT_EQ(back[i].mesh.vertices.size(), hand().bones[i].mesh.vertices.size());
        EXPECT_EQ(back[i].mesh.triangles, hand().bones[i].mesh.triangles);
        const MeshTopology topo = meshTopology(back[i].mesh);
        EXPECT_EQ(topo.boundaryEdges + topo.nonManifoldEdges + topo.misorientedEdges, 0u);
        for (size_t k = 0; k < back[i].mesh.vertices.size(); ++k)
            EXPECT_LT((back[i].mesh.vertices[k] - hand().bones[i].mesh.vertices[k]).norm(), 1e-4);
    }
}

TEST(DefaultHand, CliWritesTheSameFile) {
    const std::string dir = test::scratchDir("default_hand_cli");
    const std::string path = dir + "/hand.obj";
    const std::string cmd =
        "\"" + test::cliPath() + "\" skeleton --out \"" + path + "\" >/dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    EXPECT_TRUE(sameObj(test::slurp(path), test::slurp(test::sourceDir() + kSamplePath)));
    const std::string help = "\"" + test::cliPath() + "\" skeleton --help >/dev/null";
    EXPECT_EQ(std::system(help.c_str()), 0);
    const std::string noOut = "\"" + test::cliPath() + "\" skeleton 2>/dev/null";
    EXPECT_NE(std::system(noOut.c_str()), 0);
}

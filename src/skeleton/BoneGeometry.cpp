#include "skeleton/BoneGeometry.h"

#include <Eigen/Eigenvalues>

#include <map>
#include <unordered_map>

namespace handvdb {

PrincipalAxes principalAxes(const std::vector<Vec3>& points) {
    PrincipalAxes pa;
    if (points.empty()) return pa;
    for (const Vec3& p : points)
        pa.centroid += p;
    pa.centroid /= double(points.size());
    Mat3 cov = Mat3::Zero();
    for (const Vec3& p : points)
        cov += (p - pa.centroid) * (p - pa.centroid).transpose();
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
    // Eigen sorts ascending; we want the longest axis first.
    for (int i = 0; i < 3; ++i)
        pa.axes.col(i) = eig.eigenvectors().col(2 - i);
    if (pa.axes.determinant() < 0) pa.axes.col(2) = -pa.axes.col(2);
    for (int i = 0; i < 3; ++i) {
        double lo = 1e300, hi = -1e300;
        for (const Vec3& p : points) {
            const double t = (p - pa.centroid).dot(pa.axes.col(i));
            lo = std::min(lo, t);
            hi = std::max(hi, t);
        }
        pa.extents[i] = hi - lo;
    }
    return pa;
}

std::vector<BoneContact> findBoneContacts(const std::vector<NamedMesh>& bones,
                                          double maxDistanceMm) {
    // Spatial hash of every vertex; each cell is as large as the search radius.
    const double cell = maxDistanceMm;
    auto cellOf = [&](const Vec3& p) -> Eigen::Vector3i {
        return (p / cell).array().floor().cast<int>();
    };
    auto key = [](const Eigen::Vector3i& c) {
        return (uint64_t(uint32_t(c.x() + (1 << 20))) << 42) ^
               (uint64_t(uint32_t(c.y() + (1 << 20))) << 21) ^
               uint64_t(uint32_t(c.z() + (1 << 20)));
    };
    struct Entry {
        uint32_t bone, vertex;
    };
    std::unordered_map<uint64_t, std::vector<Entry>> grid;
    for (uint32_t b = 0; b < bones.size(); ++b)
        for (uint32_t v = 0; v < bones[b].mesh.vertices.size(); ++v)
            grid[key(cellOf(bones[b].mesh.vertices[v]))].push_back({b, v});

    std::map<std::pair<size_t, size_t>, BoneContact> best;
    for (uint32_t b = 0; b < bones.size(); ++b) {
        for (const Vec3& p : bones[b].mesh.vertices) {
            const Eigen::Vector3i c = cellOf(p);
            for (int dx = -1; dx <= 1; ++dx)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dz = -1; dz <= 1; ++dz) {
                        auto it = grid.find(key(c + Eigen::Vector3i(dx, dy, dz)));
                        if (it == grid.end()) continue;
                        for (const Entry& e : it->second) {
                            if (e.bone <= b) continue; // each pair once, from the lower index
                            const Vec3& q = bones[e.bone].mesh.vertices[e.vertex];
                            const double d = (p - q).norm();
                            if (d > maxDistanceMm) continue;
                            auto [slot, inserted] = best.try_emplace({b, e.bone});
                            if (inserted || d < slot->second.distanceMm)
                                slot->second = BoneContact{b, e.bone, d, 0.5 * (p + q)};
                        }
                    }
        }
    }
    std::vector<BoneContact> out;
    for (auto& [k, v] : best)
        out.push_back(v);
    return out;
}

} // namespace handvdb

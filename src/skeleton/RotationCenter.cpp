#include "skeleton/RotationCenter.h"

#include "field/Hrbf.h"

#include <Eigen/Dense>

namespace handvdb {

Vec3 threeVertexRotationCenter(const std::vector<Vec3>& parentVertices, const Vec3& towardChild,
                               double tipDepthMm) {
    const Vec3 u = towardChild.normalized();
    double top = -1e300;
    for (const Vec3& p : parentVertices)
        top = std::max(top, p.dot(u));
    std::vector<Vec3> tip;
    for (const Vec3& p : parentVertices)
        if (p.dot(u) >= top - tipDepthMm) tip.push_back(p);
    const std::vector<size_t> pick = farthestPointSubset(tip, 3);
    Vec3 c = Vec3::Zero();
    for (size_t i : pick)
        c += tip[i];
    return c / double(std::max<size_t>(pick.size(), 1));
}

bool fitSphere(const std::vector<Vec3>& points, Vec3& centerOut, double& radiusOut) {
    if (points.size() < 4) return false;
    // |p|^2 = 2 c . p + (r^2 - |c|^2): linear in (c, k).
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : points)
        mean += p;
    mean /= double(points.size());
    Eigen::MatrixXd A(points.size(), 4);
    Eigen::VectorXd b(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
        const Vec3 q = points[i] - mean; // centred for conditioning
        A.row(Eigen::Index(i)) << 2 * q.x(), 2 * q.y(), 2 * q.z(), 1.0;
        b(Eigen::Index(i)) = q.squaredNorm();
    }
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
    if (qr.rank() < 4) return false;
    const Eigen::Vector4d x = qr.solve(b);
    const Vec3 c = x.head<3>();
    const double r2 = x(3) + c.squaredNorm();
    if (!(r2 > 0) || !x.allFinite()) return false;
    centerOut = c + mean;
    radiusOut = std::sqrt(r2);
    return true;
}

} // namespace handvdb

#include "autodig/perception/body_filter.h"

namespace autodig::perception {

bool Capsule::Contains(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  return (p - (a + t * ab)).squaredNorm() <= radius * radius;
}

bool OrientedBox::Contains(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d local = rotation.transpose() * (p - center);
  return (local.array().abs() <= half_extents.array()).all();
}

PointCloud FilterBodyPoints(const PointCloud& cloud, const std::vector<Capsule>& bodies,
                            const std::vector<OrientedBox>& boxes) {
  PointCloud out;
  out.reserve(cloud.size());
  for (const Eigen::Vector3f& pf : cloud) {
    const Eigen::Vector3d p = pf.cast<double>();
    bool hit = false;
    for (const Capsule& c : bodies)
      if (c.Contains(p)) {
        hit = true;
        break;
      }
    if (!hit)
      for (const OrientedBox& b : boxes)
        if (b.Contains(p)) {
          hit = true;
          break;
        }
    if (!hit) out.push_back(pf);
  }
  return out;
}

}  // namespace autodig::perception

// Removes LiDAR returns that hit the machine itself, from geometry alone (no simulator ids), so
// the same filter runs on real clouds. The caller computes the bodies from the current joint
// state (boom, stick, bucket segments from URDF forward kinematics) and inflates them by the
// range noise it wants to tolerate.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "autodig/perception/elevation_map.h"

namespace autodig::perception {

// Segment a-b swept by a sphere of `radius`. Machine frame [m].
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0.0;

  bool Contains(const Eigen::Vector3d& p) const;
};

// Box with centre, orientation (box axes in the machine frame) and half extents [m].
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();

  bool Contains(const Eigen::Vector3d& p) const;
};

// Points of `cloud` inside none of the bodies, in their original order.
PointCloud FilterBodyPoints(const PointCloud& cloud, const std::vector<Capsule>& bodies,
                            const std::vector<OrientedBox>& boxes = {});

}  // namespace autodig::perception

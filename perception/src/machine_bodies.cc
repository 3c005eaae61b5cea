#include "autodig/perception/machine_bodies.h"

#include <cmath>

namespace autodig::perception {
namespace {

Eigen::Vector3d V(const std::array<double, 3>& a) { return Eigen::Vector3d(a[0], a[1], a[2]); }

OrientedBox Box(const Eigen::Vector3d& origin, const Eigen::Matrix3d& rot,
                const std::array<double, 3>& center, const std::array<double, 3>& half,
                double margin) {
  OrientedBox b;
  b.center = origin + rot * V(center);
  b.rotation = rot;
  b.half_extents = V(half) + Eigen::Vector3d::Constant(margin);
  return b;
}

}  // namespace

MachineBodies MachineBodiesAt(const core::Kinematics& kin, const core::JointArray& q,
                              const MachineBodyConfig& c) {
  const core::FkResult fk = kin.Fk(q);
  MachineBodies out;
  out.capsules.push_back(Capsule{fk.boom_pivot, fk.arm_pivot, c.boom_radius_m + c.margin_m});
  out.capsules.push_back(Capsule{fk.arm_pivot, fk.bucket_pivot, c.stick_radius_m + c.margin_m});
  out.boxes.push_back(
      Box(fk.bucket_pivot, fk.bucket_rot, c.bucket_center_m, c.bucket_half_m, c.margin_m));
  // The URDF swing joint turns about -Z by -yaw: the swing_link frame is Rz(yaw).
  const Eigen::Matrix3d yaw =
      Eigen::AngleAxisd(q[core::kSwing], Eigen::Vector3d::UnitZ()).toRotationMatrix();
  out.boxes.push_back(Box(kin.swing_axis(), yaw, c.cab_center_m, c.cab_half_m, c.margin_m));
  out.boxes.push_back(Box(kin.swing_axis(), Eigen::Matrix3d::Identity(), c.base_center_m,
                          c.base_half_m, c.margin_m));
  return out;
}

PointCloud FilterMachinePoints(const PointCloud& cloud, const core::Kinematics& kin,
                               const core::JointArray& q, const MachineBodyConfig& config) {
  const MachineBodies b = MachineBodiesAt(kin, q, config);
  return FilterBodyPoints(cloud, b.capsules, b.boxes);
}

}  // namespace autodig::perception

// URDF forward kinematics of the excavator (urdfdom + Eigen): tooth tip and bucket pitch.
// The URDF (assets/excavator.urdf) is the single source of geometry; MuJoCo loads the same file.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "autodig/core/axes.h"

namespace autodig::core {

// Machine joint vector, axis order [boom, stick, bucket, swing]:
// URDF angles of boom_joint, arm_joint, bucket_joint [rad] and the swing yaw [rad]
// (positive to the left; the URDF swing_joint turns about -Z, so its angle is -yaw).
using JointArray = AxisArray;

struct FkResult {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();             // tooth tip in fk_root [m]
  Eigen::Matrix3d bucket_rot = Eigen::Matrix3d::Identity();  // bucket_link axes in fk_root
  Eigen::Vector3d bucket_pivot = Eigen::Vector3d::Zero();    // bucket_joint origin [m]
  Eigen::Vector3d arm_pivot = Eigen::Vector3d::Zero();       // arm_joint origin [m]
  Eigen::Vector3d boom_pivot = Eigen::Vector3d::Zero();      // boom_joint origin [m]
  double pitch = 0.0;                                        // bucket pitch [rad], (-pi, pi]
};

class Kinematics {
 public:
  // Parses a URDF; throws std::runtime_error naming the file and the missing link/joint.
  static Kinematics FromUrdfFile(const std::string& path);
  static Kinematics FromUrdfString(const std::string& xml, const std::string& name = "<urdf>");
  // The shipped model (assets/excavator.urdf).
  static const Kinematics& Default();

  // Does not allocate.
  FkResult Fk(const JointArray& q) const;
  Eigen::Vector3d Tip(const JointArray& q) const { return Fk(q).tip; }
  double Pitch(const JointArray& q) const { return Fk(q).pitch; }
  // d[tip_x, tip_y, tip_z, pitch]/d[boom, stick, bucket, yaw], analytic (revolute axes).
  Eigen::Matrix4d Jacobian(const JointArray& q) const;

  // Bucket pitch from the bucket frame's rotation and the yaw (MACHINE-FACTS.md):
  // atan2(-z_b, x_b'), x_b' = x_b projected on the swing-rotated forward axis.
  static double PitchFromRotation(const Eigen::Matrix3d& bucket_rot, double yaw);

  // URDF joint limits, same order (the swing's in yaw).
  const JointArray& lower() const { return lower_; }
  const JointArray& upper() const { return upper_; }
  // Swing axis position in fk_root (the base_link origin) [m].
  const Eigen::Vector3d& swing_axis() const { return swing_origin_; }

 private:
  struct Joint {
    Eigen::Isometry3d origin;  // parent link -> joint frame at zero angle
    Eigen::Vector3d axis;      // in the joint frame
    double sign = 1.0;         // joint angle = sign * machine coordinate
  };
  // Fixed chain: root->base, swing, boom, arm, bucket, tip (fixed).
  Eigen::Isometry3d root_to_base_;
  std::array<Joint, 4> joints_;  // swing, boom, arm, bucket (chain order)
  Eigen::Isometry3d bucket_to_tip_;
  JointArray lower_{}, upper_{};
  Eigen::Vector3d swing_origin_ = Eigen::Vector3d::Zero();
};

}  // namespace autodig::core

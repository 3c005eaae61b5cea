#include "autodig/core/kinematics.h"

#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <stdexcept>

#include "autodig/core/files.h"

namespace autodig::core {
namespace {

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return t;
}

urdf::JointConstSharedPtr NeedJoint(const urdf::ModelInterfaceSharedPtr& model,
                                    const std::string& name, const std::string& file,
                                    const std::string& parent, const std::string& child) {
  auto j = model->getJoint(name);
  if (!j) throw std::runtime_error(file + ": URDF has no joint '" + name + "'");
  if (j->parent_link_name != parent || j->child_link_name != child)
    throw std::runtime_error(file + ": joint '" + name + "' must connect '" + parent + "' -> '" +
                             child + "' (found '" + j->parent_link_name + "' -> '" +
                             j->child_link_name + "')");
  return j;
}

}  // namespace

Kinematics Kinematics::FromUrdfFile(const std::string& path) {
  return FromUrdfString(ReadFile(path), path);
}

Kinematics Kinematics::FromUrdfString(const std::string& xml, const std::string& name) {
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw std::runtime_error(name + ": not a valid URDF document");
  Kinematics k;
  auto base = NeedJoint(model, "fk_root_to_base", name, "fk_root", "base_link");
  k.root_to_base_ = ToIsometry(base->parent_to_joint_origin_transform);
  k.swing_origin_ = k.root_to_base_.translation();
  const char* names[4][3] = {{"swing_joint", "base_link", "swing_link"},
                             {"boom_joint", "swing_link", "boom_link"},
                             {"arm_joint", "boom_link", "arm_link"},
                             {"bucket_joint", "arm_link", "bucket_link"}};
  for (int i = 0; i < 4; ++i) {
    auto j = NeedJoint(model, names[i][0], name, names[i][1], names[i][2]);
    if (j->type != urdf::Joint::REVOLUTE)
      throw std::runtime_error(name + ": joint '" + names[i][0] + "' must be revolute");
    Joint& out = k.joints_[i];
    out.origin = ToIsometry(j->parent_to_joint_origin_transform);
    out.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
    // Machine coordinate of the swing is the yaw: the URDF swing axis is (0,0,-1), so the joint
    // angle is -yaw. The arm joints use their URDF angle as is.
    out.sign = (i == 0 && out.axis.z() < 0) ? -1.0 : 1.0;
    double lo = j->limits ? j->limits->lower : -kPi, hi = j->limits ? j->limits->upper : kPi;
    // Machine axis order [boom, stick, bucket, swing].
    int axis = i == 0 ? int(kSwing) : i - 1;
    if (out.sign < 0) std::swap(lo, hi), lo = -lo, hi = -hi;
    k.lower_[axis] = lo;
    k.upper_[axis] = hi;
  }
  auto tip = NeedJoint(model, "bucket_to_tip", name, "bucket_link", "bucket_tip");
  k.bucket_to_tip_ = ToIsometry(tip->parent_to_joint_origin_transform);
  return k;
}

const Kinematics& Kinematics::Default() {
  static const Kinematics k = FromUrdfFile(AssetPath("excavator.urdf"));
  return k;
}

double Kinematics::PitchFromRotation(const Eigen::Matrix3d& bucket_rot, double yaw) {
  const Eigen::Vector3d xb = bucket_rot.col(0);
  const double xp = xb.x() * std::cos(yaw) + xb.y() * std::sin(yaw);
  return std::atan2(-xb.z(), xp);
}

FkResult Kinematics::Fk(const JointArray& q) const {
  // Chain order swing, boom, arm, bucket; machine order [boom, stick, bucket, swing].
  const double chain_q[4] = {joints_[0].sign * q[kSwing], q[kBoom], q[kStick], q[kBucket]};
  FkResult r;
  Eigen::Isometry3d t = root_to_base_;
  for (int i = 0; i < 4; ++i) {
    t = t * joints_[i].origin;
    if (i == 1) r.boom_pivot = t.translation();
    if (i == 2) r.arm_pivot = t.translation();
    if (i == 3) r.bucket_pivot = t.translation();
    t.rotate(Eigen::AngleAxisd(chain_q[i], joints_[i].axis));
  }
  r.bucket_rot = t.linear();
  r.tip = (t * bucket_to_tip_).translation();
  r.pitch = PitchFromRotation(r.bucket_rot, q[kSwing]);
  return r;
}

Eigen::Matrix4d Kinematics::Jacobian(const JointArray& q) const {
  const double chain_q[4] = {joints_[0].sign * q[kSwing], q[kBoom], q[kStick], q[kBucket]};
  const int machine_axis[4] = {kSwing, kBoom, kStick, kBucket};
  Eigen::Vector3d origin[4], axis[4];
  Eigen::Isometry3d t = root_to_base_;
  for (int i = 0; i < 4; ++i) {
    t = t * joints_[i].origin;
    origin[i] = t.translation();
    axis[i] = t.linear() * joints_[i].axis;
    t.rotate(Eigen::AngleAxisd(chain_q[i], joints_[i].axis));
  }
  const Eigen::Vector3d tip = (t * bucket_to_tip_).translation();
  const Eigen::Vector3d xb = t.linear().col(0);
  const double yaw = q[kSwing];
  const Eigen::Vector3d fwd(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d dfwd(-std::sin(yaw), std::cos(yaw), 0.0);
  const double xp = xb.dot(fwd), zb = xb.z(), den = xp * xp + zb * zb;
  Eigen::Matrix4d jac = Eigen::Matrix4d::Zero();
  for (int i = 0; i < 4; ++i) {
    const double s = (i == 0) ? joints_[0].sign : 1.0;  // d(chain angle)/d(machine coordinate)
    const Eigen::Vector3d dtip = s * axis[i].cross(tip - origin[i]);
    const Eigen::Vector3d dxb = s * axis[i].cross(xb);
    double dxp = dxb.dot(fwd);
    if (i == 0) dxp += xb.dot(dfwd);  // the sagittal plane turns with the yaw
    // pitch = atan2(-zb, xp)
    const double dpitch = (xp * (-dxb.z()) - (-zb) * dxp) / den;
    jac.block<3, 1>(0, machine_axis[i]) = dtip;
    jac(3, machine_axis[i]) = dpitch;
  }
  return jac;
}

}  // namespace autodig::core

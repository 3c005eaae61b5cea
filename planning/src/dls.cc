#include "autodig/planning/dls.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "autodig/core/axes.h"

namespace autodig::planning {

core::JointArray JointsOf(const core::MachineState& s) {
  return {s.joint_rad[0], s.joint_rad[1], s.joint_rad[2], s.swing_rad};
}

double ScaleToLimits(const AxisLimits& limits, core::AxisArray* command) {
  double scale = 1.0;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const double v = (*command)[i];
    const double lim = v >= 0 ? limits.speed_pos[i] : limits.speed_neg[i];
    if (std::abs(v) > lim) scale = std::min(scale, lim / std::abs(v));
  }
  if (scale < 1.0)
    for (double& v : *command) v *= scale;
  return scale;
}

DlsController::DlsController(const core::Kinematics& kin, const hydraulics::Linkage& linkage,
                             AxisLimits limits, JointBounds bounds, DlsConfig cfg)
    : kin_(kin), linkage_(linkage), limits_(limits), bounds_(bounds), cfg_(cfg) {}

core::AxisArray DlsController::JointRates(const core::JointArray& q, const Eigen::Vector3d& target,
                                          std::optional<double> pitch_ref) const {
  const core::FkResult fk = kin_.Fk(q);
  const Eigen::Vector3d e = target - fk.tip;
  Eigen::Vector3d v = cfg_.position_gain_per_s * e;
  const double speed = v.norm();
  if (speed > cfg_.max_tip_speed_mps) v *= cfg_.max_tip_speed_mps / speed;
  const double w_pitch = (cfg_.hold_pitch && pitch_ref)
                             ? cfg_.pitch_gain_per_s * core::AngleDiff(*pitch_ref, fk.pitch)
                             : 0.0;
  const Eigen::Matrix4d jac = kin_.Jacobian(q);

  Eigen::Vector4d qd = Eigen::Vector4d::Zero();
  bool locked[4] = {false, false, false, false};
  // At most one pass per axis: lock the joints that the solution drives past a bound.
  for (int pass = 0; pass < 4; ++pass) {
    Eigen::Matrix<double, 3, 4> j = jac.topRows<3>();
    Eigen::Matrix<double, 1, 4> jp = jac.row(3);
    for (int i = 0; i < 4; ++i)
      if (locked[i]) j.col(i).setZero(), jp(i) = 0.0;
    const Eigen::Matrix3d a =
        j * j.transpose() + cfg_.damping * cfg_.damping * Eigen::Matrix3d::Identity();
    const Eigen::Matrix<double, 4, 3> jpinv = j.transpose() * a.inverse();
    qd = jpinv * v;
    if (w_pitch != 0.0 || (cfg_.hold_pitch && pitch_ref)) {
      // Secondary task in the null space of the position rows.
      const Eigen::Matrix4d n = Eigen::Matrix4d::Identity() - jpinv * j;
      const Eigen::Matrix<double, 1, 4> jn = jp * n;
      const double den = jn.squaredNorm() + cfg_.pitch_damping * cfg_.pitch_damping;
      if (den > 0) qd += jn.transpose() * ((w_pitch - jp.dot(qd)) / den);
    }
    bool changed = false;
    for (int i = 0; i < 4; ++i) {
      const double m = 1e-6;
      if (!locked[i] && ((q[i] <= bounds_.lower[i] + m && qd[i] < 0) ||
                         (q[i] >= bounds_.upper[i] - m && qd[i] > 0))) {
        locked[i] = true;
        changed = true;
      }
    }
    if (!changed) break;
  }
  return {qd[0], qd[1], qd[2], qd[3]};
}

core::Command DlsController::Step(const core::MachineState& state, const Eigen::Vector3d& target,
                                  std::optional<double> pitch_ref) const {
  core::Command cmd = core::Command::Zero(core::CommandMode::kVelocity);
  const core::JointArray q = JointsOf(state);
  if ((kin_.Tip(q) - target).norm() <= cfg_.stop_radius_m) return cmd;
  cmd.value = JointRatesToCommand(linkage_, q, JointRates(q, target, pitch_ref));
  for (double v : cmd.value)
    if (!std::isfinite(v)) return core::Command::Zero(core::CommandMode::kVelocity);
  ScaleToLimits(limits_, &cmd.value);
  if (cfg_.dead_zone == "off") return cmd;
  const bool compensate = cfg_.dead_zone == "compensate";

  core::AxisArray a;  // normalized by the limit of each command's direction
  double a_max = 0.0;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const double lim = cmd.value[i] >= 0 ? limits_.speed_pos[i] : limits_.speed_neg[i];
    a[i] = lim > 0 ? cmd.value[i] / lim : 0.0;
    a_max = std::max(a_max, std::abs(a[i]));
  }
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const double mag = std::abs(a[i]);
    if (mag == 0.0) continue;
    const bool pos = a[i] > 0;
    const double lim = pos ? limits_.speed_pos[i] : limits_.speed_neg[i];
    const double dz = pos ? limits_.dead_zone_pos[i] : limits_.dead_zone_neg[i];
    const double d = std::min(cfg_.dead_zone_margin * dz, 1.0);
    double out = mag;
    if (mag < cfg_.lift_floor * a_max)
      out = 0.0;
    else if (compensate)
      out = d + std::min(mag, 1.0) * (1.0 - d);
    else if (mag < d)
      out = d;
    cmd.value[i] = (pos ? 1.0 : -1.0) * out * lim;
  }
  return cmd;
}

}  // namespace autodig::planning

// The planning pieces that read the hydraulics model: joint ranges from the strokes, speed
// limits and velocity-mode dead zones, joint rates <-> cylinder-speed commands.
#include <algorithm>

#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/controller.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/ik.h"

namespace autodig::planning {

JointBounds BoundsFromLinkage(const hydraulics::Linkage& linkage, const IkConfig& cfg) {
  JointBounds b;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const auto axis = static_cast<core::Axis>(i);
    b.lower[i] = linkage.JointMin(axis) + cfg.joint_margin_rad;
    b.upper[i] = linkage.JointMax(axis) - cfg.joint_margin_rad;
  }
  const double swing = core::DegToRad(cfg.swing_limit_deg);
  b.lower[core::kSwing] = std::max(b.lower[core::kSwing], -swing);
  b.upper[core::kSwing] = std::min(b.upper[core::kSwing], swing);
  return b;
}

AxisLimits AxisLimitsFromParams(const hydraulics::MachineParams& params) {
  AxisLimits l;
  const core::AxisArray dz_pos =
      hydraulics::VelocityModeDeadZone(params.controller, params.hydraulics, true);
  const core::AxisArray dz_neg =
      hydraulics::VelocityModeDeadZone(params.controller, params.hydraulics, false);
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    l.speed_pos[i] = params.hydraulics.axis[i].positive.speed_limit;
    l.speed_neg[i] = params.hydraulics.axis[i].negative.speed_limit;
    l.dead_zone_pos[i] = dz_pos[i];
    l.dead_zone_neg[i] = dz_neg[i];
  }
  return l;
}

// Rate frame (encoder m/s, yaw rad/s) = kCommandToRate * command direction; the map is its own
// inverse (entries +-1).
core::AxisArray JointRatesToCommand(const hydraulics::Linkage& linkage, const core::JointArray& q,
                                    const core::AxisArray& qdot) {
  core::AxisArray cmd;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const auto axis = static_cast<core::Axis>(i);
    cmd[i] = hydraulics::kCommandToRate[i] * linkage.DlDq(axis, q[i]) * qdot[i];
  }
  return cmd;
}

core::AxisArray CommandToJointRates(const hydraulics::Linkage& linkage, const core::JointArray& q,
                                    const core::AxisArray& command) {
  core::AxisArray qdot;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const auto axis = static_cast<core::Axis>(i);
    const double dl = linkage.DlDq(axis, q[i]);
    qdot[i] = dl != 0.0 ? hydraulics::kCommandToRate[i] * command[i] / dl : 0.0;
  }
  return qdot;
}

}  // namespace autodig::planning

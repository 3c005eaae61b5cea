// Damped-least-squares tooth-tip controller: the kinematic baseline of the paper's Table II.
// Tip error -> tip velocity -> joint rates by DLS on the URDF Jacobian (position rows, pitch
// held softly) -> cylinder speeds through the linkage's dL/dq (bucket sign flipped, as the
// STM32 defines it) and the swing rate -> speed limits (whole vector scaled, direction kept)
// -> dead-zone lift -> core::Command in velocity mode.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "autodig/core/kinematics.h"
#include "autodig/core/state.h"
#include "autodig/planning/config.h"
#include "autodig/planning/ik.h"

namespace autodig::hydraulics {
class Linkage;
struct MachineParams;
}  // namespace autodig::hydraulics

namespace autodig::planning {

// Command-side limits per axis [boom, stick, bucket, swing], in core::Command's signs:
// speed limits [m/s, swing rad/s] for positive and negative commands (both > 0), and the
// velocity-mode dead zones in normalized action units (command / limit of its direction).
struct AxisLimits {
  core::AxisArray speed_pos{};
  core::AxisArray speed_neg{};
  core::AxisArray dead_zone_pos{};
  core::AxisArray dead_zone_neg{};
};
AxisLimits AxisLimitsFromParams(const hydraulics::MachineParams& params);

// Joint rates [rad/s] <-> command values (cylinder speeds m/s in command signs, swing rad/s).
core::AxisArray JointRatesToCommand(const hydraulics::Linkage& linkage, const core::JointArray& q,
                                    const core::AxisArray& qdot);
core::AxisArray CommandToJointRates(const hydraulics::Linkage& linkage, const core::JointArray& q,
                                    const core::AxisArray& command);

// Scales the whole vector so that every axis is within its direction's limit (returns the
// factor, <= 1).
double ScaleToLimits(const AxisLimits& limits, core::AxisArray* command);

class DlsController {
 public:
  // Keeps references: kinematics and linkage must outlive the controller. A joint at its bound
  // (stroke end, swing limit) is not driven further out; the others take over its share.
  DlsController(const core::Kinematics& kin, const hydraulics::Linkage& linkage, AxisLimits limits,
                JointBounds bounds, DlsConfig cfg = {});

  // One control period. `target` tooth tip in fk_root [m]; `pitch_ref` [rad] held in the
  // position task's null space when given and hold_pitch is set. Reads joint_rad and swing_rad
  // of the state. Returns a velocity-mode command. Does not allocate.
  core::Command Step(const core::MachineState& state, const Eigen::Vector3d& target,
                     std::optional<double> pitch_ref = std::nullopt) const;

  // Joint rates [rad/s] the DLS law asks for (before the linkage, limits and dead zones).
  core::AxisArray JointRates(const core::JointArray& q, const Eigen::Vector3d& target,
                             std::optional<double> pitch_ref) const;

  const DlsConfig& config() const { return cfg_; }
  const AxisLimits& limits() const { return limits_; }

 private:
  const core::Kinematics& kin_;
  const hydraulics::Linkage& linkage_;
  AxisLimits limits_;
  JointBounds bounds_;
  DlsConfig cfg_;
};

// Machine joint vector [boom, stick, bucket, yaw] of a state.
core::JointArray JointsOf(const core::MachineState& state);

}  // namespace autodig::planning

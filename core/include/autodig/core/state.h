// What the machine reports each control period, and what it is told to do.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "autodig/core/axes.h"

namespace autodig::core {

// How a Command's values are to be read.
enum class CommandMode : std::uint8_t {
  // Normalized joystick action in [-1, 1] per axis (ACT, Fixed Dig/Dump, teleoperation):
  // STM32 mode 1. The valves are driven directly, after the manual dead zone.
  kNormalized = 1,
  // Physical velocity references (RL Tracker, DLS): cylinder speeds in m/s for boom, stick and
  // bucket (positive lengthens boom and stick, shortens bucket, as the STM32 defines) and the
  // swing rate in rad/s (positive increases yaw). STM32 mode 2, run through its velocity loop.
  kVelocity = 2,
};

// One command for the next control period. Axis order [boom, stick, bucket, swing].
struct Command {
  CommandMode mode = CommandMode::kVelocity;
  AxisArray value{0.0, 0.0, 0.0, 0.0};
  // Sequence number shared by both schemas (the STM32's `command_seq`).
  std::uint32_t seq = 0;

  bool IsZero() const {
    for (double v : value)
      if (v != 0.0) return false;
    return true;
  }
  static Command Zero(CommandMode mode) { return Command{mode, {0, 0, 0, 0}, 0}; }
};

// The machine's lifecycle (ros2_control-style). What each state allows:
//  - kInactive: state is readable, commands are refused, actuators are not driven.
//  - kActive:   commands of the claimed mode move the machine.
//  - kSafeZero: every axis is held at zero motion until Activate() is called again;
//               entered on a watchdog timeout, a fault, a rejected command or on request.
enum class Lifecycle : std::uint8_t { kInactive = 0, kActive = 1, kSafeZero = 3 };

// Proprioceptive state as the STM32 reports it (or the simulator reports it on the STM32's
// terms). Machine root frame `fk_root`: X forward, Y left, Z up; SI units.
struct MachineState {
  // Machine clock at which the state was sampled [s].
  double stamp_s = 0.0;
  // Cylinder positions as the cable encoders read them [m] (boom 0.080–0.190, stick
  // 0.060–0.220, bucket 0.060–0.160), and their estimated rates [m/s].
  CylArray cyl_pos_m{0, 0, 0};
  CylArray cyl_vel_mps{0, 0, 0};
  // URDF joint angles of boom_joint, arm_joint and bucket_joint [rad].
  CylArray joint_rad{0, 0, 0};
  // Swing yaw (IMU) [rad], positive to the left (counter-clockwise seen from above), and rate.
  double swing_rad = 0.0;
  double swing_rate_radps = 0.0;
  // Central tooth tip in the root frame [m] and its velocity [m/s], from URDF kinematics.
  Eigen::Vector3d tip_pos_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_vel_mps = Eigen::Vector3d::Zero();
  // Bucket pitch: signed bucket-axis angle in the swing-rotated sagittal plane [rad],
  // atan2(-z_b, x_b') (see MACHINE-FACTS.md). 70 deg approach, 180 deg transport.
  double bucket_pitch_rad = 0.0;
  double bucket_pitch_rate_radps = 0.0;
  // Controller side.
  Lifecycle lifecycle = Lifecycle::kInactive;
  CommandMode mode = CommandMode::kVelocity;
  // Sequence number of the last command the controller accepted.
  std::uint32_t command_rx_seq = 0;
  bool command_timed_out = false;
  // Nonzero on a controller fault (estop, sensor failure, rejected command, ...).
  std::uint32_t fault_flags = 0;
};

}  // namespace autodig::core

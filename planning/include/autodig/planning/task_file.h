// Waypoint tasks as data (assets/tasks/*.yaml): used by the tracker's evaluation, the studies
// and the sim-to-real comparison (P01-P10).
//
//   description: "..."                 # optional
//   tasks:
//     - name: P01
//       mode: approach                 # approach | transport
//       initial_tip_m: [x, y, z]       # tooth tip at the start, fk_root [m]
//       initial_pitch_deg: 95.0        # bucket pitch at the start [deg]
//       initial_joints_rad: [boom, stick, bucket, yaw]   # optional
//       waypoints_m: [[x, y, z], ...]  # points[0] = path origin (see WaypointSet)
//       target_pitch_deg: 70.0         # optional, default per mode (70 / 180)
//       intermediate_tolerance_m: 0.40 # optional
//       endpoint_tolerance_m: 0.25     # optional
//
// Errors are core::ConfigError naming the file and the key ("p.yaml: key 'tasks[2].mode': ...").
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "autodig/core/kinematics.h"
#include "autodig/planning/waypoints.h"

namespace autodig::planning {

struct WaypointTask {
  std::string name;
  Eigen::Vector3d initial_tip = Eigen::Vector3d::Zero();  // [m]
  double initial_pitch = 0.0;                             // [rad]
  std::optional<core::JointArray> initial_joints;         // [rad], yaw last
  WaypointSet waypoints;  // mode, target pitch [rad], tolerances [m], points [m]
};

struct TaskFile {
  std::string description;
  std::vector<WaypointTask> tasks;

  // nullptr if absent.
  const WaypointTask* Find(const std::string& name) const;
};

// Validates: at least one task, unique nonempty names, a known mode, >= 2 finite waypoints,
// tolerances in (0, 5] m, pitches in [-180, 180] deg, 3 or 4 numbers where expected.
TaskFile LoadTaskFile(const std::string& path);
TaskFile ParseTaskFile(const std::string& yaml, const std::string& name = "<string>");
std::string TaskFileToYaml(const TaskFile& file);
// Atomic (core::WriteFileAtomic).
void SaveTaskFile(const TaskFile& file, const std::string& path);

}  // namespace autodig::planning

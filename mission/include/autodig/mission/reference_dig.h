// The scripted reference dig (what a competent operator does: penetrate, drag toward the machine
// while curling, curl to the carrying angle, lift) and the loaded carry to the truck, planned
// as tooth-tip poses in the bucket's vertical plane, turned into joint waypoints by the URDF IK
// (planning::IkSolver) and the linkage, and executed by a WaypointFollower in velocity mode.
// Pitch = the bucket x axis (pivot -> teeth) below the horizontal (core::MachineState):
// 90 deg teeth down, 180 deg teeth pointing back at the machine (carrying).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "autodig/hydraulics/linkage.h"
#include "autodig/mission/waypoint_follower.h"
#include "autodig/planning/ik.h"

namespace autodig::mission {

struct ReferenceDigConfig {
  double depth_m = 0.08;              // cutting depth of the teeth below the surface
  double drag_m = 0.30;               // drag length toward the machine
  double entry_offset_m = -0.10;      // entry radius minus the target's (about the swing axis)
  double entry_clearance_m = 0.04;    // teeth above the surface before penetrating
  double entry_pitch_deg = 65.0;      // pitch while penetrating
  double drag_end_pitch_deg = 100.0;  // pitch at the end of the drag (curling while dragging)
  double carry_pitch_deg = 165.0;     // pitch after the curl (largest retention)
  double curl_raise_m = 0.04;         // pivot raised during the curl
  double lift_m = 0.30;               // teeth raised after the curl
  double spacing_m = 0.02;            // waypoint spacing along the drag
  double curl_step_deg = 15.0;        // waypoint spacing along the curl
  double penetrate_speed_scale = 0.6;
  double drag_speed_scale = 1.0;
  // Largest pitch miss accepted where the curl range cannot give the planned pitch (near the
  // workspace edge) [deg]; the tip position is always required.
  double max_pitch_miss_deg = 20.0;
  // Where a pose is out of reach, the dig is moved radially (toward the swing axis or away from
  // it, nearest first) in these steps, up to this far [m].
  double max_pull_in_m = 0.30;
  double pull_in_step_m = 0.025;

  template <class A>
  void Serialize(A* a) {
    a->Visit("depth_m", &depth_m, 0.0, 0.3);
    a->Visit("drag_m", &drag_m, 0.0, 1.0);
    a->Visit("entry_offset_m", &entry_offset_m, -1.0, 1.0);
    a->Visit("entry_clearance_m", &entry_clearance_m, 0.0, 0.5);
    a->Visit("entry_pitch_deg", &entry_pitch_deg, 0.0, 200.0);
    a->Visit("drag_end_pitch_deg", &drag_end_pitch_deg, 0.0, 200.0);
    a->Visit("carry_pitch_deg", &carry_pitch_deg, 90.0, 220.0);
    a->Visit("curl_raise_m", &curl_raise_m, 0.0, 0.3);
    a->Visit("lift_m", &lift_m, 0.0, 1.0);
    a->Visit("spacing_m", &spacing_m, 0.005, 0.2);
    a->Visit("curl_step_deg", &curl_step_deg, 1.0, 90.0);
    a->Visit("penetrate_speed_scale", &penetrate_speed_scale, 0.05, 1.0);
    a->Visit("drag_speed_scale", &drag_speed_scale, 0.05, 1.0);
    a->Visit("max_pitch_miss_deg", &max_pitch_miss_deg, 0.0, 180.0);
    a->Visit("max_pull_in_m", &max_pull_in_m, 0.0, 1.0);
    a->Visit("pull_in_step_m", &pull_in_step_m, 0.0, 0.5);
  }
};

// Loaded carry: from wherever the dig ended to the bucket pivot at `dump_pivot_xyz` (machine
// frame), the pitch held at `carry_pitch_deg`, through `steps` IK waypoints interpolated in
// cylindrical coordinates about the swing axis (radius, height, yaw). The pitch is a soft
// objective (the curl range limits it when the stick is pulled in), and a pose out of reach is
// replaced by the nearest reachable one if it is within max_residual_m.
struct CarryConfig {
  std::array<double, 3> dump_pivot_xyz{-0.21, -0.90, -0.05};
  double carry_pitch_deg = 180.0;
  int steps = 6;
  double speed_scale = 1.0;
  double max_residual_m = 0.10;

  template <class A>
  void Serialize(A* a) {
    a->Visit("dump_pivot_xyz", &dump_pivot_xyz, -5.0, 5.0);
    a->Visit("carry_pitch_deg", &carry_pitch_deg, 90.0, 220.0);
    a->Visit("steps", &steps, 1, 100);
    a->Visit("speed_scale", &speed_scale, 0.05, 1.0);
    a->Visit("max_residual_m", &max_residual_m, 0.0, 1.0);
  }
};

// Tooth-tip pose targets in the machine frame and the joint solution found for each.
struct PlannedPose {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  double pitch = 0;       // rad
  core::JointArray q{};   // IK solution (machine order, swing as yaw)
  double residual_m = 0;  // IK position residual [m]
  double pitch_miss = 0;  // IK pitch residual [rad]
  std::string label;
};

struct PlannedPath {
  std::vector<PlannedPose> poses;
  std::vector<JointWaypoint> waypoints;  // one per pose, strokes from the linkage
  bool ok = false;
  std::string error;       // first pose that IK could not reach, and by how much
  double pulled_in_m = 0;  // reference dig: radial move toward the swing axis (< 0: away) [m]
  double drag_m = 0;       // reference dig: the drag it plans (shortened in a deep hole) [m]
};

// Converts IK poses to follower waypoints (labels and speed scales copied).
JointWaypoint WaypointFromJoints(const hydraulics::Linkage& linkage, const core::JointArray& q,
                                 double speed_scale, const std::string& label);

// Reference dig entering at the catalog target (x, y) with the surface at `surface_z` (m),
// starting from joints `start` (the pre-dig pose). Where no radial move makes every pose
// reachable (a deep hole near the machine: the full drag ends where the stick cannot curl the
// bucket to its carry pitch), the drag is shortened to 2/3, then 1/3 of its length.
PlannedPath PlanReferenceDig(const ReferenceDigConfig& config, const planning::IkSolver& ik,
                             const hydraulics::Linkage& linkage, const Eigen::Vector2d& target_xy,
                             double surface_z, const core::JointArray& start);

// Carry from joints `start` to the dump pose.
PlannedPath PlanCarry(const CarryConfig& config, const planning::IkSolver& ik,
                      const hydraulics::Linkage& linkage, const core::JointArray& start);

// The pre-dig pose of a target (planning::PreDigGoal with the shipped planner config): joints
// of the executed goal. `ok` false with the planner's reason when rejected.
struct PreDigPose {
  core::JointArray q{};
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  bool ok = false;
  std::string reason;
};
PreDigPose PlanPreDigPose(const Eigen::Vector3d& target, const planning::IkSolver& ik);

}  // namespace autodig::mission

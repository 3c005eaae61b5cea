// Three-point bucket-tip references for the RL Tracker (and the DLS baseline): approach
// (current tip -> pre-dig goal) and loaded transport (current tip -> unloading location).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "autodig/planning/config.h"

namespace autodig::planning {

enum class TaskMode { kApproach = 0, kTransport = 1 };
// "approach" / "transport" (task files, JSON, the tracker's one-hot order).
std::string_view TaskModeName(TaskMode mode);
// Throws std::invalid_argument for anything else.
TaskMode ParseTaskMode(std::string_view name);

// A reference path as the tracker sees it. points[0] is the path origin (the tip where the
// motion starts; it counts as reached at the start), points.back() the goal. Arrival uses
// intermediate_tolerance_m for points[1 .. n-2] and endpoint_tolerance_m for points.back().
// Machine root frame fk_root [m].
struct WaypointSet {
  std::vector<Eigen::Vector3d> points;
  // Target bucket pitch [rad] (70 deg approach, 180 deg transport; core::MachineState's sign).
  double target_pitch = 0.0;
  TaskMode mode = TaskMode::kApproach;
  double intermediate_tolerance_m = 0.40;
  double endpoint_tolerance_m = 0.25;

  double ToleranceFor(std::size_t index) const {
    return index + 1 == points.size() ? endpoint_tolerance_m : intermediate_tolerance_m;
  }
};

// Cylindrical coordinates about the swing axis (axis_xy = swing axis position in X/Y [m]):
// radius [m], azimuth [rad] in (-pi, pi] (0 = +X, positive to the left), height z [m].
struct Cylindrical {
  double radius = 0.0;
  double azimuth = 0.0;
  double z = 0.0;
};
Cylindrical ToCylindrical(const Eigen::Vector3d& p, const Eigen::Vector2d& axis_xy);
Eigen::Vector3d FromCylindrical(const Cylindrical& c, const Eigen::Vector2d& axis_xy);

// The paper's midpoint: mean radius and mean height of the endpoints about the swing axis, at
// the azimuth that bisects the shortest angular displacement from a to b (correct across the
// +-180 deg seam; an exact half-turn is bisected in the positive direction).
Eigen::Vector3d SwingMidpoint(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector2d& axis_xy);

// {start, midpoint, goal}, approach pitch and tolerances from `cfg`.
WaypointSet ApproachWaypoints(const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                              const Eigen::Vector2d& axis_xy, const WaypointConfig& cfg);
// {start, midpoint raised to at least the goal's height, goal}, transport pitch.
WaypointSet TransportWaypoints(const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                               const Eigen::Vector2d& axis_xy, const WaypointConfig& cfg);

}  // namespace autodig::planning

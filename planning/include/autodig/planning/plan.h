// Target -> pre-dig goal -> approach waypoints, and tip -> unloading waypoints: what the mission
// scheduler and `autodig plan` call.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "autodig/planning/config.h"
#include "autodig/planning/ik.h"
#include "autodig/planning/waypoints.h"

namespace autodig::planning {

// A goal after the offset, the execution filters and the reachability check.
struct GoalResult {
  // Target as selected (g) and the goal after the approach offset, before any filter [m].
  Eigen::Vector3d raw_target = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset_goal = Eigen::Vector3d::Zero();
  // Goal that is executed (after the filters and any clipping) [m].
  Eigen::Vector3d executed_target = Eigen::Vector3d::Zero();
  // Filters that changed the goal, in the order applied: "pool_margin_x", "pool_margin_y",
  // "min_x", "max_z", "clipped to the nearest reachable point at distance 0.034 m".
  std::vector<std::string> filters_applied;
  // IK at the executed target (target pitch of the task mode as a soft objective).
  IkResult ik;
  // False when the goal was rejected; `reason` says why.
  bool ok = false;
  std::string reason;
};

// Offset only (no filters): "offline" = radial_offset_m outward about the swing axis and
// vertical_offset_m up; "physical" = X/Y kept, physical_z_offset_m added.
Eigen::Vector3d ApplyApproachOffset(const Eigen::Vector3d& target, const Eigen::Vector2d& axis_xy,
                                    const PreDigConfig& cfg);

// Pool-edge margin, X >= min_x_m, Z <= max_z_m (when apply_execution_filters); appends the
// names of the filters that changed `p`.
Eigen::Vector3d ApplyExecutionFilters(const Eigen::Vector3d& p, const PreDigConfig& cfg,
                                      std::vector<std::string>* applied);

// Reachability at `goal` with `pitch` as a soft objective; clips to the nearest reachable tip
// position within max_clip_distance_m (if clip_to_reachable) or rejects with a reason.
void CheckReachable(const IkSolver& ik, double pitch, const std::optional<core::JointArray>& seed,
                    const PreDigConfig& cfg, GoalResult* goal);

// The whole pre-dig goal from a selected target g.
GoalResult PreDigGoal(const Eigen::Vector3d& target, const IkSolver& ik, const PlannerConfig& cfg,
                      const std::optional<core::JointArray>& seed = std::nullopt);

struct Plan {
  GoalResult goal;
  WaypointSet waypoints;  // empty when !goal.ok
  // Per waypoint: reachable position (IK residual within tolerance) and residual [m].
  std::vector<bool> waypoint_reachable;
  std::vector<double> waypoint_residual_m;
  bool ok = false;
};

// Pre-dig goal from `target` and the approach reference from `start_tip` to it.
Plan PlanFromTarget(const Eigen::Vector3d& target, const Eigen::Vector3d& start_tip,
                    const IkSolver& ik, const PlannerConfig& cfg,
                    const std::optional<core::JointArray>& seed = std::nullopt);
// Loaded transport from `start_tip` to the unloading location (no pool filters; clipped to
// reach like a goal, but by at most unload_radius_m).
Plan PlanTransport(const Eigen::Vector3d& start_tip, const IkSolver& ik, const PlannerConfig& cfg,
                   const std::optional<core::JointArray>& seed = std::nullopt);

// JSON for `autodig plan --json`: raw and executed target, filters, waypoints, target pitch
// (rad and deg), tolerances, reachability. One object, trailing newline.
std::string PlanToJson(const Plan& plan);

}  // namespace autodig::planning

#include "autodig/planning/waypoints.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "autodig/core/axes.h"

namespace autodig::planning {

std::string_view TaskModeName(TaskMode mode) {
  return mode == TaskMode::kTransport ? "transport" : "approach";
}

TaskMode ParseTaskMode(std::string_view name) {
  if (name == "approach") return TaskMode::kApproach;
  if (name == "transport") return TaskMode::kTransport;
  throw std::invalid_argument("unknown task mode '" + std::string(name) +
                              "' (expected approach or transport)");
}

Cylindrical ToCylindrical(const Eigen::Vector3d& p, const Eigen::Vector2d& axis_xy) {
  const Eigen::Vector2d d = p.head<2>() - axis_xy;
  return {d.norm(), std::atan2(d.y(), d.x()), p.z()};
}

Eigen::Vector3d FromCylindrical(const Cylindrical& c, const Eigen::Vector2d& axis_xy) {
  return {axis_xy.x() + c.radius * std::cos(c.azimuth),
          axis_xy.y() + c.radius * std::sin(c.azimuth), c.z};
}

Eigen::Vector3d SwingMidpoint(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector2d& axis_xy) {
  const Cylindrical ca = ToCylindrical(a, axis_xy), cb = ToCylindrical(b, axis_xy);
  // AngleDiff is in (-pi, pi]: the shortest displacement, +pi for an exact half turn.
  const double dtheta = core::AngleDiff(cb.azimuth, ca.azimuth);
  Cylindrical m;
  m.radius = 0.5 * (ca.radius + cb.radius);
  m.z = 0.5 * (ca.z + cb.z);
  m.azimuth = core::WrapAngle(ca.azimuth + 0.5 * dtheta);
  return FromCylindrical(m, axis_xy);
}

namespace {
WaypointSet ThreePoint(const Eigen::Vector3d& start, const Eigen::Vector3d& mid,
                       const Eigen::Vector3d& goal, TaskMode mode, double pitch_deg,
                       const WaypointConfig& cfg) {
  WaypointSet w;
  w.points = {start, mid, goal};
  w.mode = mode;
  w.target_pitch = core::DegToRad(pitch_deg);
  w.intermediate_tolerance_m = cfg.intermediate_tolerance_m;
  w.endpoint_tolerance_m = cfg.endpoint_tolerance_m;
  return w;
}
}  // namespace

WaypointSet ApproachWaypoints(const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                              const Eigen::Vector2d& axis_xy, const WaypointConfig& cfg) {
  return ThreePoint(start, SwingMidpoint(start, goal, axis_xy), goal, TaskMode::kApproach,
                    cfg.approach_pitch_deg, cfg);
}

WaypointSet TransportWaypoints(const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                               const Eigen::Vector2d& axis_xy, const WaypointConfig& cfg) {
  Eigen::Vector3d mid = SwingMidpoint(start, goal, axis_xy);
  // Carry loaded material over the pool edge and the truck: never below the target height.
  mid.z() = std::max(mid.z(), goal.z());
  return ThreePoint(start, mid, goal, TaskMode::kTransport, cfg.transport_pitch_deg, cfg);
}

}  // namespace autodig::planning

// A coordinated joint-space mover in velocity mode, as an operator moving several levers at
// once: through a list of waypoints in cylinder-stroke space (boom, stick, bucket strokes [m],
// swing yaw [rad]) on straight lines, the slowest axis of each segment at its speed cap and the
// others in proportion, so that all axes arrive together. Position feedback every control
// period; only the last waypoint is approached with braking and a tight tolerance.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "autodig/core/machine.h"
#include "autodig/planning/dls.h"

namespace autodig::mission {

struct JointWaypoint {
  core::AxisArray pos{};     // encoder strokes [m] of boom, stick, bucket; swing yaw [rad]
  double speed_scale = 1.0;  // fraction of the speed caps on the segment that ends here
  double hold_s = 0.0;       // zero hold on arrival [s]
  std::string label;         // for reports ("penetrate", "drag", ...)
};

struct FollowerConfig {
  // Speed caps per axis in the rate frame: cylinder [m/s], swing [rad/s]. Below the paper's
  // speed limits (35.1/18.5, 44.4/35.7, 34.2/41.9 mm/s), as an operator keeps some margin.
  core::AxisArray max_speed{0.018, 0.030, 0.030, 0.25};
  // Lowest speed commanded while braking onto the last waypoint (keeps the velocity loop out of
  // the valve dead zone) [m/s, rad/s].
  core::AxisArray min_speed{0.005, 0.005, 0.005, 0.04};
  // Braking: the speed of the leading axis is at most its error / braking_time [s].
  double braking_time_s = 0.25;
  // An intermediate waypoint is passed when every axis is within these [m, rad] ...
  double pass_tolerance_m = 0.004;
  double pass_tolerance_rad = 0.02;
  // ... the last one is reached within these.
  double final_tolerance_m = 0.0015;
  double final_tolerance_rad = 0.008;
  // Per-waypoint timeout [s] (a stalled axis gives up the waypoint and moves on).
  double timeout_s = 15.0;
  // With the machine's axis limits given: velocity-mode dead-zone compensation, as the DLS
  // baseline's "compensate" (a -> sign(a) (D + |a| (1 - D)), D = margin x dead zone), so that
  // an axis with a small share of the motion still moves in proportion.
  double dead_zone_margin = 1.1;

  template <class A>
  void Serialize(A* a) {
    a->Visit("max_speed", &max_speed, 1e-4, 2.0);
    a->Visit("min_speed", &min_speed, 0.0, 2.0);
    a->Visit("braking_time_s", &braking_time_s, 0.0, 10.0);
    a->Visit("pass_tolerance_m", &pass_tolerance_m, 1e-5, 0.1);
    a->Visit("pass_tolerance_rad", &pass_tolerance_rad, 1e-5, 1.0);
    a->Visit("final_tolerance_m", &final_tolerance_m, 1e-5, 0.1);
    a->Visit("final_tolerance_rad", &final_tolerance_rad, 1e-5, 1.0);
    a->Visit("timeout_s", &timeout_s, 0.1, 600.0);
    a->Visit("dead_zone_margin", &dead_zone_margin, 0.0, 3.0);
  }
};

class WaypointFollower {
 public:
  // `limits` (planning::AxisLimitsFromParams of the machine): speed caps are kept within them
  // and the velocity-mode dead zones are compensated; without, commands are the raw rates.
  WaypointFollower(std::vector<JointWaypoint> waypoints, FollowerConfig config = {},
                   std::optional<planning::AxisLimits> limits = std::nullopt);
  void Start();
  // One control period: state in, velocity command out (cylinder speeds in command signs:
  // positive lengthens boom and stick, shortens the bucket; swing rad/s). Zero when done().
  core::Command Step(const core::MachineState& state);
  bool done() const { return index_ >= int(waypoints_.size()); }
  int index() const { return index_; }
  int timeouts() const { return timeouts_; }
  const std::vector<JointWaypoint>& waypoints() const { return waypoints_; }

 private:
  std::vector<JointWaypoint> waypoints_;
  FollowerConfig cfg_;
  std::optional<planning::AxisLimits> limits_;
  int index_ = 0;
  bool started_ = false, holding_ = false;
  double t0_ = 0, hold_t0_ = 0;
  int timeouts_ = 0;
};

struct FollowRun {
  bool ok = false;
  std::string error;
  int cycles = 0;
  double duration_s = 0;
  int timeouts = 0;
};
// Claims velocity mode, then Read -> Step -> Write -> Cycle until done (or `max_cycles`).
FollowRun RunFollower(core::Machine* machine, WaypointFollower* follower, int max_cycles = 40000);

}  // namespace autodig::mission

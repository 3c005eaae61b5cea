#include "autodig/mission/waypoint_follower.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "autodig/hydraulics/actuator.h"
#include "autodig/mission/control_loop.h"

namespace autodig::mission {
namespace {
core::AxisArray Position(const core::MachineState& s) {
  return {s.cyl_pos_m[0], s.cyl_pos_m[1], s.cyl_pos_m[2], s.swing_rad};
}
}  // namespace

WaypointFollower::WaypointFollower(std::vector<JointWaypoint> waypoints, FollowerConfig config,
                                   std::optional<planning::AxisLimits> limits)
    : waypoints_(std::move(waypoints)), cfg_(config), limits_(limits) {
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    if (!(cfg_.max_speed[a] > 0))
      throw std::invalid_argument("mission: follower max_speed must be > 0 on every axis");
    if (limits_) {
      const double lim = std::min(limits_->speed_pos[a], limits_->speed_neg[a]);
      cfg_.max_speed[a] = std::min(cfg_.max_speed[a], lim);
    }
  }
}

void WaypointFollower::Start() {
  index_ = 0;
  started_ = holding_ = false;
  timeouts_ = 0;
}

core::Command WaypointFollower::Step(const core::MachineState& s) {
  core::Command cmd = core::Command::Zero(core::CommandMode::kVelocity);
  while (!done()) {
    const JointWaypoint& w = waypoints_[index_];
    const bool last = index_ + 1 == int(waypoints_.size());
    if (!started_) {
      started_ = true;
      holding_ = false;
      t0_ = s.stamp_s;
    }
    if (holding_) {
      if (s.stamp_s - hold_t0_ + 1e-9 < w.hold_s) return cmd;
      ++index_;
      started_ = false;
      continue;
    }
    const core::AxisArray p = Position(s);
    core::AxisArray e;
    bool within = true;
    double lead_time = 0;  // time the slowest axis needs at its cap [s]
    const double scale = std::clamp(w.speed_scale, 1e-3, 1.0);
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      e[a] = w.pos[a] - p[a];
      const bool rot = a == core::kSwing;
      const double tol = last || w.hold_s > 0
                             ? (rot ? cfg_.final_tolerance_rad : cfg_.final_tolerance_m)
                             : (rot ? cfg_.pass_tolerance_rad : cfg_.pass_tolerance_m);
      if (std::abs(e[a]) > tol) within = false;
      lead_time = std::max(lead_time, std::abs(e[a]) / (scale * cfg_.max_speed[a]));
    }
    const bool timed_out = s.stamp_s - t0_ + 1e-9 >= cfg_.timeout_s;
    if (within || timed_out) {
      if (timed_out && !within) ++timeouts_;
      holding_ = true;
      hold_t0_ = s.stamp_s;
      continue;
    }
    // Braking onto a stop: the leading axis slows to error / braking_time (not below min).
    double k = 1.0;
    if ((last || w.hold_s > 0) && cfg_.braking_time_s > 0 && lead_time > 0) {
      // Leading-axis speed ratio that braking allows.
      double ratio = 1.0;
      for (std::size_t a = 0; a < core::kNumAxes; ++a) {
        const double v = std::abs(e[a]) / lead_time;  // this axis' share at full speed
        if (v <= 0) continue;
        const double allowed = std::max(std::abs(e[a]) / cfg_.braking_time_s, cfg_.min_speed[a]);
        ratio = std::min(ratio, std::max(allowed / v, 0.0));
      }
      k = std::min(1.0, ratio);
      // Never brake an axis below its minimum speed while it is outside its tolerance.
    }
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      double v = lead_time > 0 ? k * e[a] / lead_time : 0.0;
      const bool rot = a == core::kSwing;
      const double tol = last || w.hold_s > 0
                             ? (rot ? cfg_.final_tolerance_rad : cfg_.final_tolerance_m)
                             : (rot ? cfg_.pass_tolerance_rad : cfg_.pass_tolerance_m);
      if (std::abs(e[a]) > tol && std::abs(v) < cfg_.min_speed[a] && (last || w.hold_s > 0))
        v = std::copysign(cfg_.min_speed[a], e[a]);
      if (std::abs(e[a]) <= tol && (last || w.hold_s > 0)) v = 0;
      // Command signs: the bucket command shortens its cylinder.
      double c = hydraulics::kCommandToRate[a] * v;
      if (limits_ && c != 0.0) {
        const bool pos = c > 0;
        const double lim = pos ? limits_->speed_pos[a] : limits_->speed_neg[a];
        const double dz = pos ? limits_->dead_zone_pos[a] : limits_->dead_zone_neg[a];
        const double d = std::min(cfg_.dead_zone_margin * dz, 1.0);
        const double mag = std::min(std::abs(c) / lim, 1.0);
        c = (pos ? 1.0 : -1.0) * (d + mag * (1.0 - d)) * lim;
      }
      cmd.value[a] = c;
    }
    return cmd;
  }
  return cmd;
}

FollowRun RunFollower(core::Machine* machine, WaypointFollower* follower, int max_cycles) {
  const LoopRun r = RunControlLoop(machine, core::CommandMode::kVelocity, follower, max_cycles,
                                   "cycle cap reached before the last waypoint");
  return FollowRun{r.ok, r.error, r.cycles, r.duration_s, follower->timeouts()};
}

}  // namespace autodig::mission

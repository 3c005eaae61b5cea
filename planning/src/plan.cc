#include "autodig/planning/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "autodig/core/axes.h"

namespace autodig::planning {
namespace {

std::string Fmt(const char* fmt, double a, double b = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

Eigen::Vector2d AxisXy(const IkSolver& ik) { return ik.kinematics().swing_axis().head<2>(); }

}  // namespace

Eigen::Vector3d ApplyApproachOffset(const Eigen::Vector3d& target, const Eigen::Vector2d& axis_xy,
                                    const PreDigConfig& cfg) {
  Eigen::Vector3d p = target;
  if (cfg.mode == "physical") {
    p.z() += cfg.physical_z_offset_m;
    return p;
  }
  Eigen::Vector2d radial = target.head<2>() - axis_xy;
  const double r = radial.norm();
  // A target on the swing axis has no outward direction: use the machine's forward axis.
  radial = r > 1e-9 ? Eigen::Vector2d(radial / r) : Eigen::Vector2d(1.0, 0.0);
  p.head<2>() += cfg.radial_offset_m * radial;
  p.z() += cfg.vertical_offset_m;
  return p;
}

Eigen::Vector3d ApplyExecutionFilters(const Eigen::Vector3d& p_in, const PreDigConfig& cfg,
                                      std::vector<std::string>* applied) {
  Eigen::Vector3d p = p_in;
  if (!cfg.apply_execution_filters) return p;
  auto clamp = [&](double* v, double lo, double hi, const char* name) {
    // An empty interval (margin wider than the pool) collapses to its center.
    const double c = lo <= hi ? std::clamp(*v, lo, hi) : 0.5 * (lo + hi);
    if (c != *v) {
      *v = c;
      if (applied) applied->push_back(name);
    }
  };
  const double m = cfg.pool_margin_m;
  clamp(&p.x(), cfg.pool_x_m[0] + m, cfg.pool_x_m[1] - m, "pool_margin_x");
  clamp(&p.y(), cfg.pool_y_m[0] + m, cfg.pool_y_m[1] - m, "pool_margin_y");
  clamp(&p.x(), cfg.min_x_m, core::kInf, "min_x");
  clamp(&p.z(), -core::kInf, cfg.max_z_m, "max_z");
  return p;
}

void CheckReachable(const IkSolver& ik, double pitch, const std::optional<core::JointArray>& seed,
                    const PreDigConfig& cfg, GoalResult* goal) {
  goal->ik = ik.Solve(goal->executed_target, pitch, seed, /*require_pitch=*/false);
  if (goal->ik.position_reachable) {
    goal->ok = true;
    return;
  }
  const double d = goal->ik.position_residual_m;
  if (cfg.clip_to_reachable && d <= cfg.max_clip_distance_m) {
    goal->executed_target = goal->ik.tip;
    goal->filters_applied.push_back(
        Fmt("clipped to the nearest reachable point at distance %.3f m", d));
    goal->ik = ik.Solve(goal->executed_target, pitch, goal->ik.q, false);
    goal->ok = goal->ik.position_reachable;
    if (!goal->ok) goal->reason = "clipped goal is not reachable: " + goal->ik.reason;
    return;
  }
  goal->ok = false;
  goal->reason = goal->ik.reason;
  if (cfg.clip_to_reachable)
    goal->reason += Fmt("; farther than max_clip_distance_m = %.3f m", cfg.max_clip_distance_m);
  else
    goal->reason += "; clip_to_reachable is off";
}

GoalResult PreDigGoal(const Eigen::Vector3d& target, const IkSolver& ik, const PlannerConfig& cfg,
                      const std::optional<core::JointArray>& seed) {
  GoalResult g;
  g.raw_target = target;
  if (!target.allFinite()) {
    g.reason = "target is not finite";
    return g;
  }
  g.offset_goal = ApplyApproachOffset(target, AxisXy(ik), cfg.pre_dig);
  g.executed_target = ApplyExecutionFilters(g.offset_goal, cfg.pre_dig, &g.filters_applied);
  CheckReachable(ik, core::DegToRad(cfg.waypoints.approach_pitch_deg), seed, cfg.pre_dig, &g);
  return g;
}

namespace {
void CheckWaypoints(const IkSolver& ik, const std::optional<core::JointArray>& seed, Plan* plan) {
  WaypointSet& w = plan->waypoints;
  std::optional<core::JointArray> warm = seed;
  for (std::size_t i = 0; i < w.points.size(); ++i) {
    IkResult r = ik.Solve(w.points[i], w.target_pitch, warm, false);
    // An unreachable intermediate point moves to the nearest reachable one: the tracker only
    // has to pass within the intermediate tolerance of it.
    if (!r.position_reachable && i > 0 && i + 1 < w.points.size()) w.points[i] = r.tip;
    plan->waypoint_reachable.push_back(r.position_reachable);
    plan->waypoint_residual_m.push_back(r.position_residual_m);
    warm = r.q;
  }
}
}  // namespace

Plan PlanFromTarget(const Eigen::Vector3d& target, const Eigen::Vector3d& start_tip,
                    const IkSolver& ik, const PlannerConfig& cfg,
                    const std::optional<core::JointArray>& seed) {
  Plan plan;
  plan.goal = PreDigGoal(target, ik, cfg, seed);
  if (!plan.goal.ok) return plan;
  plan.waypoints =
      ApproachWaypoints(start_tip, plan.goal.executed_target, AxisXy(ik), cfg.waypoints);
  CheckWaypoints(ik, seed, &plan);
  plan.ok = true;
  return plan;
}

Plan PlanTransport(const Eigen::Vector3d& start_tip, const IkSolver& ik, const PlannerConfig& cfg,
                   const std::optional<core::JointArray>& seed) {
  Plan plan;
  GoalResult& g = plan.goal;
  const auto& u = cfg.waypoints.unload_xyz_m;
  g.raw_target = g.offset_goal = g.executed_target = Eigen::Vector3d(u[0], u[1], u[2]);
  // The dump still has to land in the unloading radius.
  PreDigConfig clip = cfg.pre_dig;
  clip.max_clip_distance_m = std::min(clip.max_clip_distance_m, cfg.waypoints.unload_radius_m);
  CheckReachable(ik, core::DegToRad(cfg.waypoints.transport_pitch_deg), seed, clip, &g);
  if (!g.ok) return plan;
  plan.waypoints = TransportWaypoints(start_tip, g.executed_target, AxisXy(ik), cfg.waypoints);
  CheckWaypoints(ik, seed, &plan);
  plan.ok = true;
  return plan;
}

namespace {
std::string Vec(const Eigen::Vector3d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%.6f, %.6f, %.6f]", v.x(), v.y(), v.z());
  return buf;
}
std::string Str(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
      continue;
    }
    out += c;
  }
  return out + "\"";
}
std::string Num(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}
}  // namespace

std::string PlanToJson(const Plan& plan) {
  const GoalResult& g = plan.goal;
  std::string j = "{\n";
  j += "  \"ok\": " + std::string(plan.ok ? "true" : "false") + ",\n";
  j += "  \"reason\": " + Str(g.reason) + ",\n";
  j += "  \"raw_target\": " + Vec(g.raw_target) + ",\n";
  j += "  \"offset_goal\": " + Vec(g.offset_goal) + ",\n";
  j += "  \"executed_target\": " + Vec(g.executed_target) + ",\n";
  j += "  \"filters_applied\": [";
  for (std::size_t i = 0; i < g.filters_applied.size(); ++i)
    j += (i ? ", " : "") + Str(g.filters_applied[i]);
  j += "],\n";
  j += "  \"reachability\": {\"reachable\": " +
       std::string(g.ik.position_reachable ? "true" : "false") +
       ", \"position_residual_m\": " + Num(g.ik.position_residual_m) +
       ", \"pitch_residual_deg\": " + Num(core::RadToDeg(g.ik.pitch_residual_rad)) +
       ", \"joints_rad\": [" + Num(g.ik.q[0]) + ", " + Num(g.ik.q[1]) + ", " + Num(g.ik.q[2]) +
       ", " + Num(g.ik.q[3]) + "]},\n";
  const WaypointSet& w = plan.waypoints;
  j += "  \"mode\": " + Str(std::string(TaskModeName(w.mode))) + ",\n";
  j += "  \"target_pitch_rad\": " + Num(w.target_pitch) + ",\n";
  j += "  \"target_pitch_deg\": " + Num(core::RadToDeg(w.target_pitch)) + ",\n";
  j += "  \"intermediate_tolerance_m\": " + Num(w.intermediate_tolerance_m) + ",\n";
  j += "  \"endpoint_tolerance_m\": " + Num(w.endpoint_tolerance_m) + ",\n";
  j += "  \"waypoints\": [";
  for (std::size_t i = 0; i < w.points.size(); ++i) {
    j += std::string(i ? ", " : "") + "{\"xyz\": " + Vec(w.points[i]);
    if (i < plan.waypoint_reachable.size())
      j += ", \"reachable\": " + std::string(plan.waypoint_reachable[i] ? "true" : "false") +
           ", \"residual_m\": " + Num(plan.waypoint_residual_m[i]);
    j += "}";
  }
  j += "]\n}\n";
  return j;
}

}  // namespace autodig::planning

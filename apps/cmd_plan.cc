// autodig plan: a selected dig target -> pre-dig goal (approach offset, execution filters,
// reachability) -> the three-point approach waypoints, or the loaded-transport waypoints from
// the current tip to the unloading location. Human-readable by default, --json for machines.
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "autodig/core/axes.h"
#include "autodig/core/files.h"
#include "autodig/core/kinematics.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/planning/config.h"
#include "autodig/planning/ik.h"
#include "autodig/planning/plan.h"
#include "cli.h"

namespace autodig::apps {
namespace {

// Parses the values of a multi-value flag as finite numbers, naming the flag on error.
std::vector<double> Numbers(const Args& args, const std::string& name) {
  std::vector<double> out;
  for (const std::string& v : args.GetAll(name)) {
    double x = 0;
    std::size_t used = 0;
    try {
      x = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != v.size() || !std::isfinite(x))
      throw std::invalid_argument("--" + name + ": expected a finite number, got '" + v + "'");
    out.push_back(x);
  }
  return out;
}

Eigen::Vector3d Vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

// Default start: a parked pose facing forward, tooth tip at about (0.86, 0, -0.56) m, i.e.
// 0.14 m above the level soil surface (-0.70 m). (The middle of the joint ranges would put the
// tip in the soil.)
constexpr core::JointArray kParkedJoints{0.70, 1.60, 3.10, 0.0};

void PrintPoint(const char* label, const Eigen::Vector3d& p) {
  std::printf("  %-18s (%7.3f, %7.3f, %7.3f) m\n", label, p.x(), p.y(), p.z());
}

void PrintHuman(const planning::Plan& plan, bool transport, const Eigen::Vector3d& start_tip,
                const std::string& start_source) {
  const planning::GoalResult& g = plan.goal;
  std::printf("%s plan: %s\n", transport ? "transport" : "approach", plan.ok ? "ok" : "REJECTED");
  PrintPoint("start tip", start_tip);
  std::printf("  %-18s %s\n", "", start_source.c_str());
  PrintPoint(transport ? "unloading location" : "raw target", g.raw_target);
  if (!transport) PrintPoint("after offset", g.offset_goal);
  PrintPoint("executed target", g.executed_target);
  if (g.filters_applied.empty()) {
    std::printf("  %-18s none\n", "filters applied");
  } else {
    for (std::size_t i = 0; i < g.filters_applied.size(); ++i)
      std::printf("  %-18s %s\n", i == 0 ? "filters applied" : "", g.filters_applied[i].c_str());
  }
  if (!plan.ok) {
    std::printf("  %-18s %s\n", "reason", g.reason.c_str());
    return;
  }
  std::printf(
      "  %-18s residual %.4f m, joints [%.3f, %.3f, %.3f, %.3f] rad, pitch residual %.1f deg\n",
      "reachability", g.ik.position_residual_m, g.ik.q[0], g.ik.q[1], g.ik.q[2], g.ik.q[3],
      core::RadToDeg(g.ik.pitch_residual_rad));
  const planning::WaypointSet& w = plan.waypoints;
  std::printf(
      "  %-18s %s, target pitch %.1f deg, tolerances %.2f m (intermediate) / %.2f m (end)\n",
      "waypoints", std::string(planning::TaskModeName(w.mode)).c_str(),
      core::RadToDeg(w.target_pitch), w.intermediate_tolerance_m, w.endpoint_tolerance_m);
  for (std::size_t i = 0; i < w.points.size(); ++i) {
    const char* role = i == 0 ? "start" : i + 1 == w.points.size() ? "goal" : "midpoint";
    const bool reach = i < plan.waypoint_reachable.size() && plan.waypoint_reachable[i];
    const double res = i < plan.waypoint_residual_m.size() ? plan.waypoint_residual_m[i] : NAN;
    std::printf("    %zu %-9s (%7.3f, %7.3f, %7.3f) m  %s (IK residual %.4f m)\n", i, role,
                w.points[i].x(), w.points[i].y(), w.points[i].z(),
                reach ? "reachable" : "UNREACHABLE", res);
  }
}

int Plan(const std::vector<std::string>& argv) {
  Args args(
      "plan",
      "Pre-dig goal of a selected dig target (approach offset, execution filters, IK\n"
      "reachability) and the three-point approach waypoints from the start tip to it; with\n"
      "--transport, the loaded-transport waypoints from the start tip to the unloading\n"
      "location instead. Machine root frame fk_root [m]. The start tip is --start, or the FK\n"
      "of --joints, or the FK of a parked pose (joints 0.70 1.60 3.10 0).");
  args.Opt("target", "", "dig target X Y Z [m] (required unless --transport)", 3)
      .Opt("mode", "", "pre-dig offset: offline | physical (default: the config's)")
      .Opt("start", "", "start tooth tip X Y Z [m]", 3)
      .Opt("joints", "", "start joints boom stick bucket [rad] and yaw [rad]", 4)
      .Bool("transport", "plan the loaded transport to the unloading location")
      .Opt("config", core::AssetPath("planning/planner.yaml"), "planner config")
      .Opt("machine", core::AssetPath("machines/training.yaml"), "machine (linkage strokes)")
      .Bool("json", "print the plan as JSON on stdout");
  if (!args.Parse(argv)) return 0;
  if (!args.positional().empty())
    throw std::invalid_argument("unexpected argument '" + args.positional()[0] + "' (see --help)");
  const bool transport = args.GetBool("transport");
  if (!transport && !args.Has("target"))
    throw std::invalid_argument("--target X Y Z is required (or --transport)");
  if (transport && args.Has("target"))
    throw std::invalid_argument("--target and --transport exclude each other");
  if (args.Has("start") && args.Has("joints"))
    throw std::invalid_argument("give either --start or --joints, not both");

  planning::PlannerConfig cfg = planning::LoadPlannerConfig(args.Get("config"));
  if (args.Has("mode")) {
    const std::string mode = args.Get("mode");
    if (mode != "offline" && mode != "physical")
      throw std::invalid_argument("--mode: expected 'offline' or 'physical', got '" + mode + "'");
    cfg.pre_dig.mode = mode;
  }
  const hydraulics::MachineParams params = hydraulics::LoadMachineParams(args.Get("machine"));
  const hydraulics::Linkage linkage(params.linkage);
  const core::Kinematics& kin = core::Kinematics::Default();
  const planning::IkSolver ik(kin, planning::BoundsFromLinkage(linkage, cfg.ik), cfg.ik);

  // Start: a tip (IK gives the warm start), joints (their FK), or the parked pose.
  std::optional<core::JointArray> seed;
  Eigen::Vector3d start_tip;
  std::string start_source;
  if (args.Has("start")) {
    start_tip = Vec3(Numbers(args, "start"));
    const planning::IkResult r = ik.Solve(start_tip);
    if (!r.position_reachable) throw std::invalid_argument("--start is not reachable: " + r.reason);
    seed = r.q;
    start_source = "(from --start)";
  } else {
    core::JointArray q;
    if (args.Has("joints")) {
      const std::vector<double> j = Numbers(args, "joints");
      for (int i = 0; i < 4; ++i) q[i] = j[i];
      if (!ik.bounds().Contains(q, 1e-6)) {
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "--joints outside the joint ranges: boom [%.3f, %.3f], stick [%.3f, %.3f], "
                      "bucket [%.3f, %.3f], yaw [%.3f, %.3f] rad",
                      ik.bounds().lower[0], ik.bounds().upper[0], ik.bounds().lower[1],
                      ik.bounds().upper[1], ik.bounds().lower[2], ik.bounds().upper[2],
                      ik.bounds().lower[3], ik.bounds().upper[3]);
        throw std::invalid_argument(buf);
      }
      start_source = "(FK of --joints)";
    } else {
      q = ik.bounds().Clamp(kParkedJoints);
      start_source = "(FK of the parked pose)";
    }
    seed = q;
    start_tip = kin.Tip(q);
  }

  planning::Plan plan;
  if (transport) {
    plan = planning::PlanTransport(start_tip, ik, cfg, seed);
  } else {
    plan = planning::PlanFromTarget(Vec3(Numbers(args, "target")), start_tip, ik, cfg, seed);
  }
  if (args.GetBool("json")) {
    std::fputs(planning::PlanToJson(plan).c_str(), stdout);
  } else {
    PrintHuman(plan, transport, start_tip, start_source);
  }
  // A rejected goal is a result, not a usage error, but scripts need to see it.
  return plan.ok ? 0 : 3;
}

Register reg_plan("plan", "pre-dig goal and approach (or transport) waypoints for a target", Plan);

}  // namespace
}  // namespace autodig::apps

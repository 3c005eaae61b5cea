#include "autodig/mission/dig_cycle.h"

namespace autodig::mission {
namespace {
core::JointArray JointsOf(core::Machine* m) {
  core::MachineState s;
  m->Read(&s);
  return {s.joint_rad[0], s.joint_rad[1], s.joint_rad[2], s.swing_rad};
}
}  // namespace

const char* DigMethodName(DigMethod m) {
  return m == DigMethod::kFixedDig ? "fixed_dig" : "reference_dig";
}

DigCycleResult RunDigCycle(core::Machine* machine, DigMethod method, const DigCycleConfig& c,
                           const hydraulics::MachineParams& machine_params,
                           const planning::IkSolver& ik, const Eigen::Vector2d& target_xy,
                           double surface_z, const PhaseCallback& on_phase) {
  DigCycleResult out;
  const hydraulics::Linkage linkage(machine_params.linkage);
  const planning::AxisLimits limits = planning::AxisLimitsFromParams(machine_params);
  auto phase = [&](const char* name, bool begin) {
    if (on_phase) on_phase(name, begin);
  };
  // Dig.
  phase("dig", true);
  if (method == DigMethod::kFixedDig) {
    SetpointRoutine dig = MakeFixedDig(c.fixed_dig, linkage);
    const RoutineRun r = RunRoutine(machine, &dig);
    out.dig_s = r.duration_s;
    out.dig_stages = dig.reports();
    if (!r.ok) {
      out.error = "fixed dig: " + r.error;
      return out;
    }
  } else {
    const PlannedPath plan =
        PlanReferenceDig(c.reference_dig, ik, linkage, target_xy, surface_z, JointsOf(machine));
    if (!plan.ok) {
      out.error = "reference dig plan: " + plan.error;
      return out;
    }
    WaypointFollower f(plan.waypoints, c.follower, limits);
    const FollowRun r = RunFollower(machine, &f);
    out.dig_s = r.duration_s;
    out.follower_timeouts += r.timeouts;
    if (!r.ok) {
      out.error = "reference dig: " + r.error;
      return out;
    }
  }
  phase("dig", false);
  // Carry.
  phase("carry", true);
  {
    const PlannedPath plan = PlanCarry(c.carry, ik, linkage, JointsOf(machine));
    if (!plan.ok) {
      out.error = "carry plan: " + plan.error;
      return out;
    }
    WaypointFollower f(plan.waypoints, c.follower, limits);
    const FollowRun r = RunFollower(machine, &f);
    out.carry_s = r.duration_s;
    out.follower_timeouts += r.timeouts;
    if (!r.ok) {
      out.error = "carry: " + r.error;
      return out;
    }
  }
  phase("carry", false);
  // Dump.
  phase("dump", true);
  {
    SetpointRoutine dump = MakeFixedDump(c.fixed_dump, linkage);
    const RoutineRun r = RunRoutine(machine, &dump);
    out.dump_s = r.duration_s;
    if (!r.ok) {
      out.error = "fixed dump: " + r.error;
      return out;
    }
  }
  phase("dump", false);
  out.ok = true;
  return out;
}

}  // namespace autodig::mission

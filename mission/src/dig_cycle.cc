#include "autodig/mission/dig_cycle.h"

#include "autodig/mission/control_loop.h"

namespace autodig::mission {
namespace {
core::JointArray JointsOf(MotionInterface* m) {
  core::MachineState s;
  m->Read(&s);
  return {s.joint_rad[0], s.joint_rad[1], s.joint_rad[2], s.swing_rad};
}
// Cycle caps of the phases (as RunRoutine and RunFollower).
constexpr int kRoutineCycles = 20000;
constexpr int kFollowerCycles = 40000;
}  // namespace

const char* DigMethodName(DigMethod m) {
  return m == DigMethod::kFixedDig ? "fixed_dig" : "reference_dig";
}

DigCycleResult RunDigCycle(core::Machine* machine, DigMethod method, const DigCycleConfig& c,
                           const hydraulics::MachineParams& machine_params,
                           const planning::IkSolver& ik, const Eigen::Vector2d& target_xy,
                           double surface_z, const PhaseCallback& on_phase) {
  MotionInterface motion(machine, machine_params, c.motion);
  return RunDigCycle(&motion, method, c, machine_params, ik, target_xy, surface_z, on_phase);
}

DigCycleResult RunDigCycle(MotionInterface* motion, DigMethod method, const DigCycleConfig& c,
                           const hydraulics::MachineParams& machine_params,
                           const planning::IkSolver& ik, const Eigen::Vector2d& target_xy,
                           double surface_z, const PhaseCallback& on_phase) {
  DigCycleResult out;
  const hydraulics::Linkage linkage(machine_params.linkage);
  const planning::AxisLimits limits = planning::AxisLimitsFromParams(machine_params);
  const std::size_t first_handoff = motion->handoffs().size();
  auto phase = [&](const char* name, bool begin) {
    if (on_phase) on_phase(name, begin);
  };
  // The reports are copied at the end: a handoff's first-nonzero acknowledgment arrives during
  // the phase after it.
  auto finish = [&]() -> DigCycleResult {
    const auto& h = motion->handoffs();
    out.handoffs.assign(h.begin() + std::ptrdiff_t(first_handoff), h.end());
    return out;
  };
  // Dig.
  phase("dig", true);
  if (method == DigMethod::kFixedDig) {
    SetpointRoutine dig = MakeFixedDig(c.fixed_dig, linkage);
    const LoopRun r =
        RunOwnedLoop(motion, DigMethodName(method), core::CommandMode::kNormalized, &dig,
                     kRoutineCycles, "cycle cap reached before the routine finished");
    out.dig_s = r.duration_s;
    out.dig_stages = dig.reports();
    if (!r.ok) {
      out.error = "fixed dig: " + r.error;
      return finish();
    }
  } else {
    const PlannedPath plan =
        PlanReferenceDig(c.reference_dig, ik, linkage, target_xy, surface_z, JointsOf(motion));
    if (!plan.ok) {
      out.error = "reference dig plan: " + plan.error;
      return finish();
    }
    WaypointFollower f(plan.waypoints, c.follower, limits);
    const LoopRun r = RunOwnedLoop(motion, DigMethodName(method), core::CommandMode::kVelocity, &f,
                                   kFollowerCycles, "cycle cap reached before the last waypoint");
    out.dig_s = r.duration_s;
    out.follower_timeouts += f.timeouts();
    if (!r.ok) {
      out.error = "reference dig: " + r.error;
      return finish();
    }
  }
  phase("dig", false);
  // Carry.
  phase("carry", true);
  {
    const PlannedPath plan = PlanCarry(c.carry, ik, linkage, JointsOf(motion));
    if (!plan.ok) {
      out.error = "carry plan: " + plan.error;
      return finish();
    }
    WaypointFollower f(plan.waypoints, c.follower, limits);
    const LoopRun r = RunOwnedLoop(motion, "carry", core::CommandMode::kVelocity, &f,
                                   kFollowerCycles, "cycle cap reached before the last waypoint");
    out.carry_s = r.duration_s;
    out.follower_timeouts += f.timeouts();
    if (!r.ok) {
      out.error = "carry: " + r.error;
      return finish();
    }
  }
  phase("carry", false);
  // Dump.
  phase("dump", true);
  {
    SetpointRoutine dump = MakeFixedDump(c.fixed_dump, linkage);
    const LoopRun r = RunOwnedLoop(motion, "fixed_dump", core::CommandMode::kNormalized, &dump,
                                   kRoutineCycles, "cycle cap reached before the routine finished");
    out.dump_s = r.duration_s;
    if (!r.ok) {
      out.error = "fixed dump: " + r.error;
      return finish();
    }
    std::string why;
    if (!motion->Release("fixed_dump", &why)) {
      out.error = "fixed dump: " + why;
      return finish();
    }
  }
  phase("dump", false);
  out.ok = true;
  return finish();
}

}  // namespace autodig::mission

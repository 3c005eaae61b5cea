#include "autodig/mission/dig_cycle.h"

#include "autodig/mission/control_loop.h"
#include "autodig/planning/dls.h"

namespace autodig::mission {
namespace {
core::JointArray JointsOf(MotionInterface* m) {
  core::MachineState s;
  m->Read(&s);
  return planning::JointsOf(s);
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

PhaseRun RunDigPhase(MotionInterface* motion, DigMethod method, const DigCycleConfig& c,
                     const hydraulics::MachineParams& machine_params, const planning::IkSolver& ik,
                     const Eigen::Vector2d& target_xy, double surface_z) {
  PhaseRun out;
  const hydraulics::Linkage linkage(machine_params.linkage);
  if (method == DigMethod::kFixedDig) {
    SetpointRoutine dig =
        MakeFixedDig(c.fixed_dig, linkage, planning::AxisLimitsFromParams(machine_params));
    const LoopRun r =
        RunOwnedLoop(motion, DigMethodName(method), core::CommandMode::kVelocity, &dig,
                     kRoutineCycles, "cycle cap reached before the routine finished");
    out.duration_s = r.duration_s;
    out.stages = dig.reports();
    out.ok = r.ok && !dig.failed();
    if (!r.ok) out.error = "fixed dig: " + r.error;
    else if (dig.failed())
      out.error = "fixed dig: " + TimeoutError(dig);
    return out;
  }
  const PlannedPath plan =
      PlanReferenceDig(c.reference_dig, ik, linkage, target_xy, surface_z, JointsOf(motion));
  if (!plan.ok) {
    out.error = "reference dig plan: " + plan.error;
    return out;
  }
  WaypointFollower f(plan.waypoints, c.follower, planning::AxisLimitsFromParams(machine_params));
  const LoopRun r = RunOwnedLoop(motion, DigMethodName(method), core::CommandMode::kVelocity, &f,
                                 kFollowerCycles, "cycle cap reached before the last waypoint");
  out.duration_s = r.duration_s;
  out.follower_timeouts = f.timeouts();
  out.ok = r.ok;
  if (!r.ok) out.error = "reference dig: " + r.error;
  return out;
}

PhaseRun RunCarryPhase(MotionInterface* motion, const DigCycleConfig& c,
                       const hydraulics::MachineParams& machine_params,
                       const planning::IkSolver& ik) {
  PhaseRun out;
  const hydraulics::Linkage linkage(machine_params.linkage);
  const PlannedPath plan = PlanCarry(c.carry, ik, linkage, JointsOf(motion));
  if (!plan.ok) {
    out.error = "carry plan: " + plan.error;
    return out;
  }
  WaypointFollower f(plan.waypoints, c.follower, planning::AxisLimitsFromParams(machine_params));
  const LoopRun r = RunOwnedLoop(motion, "carry", core::CommandMode::kVelocity, &f, kFollowerCycles,
                                 "cycle cap reached before the last waypoint");
  out.duration_s = r.duration_s;
  out.follower_timeouts = f.timeouts();
  out.ok = r.ok;
  if (!r.ok) out.error = "carry: " + r.error;
  return out;
}

PhaseRun RunDumpPhase(MotionInterface* motion, const DigCycleConfig& c,
                      const hydraulics::MachineParams& machine_params) {
  PhaseRun out;
  SetpointRoutine dump = MakeFixedDump(c.fixed_dump, hydraulics::Linkage(machine_params.linkage),
                                       planning::AxisLimitsFromParams(machine_params));
  const LoopRun r = RunOwnedLoop(motion, "fixed_dump", core::CommandMode::kVelocity, &dump,
                                 kRoutineCycles, "cycle cap reached before the routine finished");
  out.duration_s = r.duration_s;
  out.stages = dump.reports();
  if (!r.ok || dump.failed()) {
    out.error = "fixed dump: " + (r.ok ? TimeoutError(dump) : r.error);
    return out;
  }
  std::string why;
  if (!motion->Release("fixed_dump", &why)) {
    out.error = "fixed dump: " + why;
    return out;
  }
  out.ok = true;
  return out;
}

DigCycleResult RunDigCycle(MotionInterface* motion, DigMethod method, const DigCycleConfig& c,
                           const hydraulics::MachineParams& machine_params,
                           const planning::IkSolver& ik, const Eigen::Vector2d& target_xy,
                           double surface_z, const PhaseCallback& on_phase) {
  DigCycleResult out;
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
  phase("dig", true);
  const PhaseRun dig = RunDigPhase(motion, method, c, machine_params, ik, target_xy, surface_z);
  out.dig_s = dig.duration_s;
  out.dig_stages = dig.stages;
  out.follower_timeouts += dig.follower_timeouts;
  if (!dig.ok) {
    out.error = dig.error;
    return finish();
  }
  phase("dig", false);
  phase("carry", true);
  const PhaseRun carry = RunCarryPhase(motion, c, machine_params, ik);
  out.carry_s = carry.duration_s;
  out.follower_timeouts += carry.follower_timeouts;
  if (!carry.ok) {
    out.error = carry.error;
    return finish();
  }
  phase("carry", false);
  phase("dump", true);
  const PhaseRun dump = RunDumpPhase(motion, c, machine_params);
  out.dump_s = dump.duration_s;
  if (!dump.ok) {
    out.error = dump.error;
    return finish();
  }
  phase("dump", false);
  out.ok = true;
  return finish();
}

}  // namespace autodig::mission

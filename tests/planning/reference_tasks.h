// How assets/tasks/p01_p10.yaml is built (tests/planning/make_reference_tasks.cc writes it;
// task_file_test.cc checks that the shipped file is what this builds): ten three-waypoint tasks
// from the integrated cycle. P01-P05 approach the pre-dig goals of the payload study's five
// catalog targets (MACHINE-FACTS) from post-dump and raised poses; P06-P10 carry from a lifted
// pose over each catalog target to the unloading location. Every start is a joint
// configuration (initial_joints_rad) and every endpoint is reachable (planner IK).
#pragma once

#include <stdexcept>

#include "autodig/core/axes.h"
#include "autodig/planning/plan.h"
#include "autodig/planning/task_file.h"

namespace autodig::planning {

inline TaskFile BuildReferenceTasks(const IkSolver& ik, const PlannerConfig& cfg) {
  const core::Kinematics& kin = ik.kinematics();
  // Catalog targets (X, Y) with surface heights in the range of the offline maps' Z.
  const double ys[5] = {0.55, 0.25, -0.05, -0.35, -0.60};
  const double zs[5] = {-0.70, -0.75, -0.80, -0.72, -0.78};
  // Post-dump pose: the reachable point nearest the unloading location.
  const Plan dump = PlanTransport(kin.Tip(ik.bounds().Mid()), ik, cfg);
  if (!dump.ok) throw std::runtime_error("unloading location unreachable: " + dump.goal.reason);
  const core::JointArray q_dump = dump.goal.ik.q;
  // Raised poses straight ahead and to the right.
  const core::JointArray q_raised0{0.9, 1.3, 3.0, 0.0};
  const core::JointArray q_raised45{0.8, 1.5, 3.4, core::DegToRad(-45)};
  const core::JointArray approach_starts[5] = {q_dump, q_raised0, q_dump, q_raised45, q_dump};

  TaskFile file;
  file.description =
      "P01-P10: paired three-waypoint tasks for the simulation-real comparison (built by "
      "tests/planning/make_reference_tasks.cc; do not edit by hand)";
  char name[8];
  for (int i = 0; i < 5; ++i) {
    const core::JointArray& q0 = approach_starts[i];
    const core::FkResult fk = kin.Fk(q0);
    const Plan p = PlanFromTarget({1.1, ys[i], zs[i]}, fk.tip, ik, cfg, q0);
    if (!p.ok) throw std::runtime_error("approach goal unreachable: " + p.goal.reason);
    std::snprintf(name, sizeof name, "P%02d", i + 1);
    file.tasks.push_back({name, fk.tip, fk.pitch, q0, p.waypoints});
  }
  for (int i = 0; i < 5; ++i) {
    // Lifted after the scoop: 0.4 m above the surface over the target, bucket curled.
    const IkResult lift = ik.Solve({1.1, ys[i], zs[i] + 0.4}, core::DegToRad(150.0));
    if (!lift.position_reachable) throw std::runtime_error("lift pose: " + lift.reason);
    const core::FkResult fk = kin.Fk(lift.q);
    const Plan p = PlanTransport(fk.tip, ik, cfg, lift.q);
    if (!p.ok) throw std::runtime_error("transport goal unreachable: " + p.goal.reason);
    std::snprintf(name, sizeof name, "P%02d", i + 6);
    file.tasks.push_back({name, fk.tip, fk.pitch, lift.q, p.waypoints});
  }
  return file;
}

}  // namespace autodig::planning

// Writes the P01-P10 task set: make_reference_tasks [out.yaml] (default: the shipped asset).
#include <cstdio>

#include "autodig/core/files.h"
#include "reference_tasks.h"

int main(int argc, char** argv) {
  using namespace autodig;
  const std::string out = argc > 1 ? argv[1] : core::AssetPath("tasks/p01_p10.yaml");
  const planning::PlannerConfig cfg =
      planning::LoadPlannerConfig(core::AssetPath("planning/planner.yaml"));
  const core::Kinematics& kin = core::Kinematics::Default();
  const planning::IkSolver ik(kin, planning::BoundsFromKinematics(kin, cfg.ik), cfg.ik);
  planning::SaveTaskFile(planning::BuildReferenceTasks(ik, cfg), out);
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

// Writes the P01-P10 task set: make_reference_tasks [out.yaml] (default: the shipped asset).
#include <cstdio>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "reference_tasks.h"

int main(int argc, char** argv) {
  using namespace autodig;
  const std::string out = argc > 1 ? argv[1] : core::AssetPath("tasks/p01_p10.yaml");
  const planning::PlannerConfig cfg =
      planning::LoadPlannerConfig(core::AssetPath("planning/planner.yaml"));
  const core::Kinematics& kin = core::Kinematics::Default();
  // Starts and goals within the cylinder strokes (the URDF limits carry a small margin).
  const hydraulics::Linkage linkage(
      hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml")).linkage);
  const planning::IkSolver ik(kin, planning::BoundsFromLinkage(linkage, cfg.ik), cfg.ik);
  planning::SaveTaskFile(planning::BuildReferenceTasks(ik, cfg), out);
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

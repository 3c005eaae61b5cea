// ACT as the mission's dig skill on the simulated site: each control period the front camera is
// rendered and the 11-D proprioception measured exactly as the dig environment gives them to
// ACT in training (envs/dig_env.cc), and the policy's joystick command goes to the machine.
#pragma once

#include <memory>

#include "autodig/act/act_policy.h"
#include "autodig/mission/dig_skill.h"
#include "autodig/sim/camera.h"
#include "autodig/sim/proprioception.h"
#include "autodig/sim/soil_world.h"

namespace autodig::apps {

class SimActSkill : public mission::DigSkill {
 public:
  // `policy` and `sim` must outlive the skill. Frames at 160 x 120 with shadows, as recorded.
  SimActSkill(act::ActPolicy* policy, sim::SoilSim* sim, int width = 160, int height = 120);
  const char* name() const override { return "act"; }
  void Start(const core::MachineState& state) override;
  core::Command Step(const core::MachineState& state) override;
  bool done() const override { return policy_->done(); }
  int max_steps() const override { return policy_->run_config().max_steps; }

 private:
  act::ActPolicy* policy_;
  sim::SoilSim* sim_;
  std::unique_ptr<sim::CameraRenderer> renderer_;
  sim::Proprioception proprio_;
  std::uint64_t uploaded_ = ~std::uint64_t(0);
  sim::RgbImage image_;
};

}  // namespace autodig::apps

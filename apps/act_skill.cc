#include "act_skill.h"

namespace autodig::apps {
namespace {
sim::CameraConfig Camera(int w, int h) {
  sim::CameraConfig c;
  c.width = w;
  c.height = h;
  c.shadows = true;
  return c;
}
}  // namespace

SimActSkill::SimActSkill(act::ActPolicy* policy, sim::SoilSim* sim, int width, int height)
    : policy_(policy),
      sim_(sim),
      renderer_(std::make_unique<sim::CameraRenderer>(sim->model(), Camera(width, height))),
      proprio_(sim->machine().linkage()) {}

void SimActSkill::Start(const core::MachineState&) {
  policy_->Reset();
  proprio_.Reset();
}

core::Command SimActSkill::Step(const core::MachineState&) {
  sim::SimMachine& m = sim_->machine();
  const sim::ActProprio q = sim::ActProprioception(proprio_.Measure(sim::TruthOf(m)));
  if (sim_->hfield_version() != uploaded_) {
    renderer_->UploadHField(m.index().hfield_soil);
    uploaded_ = sim_->hfield_version();
  }
  renderer_->Render(m.data(), m.index().cam_front, &image_);
  float qf[act::kActQposDim];
  for (int k = 0; k < act::kActQposDim; ++k) qf[k] = float(q[k]);
  const act::ActAction a = policy_->Step(image_.rgb.data(), image_.height, image_.width, qf);
  core::Command c = core::Command::Zero(core::CommandMode::kNormalized);
  for (int k = 0; k < 4; ++k) c.value[k] = a[k];
  return c;
}

}  // namespace autodig::apps

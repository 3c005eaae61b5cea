// A kinematic test double of core::Machine: each axis integrates its command directly
// (manual mode: rate = action x speed; velocity mode: rate = command), in the rate frame
// (bucket command sign flipped, as on the machine). No dead zones, no lag, no loads; an axis
// can be frozen to test timeouts.
#pragma once

#include <algorithm>

#include "autodig/core/machine.h"
#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/linkage.h"

namespace autodig::mission::testing {

class FakeMachine : public core::Machine {
 public:
  explicit FakeMachine(const hydraulics::Linkage& linkage) : linkage_(linkage) {}
  // Encoder strokes [m] and yaw [rad].
  void Set(const core::AxisArray& pos) { pos_ = pos; }
  const core::AxisArray& pos() const { return pos_; }
  // Manual-mode speed at full action [m/s, rad/s] per axis.
  core::AxisArray manual_speed{0.030, 0.040, 0.040, 0.30};
  std::array<bool, core::kNumAxes> frozen{};
  std::vector<core::Command> log;  // every command written

  bool Activate(core::CommandMode mode, std::string* = nullptr) override {
    mode_ = mode;
    active_ = true;
    return true;
  }
  void Deactivate() override { active_ = false; }
  void SafeZero() override { active_ = false; }
  bool Read(core::MachineState* s) override {
    *s = core::MachineState{};
    s->stamp_s = t_;
    for (std::size_t a = 0; a < 3; ++a) {
      s->cyl_pos_m[a] = pos_[a];
      s->joint_rad[a] = linkage_.JointFromCylinder(core::Axis(a), pos_[a]);
    }
    s->swing_rad = pos_[3];
    s->mode = mode_;
    s->lifecycle = active_ ? core::Lifecycle::kActive : core::Lifecycle::kInactive;
    return true;
  }
  bool Write(const core::Command& c) override {
    if (!active_ || c.mode != mode_) return false;
    cmd_ = c;
    log.push_back(c);
    return true;
  }
  void Cycle() override {
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      if (frozen[a]) continue;
      const double rate = hydraulics::kCommandToRate[a] * (mode_ == core::CommandMode::kNormalized
                                                               ? cmd_.value[a] * manual_speed[a]
                                                               : cmd_.value[a]);
      pos_[a] = std::clamp(pos_[a] + rate * period_, linkage_.StrokeMin(core::Axis(a)),
                           linkage_.StrokeMax(core::Axis(a)));
    }
    cmd_ = core::Command::Zero(mode_);
    t_ += period_;
  }
  double control_period_s() const override { return period_; }
  std::uint32_t last_command_seq() const override { return std::uint32_t(log.size()); }
  double time() const { return t_; }

 private:
  hydraulics::Linkage linkage_;
  core::AxisArray pos_{0.135, 0.14, 0.11, 0.0};
  core::CommandMode mode_ = core::CommandMode::kNormalized;
  core::Command cmd_ = core::Command::Zero(core::CommandMode::kNormalized);
  bool active_ = false;
  double t_ = 0.0;
  double period_ = 0.05;
};

}  // namespace autodig::mission::testing

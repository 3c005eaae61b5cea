// A kinematic test double of core::Machine: each axis integrates its command directly
// (manual mode: rate = action x speed; velocity mode: rate = command), in the rate frame
// (bucket command sign flipped, as on the machine). No dead zones, no lag, no loads; an axis
// can be frozen to test timeouts.
//
// Behind it, a small model of the STM32 link (STM32-LINK.md): every command (mode claims
// included) is a numbered frame that reaches the controller `ack_latency` control periods after
// it was written (0: at once). On arrival the controller acts on it and acknowledges it
// (MachineState::command_rx_seq): a command of the active mode is held until the next one or the
// 300-ms command timeout; an all-zero command of another mode claims that mode; a nonzero one of
// another mode, or any nonzero one in safe zero, drops the controller to safe zero. Frames can be
// lost (`drop`), a controller fault reported (`fault_flags`) or a safe zero injected.
#pragma once

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "autodig/core/machine.h"
#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/linkage.h"

namespace autodig::mission::testing {

class FakeMachine : public core::Machine {
 public:
  // One frame on the wire.
  struct Frame {
    core::Command cmd;     // numbered (cmd.seq)
    bool claim = false;    // sent by Activate()
    double written_s = 0;  // machine clock when written [s]
    // Machine clock of the first state that acknowledges it [s]; NaN if it never arrived.
    double acked_s = std::numeric_limits<double>::quiet_NaN();
    int due_cycle = 0;
  };

  explicit FakeMachine(const hydraulics::Linkage& linkage) : linkage_(linkage) {}
  // Encoder strokes [m] and yaw [rad].
  void Set(const core::AxisArray& pos) { pos_ = pos; }
  const core::AxisArray& pos() const { return pos_; }
  // Manual-mode speed at full action [m/s, rad/s] per axis.
  core::AxisArray manual_speed{0.030, 0.040, 0.040, 0.30};
  std::array<bool, core::kNumAxes> frozen{};
  std::vector<core::Command> log;  // every command Write() accepted (numbered)
  std::vector<Frame> wire;         // every frame sent, claims included, in order

  // Control periods from a frame's write to its arrival and acknowledgment (0: at once).
  int ack_latency = 0;
  // A frame for which this returns true is lost: it never arrives (no action, no ack).
  std::function<bool(const Frame&)> drop;
  // Reported in every state (nonzero: a controller fault).
  std::uint32_t fault_flags = 0;
  // The controller's command timeout [s] (the STM32's).
  double command_timeout_s = 0.3;
  // Activate() refuses (as a link that is not open would).
  bool refuse_activate = false;

  // The controller drops to safe zero now (an STM32-side fault).
  void InjectSafeZero() {
    CtrlSafeZero();
    dropped_ = true;
  }

  bool Activate(core::CommandMode mode, std::string* why = nullptr) override {
    if (refuse_activate) {
      if (why) *why = "the fake refuses activation";
      return false;
    }
    mode_ = mode;
    active_ = true;
    Send(core::Command::Zero(mode), true);
    return true;
  }
  void Deactivate() override {
    active_ = false;
    in_flight_.clear();
    CtrlSafeZero();
    ctrl_life_ = core::Lifecycle::kInactive;
  }
  void SafeZero() override {
    active_ = false;
    in_flight_.clear();
    CtrlSafeZero();
  }
  bool Read(core::MachineState* s) override {
    *s = core::MachineState{};
    s->stamp_s = t_;
    for (std::size_t a = 0; a < 3; ++a) {
      s->cyl_pos_m[a] = pos_[a];
      s->joint_rad[a] = linkage_.JointFromCylinder(core::Axis(a), pos_[a]);
    }
    s->swing_rad = pos_[3];
    s->mode = ctrl_mode_;
    s->lifecycle = ctrl_life_;
    s->command_rx_seq = rx_seq_;
    s->command_timed_out = timed_out_;
    s->fault_flags = fault_flags;
    return true;
  }
  bool Write(const core::Command& c) override {
    if (!active_) return false;
    for (double v : c.value)
      if (!std::isfinite(v)) {
        SafeZero();
        return false;
      }
    if (c.mode != mode_) {
      if (!c.IsZero()) SafeZero();
      return false;
    }
    log.push_back(Send(c, false));
    return true;
  }
  void Cycle() override {
    const bool moving = ctrl_life_ == core::Lifecycle::kActive;
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      if (frozen[a] || !moving) continue;
      const double rate =
          hydraulics::kCommandToRate[a] *
          (ctrl_mode_ == core::CommandMode::kNormalized ? held_[a] * manual_speed[a] : held_[a]);
      pos_[a] = std::clamp(pos_[a] + rate * period_, linkage_.StrokeMin(core::Axis(a)),
                           linkage_.StrokeMax(core::Axis(a)));
    }
    t_ += period_;
    ++cycles_;
    age_ += period_;
    while (!in_flight_.empty() && wire[in_flight_.front()].due_cycle <= cycles_) {
      Deliver(in_flight_.front());
      in_flight_.pop_front();
    }
    if (ctrl_life_ == core::Lifecycle::kActive && age_ + 1e-9 >= command_timeout_s) {
      CtrlSafeZero();
      timed_out_ = true;
      dropped_ = true;
    }
    // The client side follows the controller into safe zero, as SimMachine does.
    if (dropped_) active_ = false;
    dropped_ = false;
  }
  double control_period_s() const override { return period_; }
  std::uint32_t last_command_seq() const override { return seq_; }
  double time() const { return t_; }
  core::Lifecycle controller_lifecycle() const { return ctrl_life_; }
  // The command the controller holds (zero in safe zero).
  const core::AxisArray& held() const { return held_; }

 private:
  core::Command Send(const core::Command& c, bool claim) {
    Frame f;
    f.cmd = c;
    f.cmd.seq = ++seq_;
    f.claim = claim;
    f.written_s = t_;
    f.due_cycle = cycles_ + ack_latency;
    wire.push_back(f);
    if (ack_latency <= 0) {
      Deliver(wire.size() - 1);
    } else {
      in_flight_.push_back(wire.size() - 1);
    }
    return f.cmd;
  }
  void Deliver(std::size_t i) {
    Frame& f = wire[i];
    if (drop && drop(f)) return;
    const core::Command& c = f.cmd;
    if (ctrl_life_ == core::Lifecycle::kActive && c.mode == ctrl_mode_) {
      held_ = c.value;
    } else if (c.IsZero()) {
      ctrl_life_ = core::Lifecycle::kActive;
      ctrl_mode_ = c.mode;
      held_ = {0, 0, 0, 0};
    } else {
      CtrlSafeZero();
      dropped_ = true;
      return;
    }
    rx_seq_ = c.seq;
    age_ = 0;
    timed_out_ = false;
    f.acked_s = t_;
  }
  void CtrlSafeZero() {
    ctrl_life_ = core::Lifecycle::kSafeZero;
    held_ = {0, 0, 0, 0};
  }

  hydraulics::Linkage linkage_;
  core::AxisArray pos_{0.135, 0.14, 0.11, 0.0};
  // Client side (what Write() checks).
  core::CommandMode mode_ = core::CommandMode::kNormalized;
  bool active_ = false;
  std::uint32_t seq_ = 0;
  std::deque<std::size_t> in_flight_;  // indices into wire, in order
  // Controller side.
  core::Lifecycle ctrl_life_ = core::Lifecycle::kInactive;
  core::CommandMode ctrl_mode_ = core::CommandMode::kNormalized;
  core::AxisArray held_{0, 0, 0, 0};
  std::uint32_t rx_seq_ = 0;
  double age_ = 0;
  bool timed_out_ = false;
  bool dropped_ = false;
  double t_ = 0.0;
  int cycles_ = 0;
  double period_ = 0.05;
};

}  // namespace autodig::mission::testing

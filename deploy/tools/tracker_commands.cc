#include "tracker_commands.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <functional>
#include <memory>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>

#include "autodig/core/files.h"
#include "autodig/core/kinematics.h"
#include "autodig/deploy/serial_port.h"
#include "autodig/deploy/stm32_machine.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/mission/control_loop.h"
#include "autodig/mission/motion_interface.h"
#include "autodig/mission/tracker_motion.h"
#include "autodig/mission/waypoint_follower.h"
#include "autodig/planning/config.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/ik.h"
#include "autodig/planning/plan.h"
#include "autodig/planning/task_file.h"
#include "autodig/planning/waypoints.h"
#include "autodig/policy/checkpoint.h"
#include "autodig/policy/tracker.h"
#include "autodig/policy/tracker_runner.h"
#include "tool_util.h"

namespace autodig::deploy::tools {

const char* const kTrackerUsage =
    "  move --port DEV --policy CKPT --to X Y Z [--mode approach|transport] [--raw]\n"
    "       [--machine FILE.yaml] [--policy-machine FILE.yaml] [--planner FILE.yaml]\n"
    "       [--episode-time S] [--timeout S] [--smoothing A] [--json FILE]\n"
    "      Reads the machine state, plans the three-point reference from the current tooth tip\n"
    "      (approach: the planner's pre-dig goal of target X Y Z [m, machine frame], or the raw\n"
    "      point with --raw; transport: to X Y Z), runs the RL Tracker through the motion\n"
    "      interface (velocity mode) with a progress line per second, releases authority with an\n"
    "      acknowledged terminal zero and waits for the controller's safe zero. Prints success,\n"
    "      time, terminal distance, pitch and the handoff times. --episode-time: the trained\n"
    "      episode (default 20 s; it sets the observation's episode-progress feature, so keep the\n"
    "      trained value). --timeout: the tracking time limit (default 60 s, the machine's\n"
    "      catalogs; past the episode the progress feature stays at 1). --policy-machine: the\n"
    "      machine file the policy was trained on (default machines/training.yaml): its speed\n"
    "      limits normalize the observation and scale the actions. --smoothing: the\n"
    "      action filter's weight (default 0.6, as trained). SIGINT/SIGTERM stop motion at once.\n"
    "      Exit 0 on success, 1 on failure or any fault (its reason is printed).\n"
    "\n"
    "  tasks --port DEV --policy CKPT --tasks FILE.yaml [--only NAME,...] [--machine FILE.yaml]\n"
    "        [--planner FILE.yaml] [--episode-time S] [--timeout S] [--smoothing A] "
    "[--position-tol DEG]\n"
    "        [--position-timeout S] [--json FILE]\n"
    "      The sim-to-real task protocol: for each task (e.g. assets/tasks/p01_p10.yaml) first\n"
    "      brings the machine to the task's initial joints (joint-space follower, owner\n"
    "      \"positioner\"; every joint within --position-tol, default 2 deg, or the task is not\n"
    "      run), then runs the tracker on the task's waypoints. One line per task, a summary\n"
    "      table (successes, mean tracking time, mean terminal error) and --json. A fault stops\n"
    "      motion and the protocol. Exit 0 when all tasks ran without a fault, 1 otherwise.\n";

namespace {

using core::CommandMode;
using mission::MotionInterface;

constexpr const char* kPositionerOwner = "positioner";

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int sig) { g_stop_signal = sig; }

// SIGINT/SIGTERM set a flag (the control loop stops motion); restored on destruction.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    struct sigaction sa = {};
    sa.sa_handler = OnStopSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }

 private:
  struct sigaction old_int_ = {}, old_term_ = {};
};

// The deployment loop's timing while the tracker holds authority: the steady-clock time at which
// each control period ended (Cycle() returned: the period's telemetry row came in) and when the
// next began (Cycle() called, after the policy step and the command's send). A period is the
// time between two successive ends of periods that both belong to the tracker's loop.
class LoopTimer {
 public:
  explicit LoopTimer(double nominal_s) : nominal_s_(nominal_s) {}
  // Around each Cycle(): `tracked` whether the tracker holds authority for it.
  void CycleBegins(bool tracked) {
    const double now = Stm32Machine::Now();
    if (tracked && last_tracked_ && std::isfinite(last_end_s_))
      steps_s_.push_back(now - last_end_s_);
    tracked_ = tracked;
  }
  // `stamp_ms`: the controller's control_stamp_ms of the latest row (its own clock).
  void CycleEnded(std::optional<std::uint32_t> stamp_ms) {
    const double now = Stm32Machine::Now();
    if (tracked_ && last_tracked_ && std::isfinite(last_end_s_)) {
      periods_s_.push_back(now - last_end_s_);
      if (stamp_ms && last_stamp_ms_)
        ctrl_periods_ms_.push_back(double(*stamp_ms - *last_stamp_ms_));
    }
    last_end_s_ = now;
    last_stamp_ms_ = stamp_ms;
    last_tracked_ = tracked_;
  }

  struct Stats {
    double nominal_ms = 0;
    int periods = 0;
    double median_ms = NAN, p99_ms = NAN, max_ms = NAN, min_ms = NAN;
    double jitter_median_ms = NAN, jitter_p99_ms = NAN, jitter_max_ms = NAN;
    int missed = 0;  // periods longer than 1.5x nominal
    double step_median_ms = NAN, step_p99_ms = NAN, step_max_ms = NAN;
    // The same periods on the controller's clock (control_stamp_ms of the rows, 1-ms
    // resolution): how much of the jitter the controller (here the emulator) itself has.
    double ctrl_jitter_p99_ms = NAN, ctrl_jitter_max_ms = NAN;
  };
  Stats stats() const {
    Stats st;
    st.nominal_ms = nominal_s_ * 1e3;
    st.periods = int(periods_s_.size());
    std::vector<double> p, j, w;
    for (double x : periods_s_) {
      p.push_back(x * 1e3);
      j.push_back(std::abs(x - nominal_s_) * 1e3);
      if (x > 1.5 * nominal_s_) ++st.missed;
    }
    for (double x : steps_s_) w.push_back(x * 1e3);
    std::vector<double> cj;
    double unused = NAN;
    for (double x : ctrl_periods_ms_) cj.push_back(std::abs(x - nominal_s_ * 1e3));
    Quantiles(&cj, &unused, &st.ctrl_jitter_p99_ms, &st.ctrl_jitter_max_ms);
    Quantiles(&p, &st.median_ms, &st.p99_ms, &st.max_ms);
    if (!p.empty()) st.min_ms = p.front();
    Quantiles(&j, &st.jitter_median_ms, &st.jitter_p99_ms, &st.jitter_max_ms);
    Quantiles(&w, &st.step_median_ms, &st.step_p99_ms, &st.step_max_ms);
    return st;
  }

 private:
  // Sorts *v; median, p99 (nearest rank) and max; NaN when empty.
  static void Quantiles(std::vector<double>* v, double* median, double* p99, double* max) {
    if (v->empty()) return;
    std::sort(v->begin(), v->end());
    const std::size_t n = v->size();
    *median = n % 2 ? (*v)[n / 2] : 0.5 * ((*v)[n / 2 - 1] + (*v)[n / 2]);
    *p99 = (*v)[std::size_t(std::ceil(0.99 * double(n))) - 1];
    *max = v->back();
  }
  double nominal_s_;
  std::vector<double> periods_s_, steps_s_, ctrl_periods_ms_;
  std::optional<std::uint32_t> last_stamp_ms_;
  double last_end_s_ = NAN;
  bool tracked_ = false, last_tracked_ = false;
};

void PrintLoopTiming(const LoopTimer::Stats& t) {
  if (t.periods == 0) {
    std::printf("loop timing: no tracker control periods\n");
    return;
  }
  std::printf(
      "loop timing (tracker, %.0f-ms control loop, %d periods, steady clock): period median %.2f "
      "ms, p99 %.2f ms, max %.2f ms, min %.2f ms; jitter |period - %.0f ms| median %.2f ms, p99 "
      "%.2f ms (goal <= 1 ms), max %.2f ms; missed periods (> 1.5 x %.0f ms) %d; step (policy + "
      "send) median %.2f ms, p99 %.2f ms, max %.2f ms; the controller's own clock (rows' "
      "control_stamp_ms): jitter p99 %.0f ms, max %.0f ms\n",
      t.nominal_ms, t.periods, t.median_ms, t.p99_ms, t.max_ms, t.min_ms, t.nominal_ms,
      t.jitter_median_ms, t.jitter_p99_ms, t.jitter_max_ms, t.nominal_ms, t.missed,
      t.step_median_ms, t.step_p99_ms, t.step_max_ms, t.ctrl_jitter_p99_ms, t.ctrl_jitter_max_ms);
}

void LoopTimingJson(JsonWriter* j, const LoopTimer::Stats& t) {
  j->BeginObject("loop_timing")
      .Str("clock", "steady")
      .Str("what", "tracker control periods: between successive Cycle() returns (telemetry rows)")
      .Num("nominal_ms", t.nominal_ms)
      .Int("periods", t.periods)
      .Num("period_median_ms", t.median_ms)
      .Num("period_p99_ms", t.p99_ms)
      .Num("period_max_ms", t.max_ms)
      .Num("period_min_ms", t.min_ms)
      .Num("jitter_median_ms", t.jitter_median_ms)
      .Num("jitter_p99_ms", t.jitter_p99_ms)
      .Num("jitter_max_ms", t.jitter_max_ms)
      .Num("jitter_p99_goal_ms", 1.0)
      .Int("missed_periods", t.missed)
      .Str("missed_definition", "period > 1.5 x nominal")
      .Num("step_median_ms", t.step_median_ms)
      .Num("step_p99_ms", t.step_p99_ms)
      .Num("step_max_ms", t.step_max_ms)
      .Num("controller_jitter_p99_ms", t.ctrl_jitter_p99_ms)
      .Num("controller_jitter_max_ms", t.ctrl_jitter_max_ms)
      .EndObject();
}

// The link as the motion interface sees it: forwards to the Stm32Machine; after a stop signal
// it puts the machine into safe zero (zero, then silence) and refuses every further command and
// claim, so that the interface revokes authority. `on_cycle` sees the state after each period.
class GuardedMachine : public core::Machine {
 public:
  explicit GuardedMachine(Stm32Machine* link) : link_(link) {}

  bool Activate(CommandMode mode, std::string* why) override {
    if (Interrupted()) {
      if (why) *why = interrupt_reason_;
      return false;
    }
    return link_->Activate(mode, why);
  }
  void Deactivate() override { link_->Deactivate(); }
  void SafeZero() override { link_->SafeZero(); }
  bool Read(core::MachineState* s) override { return link_->Read(s); }
  bool Write(const core::Command& c) override {
    if (Interrupted()) return false;
    return link_->Write(c);
  }
  void Cycle() override {
    const bool tracked =
        timed_motion && timed_motion->owned() && timed_motion->owner() == mission::kTrackerOwner;
    timer.CycleBegins(tracked);
    link_->Cycle();
    timer.CycleEnded(link_->last_row()
                         ? std::optional<std::uint32_t>(link_->last_row()->control_stamp_ms)
                         : std::nullopt);
    if (on_cycle) {
      core::MachineState s;
      if (link_->Read(&s)) on_cycle(s);
    }
  }
  double control_period_s() const override { return link_->control_period_s(); }
  std::uint32_t last_command_seq() const override { return link_->last_command_seq(); }

  bool interrupted() const { return !interrupt_reason_.empty(); }
  const std::string& interrupt_reason() const { return interrupt_reason_; }
  std::function<void(const core::MachineState&)> on_cycle;
  // The loop's timing while `timed_motion` (if set) has the tracker as its owner.
  const MotionInterface* timed_motion = nullptr;
  LoopTimer timer{0.05};

 private:
  bool Interrupted() {
    if (g_stop_signal != 0 && interrupt_reason_.empty()) {
      interrupt_reason_ =
          std::string("stopped by ") + (g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
      link_->SafeZero();
    }
    return !interrupt_reason_.empty();
  }
  Stm32Machine* link_;
  std::string interrupt_reason_;
};

// What both subcommands load before they touch the port (so that a bad file costs no motion).
struct Setup {
  std::string port, policy_path, machine_path, policy_machine_path, planner_path, json_path;
  hydraulics::MachineParams params;
  // The machine the policy was trained on: its speed limits normalize the observation and scale
  // the action filter (the policy's contract), whatever machine runs it.
  hydraulics::MachineParams policy_params;
  planning::PlannerConfig planner;
  policy::Mlp mlp;
  double episode_time_s = 20.0;
  double timeout_s = 60.0;
  double smoothing = 0.6;
};

void CommonFlags(Flags* f) {
  f->Value("--port")
      .Value("--policy")
      .Value("--machine")
      .Value("--policy-machine")
      .Value("--planner")
      .Value("--episode-time")
      .Value("--timeout")
      .Value("--smoothing")
      .Value("--json");
}

// Returns false (message printed) if a file cannot be used.
bool LoadSetup(const Flags& f, const char* cmd, Setup* s) {
  f.Require("--port", "e.g. --port /dev/ttyTHS1");
  f.Require("--policy", "a tracker checkpoint, e.g. runs/tracker/policy.bin");
  s->port = f.Get("--port");
  s->policy_path = f.Get("--policy");
  s->machine_path = f.Get("--machine", core::AssetPath("machines/real.yaml"));
  s->policy_machine_path = f.Get("--policy-machine", core::AssetPath("machines/training.yaml"));
  s->planner_path = f.Get("--planner", core::AssetPath("planning/planner.yaml"));
  s->json_path = f.Get("--json");
  s->episode_time_s = f.Number("--episode-time", 20.0, 0.1, 600.0);
  s->timeout_s = f.Number("--timeout", 60.0, 0.1, 600.0);
  s->smoothing = f.Number("--smoothing", 0.6, 0.0, 0.99);
  try {
    s->mlp =
        policy::LoadPolicy(s->policy_path, policy::ObservationContract{policy::kTrackerObsContract,
                                                                       policy::kTrackerObsDim,
                                                                       policy::kTrackerActDim});
  } catch (const std::exception& e) {
    std::printf("%s: --policy: %s\n", cmd, e.what());
    return false;
  }
  s->params = hydraulics::LoadMachineParams(s->machine_path);
  s->policy_params = hydraulics::LoadMachineParams(s->policy_machine_path);
  s->planner = planning::LoadPlannerConfig(s->planner_path);
  return true;
}

// The link and the interface over it, with the first state read.
struct Session {
  std::unique_ptr<Stm32Machine> link;
  std::unique_ptr<GuardedMachine> guarded;
  std::unique_ptr<MotionInterface> motion;
  core::MachineState start;
};

// Opens the port and waits (up to 2 s) for a valid state. False with *why.
bool OpenSession(const Setup& s, Session* out, std::string* why) {
  out->link = std::make_unique<Stm32Machine>(OpenSerial(s.port), s.params);
  const double t0 = Stm32Machine::Now();
  bool have = false;
  while (Stm32Machine::Now() - t0 < 2.0 && !out->link->faulted()) {
    out->link->WaitRow(0.25);
    if ((have = out->link->Read(&out->start))) break;
  }
  if (out->link->faulted()) {
    *why = "link fault before any motion: " + out->link->fault();
    return false;
  }
  if (!have) {
    *why =
        "no machine state from " + s.port + " in 2 s (is the controller powered and on this port?)";
    return false;
  }
  if (out->start.fault_flags != 0) {
    char b[64];
    std::snprintf(b, sizeof b, "0x%x", out->start.fault_flags);
    *why = std::string("the controller reports fault_flags ") + b;
    return false;
  }
  out->guarded = std::make_unique<GuardedMachine>(out->link.get());
  out->guarded->timer = LoopTimer(out->link->control_period_s());
  out->motion = std::make_unique<MotionInterface>(out->guarded.get(), s.params);
  out->guarded->timed_motion = out->motion.get();
  return true;
}

double Deg(double rad) { return core::RadToDeg(rad); }

std::string Xyz(const Eigen::Vector3d& p) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
  return b;
}

const char* ModeName(CommandMode m) {
  return m == CommandMode::kNormalized ? "manual" : "velocity";
}

std::string Owner(const std::string& o) { return o.empty() ? "(none)" : "'" + o + "'"; }

// One line per handoff: the waits, the acknowledgments and the handoff time.
std::string DescribeHandoff(const mission::HandoffReport& h) {
  std::ostringstream o;
  char b[160];
  if (h.to.empty()) {
    o << "release of " << Owner(h.from) << ": ";
    if (!h.terminal_zero) {
      o << "no terminal zero needed (machine not active)";
    } else {
      std::snprintf(b, sizeof b, "terminal zero seq %u %s (%d period%s)", h.zero_seq,
                    h.zero_ack.seen() ? "acknowledged" : "NOT acknowledged", h.zero_wait_periods,
                    h.zero_wait_periods == 1 ? "" : "s");
      o << b;
    }
  } else {
    o << "handoff " << Owner(h.from) << " -> " << Owner(h.to) << " (" << ModeName(h.to_mode)
      << "): ";
    if (h.terminal_zero) {
      std::snprintf(b, sizeof b, "terminal zero seq %u acknowledged in %d period%s, ", h.zero_seq,
                    h.zero_wait_periods, h.zero_wait_periods == 1 ? "" : "s");
      o << b;
    }
    std::snprintf(b, sizeof b, "claim seq %u acknowledged in %d period%s", h.claim_seq,
                  h.claim_wait_periods, h.claim_wait_periods == 1 ? "" : "s");
    o << b;
    if (h.complete()) {
      std::snprintf(b, sizeof b, "; handoff %.3f s (machine clock), %.3f s (monotonic)",
                    h.handoff_s(), h.handoff_monotonic_s());
      o << b;
    } else if (h.claim_ack.seen() && h.first_nonzero_ack.seen()) {
      std::snprintf(b, sizeof b, "; first nonzero acknowledged %.3f s after the claim",
                    h.first_nonzero_ack.machine_s - h.claim_ack.machine_s);
      o << b;
    }
  }
  if (!h.ok) o << " FAILED: " << h.error;
  return o.str();
}

void HandoffJson(JsonWriter* j, const mission::HandoffReport& h) {
  j->BeginObject()
      .Str("from", h.from)
      .Str("to", h.to)
      .Str("to_mode", ModeName(h.to_mode))
      .Bool("ok", h.ok)
      .Str("error", h.error)
      .Bool("terminal_zero", h.terminal_zero)
      .Int("zero_seq", h.zero_seq)
      .Int("claim_seq", h.claim_seq)
      .Int("first_nonzero_seq", h.first_nonzero_seq)
      .Bool("zero_acknowledged", h.zero_ack.seen())
      .Bool("claim_acknowledged", h.claim_ack.seen())
      .Bool("first_nonzero_acknowledged", h.first_nonzero_ack.seen())
      .Int("zero_wait_periods", h.zero_wait_periods)
      .Int("claim_wait_periods", h.claim_wait_periods)
      .Num("handoff_s", h.handoff_s())
      .Num("handoff_monotonic_s", h.handoff_monotonic_s())
      .Num("claim_to_first_nonzero_s", h.first_nonzero_ack.machine_s - h.claim_ack.machine_s)
      .EndObject();
}

// The reason motion stopped, from the interface, the link and the stop signal.
std::string FaultText(const Session& s) {
  std::string t;
  if (s.guarded && s.guarded->interrupted()) t = s.guarded->interrupt_reason();
  if (s.motion && s.motion->fault().kind != mission::FaultKind::kNone) {
    if (!t.empty()) t += "; ";
    t += std::string(mission::FaultKindName(s.motion->fault().kind)) + ": " +
         s.motion->fault().reason;
  }
  if (s.link && s.link->faulted()) {
    if (!t.empty()) t += "; ";
    t += "link: " + s.link->fault();
  } else if (s.link && s.motion && !s.link->stop_reason().empty() &&
             (s.motion->fault().kind == mission::FaultKind::kLifecycle ||
              s.motion->fault().kind == mission::FaultKind::kRefused)) {
    t += "; link: " + s.link->stop_reason();  // why the machine left active (no latched fault)
  }
  return t;
}

void FaultJson(JsonWriter* j, const Session& s) {
  j->BeginObject("fault")
      .Bool("any", !FaultText(s).empty())
      .Str("kind", s.motion ? mission::FaultKindName(s.motion->fault().kind) : "none")
      .Str("reason", s.motion ? s.motion->fault().reason : "")
      .Str("link", s.link ? s.link->fault() : "")
      .Str("signal", s.guarded ? s.guarded->interrupt_reason() : "")
      .Str("text", FaultText(s))
      .EndObject();
}

// End of a run: the owner's terminal zero acknowledged (Release), then silence until the
// controller reports safe zero (its watchdog, or already after a fault) with the last command
// acknowledged, at most 1 s. False with *why if the release failed.
bool ReleaseAndWait(Session* s, std::string* why, double* safe_zero_after_s) {
  *safe_zero_after_s = NAN;
  bool released = true;
  if (s->motion->owned()) {
    released = s->motion->Release(s->motion->owner(), why);
    std::printf("%s\n", DescribeHandoff(s->motion->handoffs().back()).c_str());
  }
  Stm32Machine& link = *s->link;
  auto safe = [&] { return link.last_row() && link.last_row()->control_mode == 3; };
  auto acked = [&] {
    return link.last_row() && link.last_row()->command_rx_seq >= link.last_command_seq();
  };
  const double t0 = Stm32Machine::Now();
  while (!(safe() && acked()) && Stm32Machine::Now() - t0 < 1.0) link.Cycle();
  if (safe()) *safe_zero_after_s = Stm32Machine::Now() - t0;
  if (link.last_row()) {
    const auto& r = *link.last_row();
    std::printf(
        "controller: control_mode %u (%s), command_rx_seq %u, last sent %u (%s), timed out %u\n",
        r.control_mode, r.control_mode == 3 ? "safe zero" : "NOT safe zero", r.command_rx_seq,
        link.last_command_seq(), acked() ? "acknowledged" : "NOT acknowledged",
        r.command_timed_out);
  }
  return released;
}

// A progress line per second of machine time while the tracker holds authority.
std::function<void(const core::MachineState&)> TrackerProgressPrinter(
    const MotionInterface* motion, const policy::TrackerRunner* const* runner) {
  auto next = std::make_shared<double>(NAN);
  auto t0 = std::make_shared<double>(NAN);
  return [=](const core::MachineState& s) {
    if (!motion->owned() || motion->owner() != mission::kTrackerOwner || !*runner) return;
    const policy::TrackerRunner& r = **runner;
    if (r.steps() <= 1 || std::isnan(*t0)) {
      *t0 = s.stamp_s;
      *next = s.stamp_s + 1.0;
      return;
    }
    if (s.stamp_s + 1e-9 < *next || r.done()) return;
    *next += 1.0;
    const auto& task = r.task();
    std::printf(
        "  t %5.1f s  waypoint %d/%zu  to it %.3f m  to the goal %.3f m  tip %s  pitch %.1f deg\n",
        s.stamp_s - *t0, r.progress().target_index(), task.points.size() - 1,
        (task.points[r.progress().target_index()] - s.tip_pos_m).norm(),
        (task.points.back() - s.tip_pos_m).norm(), Xyz(s.tip_pos_m).c_str(),
        Deg(s.bucket_pitch_rad));
    std::fflush(stdout);
  };
}

void WriteJson(const std::string& path, const JsonWriter& j) {
  if (path.empty()) return;
  core::WriteFileAtomic(path, j.str());
  std::printf("wrote %s\n", path.c_str());
}

}  // namespace

// ---------------------------------------------------------------------------------------------

int Move(const std::vector<std::string>& args) {
  Flags f("move");
  CommonFlags(&f);
  f.Value("--to", 3).Value("--mode").Switch("--raw");
  if (!f.Parse(args)) {
    std::fputs(kTrackerUsage, stdout);
    return 0;
  }
  f.Require("--to", "the target X Y Z [m] in the machine frame");
  Eigen::Vector3d to;
  for (int k = 0; k < 3; ++k)
    to[k] = f.ParseNumber("--to " + std::string(1, "XYZ"[k]), f.Values("--to")[k], -10, 10);
  const std::string mode_name = f.Get("--mode", "approach");
  if (mode_name != "approach" && mode_name != "transport")
    f.Fail("--mode: expected approach or transport, got '" + mode_name + "'");
  const bool transport = mode_name == "transport";
  const bool raw = f.Has("--raw");
  if (raw && transport) f.Fail("--raw applies to approach only (transport goes to the point)");

  Setup setup;
  if (!LoadSetup(f, "move", &setup)) return 1;
  StopSignals signals;
  Session session;
  std::string why;
  if (!OpenSession(setup, &session, &why)) {
    std::printf("move: %s\nmove: FAILED\n", why.c_str());
    return 1;
  }
  const core::MachineState& s0 = session.start;
  std::printf("port: %s; policy: %s\n", setup.port.c_str(), setup.policy_path.c_str());
  std::printf("start: tip %s m, bucket pitch %.1f deg, swing %.1f deg\n", Xyz(s0.tip_pos_m).c_str(),
              Deg(s0.bucket_pitch_rad), Deg(s0.swing_rad));

  // Plan the three-point reference from the current tip.
  const core::Kinematics& kin = core::Kinematics::Default();
  const hydraulics::Linkage linkage(setup.params.linkage);
  const planning::IkSolver ik(kin, planning::BoundsFromLinkage(linkage, setup.planner.ik),
                              setup.planner.ik);
  const Eigen::Vector2d axis_xy = kin.swing_axis().head<2>();
  const core::JointArray seed = planning::JointsOf(s0);
  planning::WaypointSet wps;
  std::vector<std::string> filters;
  Eigen::Vector3d goal = to;
  if (!transport && !raw) {
    const planning::Plan plan = planning::PlanFromTarget(to, s0.tip_pos_m, ik, setup.planner, seed);
    if (!plan.ok) {
      std::printf("plan: target %s refused: %s\nmove: FAILED\n", Xyz(to).c_str(),
                  plan.goal.reason.c_str());
      return 1;
    }
    wps = plan.waypoints;
    filters = plan.goal.filters_applied;
    goal = plan.goal.executed_target;
  } else {
    // The point as given, clipped to the nearest reachable tip position within the planner's
    // max_clip_distance_m (as goals are), otherwise refused.
    planning::GoalResult g;
    g.raw_target = g.offset_goal = g.executed_target = to;
    const double pitch = core::DegToRad(transport ? setup.planner.waypoints.transport_pitch_deg
                                                  : setup.planner.waypoints.approach_pitch_deg);
    planning::CheckReachable(ik, pitch, seed, setup.planner.pre_dig, &g);
    if (!g.ok) {
      std::printf("plan: %s %s refused: %s\nmove: FAILED\n",
                  transport ? "transport point" : "raw point", Xyz(to).c_str(), g.reason.c_str());
      return 1;
    }
    goal = g.executed_target;
    filters = g.filters_applied;
    wps = transport
              ? planning::TransportWaypoints(s0.tip_pos_m, goal, axis_xy, setup.planner.waypoints)
              : planning::ApproachWaypoints(s0.tip_pos_m, goal, axis_xy, setup.planner.waypoints);
  }
  std::printf("plan: %s to %s%s, target pitch %.1f deg, tolerances %.2f / %.2f m\n",
              mode_name.c_str(), Xyz(goal).c_str(), raw ? " (raw point)" : "",
              Deg(wps.target_pitch), wps.intermediate_tolerance_m, wps.endpoint_tolerance_m);
  for (std::size_t i = 0; i < wps.points.size(); ++i)
    std::printf("  waypoint %zu: %s\n", i, Xyz(wps.points[i]).c_str());
  for (const auto& fl : filters) std::printf("  filter: %s\n", fl.c_str());

  // Run.
  policy::TrackerRunner runner(
      setup.mlp,
      mission::TrackerRunnerConfigFor(setup.policy_params, setup.smoothing, setup.episode_time_s,
                                      session.link->control_period_s(), setup.timeout_s));
  const policy::TrackerRunner* runner_ptr = &runner;
  session.guarded->on_cycle = TrackerProgressPrinter(session.motion.get(), &runner_ptr);
  std::printf("tracking (time limit %.1f s)\n", setup.timeout_s);
  std::fflush(stdout);
  const policy::TrackerTask task = mission::TrackerTaskFrom(wps);
  const mission::TrackerMotionResult r = mission::RunTracker(session.motion.get(), &runner, task);
  session.guarded->on_cycle = nullptr;
  for (const auto& h : session.motion->handoffs()) std::printf("%s\n", DescribeHandoff(h).c_str());

  std::string release_error;
  double safe_zero_s = NAN;
  const bool released = ReleaseAndWait(&session, &release_error, &safe_zero_s);
  const std::string fault = FaultText(session);

  core::MachineState s1;
  session.motion->Read(&s1);
  std::printf("result: %s%s%s\n", r.ok ? "success" : "FAILED", r.ok ? "" : ": ",
              r.ok ? "" : r.error.c_str());
  std::printf(
      "  time %.2f s (%d steps), terminal distance %.3f m (tolerance %.2f m), pitch %.1f deg "
      "(target %.1f deg), tip %s\n",
      r.duration_s, r.steps, r.final_distance_m, wps.endpoint_tolerance_m, Deg(r.final_pitch_rad),
      Deg(wps.target_pitch), Xyz(s1.tip_pos_m).c_str());
  if (session.motion->clamped_count() > 0)
    std::printf("  %d commands clamped to the actuator limits\n", session.motion->clamped_count());
  if (!fault.empty()) std::printf("fault: %s\n", fault.c_str());
  if (!released) std::printf("release: FAILED: %s\n", release_error.c_str());
  if (std::isnan(safe_zero_s))
    std::printf("watchdog: the controller did not report safe zero within 1 s\n");
  else
    std::printf("watchdog: safe zero %.0f ms after commanding ended\n", safe_zero_s * 1e3);
  const LoopTimer::Stats timing = session.guarded->timer.stats();
  PrintLoopTiming(timing);

  JsonWriter j;
  j.BeginObject()
      .Str("command", "move")
      .Str("port", setup.port)
      .Str("policy", setup.policy_path)
      .Str("machine", setup.machine_path)
      .Str("mode", mode_name)
      .Bool("raw", raw)
      .Vec3("target_m", to)
      .Vec3("goal_m", goal)
      .StrVec("filters", filters)
      .BeginArray("waypoints_m");
  for (const auto& p : wps.points) j.Vec3({}, p);
  j.EndArray()
      .Num("target_pitch_deg", Deg(wps.target_pitch))
      .Num("endpoint_tolerance_m", wps.endpoint_tolerance_m)
      .Vec3("start_tip_m", s0.tip_pos_m)
      .Num("start_pitch_deg", Deg(s0.bucket_pitch_rad))
      .Bool("success", r.ok)
      .Str("error", r.error)
      .Num("time_s", r.duration_s)
      .Int("steps", r.steps)
      .Num("terminal_distance_m", r.final_distance_m)
      .Num("pitch_deg", Deg(r.final_pitch_rad))
      .Vec3("end_tip_m", s1.tip_pos_m)
      .Int("clamped_commands", session.motion->clamped_count())
      .Bool("released", released)
      .Str("release_error", release_error)
      .Num("safe_zero_after_s", safe_zero_s)
      .BeginArray("handoffs");
  for (const auto& h : session.motion->handoffs()) HandoffJson(&j, h);
  j.EndArray();
  LoopTimingJson(&j, timing);
  FaultJson(&j, session);
  j.EndObject();
  WriteJson(setup.json_path, j);

  const bool ok = r.ok && released && fault.empty();
  std::printf("move: %s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}

// ---------------------------------------------------------------------------------------------

namespace {

struct TaskResult {
  std::string name;
  bool transport = false;
  bool ran = false;  // positioned and tracked (false: skipped or stopped before the tracker)
  bool positioned = false;
  core::AxisArray joint_error_rad{NAN, NAN, NAN, NAN};
  double position_error_max_deg = NAN;
  double positioning_time_s = NAN;
  bool success = false;
  double time_s = NAN;
  int steps = 0;
  double terminal_error_m = NAN;
  double pitch_change_deg = NAN;
  double handoff_s = NAN;
  std::string error;
  std::vector<std::string> clamped;  // initial joints clamped into the machine's ranges
};

double Mean(const std::vector<double>& v) {
  return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}
double SampleSd(const std::vector<double>& v) {
  if (v.size() < 2) return NAN;
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

struct Summary {
  int tasks = 0, ran = 0, successes = 0;
  std::vector<double> times, errors;
};
Summary Summarize(const std::vector<TaskResult>& rs, int which /* 0 approach 1 transport 2 all */) {
  Summary s;
  for (const auto& r : rs) {
    if (which != 2 && int(r.transport) != which) continue;
    ++s.tasks;
    if (!r.ran) continue;
    ++s.ran;
    if (r.success) {
      ++s.successes;
      s.times.push_back(r.time_s);
    }
    s.errors.push_back(r.terminal_error_m);
  }
  return s;
}

void PrintSummaryRow(const char* label, const Summary& s) {
  if (s.tasks == 0) return;
  std::printf("  %-10s %4d/%-4d %4d  %6.1f%%   %6.2f ± %4.2f s   %6.1f cm\n", label, s.successes,
              s.tasks, s.ran, 100.0 * s.successes / s.tasks, Mean(s.times), SampleSd(s.times),
              100 * Mean(s.errors));
}

void SummaryJson(JsonWriter* j, std::string_view key, const Summary& s) {
  j->BeginObject(key)
      .Int("tasks", s.tasks)
      .Int("ran", s.ran)
      .Int("successes", s.successes)
      .Num("success_rate", s.tasks ? double(s.successes) / s.tasks : NAN)
      .Num("time_mean_s", Mean(s.times))
      .Num("time_sd_s", SampleSd(s.times))
      .Num("terminal_error_mean_m", Mean(s.errors))
      .EndObject();
}

std::vector<std::string> SplitNames(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s + ",") {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  return out;
}

}  // namespace

int Tasks(const std::vector<std::string>& args) {
  Flags f("tasks");
  CommonFlags(&f);
  f.Value("--tasks").Value("--only").Value("--position-tol").Value("--position-timeout");
  if (!f.Parse(args)) {
    std::fputs(kTrackerUsage, stdout);
    return 0;
  }
  f.Require("--tasks", "a task file, e.g. assets/tasks/p01_p10.yaml");
  const double tol_rad = core::DegToRad(f.Number("--position-tol", 2.0, 0.05, 30.0));
  const double position_timeout_s = f.Number("--position-timeout", 30.0, 1.0, 600.0);
  const std::string tasks_path = f.Get("--tasks");
  const planning::TaskFile file = planning::LoadTaskFile(tasks_path);
  std::vector<const planning::WaypointTask*> selected;
  if (f.Has("--only")) {
    const auto names = SplitNames(f.Get("--only"));
    if (names.empty()) f.Fail("--only: expected NAME[,NAME...], got '" + f.Get("--only") + "'");
    std::set<std::string> seen;
    for (const auto& n : names) {
      const planning::WaypointTask* t = file.Find(n);
      if (!t) {
        std::string known;
        for (const auto& k : file.tasks) known += (known.empty() ? "" : ", ") + k.name;
        f.Fail("--only: no task '" + n + "' in " + tasks_path + " (it has: " + known + ")");
      }
      if (seen.insert(n).second) selected.push_back(t);
    }
  } else {
    for (const auto& t : file.tasks) selected.push_back(&t);
  }

  Setup setup;
  if (!LoadSetup(f, "tasks", &setup)) return 1;
  StopSignals signals;
  Session session;
  std::string why;
  if (!OpenSession(setup, &session, &why)) {
    std::printf("tasks: %s\ntasks: FAILED\n", why.c_str());
    return 1;
  }
  std::printf("port: %s; policy: %s; tasks: %s (%zu of %zu)\n", setup.port.c_str(),
              setup.policy_path.c_str(), tasks_path.c_str(), selected.size(), file.tasks.size());

  const core::Kinematics& kin = core::Kinematics::Default();
  const hydraulics::Linkage linkage(setup.params.linkage);
  const planning::IkSolver ik(kin, planning::BoundsFromLinkage(linkage, setup.planner.ik),
                              setup.planner.ik);
  const planning::AxisLimits limits = planning::AxisLimitsFromParams(setup.params);
  mission::FollowerConfig follower_cfg;
  follower_cfg.timeout_s = position_timeout_s;
  follower_cfg.final_tolerance_m = 0.001;
  follower_cfg.final_tolerance_rad = 0.006;
  const double period = session.link->control_period_s();

  std::vector<TaskResult> results;
  bool stopped = false;
  for (const planning::WaypointTask* t : selected) {
    TaskResult res;
    res.name = t->name;
    res.transport = t->waypoints.mode == planning::TaskMode::kTransport;
    if (stopped) {
      res.error = "not run (motion stopped by a fault)";
      results.push_back(res);
      continue;
    }
    // The task's initial joints, as strokes and yaw.
    core::MachineState now;
    session.motion->Read(&now);
    core::JointArray q0;
    if (t->initial_joints) {
      q0 = *t->initial_joints;
    } else {
      const planning::IkResult ikr =
          ik.Solve(t->initial_tip, t->initial_pitch, planning::JointsOf(now));
      if (!ikr.position_reachable) {
        res.error = "initial tip not reachable: " + ikr.reason;
        std::printf("  %-6s skipped: %s\n", t->name.c_str(), res.error.c_str());
        results.push_back(res);
        continue;
      }
      q0 = ikr.q;
    }
    // As the simulator starts a task (SimMachine::Reset), strokes and yaw outside the machine's
    // ranges are clamped to their ends; the clamped pose is the one positioned and checked.
    mission::JointWaypoint target;
    target.label = "initial";
    target.hold_s = 0.2;
    for (int a = 0; a < 3; ++a) {
      const core::Axis ax = core::Axis(a);
      const double cyl = linkage.CylinderFromJoint(ax, q0[a]);
      target.pos[a] = std::clamp(cyl, linkage.StrokeMin(ax), linkage.StrokeMax(ax));
      if (target.pos[a] != cyl) {
        const double q = linkage.JointFromCylinder(ax, target.pos[a]);
        char b[160];
        std::snprintf(b, sizeof b, "%s %.4f -> %.4f rad (stroke end)", core::kAxisNames[a].data(),
                      q0[a], q);
        res.clamped.push_back(b);
        q0[a] = q;
      }
    }
    const double swing_limit = setup.params.linkage.swing_limit_rad;
    target.pos[core::kSwing] = std::clamp(q0[core::kSwing], -swing_limit, swing_limit);
    if (target.pos[core::kSwing] != q0[core::kSwing]) {
      char b[160];
      std::snprintf(b, sizeof b, "swing %.4f -> %.4f rad (swing limit)", q0[core::kSwing],
                    target.pos[core::kSwing]);
      res.clamped.push_back(b);
      q0[core::kSwing] = target.pos[core::kSwing];
    }
    for (const auto& c : res.clamped)
      std::printf("  %-6s initial joints clamped as in simulation: %s\n", t->name.c_str(),
                  c.c_str());

    // 1. Position (owner "positioner").
    std::printf("  %-6s positioning ...\n", t->name.c_str());
    std::fflush(stdout);
    mission::WaypointFollower follower({target}, follower_cfg, limits);
    const int max_cycles = int(std::ceil((position_timeout_s + 1.0) / period));
    const mission::LoopRun pr =
        mission::RunOwnedLoop(session.motion.get(), kPositionerOwner, CommandMode::kVelocity,
                              &follower, max_cycles, "positioning did not finish");
    core::MachineState s;
    session.motion->Read(&s);
    res.positioning_time_s = pr.duration_s;
    double max_err = 0;
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      const double q = a < 3 ? s.joint_rad[a] : s.swing_rad;
      res.joint_error_rad[a] = q - q0[a];
      max_err = std::max(max_err, std::abs(res.joint_error_rad[a]));
    }
    res.position_error_max_deg = Deg(max_err);
    if (!pr.ok) {
      res.error = "positioning: " + pr.error;
      stopped = true;
      std::printf("  %-6s positioning FAILED: %s\n", t->name.c_str(), pr.error.c_str());
      results.push_back(res);
      continue;
    }
    res.positioned = max_err <= tol_rad;
    if (!res.positioned) {
      char b[160];
      std::snprintf(b, sizeof b, "not positioned: joint error %.2f deg > %.2f deg after %.1f s",
                    Deg(max_err), Deg(tol_rad), pr.duration_s);
      res.error = b;
      std::printf("  %-6s %s\n", t->name.c_str(), b);
      results.push_back(res);
      continue;
    }

    // 2. Track (owner "rl_tracker"; the handoff confirms the positioner's terminal zero).
    policy::TrackerRunner runner(
        setup.mlp, mission::TrackerRunnerConfigFor(setup.policy_params, setup.smoothing,
                                                   setup.episode_time_s, period, setup.timeout_s));
    const double pitch0 = s.bucket_pitch_rad;
    const int faults_before = session.motion->fault_count();
    const std::size_t handoffs_before = session.motion->handoffs().size();
    const mission::TrackerMotionResult r =
        mission::RunTracker(session.motion.get(), &runner, mission::TrackerTaskFrom(t->waypoints));
    session.motion->Read(&s);
    if (session.motion->handoffs().size() > handoffs_before)
      res.handoff_s = session.motion->handoffs().back().handoff_s();
    res.ran = true;
    res.success = r.ok;
    res.time_s = r.duration_s;
    res.steps = r.steps;
    res.terminal_error_m = r.final_distance_m;
    res.pitch_change_deg = Deg(std::abs(core::AngleDiff(s.bucket_pitch_rad, pitch0)));
    res.error = r.error;
    if (session.motion->fault_count() > faults_before || session.guarded->interrupted() ||
        !session.motion->owned()) {
      stopped = true;
      res.ran = false;
      res.success = false;
    }
    char handoff[32] = "-";
    if (std::isfinite(res.handoff_s))
      std::snprintf(handoff, sizeof handoff, "%.3f s", res.handoff_s);
    std::printf(
        "  %-6s %-9s %s  %5.2f s  %5.1f cm  pitch change %5.1f deg  positioned %.2f deg in "
        "%.1f s  handoff %s%s%s\n",
        t->name.c_str(), res.transport ? "transport" : "approach",
        res.success ? "done  " : "FAILED", res.time_s, 100 * res.terminal_error_m,
        res.pitch_change_deg, res.position_error_max_deg, res.positioning_time_s, handoff,
        res.success ? "" : ": ", res.success ? "" : res.error.c_str());
    std::fflush(stdout);
    results.push_back(res);
  }

  std::string release_error;
  double safe_zero_s = NAN;
  const bool released = ReleaseAndWait(&session, &release_error, &safe_zero_s);
  const std::string fault = FaultText(session);
  if (!fault.empty()) std::printf("fault: %s\n", fault.c_str());
  if (!released) std::printf("release: FAILED: %s\n", release_error.c_str());

  const Summary sa = Summarize(results, 0), st = Summarize(results, 1), all = Summarize(results, 2);
  std::printf("\nRL Tracker on the machine (%s, %s)\n  %-10s %9s %4s  %7s   %-15s   %s\n",
              setup.policy_path.c_str(), setup.port.c_str(), "mode", "success", "ran", "rate",
              "time (s)", "terminal error");
  PrintSummaryRow("approach", sa);
  PrintSummaryRow("transport", st);
  PrintSummaryRow("all", all);
  const LoopTimer::Stats timing = session.guarded->timer.stats();
  PrintLoopTiming(timing);

  JsonWriter j;
  j.BeginObject()
      .Str("command", "tasks")
      .Str("port", setup.port)
      .Str("policy", setup.policy_path)
      .Str("tasks_file", tasks_path)
      .Num("episode_time_s", setup.episode_time_s)
      .Num("timeout_s", setup.timeout_s)
      .Num("position_tolerance_deg", Deg(tol_rad))
      .Int("tasks", all.tasks)
      .Int("ran", all.ran)
      .Int("successes", all.successes)
      .Num("success_rate", all.tasks ? double(all.successes) / all.tasks : NAN)
      .Num("time_mean_s", Mean(all.times))
      .Num("terminal_error_mean_m", Mean(all.errors));
  SummaryJson(&j, "approach", sa);
  SummaryJson(&j, "transport", st);
  j.BeginArray("results");
  for (const auto& r : results) {
    j.BeginObject()
        .Str("name", r.name)
        .Str("mode", r.transport ? "transport" : "approach")
        .Bool("positioned", r.positioned)
        .Vec("joint_error_rad", {r.joint_error_rad.begin(), r.joint_error_rad.end()})
        .Num("position_error_max_deg", r.position_error_max_deg)
        .Num("positioning_time_s", r.positioning_time_s)
        .Bool("ran", r.ran)
        .Bool("success", r.success)
        .Num("time_s", r.time_s)
        .Int("steps", r.steps)
        .Num("terminal_error_m", r.terminal_error_m)
        .Num("pitch_change_deg", r.pitch_change_deg)
        .Num("handoff_s", r.handoff_s)
        .StrVec("initial_joints_clamped", r.clamped)
        .Str("error", r.error)
        .EndObject();
  }
  j.EndArray().BeginArray("handoffs");
  for (const auto& h : session.motion->handoffs()) HandoffJson(&j, h);
  j.EndArray().Bool("released", released).Num("safe_zero_after_s", safe_zero_s);
  LoopTimingJson(&j, timing);
  FaultJson(&j, session);
  j.EndObject();
  WriteJson(setup.json_path, j);

  const bool ok = !stopped && released && fault.empty();
  std::printf("tasks: %s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace autodig::deploy::tools

#include "autodig/eval/tracker_protocols.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "autodig/core/kinematics.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/ik.h"
#include "autodig/sim/sim_machine.h"

namespace autodig::eval {

double Mean(const std::vector<double>& v) {
  return v.empty() ? std::numeric_limits<double>::quiet_NaN()
                   : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

double SampleSd(const std::vector<double>& v) {
  if (v.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

EpisodeResult RunPolicyEpisode(envs::TrackerEnv& env, policy::Mlp& mlp,
                               const envs::EpisodeSpec& spec, std::mt19937_64& rng) {
  env.Reset(spec, rng);
  const double pitch0 = env.state().bucket_pitch_rad;
  float action[policy::kTrackerActDim];
  while (!env.done()) {
    mlp.Forward(env.observation(), action);
    env.Step(action);
  }
  EpisodeResult r;
  r.transport = spec.task.mode == policy::TaskMode::kTransport;
  r.success = env.success();
  r.time_s = env.steps() * env.machine().control_period_s();
  r.terminal_error_m = (spec.task.points.back() - env.state().tip_pos_m).norm();
  r.pitch_change_rad = std::abs(core::AngleDiff(env.state().bucket_pitch_rad, pitch0));
  return r;
}

envs::EpisodeSpec SpecFromTask(const planning::WaypointTask& t,
                               const hydraulics::MachineParams& machine) {
  envs::EpisodeSpec s;
  if (t.initial_joints) {
    s.q0 = *t.initial_joints;
  } else {
    hydraulics::Linkage linkage(machine.linkage);
    planning::IkSolver ik(core::Kinematics::Default(), planning::BoundsFromLinkage(linkage, {}));
    planning::IkResult r = ik.Solve(t.initial_tip, t.initial_pitch);
    if (!r.position_reachable)
      throw std::runtime_error("task " + t.name + ": initial tip not reachable: " + r.reason);
    s.q0 = r.q;
  }
  s.task.points = t.waypoints.points;
  s.task.mode = t.waypoints.mode == planning::TaskMode::kTransport ? policy::TaskMode::kTransport
                                                                   : policy::TaskMode::kApproach;
  s.task.target_pitch_rad = t.waypoints.target_pitch;
  s.task.intermediate_tol_m = t.waypoints.intermediate_tolerance_m;
  s.task.endpoint_tol_m = t.waypoints.endpoint_tolerance_m;
  s.payload_kg = s.task.mode == policy::TaskMode::kTransport ? 6.5 : 0.0;
  s.randomize = false;
  return s;
}

std::vector<EpisodeResult> RunHeldOut(const envs::TrackerEnvConfig& cfg, policy::Mlp& mlp,
                                      int episodes, std::uint64_t seed, double intermediate_tol_m,
                                      double endpoint_tol_m,
                                      const std::function<void(int done)>& on_episode) {
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg);
  envs::TrackerEnv env(sim::SimWorld::Default(), machine, cfg);
  std::mt19937_64 rng(seed);
  std::vector<EpisodeResult> out;
  for (int i = 0; i < episodes; ++i) {
    envs::EpisodeSpec spec = env.SampleEpisode(rng);
    spec.task.intermediate_tol_m = intermediate_tol_m;
    spec.task.endpoint_tol_m = endpoint_tol_m;
    out.push_back(RunPolicyEpisode(env, mlp, spec, rng));
    if (on_episode) on_episode(i + 1);
  }
  return out;
}

std::vector<EpisodeResult> RunTaskFile(envs::TrackerEnvConfig cfg, policy::Mlp& mlp,
                                       const planning::TaskFile& tf, double timeout_s) {
  cfg.timeout_s = timeout_s;  // the progress feature keeps the trained episode length
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg);
  envs::TrackerEnv env(sim::SimWorld::Default(), machine, cfg);
  std::mt19937_64 rng(1);
  std::vector<EpisodeResult> out;
  for (const auto& t : tf.tasks) {
    EpisodeResult r = RunPolicyEpisode(env, mlp, SpecFromTask(t, machine), rng);
    r.name = t.name;
    out.push_back(r);
  }
  return out;
}

SuccessSummary Summarize(const std::vector<EpisodeResult>& results) {
  SuccessSummary s;
  std::vector<double> times, errs;
  for (const auto& r : results) {
    ++s.episodes;
    if (r.success) {
      ++s.successes;
      times.push_back(r.time_s);
    }
    errs.push_back(r.terminal_error_m);
  }
  s.time_mean_s = Mean(times);
  s.time_sd_s = SampleSd(times);
  s.terminal_error_mean_m = Mean(errs);
  return s;
}

std::vector<core::JointArray> MotionTrialStarts(const hydraulics::Linkage& linkage,
                                                double pitch_rad) {
  const core::JointArray q0s[5] = {{0.55, 1.75, 3.10, 0.0},
                                   {0.40, 1.95, 3.00, 0.25},
                                   {0.70, 1.55, 3.25, -0.25},
                                   {0.50, 2.05, 2.85, 0.45},
                                   {0.65, 1.65, 3.15, -0.45}};
  const core::Kinematics& kin = core::Kinematics::Default();
  std::vector<core::JointArray> out;
  for (core::JointArray q : q0s) {
    // Pitch falls one for one with the bucket angle.
    q[core::kBucket] += core::AngleDiff(kin.Pitch(q), pitch_rad);
    for (int a = 0; a < 3; ++a)
      q[a] = std::clamp(q[a], linkage.JointMin(core::Axis(a)), linkage.JointMax(core::Axis(a)));
    out.push_back(q);
  }
  return out;
}

namespace {
void AddTrial(MotionSummary* s, bool ok, double time, double err_m, double dpitch) {
  ++s->trials;
  s->successes += ok;
  if (ok) s->times.push_back(time);
  s->errors_cm.push_back(100 * err_m);
  s->pitch_deg.push_back(core::RadToDeg(dpitch));
}
}  // namespace

MotionResult RunMotionProtocol(envs::TrackerEnvConfig cfg, policy::Mlp& mlp, double tol,
                               double timeout) {
  cfg.timeout_s = timeout;  // the progress feature keeps the trained episode length
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg);
  hydraulics::Linkage linkage(machine.linkage);
  const core::Kinematics& kin = core::Kinematics::Default();
  struct Trial {
    core::JointArray q0;
    Eigen::Vector3d start, target;
  };
  std::vector<Trial> trials;
  for (const auto& q : MotionTrialStarts(linkage, core::DegToRad(cfg.tasks.approach_pitch_deg))) {
    Trial t{q, kin.Tip(q), {}};
    // 45 deg upward in the sagittal plane, radially outward from the swing axis.
    Eigen::Vector3d radial = t.start - kin.swing_axis();
    radial.z() = 0;
    radial.normalize();
    t.target = t.start + 0.10 * (std::cos(core::kPi / 4) * radial +
                                 std::sin(core::kPi / 4) * Eigen::Vector3d::UnitZ());
    trials.push_back(t);
  }
  std::mt19937_64 rng(1);
  MotionResult out;
  envs::TrackerEnv env(sim::SimWorld::Default(), machine, cfg);
  for (const auto& t : trials) {
    envs::EpisodeSpec spec;
    spec.q0 = t.q0;
    spec.randomize = false;
    spec.task.mode = policy::TaskMode::kApproach;
    spec.task.target_pitch_rad = kin.Pitch(t.q0);  // hold the initial pitch
    spec.task.points = {t.start, 0.5 * (t.start + t.target), t.target};
    spec.task.intermediate_tol_m = cfg.tasks.intermediate_tol_m;
    spec.task.endpoint_tol_m = tol;
    EpisodeResult r = RunPolicyEpisode(env, mlp, spec, rng);
    AddTrial(&out.rl, r.success, r.time_s, r.terminal_error_m, r.pitch_change_rad);
  }

  sim::SimMachine m(sim::SimWorld::Default(), machine, cfg.sim);
  planning::DlsController ctl(kin, m.linkage(), planning::AxisLimitsFromParams(machine),
                              planning::BoundsFromLinkage(m.linkage(), {}));
  for (const auto& t : trials) {
    m.ResetJoints(t.q0);
    m.Activate(core::CommandMode::kVelocity);
    core::MachineState s;
    m.Read(&s);
    const double pitch0 = s.bucket_pitch_rad;
    const int max_cycles = int(timeout / m.control_period_s());
    int c = 0;
    bool ok = false;
    for (; c < max_cycles; ++c) {
      if ((s.tip_pos_m - t.target).norm() <= tol) {
        ok = true;
        break;
      }
      m.Write(ctl.Step(s, t.target, pitch0));
      m.Cycle();
      m.Read(&s);
    }
    AddTrial(&out.dls, ok, c * m.control_period_s(), (s.tip_pos_m - t.target).norm(),
             std::abs(core::AngleDiff(s.bucket_pitch_rad, pitch0)));
  }
  return out;
}

}  // namespace autodig::eval

#include "autodig/eval/tracker_protocols.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "autodig/core/files.h"
#include "autodig/core/kinematics.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/ik.h"
#include "autodig/sim/sim_machine.h"
#include "plot.h"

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
                               const envs::EpisodeSpec& spec, std::mt19937_64& rng,
                               const std::function<void(const envs::TrackerEnv&)>& on_step) {
  env.Reset(spec, rng);
  const double pitch0 = env.state().bucket_pitch_rad;
  if (on_step) on_step(env);
  float action[policy::kTrackerActDim];
  while (!env.done()) {
    mlp.Forward(env.observation(), action);
    env.Step(action);
    if (on_step) on_step(env);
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

std::vector<EpisodeResult> RunTaskFile(
    envs::TrackerEnvConfig cfg, policy::Mlp& mlp, const planning::TaskFile& tf, double timeout_s,
    const std::function<void(int index, const envs::TrackerEnv&)>& on_step) {
  cfg.timeout_s = timeout_s;  // the progress feature keeps the trained episode length
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg);
  envs::TrackerEnv env(sim::SimWorld::Default(), machine, cfg);
  std::mt19937_64 rng(1);
  std::vector<EpisodeResult> out;
  for (const auto& t : tf.tasks) {
    const int index = int(out.size());
    std::function<void(const envs::TrackerEnv&)> hook;
    if (on_step) hook = [&](const envs::TrackerEnv& e) { on_step(index, e); };
    EpisodeResult r = RunPolicyEpisode(env, mlp, SpecFromTask(t, machine), rng, hook);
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

void MotionTrace::Add(double t, const core::MachineState& s, const Eigen::Vector3d& target,
                      double pitch0_rad) {
  t_s.push_back(t);
  distance_m.push_back((s.tip_pos_m - target).norm());
  pitch_change_deg.push_back(core::RadToDeg(core::AngleDiff(s.bucket_pitch_rad, pitch0_rad)));
  tip.push_back(s.tip_pos_m);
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
  const double period = env.machine().control_period_s();
  for (const auto& t : trials) {
    envs::EpisodeSpec spec;
    spec.q0 = t.q0;
    spec.randomize = false;
    spec.task.mode = policy::TaskMode::kApproach;
    spec.task.target_pitch_rad = kin.Pitch(t.q0);  // hold the initial pitch
    spec.task.points = {t.start, 0.5 * (t.start + t.target), t.target};
    spec.task.intermediate_tol_m = cfg.tasks.intermediate_tol_m;
    spec.task.endpoint_tol_m = tol;
    MotionTrace tr;
    double pitch0 = 0;
    const EpisodeResult r = RunPolicyEpisode(env, mlp, spec, rng, [&](const envs::TrackerEnv& e) {
      if (e.steps() == 0) pitch0 = e.state().bucket_pitch_rad;
      tr.Add(e.steps() * period, e.state(), t.target, pitch0);
    });
    AddTrial(&out.rl, r.success, r.time_s, r.terminal_error_m, r.pitch_change_rad);
    out.rl_traces.push_back(std::move(tr));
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
    MotionTrace tr;
    for (; c < max_cycles; ++c) {
      tr.Add(c * m.control_period_s(), s, t.target, pitch0);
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
    out.dls_traces.push_back(std::move(tr));
  }
  out.tolerance_m = tol;
  return out;
}

namespace {

const cv::Scalar kRl(200, 90, 30), kDls(40, 140, 40);
using plot::Axes;
using plot::kFrame;
using plot::kInk;
using plot::Num;
using plot::Text;

}  // namespace

void WriteMotionPng(const MotionResult& res, const std::string& path, const std::string& title) {
  const int n = int(std::min(res.rl_traces.size(), res.dls_traces.size()));
  const int row_h = 170, top = 60, W = 1200, H = top + std::max(1, n) * row_h + 20;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(img, title, {20, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.6, kInk, 2, cv::LINE_AA);
  Text(img, "RL Tracker", {20, 50}, 0.5, kRl);
  Text(img, "DLS", {140, 50}, 0.5, kDls);
  Text(img, "dashed: success radius " + Num(100 * res.tolerance_m, 0) + " cm", {220, 50}, 0.45);
  const core::Kinematics& kin = core::Kinematics::Default();
  for (int i = 0; i < n; ++i) {
    const MotionTrace &a = res.rl_traces[std::size_t(i)], &b = res.dls_traces[std::size_t(i)];
    double t_max = 1.0, p_abs = 2.0;
    for (const auto* tr : {&a, &b}) {
      if (!tr->t_s.empty()) t_max = std::max(t_max, tr->t_s.back());
      for (double p : tr->pitch_change_deg) p_abs = std::max(p_abs, std::abs(p));
    }
    t_max = std::min(t_max, 30.0);
    const int y = top + i * row_h + 20;
    Axes d{{80, y, 420, row_h - 55}, 0, t_max, 0, 0.12};
    d.Draw(img, "time [s]", "trial " + std::to_string(i + 1) + ": distance to target [m]", 2);
    const int yt = d.py(res.tolerance_m);
    for (int x = d.r.x; x < d.r.x + d.r.width; x += 12)
      cv::line(img, {x, yt}, {std::min(x + 6, d.r.x + d.r.width), yt}, kFrame, 1);
    d.Line(img, b.t_s, b.distance_m, kDls);
    d.Line(img, a.t_s, a.distance_m, kRl);
    Axes p{{570, y, 300, row_h - 55}, 0, t_max, -p_abs, p_abs};
    p.Draw(img, "time [s]", "pitch change [deg]", 1);
    p.Line(img, b.t_s, b.pitch_change_deg, kDls);
    p.Line(img, a.t_s, a.pitch_change_deg, kRl);
    // Tip path in the sagittal plane: radial distance from the swing axis against height.
    auto radial = [&](const Eigen::Vector3d& q) { return (q - kin.swing_axis()).head<2>().norm(); };
    double r0 = 1e9, r1 = -1e9, z0 = 1e9, z1 = -1e9;
    for (const auto* tr : {&a, &b})
      for (const auto& q : tr->tip) {
        r0 = std::min(r0, radial(q)), r1 = std::max(r1, radial(q));
        z0 = std::min(z0, q.z()), z1 = std::max(z1, q.z());
      }
    const double span = std::max({r1 - r0, z1 - z0, 0.12}) + 0.02;
    const double rc = 0.5 * (r0 + r1), zc = 0.5 * (z0 + z1);
    Axes s{{940, y, row_h - 55, row_h - 55},
           rc - span / 2,
           rc + span / 2,
           zc - span / 2,
           zc + span / 2};
    s.Draw(img, "radial [m]", "tip path (height [m])", 2, 2);
    for (const auto* tr : {&b, &a}) {
      std::vector<double> xs, zs;
      for (const auto& q : tr->tip) xs.push_back(radial(q)), zs.push_back(q.z());
      s.Line(img, xs, zs, tr == &a ? kRl : kDls);
    }
  }
  plot::WritePng(img, path);
}

}  // namespace autodig::eval

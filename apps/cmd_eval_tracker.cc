// autodig eval tracker / eval motion: the RL Tracker on held-out tasks and the paper's Table II
// protocol (RL Tracker vs the DLS baseline).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "autodig/core/files.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/ik.h"
#include "autodig/planning/task_file.h"
#include "autodig/sim/mujoco_util.h"
#include "cli.h"
#include "json.h"
#include "tracker_setup.h"

namespace autodig::apps {
namespace {

struct EpisodeResult {
  std::string name;
  bool transport = false;
  bool success = false;
  double time_s = 0;            // tracking time (to completion, or the whole episode)
  double terminal_error_m = 0;  // distance to the final waypoint at the end
  double pitch_change_rad = 0;  // |pitch_end - pitch_start|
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

// Runs the policy on one episode until completion or the time limit.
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

envs::EpisodeSpec SpecFromTask(const planning::WaypointTask& t, const planning::IkSolver& ik) {
  envs::EpisodeSpec s;
  if (t.initial_joints) {
    s.q0 = *t.initial_joints;
  } else {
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

void PrintSummary(const char* label, const std::vector<EpisodeResult>& rs) {
  int n = 0, ok = 0;
  std::vector<double> times, errs;
  for (const auto& r : rs) {
    ++n;
    if (r.success) {
      ++ok;
      times.push_back(r.time_s);
    }
    errs.push_back(r.terminal_error_m);
  }
  if (n == 0) return;
  std::printf("  %-10s %4d/%-4d  %6.1f%%   %6.2f ± %4.2f s   %6.1f cm\n", label, ok, n,
              100.0 * ok / n, Mean(times), SampleSd(times), 100 * Mean(errs));
}

int EvalTracker(const std::vector<std::string>& argv) {
  Args args("eval tracker",
            "Success rate, tracking time and terminal error of a trained RL Tracker on held-out\n"
            "random three-waypoint tasks (approach and transport) or on a task file.");
  args.Opt("policy", "runs/tracker/policy.bin", "policy checkpoint")
      .Opt("tasks", "", "task file (YAML, e.g. assets/tasks/p01_p10.yaml); default: random tasks")
      .Opt("episodes", "200", "random held-out episodes")
      .Opt("seed", "1000000007", "seed of the held-out tasks (disjoint from training seeds)")
      .Opt("config", core::AssetPath("training/tracker.yaml"), "environment config")
      .Opt("timeout", "60",
           "tracking time limit of a --tasks task [s] (the machine's catalogs: 60 s; the "
           "episode-progress feature keeps the trained episode length); random tasks use the "
           "trained episode")
      .Opt("json", "", "write results as JSON");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  policy::Mlp mlp = LoadTrackerPolicy(args.Get("policy"));
  TrackerTrainConfig cfg = LoadTrackerTrainConfig(args.Get("config"));
  if (!args.Get("tasks").empty()) cfg.env.timeout_s = args.GetDouble("timeout");
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg.env);
  envs::TrackerEnv env(sim::SimWorld::Default(), machine, cfg.env);
  std::mt19937_64 rng(std::uint64_t(args.GetInt("seed")));
  std::vector<EpisodeResult> results;
  if (!args.Get("tasks").empty()) {
    planning::TaskFile tf = planning::LoadTaskFile(args.Get("tasks"));
    hydraulics::Linkage linkage(machine.linkage);
    planning::IkSolver ik(core::Kinematics::Default(), planning::BoundsFromLinkage(linkage, {}));
    for (const auto& t : tf.tasks) {
      EpisodeResult r = RunPolicyEpisode(env, mlp, SpecFromTask(t, ik), rng);
      r.name = t.name;
      std::printf("  %-6s %-9s %s  %5.2f s  %5.1f cm\n", t.name.c_str(),
                  r.transport ? "transport" : "approach", r.success ? "done  " : "FAILED", r.time_s,
                  100 * r.terminal_error_m);
      results.push_back(r);
    }
  } else {
    const long long n = args.GetInt("episodes");
    Progress progress("eval tracker", double(n));
    for (long long i = 0; i < n; ++i) {
      envs::EpisodeSpec spec = env.SampleEpisode(rng);
      // Held-out tasks use the paper's task tolerances (intermediate 40 cm, endpoint 25 cm).
      spec.task.intermediate_tol_m = cfg.env.tasks.intermediate_tol_m;
      spec.task.endpoint_tol_m = cfg.env.tasks.endpoint_tol_m;
      results.push_back(RunPolicyEpisode(env, mlp, spec, rng));
      progress.Update(double(i + 1));
    }
    progress.Finish();
  }
  std::vector<EpisodeResult> approach, transport;
  for (const auto& r : results) (r.transport ? transport : approach).push_back(r);
  std::printf("\nRL Tracker (%s)\n  %-10s %9s  %7s   %-15s   %s\n", args.Get("policy").c_str(),
              "mode", "success", "rate", "time (s)", "terminal error");
  PrintSummary("approach", approach);
  PrintSummary("transport", transport);
  PrintSummary("all", results);
  if (!args.Get("json").empty()) {
    int ok = 0;
    std::vector<double> times, errs;
    for (const auto& r : results) {
      ok += r.success;
      if (r.success) times.push_back(r.time_s);
      errs.push_back(r.terminal_error_m);
    }
    Json j;
    j.Begin()
        .Str("policy", args.Get("policy"))
        .Num("success_rate", results.empty() ? 0.0 : double(ok) / results.size())
        .Int("episodes", (long long)results.size())
        .Int("successes", ok)
        .Num("time_mean_s", Mean(times))
        .Num("terminal_error_mean_m", Mean(errs));
    for (auto* group : {&approach, &transport}) {
      int g_ok = 0;
      for (const auto& r : *group) g_ok += r.success;
      j.BeginObject(group == &approach ? "approach" : "transport")
          .Int("episodes", (long long)group->size())
          .Num("success_rate", group->empty() ? 0.0 : double(g_ok) / group->size())
          .End();
    }
    j.BeginArray("results");
    for (const auto& r : results)
      j.BeginObject()
          .Str("name", r.name)
          .Str("mode", r.transport ? "transport" : "approach")
          .Bool("success", r.success)
          .Num("time_s", r.time_s)
          .Num("terminal_error_m", r.terminal_error_m)
          .End();
    j.EndArray().End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
// Table II: five 10-cm moves at 45 deg upward from matched initial states.

struct MotionTrial {
  core::JointArray q0;
  Eigen::Vector3d start, target;
};

std::vector<MotionTrial> MotionTrials(const hydraulics::Linkage& linkage) {
  // Matched initial states spread over the digging region (empty bucket, approach-like pitch).
  const core::JointArray q0s[5] = {{0.55, 1.75, 3.10, 0.0},
                                   {0.40, 1.95, 3.00, 0.25},
                                   {0.70, 1.55, 3.25, -0.25},
                                   {0.50, 2.05, 2.85, 0.45},
                                   {0.65, 1.65, 3.15, -0.45}};
  const core::Kinematics& kin = core::Kinematics::Default();
  std::vector<MotionTrial> out;
  for (const auto& q : q0s) {
    MotionTrial t;
    t.q0 = q;
    for (int a = 0; a < 3; ++a)
      t.q0[a] = std::clamp(q[a], linkage.JointMin(core::Axis(a)), linkage.JointMax(core::Axis(a)));
    t.start = kin.Tip(t.q0);
    // 45 deg upward in the sagittal plane, radially outward from the swing axis.
    Eigen::Vector3d radial = t.start - kin.swing_axis();
    radial.z() = 0;
    radial.normalize();
    t.target = t.start + 0.10 * (std::cos(core::kPi / 4) * radial +
                                 std::sin(core::kPi / 4) * Eigen::Vector3d::UnitZ());
    out.push_back(t);
  }
  return out;
}

struct MotionSummary {
  int successes = 0, trials = 0;
  std::vector<double> times, errors_cm, pitch_deg;
};

void AddTrial(MotionSummary* s, bool ok, double time, double err_m, double dpitch) {
  ++s->trials;
  s->successes += ok;
  if (ok) s->times.push_back(time);
  s->errors_cm.push_back(100 * err_m);
  s->pitch_deg.push_back(core::RadToDeg(dpitch));
}

int EvalMotion(const std::vector<std::string>& argv) {
  Args args("eval motion",
            "The paper's Table II protocol: RL Tracker vs the damped-least-squares controller,\n"
            "five 10-cm moves at 45 deg upward from matched initial states, success within 2 cm\n"
            "in 30 s; tracking time (mean ± SD), terminal error, absolute pitch change.");
  args.Opt("policy", "runs/tracker/policy.bin", "RL Tracker checkpoint")
      .Opt("config", core::AssetPath("training/tracker.yaml"), "environment config")
      .Opt("tolerance", "0.02", "success radius [m]")
      .Opt("timeout", "30", "time limit per trial [s]")
      .Opt("json", "", "write results as JSON");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  const double tol = args.GetDouble("tolerance"), timeout = args.GetDouble("timeout");
  policy::Mlp mlp = LoadTrackerPolicy(args.Get("policy"));
  TrackerTrainConfig cfg = LoadTrackerTrainConfig(args.Get("config"));
  cfg.env.timeout_s = timeout;  // the progress feature keeps the trained episode length
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg.env);
  hydraulics::Linkage linkage(machine.linkage);
  const auto trials = MotionTrials(linkage);
  std::mt19937_64 rng(1);

  MotionSummary rl, dls;
  envs::TrackerEnv env(sim::SimWorld::Default(), machine, cfg.env);
  for (const auto& t : trials) {
    envs::EpisodeSpec spec;
    spec.q0 = t.q0;
    spec.randomize = false;
    spec.task.mode = policy::TaskMode::kApproach;
    spec.task.target_pitch_rad = core::Kinematics::Default().Pitch(t.q0);  // initial pitch
    spec.task.points = {t.start, 0.5 * (t.start + t.target), t.target};
    spec.task.intermediate_tol_m = cfg.env.tasks.intermediate_tol_m;
    spec.task.endpoint_tol_m = tol;
    EpisodeResult r = RunPolicyEpisode(env, mlp, spec, rng);
    AddTrial(&rl, r.success, r.time_s, r.terminal_error_m, r.pitch_change_rad);
  }

  sim::SimMachine m(sim::SimWorld::Default(), machine, cfg.env.sim);
  planning::DlsController ctl(core::Kinematics::Default(), m.linkage(),
                              planning::AxisLimitsFromParams(machine),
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
    AddTrial(&dls, ok, c * m.control_period_s(), (s.tip_pos_m - t.target).norm(),
             std::abs(core::AngleDiff(s.bucket_pitch_rad, pitch0)));
  }

  std::printf("\nEmpty-bucket 10-cm motion at 45 deg upward (Table II), %d trials per controller\n",
              rl.trials);
  std::printf("  %-30s %16s %16s %16s\n", "metric", "RL Tracker", "DLS", "paper RL / DLS");
  char a[64], b[64];
  std::snprintf(a, sizeof a, "%d/%d", rl.successes, rl.trials);
  std::snprintf(b, sizeof b, "%d/%d", dls.successes, dls.trials);
  std::printf("  %-30s %16s %16s %16s\n", "position success", a, b, "5/5 / 5/5");
  std::snprintf(a, sizeof a, "%.2f ± %.2f", Mean(rl.times), SampleSd(rl.times));
  std::snprintf(b, sizeof b, "%.2f ± %.2f", Mean(dls.times), SampleSd(dls.times));
  std::printf("  %-30s %16s %16s %16s\n", "tracking time (s)", a, b, "1.04±0.54/1.93±0.11");
  std::printf("  %-30s %16.2f %16.2f %16s\n", "terminal position error (cm)", Mean(rl.errors_cm),
              Mean(dls.errors_cm), "1.62 / 1.77");
  std::printf("  %-30s %16.2f %16.2f %16s\n", "absolute pitch change (deg)", Mean(rl.pitch_deg),
              Mean(dls.pitch_deg), "2.53 / 3.56");
  if (!args.Get("json").empty()) {
    Json j;
    j.Begin();
    for (auto* s : {&rl, &dls}) {
      j.BeginObject(s == &rl ? "rl" : "dls")
          .Int("successes", s->successes)
          .Int("trials", s->trials)
          .Num("time_mean_s", Mean(s->times))
          .Num("time_sd_s", SampleSd(s->times))
          .Num("terminal_error_cm", Mean(s->errors_cm))
          .Num("pitch_change_deg", Mean(s->pitch_deg))
          .Vec("times_s", s->times)
          .End();
    }
    j.End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return 0;
}

Register reg_eval_tracker("eval tracker",
                          "RL Tracker success rate, time and error on held-out tasks", EvalTracker);
Register reg_eval_motion("eval motion", "Table II: RL Tracker vs DLS on 10-cm moves at 45 deg",
                         EvalMotion);

}  // namespace
}  // namespace autodig::apps

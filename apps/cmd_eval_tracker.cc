// autodig eval tracker / eval motion: the RL Tracker on held-out tasks and the paper's Table II
// protocol (RL Tracker vs the DLS baseline).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "autodig/core/files.h"
#include "autodig/eval/tracker_protocols.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/ik.h"
#include "autodig/planning/task_file.h"
#include "autodig/sim/mujoco_util.h"
#include "cli.h"
#include "json.h"
#include "tracker_setup.h"

namespace autodig::apps {
namespace {

using eval::EpisodeResult;
using eval::Mean;
using eval::SampleSd;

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
      .Opt("tolerances", "",
           "held-out tasks' intermediate and endpoint tolerance [m] (default: the "
           "config's, the paper's 0.40 0.25; e.g. 0.10 0.05)",
           2)
      .Opt("seed", "1000000007", "seed of the held-out tasks (disjoint from training seeds)")
      .Opt("config", core::AssetPath("training/tracker.yaml"), "environment config")
      .Opt("timeout", "60",
           "tracking time limit of a --tasks task [s] (the machine's catalogs: 60 s; the "
           "episode-progress feature keeps the trained episode length); random tasks use the "
           "trained episode")
      .Opt("json", "", "write results as JSON")
      .Opt("trace", "",
           "with --tasks: write every control period of every task as CSV (tip, distances, "
           "pitch, normalized cylinder and swing velocities, the filtered actions)");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  policy::Mlp mlp = LoadTrackerPolicy(args.Get("policy"));
  TrackerTrainConfig cfg = LoadTrackerTrainConfig(args.Get("config"));
  if (args.Has("trace") && args.Get("tasks").empty())
    throw std::invalid_argument("--trace: needs --tasks (a task file)");
  std::vector<EpisodeResult> results;
  if (!args.Get("tasks").empty()) {
    const planning::TaskFile tf = planning::LoadTaskFile(args.Get("tasks"));
    std::string trace =
        "task,t_s,x_m,y_m,z_m,target_index,target_distance_m,final_distance_m,pitch_deg,"
        "v_boom,v_stick,v_bucket,v_swing,a_boom,a_stick,a_bucket,a_swing\n";
    std::function<void(int, const envs::TrackerEnv&)> on_step;
    if (args.Has("trace"))
      on_step = [&](int index, const envs::TrackerEnv& e) {
        const core::MachineState& s = e.state();
        const float* o = e.observation();
        char row[512];
        std::snprintf(
            row, sizeof row,
            "%s,%.3f,%.4f,%.4f,%.4f,%d,%.4f,%.4f,%.2f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,"
            "%.3f,%.3f\n",
            tf.tasks[std::size_t(index)].name.c_str(), e.steps() * cfg.env.sim.control_period_s,
            s.tip_pos_m.x(), s.tip_pos_m.y(), s.tip_pos_m.z(), e.progress().target_index(),
            e.progress().target_distance(), (e.task().points.back() - s.tip_pos_m).norm(),
            core::RadToDeg(s.bucket_pitch_rad), o[3], o[4], o[5], o[8], o[30], o[31], o[32], o[33]);
        trace += row;
      };
    results = eval::RunTaskFile(cfg.env, mlp, tf, args.GetDouble("timeout"), on_step);
    if (args.Has("trace")) {
      core::WriteFileAtomic(args.Get("trace"), trace);
      std::printf("wrote %s\n", args.Get("trace").c_str());
    }
    for (const auto& r : results)
      std::printf("  %-6s %-9s %s  %5.2f s  %5.1f cm\n", r.name.c_str(),
                  r.transport ? "transport" : "approach", r.success ? "done  " : "FAILED", r.time_s,
                  100 * r.terminal_error_m);
  } else {
    // Held-out tasks use the paper's task tolerances (intermediate 40 cm, endpoint 25 cm), or
    // those of --config, or --tolerances.
    double inter = cfg.env.tasks.intermediate_tol_m, end = cfg.env.tasks.endpoint_tol_m;
    if (args.Has("tolerances")) {
      const auto t = args.GetAll("tolerances");
      auto metres = [](const std::string& v) {
        std::size_t used = 0;
        double x = 0;
        try {
          x = std::stod(v, &used);
        } catch (const std::logic_error&) {
          used = 0;
        }
        if (used != v.size() || !(x > 0) || !std::isfinite(x))
          throw std::invalid_argument("--tolerances: expected two positive distances [m], got '" +
                                      v + "'");
        return x;
      };
      inter = metres(t[0]);
      end = metres(t[1]);
    }
    std::printf("held-out tasks at %.0f cm intermediate, %.0f cm endpoint tolerance\n", 100 * inter,
                100 * end);
    const int n = int(args.GetInt("episodes"));
    Progress progress("eval tracker", double(n));
    results = eval::RunHeldOut(cfg.env, mlp, n, std::uint64_t(args.GetInt("seed")), inter, end,
                               [&](int done) { progress.Update(double(done)); });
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

int EvalMotion(const std::vector<std::string>& argv) {
  Args args("eval motion",
            "The paper's Table II protocol: RL Tracker vs the damped-least-squares controller,\n"
            "five 10-cm moves at 45 deg upward from matched initial states, success within 2 cm\n"
            "in 30 s; tracking time (mean ± SD), terminal error, absolute pitch change.");
  args.Opt("policy", "runs/tracker/policy.bin", "RL Tracker checkpoint")
      .Opt("config", core::AssetPath("training/tracker.yaml"), "environment config")
      .Opt("tolerance", "0.02", "success radius [m]")
      .Opt("timeout", "30", "time limit per trial [s]")
      .Opt("json", "", "write results as JSON")
      .Opt("png", "", "write the trials' courses (distance, pitch, tip path; RL and DLS) as PNG");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  policy::Mlp mlp = LoadTrackerPolicy(args.Get("policy"));
  const TrackerTrainConfig cfg = LoadTrackerTrainConfig(args.Get("config"));
  const eval::MotionResult res =
      eval::RunMotionProtocol(cfg.env, mlp, args.GetDouble("tolerance"), args.GetDouble("timeout"));
  const eval::MotionSummary &rl = res.rl, &dls = res.dls;
  if (args.Has("png")) {
    eval::WriteMotionPng(res, args.Get("png"), "Table II trials: " + args.Get("policy"));
    std::printf("wrote %s\n", args.Get("png").c_str());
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
          .Vec("terminal_errors_cm", s->errors_cm)
          .Vec("pitch_changes_deg", s->pitch_deg)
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

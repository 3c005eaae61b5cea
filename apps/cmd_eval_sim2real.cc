// autodig eval sim2real: the paper's simulation-real task-completion comparison from two P01-P10
// result files (e.g. `eval tracker --tasks --json` and `autodig-deploy tasks --json`).
#include <cstdio>

#include "autodig/core/files.h"
#include "autodig/eval/sim2real.h"
#include "cli.h"
#include "json.h"

namespace autodig::apps {
namespace {

void DomainJson(Json* j, const char* key, const eval::DomainStats& s) {
  j->BeginObject(key)
      .Int("tasks", s.tasks)
      .Int("completed", s.completed)
      .Num("time_mean_s", s.time_mean_s)
      .Num("time_sd_s", s.time_sd_s)
      .Num("terminal_error_mean_m", s.error_mean_m)
      .Num("terminal_error_sd_m", s.error_sd_m)
      .End();
}

int EvalSim2Real(const std::vector<std::string>& argv) {
  Args args("eval sim2real",
            "Pairs the P01-P10 results of two domains by task name (the same policy weights) and\n"
            "prints the paper's comparison: per task completion, tracking duration (positioning\n"
            "and clean-up excluded) and 3-D terminal distance in both, mean +- SD over completed\n"
            "tasks, the mean paired difference (--real minus --sim), and a PNG with a line per\n"
            "pair, the terminal-distance axis around the 25-cm threshold. Inputs: the --json of\n"
            "`autodig eval tracker --tasks` or of `autodig-deploy tasks` (any two runs).");
  args.Opt("sim", "", "results of domain A (e.g. eval tracker --tasks ... --json)")
      .Opt("real", "", "results of domain B (e.g. autodig-deploy tasks ... --json)")
      .Opt("label-sim", "sim", "name of domain A in the table and the figure")
      .Opt("label-real", "real", "name of domain B")
      .Opt("threshold", "0.25", "completion threshold drawn in the figure [m]")
      .Opt("png", "sim2real.png", "figure (empty: none)")
      .Opt("json", "", "write the comparison as JSON");
  if (!args.Parse(argv)) return 0;
  if (args.Get("sim").empty() || args.Get("real").empty())
    throw std::invalid_argument("--sim FILE.json and --real FILE.json are required");
  const auto a = eval::ReadTaskOutcomes(args.Get("sim"));
  const auto b = eval::ReadTaskOutcomes(args.Get("real"));
  const eval::Sim2RealComparison c =
      eval::CompareSim2Real(a, b, args.Get("label-sim"), args.Get("label-real"));
  std::printf("%s", eval::FormatSim2Real(c).c_str());
  if (!args.Get("png").empty()) {
    eval::WriteSim2RealPng(c, args.Get("png"), args.GetDouble("threshold"));
    std::printf("wrote %s\n", args.Get("png").c_str());
  }
  if (!args.Get("json").empty()) {
    Json j;
    j.Begin().Str("sim", args.Get("sim")).Str("real", args.Get("real"));
    DomainJson(&j, "sim_stats", c.a);
    DomainJson(&j, "real_stats", c.b);
    j.Int("both_completed", c.both_completed)
        .Num("time_difference_mean_s", c.time_difference_mean_s)
        .Num("terminal_error_difference_mean_m", c.error_difference_mean_m);
    j.BeginArray("pairs");
    for (const auto& p : c.pairs)
      j.BeginObject()
          .Str("name", p.name)
          .Bool("sim_success", p.a.success)
          .Num("sim_time_s", p.a.time_s)
          .Num("sim_terminal_error_m", p.a.terminal_error_m)
          .Bool("real_success", p.b.success)
          .Num("real_time_s", p.b.time_s)
          .Num("real_terminal_error_m", p.b.terminal_error_m)
          .End();
    j.EndArray().End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return 0;
}

Register reg_sim2real("eval sim2real", "the simulation-real P01-P10 comparison of two result files",
                      EvalSim2Real);

}  // namespace
}  // namespace autodig::apps

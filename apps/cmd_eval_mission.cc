// autodig eval mission: the paper's Table IV in simulation. --runs continuous missions of
// --scoops scoops each (run i on the reset pile of seed i, exactly as `mission run --seed i`:
// a fresh simulated site per run), then the table (eval::RunMissionStudy): per run the scoops
// completed, payload per scoop, net mass, duration, interventions and return status, and the
// aggregate over the runs; --png the per-scoop payload figure, --json the study.
#include <cstdio>
#include <memory>

#include "autodig/core/files.h"
#include "autodig/eval/mission_study.h"
#include "cli.h"
#include "json.h"
#include "sim_site.h"

namespace autodig::apps {
namespace {

void WriteStudyJson(const std::string& path, const eval::MissionStudy& st,
                    const std::string& selector, bool rl) {
  Json j;
  j.Begin()
      .Str("dig", st.dig)
      .Str("motion", st.motion)
      .Str("selector", selector)
      .Bool("rl_tracker", rl)
      .Int("runs", int(st.rows.size()))
      .Int("scoops", st.scoops)
      .Int("scoops_completed", st.scoops_completed)
      .Num("total_kg", st.total_kg)
      .Num("payload_mean_kg", st.payload_mean_kg)
      .Num("payload_sd_kg", st.payload_sd_kg)
      .Num("run_mean_kg", st.run_mean_kg)
      .Num("run_sd_kg", st.run_sd_kg)
      .Num("duration_per_scoop_s", st.duration_per_scoop_s)
      .Vec("index_mean_kg", st.index_mean_kg)
      .Int("interventions", st.interventions)
      .Int("runs_returned", st.runs_returned);
  j.BeginArray("run");
  for (const eval::MissionRunRow& r : st.rows) {
    j.BeginObject()
        .Int("run", r.run)
        .Int("seed", (long long)r.seed)
        .Int("scoops_completed", r.scoops_completed)
        .Vec("payload_kg", r.payloads_kg)
        .Num("payload_mean_kg", r.payload_mean_kg)
        .Num("payload_sd_kg", r.payload_sd_kg)
        .Num("net_kg", r.net_kg)
        .Num("duration_s", r.duration_s)
        .Num("duration_per_scoop_s", r.duration_per_scoop_s)
        .Int("interventions", r.interventions)
        .Bool("returned", r.returned)
        .Str("status", r.status);
    j.BeginArray("failed");
    for (const std::string& f : r.failed) j.Str("", f);
    j.EndArray().End();
  }
  j.EndArray().End();
  core::WriteFileAtomic(path, j.str());
  std::printf("wrote %s\n", path.c_str());
}

int EvalMission(const std::vector<std::string>& argv) {
  Args args("eval mission",
            "The paper's Table IV: --runs continuous missions of --scoops scoops (run i on the\n"
            "reset pile of seed i, as `mission run --seed i`), each scoop selected from LiDAR\n"
            "maps, dug, carried, dumped and weighed. Prints per run: scoops completed, payload\n"
            "per scoop (mean +- SD), net mass, duration, interventions (failed stages) and the\n"
            "return status; then the aggregate over all runs. Approach and transport are the RL\n"
            "Tracker with --policy, else the scripted joint-space motions.");
  args.Opt("runs", "3", "missions (the paper: 3); run i uses pile seed i")
      .Opt("scoops", "5", "scoops per mission (the paper: 5)")
      .Opt("dig", "reference",
           "dig skill: reference (scripted operator dig) | fixed (Fixed Dig) | act (ACT, with "
           "--act-policy)")
      .Opt("selector", "temporal", "target selector: temporal | spatial | highest")
      .Opt("reset", "level", "pile reset: level | depression (the central depression)")
      .Opt("json", "", "write the study as JSON")
      .Opt("png", "", "write the per-scoop payload figure (payload per scoop by run) as PNG");
  AddSimSiteOptions(&args);
  if (!args.Parse(argv)) return 0;
  eval::MissionStudyConfig cfg;
  cfg.runs = int(args.GetInt("runs"));
  if (cfg.runs < 1) throw std::invalid_argument("--runs: expected at least 1");
  cfg.scoops = int(args.GetInt("scoops"));
  if (cfg.scoops < 1) throw std::invalid_argument("--scoops: expected at least 1");
  const DigChoice dig = ParseDigChoice(args.Get("dig"), "--dig");
  if (dig.act && args.Get("act-policy").empty())
    throw std::invalid_argument("--dig act needs --act-policy CKPT (an ACT checkpoint)");
  const std::string reset = args.Get("reset");
  if (reset != "level" && reset != "depression")
    throw std::invalid_argument("--reset: expected level or depression, got '" + reset + "'");
  sim::InstallMujocoHandlers();
  const SimSiteOptions options = SimSiteOptionsFrom(args);
  // The first run's site now: bad options (a missing policy or checkpoint) fail before any run.
  auto site = std::make_unique<SimSite>(options);
  const std::string selector_name =
      std::string(MakeSelector(args.Get("selector"), site->selector_config())->name());
  const bool rl = site->rl();
  cfg.dig = args.Get("dig");
  cfg.motion = rl ? "RL Tracker " + args.Get("policy") : "scripted";
  std::printf("eval mission: %d runs x %d scoops, dig %s, selector %s, motion %s, pile %s\n",
              cfg.runs, cfg.scoops, cfg.dig.c_str(), selector_name.c_str(), cfg.motion.c_str(),
              reset.c_str());
  std::fflush(stdout);
  const double wall0 = NowSeconds();
  double wall_run = wall0;
  const eval::MissionStudy st = eval::RunMissionStudy(
      cfg,
      [&](int run, std::uint64_t seed) {
        // A fresh site per run, so run i is `mission run --seed i` (the map builder's ground
        // reference and the machine clock start anew).
        if (!site) site = std::make_unique<SimSite>(options);
        site->Reset(reset, seed);
        std::unique_ptr<perception::TargetSelector> selector =
            MakeSelector(args.Get("selector"), site->selector_config());
        mission::SchedulerConfig sc;
        sc.scoops = cfg.scoops;
        sc.dig = dig.method;
        mission::MissionReport rep = site->Run(sc, selector.get(), /*print_stages=*/false, dig.act);
        site.reset();
        (void)run;
        return rep;
      },
      [&](const eval::MissionRunRow& r) {
        const double now = NowSeconds();
        std::printf("  S%d (seed %llu): %d/%d scoops, %.2f kg, %.1f s machine, %.1f s wall%s\n",
                    r.run, (unsigned long long)r.seed, r.scoops_completed, r.scoops, r.net_kg,
                    r.duration_s, now - wall_run,
                    r.returned ? "" : ("  (" + r.status + ")").c_str());
        std::fflush(stdout);
        wall_run = now;
      });
  std::printf("\n%s", eval::FormatMissionTable(st).c_str());
  std::printf("%.1f s wall\n", NowSeconds() - wall0);
  if (args.Has("png")) {
    eval::WriteMissionPng(st, args.Get("png"),
                          "Per-scoop payload: " + std::to_string(cfg.runs) + " runs x " +
                              std::to_string(cfg.scoops) + " scoops, dig " + cfg.dig + ", " +
                              (rl ? "RL Tracker " + args.Get("policy") : "scripted motion") +
                              ", selector " + selector_name);
    std::printf("wrote %s\n", args.Get("png").c_str());
  }
  if (args.Has("json")) WriteStudyJson(args.Get("json"), st, selector_name, rl);
  return st.runs_returned == int(st.rows.size()) ? 0 : 1;
}

Register reg_eval_mission("eval mission",
                          "Table IV: repeated five-scoop missions on reset piles, weighed per "
                          "scoop; interventions and return status",
                          EvalMission);

}  // namespace
}  // namespace autodig::apps

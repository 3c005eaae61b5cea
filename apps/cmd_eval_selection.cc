// autodig eval selection: the paper's physical target-selection comparison in simulation. Six
// pairs, three on leveled soil (F) and three on the central depression (D); each pair runs one
// complete cycle with the Temporal Target Selector and one with global highest-point selection,
// in alternating order, each on a freshly reset pile of the pair's seed, with the same dig skill,
// approach, transport and Fixed Dump. Prints the paper's table of net mass per cycle.
#include <cmath>
#include <cstdio>

#include "autodig/core/files.h"
#include "cli.h"
#include "json.h"
#include "sim_site.h"

namespace autodig::apps {
namespace {

int EvalSelection(const std::vector<std::string>& argv) {
  Args args("eval selection",
            "The physical target-selection comparison: --pairs pairs (half leveled soil F, half\n"
            "the central depression D), one cycle each with the Temporal Target Selector and with\n"
            "Highest in alternating order on freshly reset piles; net mass per cycle, paired\n"
            "differences, total and mean (the paper's table).");
  args.Opt("pairs", "6", "pairs (the first half F, the rest D; the paper: 6)")
      .Opt("dig", "reference",
           "dig skill: reference (scripted operator dig) | fixed | act (with --act-policy)")
      .Opt("seed", "1", "seed of pair 1's pile (pair i: seed + i - 1)")
      .Opt("json", "", "write the table as JSON");
  AddSimSiteOptions(&args);
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  const int pairs = int(args.GetInt("pairs"));
  if (pairs < 1) throw std::invalid_argument("--pairs: expected at least 1");
  const std::string dig = args.Get("dig");
  const DigChoice choice = ParseDigChoice(dig, "--dig");
  SimSite site(SimSiteOptionsFrom(args));
  const std::uint64_t seed = std::uint64_t(args.GetInt("seed"));
  std::printf("target-selection comparison: %d pairs, dig %s, motion %s\n", pairs, dig.c_str(),
              site.rl() ? "RL Tracker" : "scripted");
  struct Row {
    std::string surface;
    double temporal = 0, highest = 0;
    bool ok_t = false, ok_h = false;
  };
  std::vector<Row> rows(pairs);
  for (int p = 0; p < pairs; ++p) {
    Row& row = rows[p];
    row.surface = p < (pairs + 1) / 2 ? "F" : "D";
    for (int k = 0; k < 2; ++k) {
      const bool temporal = (k == 0) == (p % 2 == 0);  // alternating order
      auto selector = MakeSelector(temporal ? "temporal" : "highest", site.selector_config());
      mission::SchedulerConfig sc;
      sc.scoops = 1;
      sc.dig = choice.method;
      site.Reset(row.surface == "F" ? "level" : "depression", seed + std::uint64_t(p));
      const mission::MissionReport rep =
          site.Run(sc, selector.get(), /*print_stages=*/false, choice.act);
      const double kg = rep.ok ? rep.total_kg : 0.0;
      (temporal ? row.temporal : row.highest) = kg;
      (temporal ? row.ok_t : row.ok_h) = rep.ok;
      const auto& s = rep.scoops.back();
      std::printf("  P%d %s %-8s target (%5.2f, %5.2f, %5.2f)  %5.2f kg%s\n", p + 1,
                  row.surface.c_str(), temporal ? "Temporal" : "Highest", s.target.x(),
                  s.target.y(), s.target.z(), kg, rep.ok ? "" : ("  (" + rep.error + ")").c_str());
      std::fflush(stdout);
    }
  }
  std::printf("\n%-5s %-8s %10s %10s %11s\n", "Pair", "Surface", "Temporal", "Highest",
              "Difference");
  double tt = 0, th = 0;
  int positive = 0, ties = 0, completed = 0;
  for (int p = 0; p < pairs; ++p) {
    const Row& r = rows[p];
    const double d = r.temporal - r.highest;
    std::printf("P%-4d %-8s %10.2f %10.2f %+11.2f\n", p + 1, r.surface.c_str(), r.temporal,
                r.highest, d);
    tt += r.temporal;
    th += r.highest;
    positive += d > 1e-9;
    ties += std::abs(d) <= 1e-9;
    completed += r.ok_t + r.ok_h;
  }
  std::printf("%-14s %10.2f %10.2f %+11.2f\n", "Total", tt, th, tt - th);
  std::printf("%-14s %10.2f %10.2f %+11.3f\n", "Mean", tt / pairs, th / pairs, (tt - th) / pairs);
  std::printf(
      "%d of %d cycles complete; %d positive pairs, %d ties (paper: 40.10 vs 38.15 kg, "
      "mean +0.325 kg, four positive pairs and two ties)\n",
      completed, 2 * pairs, positive, ties);
  if (args.Has("json")) {
    Json j;
    j.Begin().Int("pairs", pairs).Str("dig", dig).Bool("rl_tracker", site.rl());
    j.BeginArray("rows");
    for (int p = 0; p < pairs; ++p)
      j.BeginObject()
          .Str("surface", rows[p].surface)
          .Num("temporal_kg", rows[p].temporal)
          .Num("highest_kg", rows[p].highest)
          .Bool("temporal_ok", rows[p].ok_t)
          .Bool("highest_ok", rows[p].ok_h)
          .End();
    j.EndArray()
        .Num("total_temporal_kg", tt)
        .Num("total_highest_kg", th)
        .Num("mean_difference_kg", (tt - th) / pairs)
        .Int("completed_cycles", completed)
        .End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return completed == 2 * pairs ? 0 : 1;
}

Register reg_eval_selection("eval selection",
                            "the target-selection comparison: Temporal vs Highest, one cycle each",
                            EvalSelection);

}  // namespace
}  // namespace autodig::apps

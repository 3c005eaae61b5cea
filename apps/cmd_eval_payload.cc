// autodig eval payload: the paper's digging-skill payload study in simulation. Paired five-scoop
// blocks of two digging skills on the same shared sequence of the five catalog targets, with the
// same approach, transport and Fixed Dump (RL Tracker with --policy, else scripted), each block
// on a freshly reset 0.30-m pile without intermediate leveling, each completed cycle weighed.
// Method A runs first in pairs 1 and 4, method B in pairs 2 and 3 (the paper's order). ACT is
// not built yet; the scripted reference dig stands in as method A by default.
#include <cstdio>
#include <numeric>

#include "autodig/core/files.h"
#include "autodig/eval/payload_study.h"
#include "cli.h"
#include "json.h"
#include "sim_site.h"

namespace autodig::apps {
namespace {

// MACHINE-FACTS, "Study settings": the payload study's catalog dig targets (X, Y) [m].
const std::vector<Eigen::Vector2d> kCatalog{
    {1.1, 0.55}, {1.1, 0.25}, {1.1, -0.05}, {1.1, -0.35}, {1.1, -0.60}};

int EvalPayload(const std::vector<std::string>& argv) {
  Args args("eval payload",
            "The digging-skill payload study: --pairs paired five-scoop blocks of two dig skills\n"
            "on the five catalog targets, each block on a reset pile, every completed cycle\n"
            "weighed; block totals, mean per cycle, block differences and the exploratory 95%\n"
            "interval over all n^n paired bootstrap resamples (the paper's table).");
  args.Opt("pairs", "4", "paired blocks (the paper: 4)")
      .Opt("a", "reference",
           "method A: reference (scripted operator dig) | act (ACT, with --act-policy) | fixed")
      .Opt("b", "fixed", "method B: fixed (the paper's Fixed Dig)")
      .Opt("seed", "1", "seed of pair 1's pile (pair i: seed + i - 1, the same for both blocks)")
      .Opt("json", "", "write the study as JSON")
      .Opt("png", "",
           "write the payload figure as PNG: each method's blocks (payload per cycle by scoop "
           "index) side by side, with the index-wise means")
      .Bool("verbose",
            "per scoop: bucket fill after the dig and before the dump, Fixed Dig's stages");
  AddSimSiteOptions(&args);
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  const int pairs = int(args.GetInt("pairs"));
  if (pairs < 1 || pairs > 8) throw std::invalid_argument("--pairs: expected 1 to 8");
  const DigChoice ma = ParseDigChoice(args.Get("a"), "--a"),
                  mb = ParseDigChoice(args.Get("b"), "--b");
  SimSite site(SimSiteOptionsFrom(args));
  const std::uint64_t seed = std::uint64_t(args.GetInt("seed"));
  std::printf(
      "payload study: %d pairs x 2 blocks x %zu catalog targets, A = %s, B = %s, motion %s\n",
      pairs, kCatalog.size(), args.Get("a").c_str(), args.Get("b").c_str(),
      site.rl() ? "RL Tracker" : "scripted");
  std::vector<eval::Block> blocks_a(pairs), blocks_b(pairs);
  int incomplete = 0;
  for (int p = 0; p < pairs; ++p) {
    const bool a_first = p == 0 || p == 3 || p >= 4;  // A first in pairs 1 and 4
    for (int k = 0; k < 2; ++k) {
      const bool is_a = (k == 0) == a_first;
      mission::SchedulerConfig sc;
      sc.scoops = int(kCatalog.size());
      const DigChoice& method = is_a ? ma : mb;
      sc.dig = method.method;
      site.Reset("level", seed + std::uint64_t(p));
      mission::CatalogTargets catalog(kCatalog);
      const mission::MissionReport rep = site.Run(sc, &catalog, /*print_stages=*/false, method.act);
      eval::Block& block = is_a ? blocks_a[p] : blocks_b[p];
      for (const auto& r : rep.scoops)
        if (r.ok) block.push_back(r.payload_kg);
      incomplete += sc.scoops - int(block.size());
      std::printf("  pair %d block %s (%s):", p + 1, is_a ? "A" : "B",
                  (is_a ? args.Get("a") : args.Get("b")).c_str());
      for (double v : block) std::printf(" %5.2f", v);
      if (args.GetBool("verbose"))
        for (const auto& sr : rep.scoops) {
          std::printf("\n    scoop %d fill after dig %.2f before dump %.2f dig xy (%.2f %.2f)",
                      sr.index, sr.fill_after_dig_kg, sr.fill_before_dump_kg, sr.dig_xy.x(),
                      sr.dig_xy.y());
          for (const auto& st : sr.dig_stages)
            std::printf(" %s %.2fs%s", st.name.c_str(), st.duration_s,
                        st.timed_out ? " TIMEOUT" : "");
        }
      std::printf("  | %6.2f kg%s\n", std::accumulate(block.begin(), block.end(), 0.0),
                  rep.ok ? "" : ("  (" + rep.error + ")").c_str());
      std::fflush(stdout);
    }
  }
  const eval::PayloadAnalysis r = eval::AnalyzePayloadBlocks(blocks_a, blocks_b);
  std::printf("\n%-22s %12s %12s %12s\n", "", args.Get("a").c_str(), args.Get("b").c_str(),
              "A - B");
  for (int p = 0; p < pairs; ++p)
    std::printf("pair %-17d %9.2f kg %9.2f kg %9.2f kg\n", p + 1, r.totals_a[p], r.totals_b[p],
                r.differences[p]);
  std::printf("%-22s %9.2f kg %9.2f kg %9.2f kg (mean)\n", "total", r.total_a, r.total_b,
              r.mean_difference);
  std::printf("%-22s %9d    %9d\n", "completed cycles", r.cycles_a, r.cycles_b);
  std::printf("%-22s %9.2f kg %9.2f kg\n", "mean per cycle", r.mean_cycle_a, r.mean_cycle_b);
  std::printf(
      "pairs favoring A: %d of %d; block difference 95%% interval [%.2f, %.2f] kg over "
      "%ld paired bootstrap resamples\n",
      r.pairs_favoring_a, pairs, r.interval_lo, r.interval_hi, r.resamples);
  std::printf("index-wise mean payload (kg):");
  for (std::size_t k = 0; k < r.index_mean_a.size(); ++k)
    std::printf("  %zu: %.2f / %.2f", k + 1, r.index_mean_a[k], r.index_mean_b[k]);
  std::printf(
      "\npaper (ACT vs Fixed Dig, real machine): 130.40 vs 53.65 kg, 6.52 vs 2.68 kg per "
      "cycle, mean difference 19.19 kg [16.83, 23.09]\n");
  if (args.Has("png")) {
    eval::WritePayloadPng(blocks_a, blocks_b, args.Get("a"), args.Get("b"), args.Get("png"),
                          "Payload per cycle: A = " + args.Get("a") + ", B = " + args.Get("b") +
                              ", " + std::to_string(pairs) + " paired blocks, " +
                              (site.rl() ? "RL Tracker " + args.Get("policy") : "scripted motion"));
    std::printf("wrote %s\n", args.Get("png").c_str());
  }
  if (args.Has("json")) {
    Json j;
    j.Begin()
        .Str("a", args.Get("a"))
        .Str("b", args.Get("b"))
        .Int("pairs", pairs)
        .Vec("totals_a_kg", r.totals_a)
        .Vec("totals_b_kg", r.totals_b)
        .Vec("differences_kg", r.differences)
        .Num("total_a_kg", r.total_a)
        .Num("total_b_kg", r.total_b)
        .Int("cycles_a", r.cycles_a)
        .Int("cycles_b", r.cycles_b)
        .Num("mean_cycle_a_kg", r.mean_cycle_a)
        .Num("mean_cycle_b_kg", r.mean_cycle_b)
        .Num("mean_difference_kg", r.mean_difference)
        .Vec("interval_95_kg", {r.interval_lo, r.interval_hi})
        .Int("resamples", r.resamples)
        .Vec("index_mean_a_kg", r.index_mean_a)
        .Vec("index_mean_b_kg", r.index_mean_b)
        .Int("incomplete_cycles", incomplete)
        .Bool("rl_tracker", site.rl())
        .End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return 0;
}

Register reg_eval_payload("eval payload",
                          "the digging-skill payload study: paired five-scoop blocks, weighed",
                          EvalPayload);

}  // namespace
}  // namespace autodig::apps

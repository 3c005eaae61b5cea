#include "seed_study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "autodig/core/files.h"
#include "autodig/eval/tracker_protocols.h"
#include "autodig/planning/task_file.h"
#include "autodig/training/progress.h"
#include "json.h"
#include "sim_site.h"

namespace autodig::apps {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One seed's figures, in the order of kMetrics.
struct SeedResult {
  std::uint64_t seed = 0;
  std::vector<double> values;
};

struct Metric {
  const char* key;
  const char* label;
  bool higher_is_better;
};
const Metric kMetrics[] = {
    {"held_out_pct", "held-out 40/25 cm [%]", true},
    {"held_out_tight_pct", "held-out 10/5 cm [%]", true},
    {"table2_successes", "Table II RL successes (of 5)", true},
    {"table2_rl_time_s", "Table II RL time [s]", false},
    {"table2_dls_time_s", "Table II DLS time [s]", false},
    {"table2_rl_pitch_change_deg", "Table II RL pitch change [deg]", false},
    {"p01_p10_successes", "P01-P10 (sim) successes (of 10)", true},
    {"mission_scoops", "mission scoops completed", true},
    {"mission_kg_per_scoop", "mission payload [kg/scoop]", true},
    {"mission_transport_loss_kg", "mission lost in transport [kg/scoop]", false},
    {"mission_cycle_s", "mission cycle [s]", false},
};
constexpr int kNumMetrics = int(sizeof(kMetrics) / sizeof(kMetrics[0]));

double Pct(const std::vector<eval::EpisodeResult>& r) { return 100.0 * eval::Summarize(r).rate(); }

SeedResult EvaluateSeed(const TrackerTrainConfig& cfg, const SeedStudyOptions& opt,
                        std::uint64_t seed, const std::string& dir) {
  SeedResult out;
  out.seed = seed;
  out.values.assign(kNumMetrics, kNaN);
  const std::string policy_path = dir + "/policy.bin";
  policy::Mlp mlp = LoadTrackerPolicy(policy_path);
  auto& v = out.values;
  const auto& t = cfg.env.tasks;
  std::printf("  held-out tasks ...\n");
  std::fflush(stdout);
  v[0] = Pct(eval::RunHeldOut(cfg.env, mlp, opt.held_out_episodes, 1000000007ull,
                              t.intermediate_tol_m, t.endpoint_tol_m));
  v[1] = Pct(eval::RunHeldOut(cfg.env, mlp, opt.held_out_episodes, 1000000007ull, 0.10, 0.05));
  std::printf("  Table II, P01-P10 ...\n");
  std::fflush(stdout);
  const eval::MotionResult m = eval::RunMotionProtocol(cfg.env, mlp, 0.02, 30.0);
  eval::WriteMotionPng(m, dir + "/table2.png", "Table II trials, seed " + std::to_string(seed));
  v[2] = m.rl.successes;
  v[3] = m.rl.time_mean_s();
  v[4] = m.dls.time_mean_s();
  v[5] = m.rl.pitch_change_mean_deg();
  const planning::TaskFile tf = planning::LoadTaskFile(core::AssetPath("tasks/p01_p10.yaml"));
  v[6] = eval::Summarize(eval::RunTaskFile(cfg.env, mlp, tf, 60.0)).successes;
  if (opt.mission_scoops > 0) {
    std::printf("  a %d-scoop mission ...\n", opt.mission_scoops);
    std::fflush(stdout);
    Args a("mission", "");
    AddSimSiteOptions(&a);
    a.Parse({"--policy", policy_path, "--tracker-config", fs::path(dir) / "tracker_config.yaml"});
    SimSite site(SimSiteOptionsFrom(a));
    auto selector = MakeSelector("temporal", site.selector_config());
    site.Reset("level", 1);
    mission::SchedulerConfig sc;
    sc.scoops = opt.mission_scoops;
    const mission::MissionReport rep = site.Run(sc, selector.get(), /*print_stages=*/false);
    PrintMissionReport(rep, sc.scoops);
    int done = 0;
    double kg = 0, lost = 0, cycle = 0;
    for (const auto& r : rep.scoops)
      if (r.ok) {
        ++done;
        kg += r.payload_kg;
        lost += r.TransportLossKg();
        cycle += r.duration_s;
      }
    v[7] = done;
    v[8] = done ? kg / done : kNaN;
    v[9] = done ? lost / done : kNaN;
    v[10] = done ? cycle / done : kNaN;
    if (!rep.ok) std::printf("  mission stopped: %s\n", rep.error.c_str());
  }
  return out;
}

std::string Fixed(double x, int digits = 2) {
  if (!std::isfinite(x)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

}  // namespace

std::vector<std::uint64_t> ParseSeedList(const std::string& text) {
  std::vector<std::uint64_t> out;
  std::stringstream ss(text);
  std::string part;
  auto num = [&](const std::string& s) {
    std::size_t used = 0;
    unsigned long long v = 0;
    try {
      v = std::stoull(s, &used);
    } catch (const std::logic_error&) {
      used = 0;
    }
    if (s.empty() || used != s.size() || s[0] == '-')
      throw std::invalid_argument("--seeds: expected seeds like 1-5 or 0,3,7, got '" + text + "'");
    return std::uint64_t(v);
  };
  while (std::getline(ss, part, ',')) {
    const std::size_t dash = part.find('-', 1);
    if (dash == std::string::npos) {
      out.push_back(num(part));
      continue;
    }
    const std::uint64_t a = num(part.substr(0, dash)), b = num(part.substr(dash + 1));
    if (b < a || b - a > 1000)
      throw std::invalid_argument("--seeds: bad range '" + part + "' in '" + text + "'");
    for (std::uint64_t s = a; s <= b; ++s) out.push_back(s);
  }
  if (out.empty()) throw std::invalid_argument("--seeds: no seeds in '" + text + "'");
  return out;
}

double InterquartileMean(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t cut = v.size() / 4;  // scipy trim_mean(x, 0.25): int(0.25 n) each end
  return std::accumulate(v.begin() + std::ptrdiff_t(cut), v.end() - std::ptrdiff_t(cut), 0.0) /
         double(v.size() - 2 * cut);
}

Aggregate AggregateOver(const std::vector<double>& all, bool higher_is_better) {
  std::vector<double> v;
  for (double x : all)
    if (std::isfinite(x)) v.push_back(x);
  Aggregate a;
  a.n = int(v.size());
  if (v.empty()) {
    a.mean = a.sd = a.worst = a.iqm = a.iqm_lo = a.iqm_hi = kNaN;
    return a;
  }
  a.mean = eval::Mean(v);
  a.sd = eval::SampleSd(v);
  a.worst = higher_is_better ? *std::min_element(v.begin(), v.end())
                             : *std::max_element(v.begin(), v.end());
  a.iqm = InterquartileMean(v);
  std::mt19937_64 rng(12345);
  std::vector<double> boots, sample(v.size());
  for (int b = 0; b < 2000; ++b) {
    for (auto& x : sample) x = v[rng() % v.size()];
    boots.push_back(InterquartileMean(sample));
  }
  std::sort(boots.begin(), boots.end());
  a.iqm_lo = boots[std::size_t(0.025 * (boots.size() - 1))];
  a.iqm_hi = boots[std::size_t(0.975 * (boots.size() - 1))];
  return a;
}

int RunSeedStudy(const TrackerTrainConfig& cfg, const SeedStudyOptions& opt, const TrainFn& train) {
  fs::create_directories(opt.out);
  std::vector<SeedResult> results;
  std::vector<std::vector<training::TrainProgress>> curves;
  int k = 0;
  for (const std::uint64_t seed : opt.seeds) {
    ++k;
    const std::string dir = (fs::path(opt.out) / ("seed_" + std::to_string(seed))).string();
    std::printf("== seed %llu (%d of %zu): %s\n", (unsigned long long)seed, k, opt.seeds.size(),
                dir.c_str());
    std::fflush(stdout);
    if (fs::exists(dir + "/policy.bin")) {
      std::printf("  trained already; keeping it\n");
      curves.push_back(training::ReadProgressCsv(dir + "/progress.csv"));
    } else {
      curves.push_back(train(dir, fs::exists(dir + "/checkpoint.bin"), seed));
    }
    results.push_back(EvaluateSeed(cfg, opt, seed, dir));
    const auto& v = results.back().values;
    std::printf(
        "  seed %llu: held-out %.1f%% (10/5 cm %.1f%%), Table II %d/5 in %s s (DLS %s s, pitch "
        "%s deg), P01-P10 %d/10, mission %s kg/scoop, lost %s kg, cycle %s s\n",
        (unsigned long long)seed, v[0], v[1], int(v[2]), Fixed(v[3]).c_str(), Fixed(v[4]).c_str(),
        Fixed(v[5], 1).c_str(), int(v[6]), Fixed(v[8]).c_str(), Fixed(v[9]).c_str(),
        Fixed(v[10], 1).c_str());
    std::fflush(stdout);
  }

  // Summary: markdown table, JSON, learning curves.
  std::string md = "# Seed study: " + opt.out + "\n\nPer seed:\n\n| metric |";
  for (const auto& r : results) md += " seed " + std::to_string(r.seed) + " |";
  md += " mean | SD | worst | IQM [95% CI] |\n|---|";
  for (std::size_t i = 0; i < results.size() + 4; ++i) md += "---|";
  md += "\n";
  Json j;
  j.Begin().Str("out", opt.out).Str("config", opt.config_path);
  j.BeginArray("seeds");
  for (const auto& r : results) {
    j.BeginObject().Int("seed", (long long)r.seed);
    for (int m = 0; m < kNumMetrics; ++m) j.Num(kMetrics[m].key, r.values[std::size_t(m)]);
    j.End();
  }
  j.EndArray().BeginObject("aggregate");
  for (int m = 0; m < kNumMetrics; ++m) {
    std::vector<double> col;
    for (const auto& r : results) col.push_back(r.values[std::size_t(m)]);
    const Aggregate a = AggregateOver(col, kMetrics[m].higher_is_better);
    md += std::string("| ") + kMetrics[m].label + " |";
    for (double x : col) md += " " + Fixed(x) + " |";
    md += " " + Fixed(a.mean) + " | " + Fixed(a.sd) + " | " + Fixed(a.worst) + " | " +
          Fixed(a.iqm) + " [" + Fixed(a.iqm_lo) + ", " + Fixed(a.iqm_hi) + "] |\n";
    j.BeginObject(kMetrics[m].key)
        .Num("mean", a.mean)
        .Num("sd", a.sd)
        .Num("worst", a.worst)
        .Num("iqm", a.iqm)
        .Num("iqm_ci_lo", a.iqm_lo)
        .Num("iqm_ci_hi", a.iqm_hi)
        .Int("n", a.n)
        .End();
  }
  j.End().End();
  md +=
      "\nWorst: the lowest value where higher is better, else the highest. IQM: mean of the "
      "middle half of the seeds; its interval is a 2000-resample percentile bootstrap over "
      "seeds.\n";
  core::WriteFileAtomic(opt.out + "/seed_study.md", md);
  core::WriteFileAtomic(opt.out + "/seed_study.json", j.str());
  training::WriteSeedCurvesPng(
      opt.out + "/learning_curves.png", curves,
      "RL Tracker, " + std::to_string(results.size()) + " seeds: " + opt.out);
  std::printf("\n%s\nwrote %s/seed_study.md, seed_study.json, learning_curves.png\n", md.c_str(),
              opt.out.c_str());
  return 0;
}

}  // namespace autodig::apps

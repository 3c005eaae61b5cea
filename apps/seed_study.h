// `autodig train tracker --seeds`: one training run per seed, each evaluated with the paper's
// protocols (eval/tracker_protocols.h) and a short mission, summarised per seed and over the
// seeds in the style of rliable (mean, SD, worst, interquartile mean with a bootstrap interval).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "autodig/training/ppo_trainer.h"
#include "tracker_setup.h"

namespace autodig::apps {

// "1-5" -> 1..5; "0,3,7"; "2-4,9". Throws std::invalid_argument naming --seeds.
std::vector<std::uint64_t> ParseSeedList(const std::string& text);

struct SeedStudyOptions {
  std::vector<std::uint64_t> seeds;
  std::string out;          // OUT/seed_S per seed, the summary files in OUT
  std::string config_path;  // the training config, for the protocols' settings
  int mission_scoops = 2;   // 0: no mission
  int held_out_episodes = 200;
};

// The interquartile mean (the mean of the middle half after trimming a quarter from each end,
// as rliable's scipy.stats.trim_mean(x, 0.25)) and its percentile bootstrap interval over
// resampled seeds (2000 resamples, fixed generator).
struct Aggregate {
  double mean = 0, sd = 0, worst = 0, iqm = 0, iqm_lo = 0, iqm_hi = 0;
  int n = 0;
};
double InterquartileMean(std::vector<double> v);
Aggregate AggregateOver(const std::vector<double>& values, bool higher_is_better);

// Trains what is missing (train(dir, resume, seed) returns the run's history), evaluates every
// seed, prints and writes the summary. Returns the process exit code.
using TrainFn = std::function<std::vector<training::TrainProgress>(const std::string& dir,
                                                                   bool resume, std::uint64_t)>;
int RunSeedStudy(const TrackerTrainConfig& cfg, const SeedStudyOptions& opt, const TrainFn& train);

}  // namespace autodig::apps

// The paper's simulation-real task-completion comparison (Sec. "Simulation--real task
// completion", Fig. "Ten simulation--real trial pairs"): the same P01-P10 tasks with the same
// policy weights in two domains, paired by task name. Per domain: completions, tracking duration
// (positioning and clean-up excluded) and 3-D terminal target distance, mean +- sample SD; the
// mean paired difference (B - A) over the pairs both domains completed; a PNG with one line per
// pair, the terminal-distance axis around the 25-cm completion threshold.
#pragma once

#include <string>
#include <vector>

namespace autodig::eval {

// One task's outcome in one domain.
struct TaskOutcome {
  std::string name;
  bool success = false;
  double time_s = 0.0;            // tracking duration [s]
  double terminal_error_m = 0.0;  // 3-D tip distance to the final waypoint at the end [m]
};

// The "results" array of `autodig eval tracker --tasks ... --json` or of
// `autodig-deploy tasks --json` (keys name, success, time_s, terminal_error_m; a deploy task
// that did not run ("ran": false) counts as not completed). Throws std::runtime_error naming
// the file and the key for anything else.
std::vector<TaskOutcome> ReadTaskOutcomes(const std::string& path);
std::vector<TaskOutcome> ParseTaskOutcomes(const std::string& json_text, const std::string& name);

struct DomainStats {
  int tasks = 0, completed = 0;
  // Over completed tasks: tracking duration and terminal distance, mean and sample SD.
  double time_mean_s = 0, time_sd_s = 0;
  double error_mean_m = 0, error_sd_m = 0;
};

struct Sim2RealPair {
  std::string name;
  TaskOutcome a, b;
};

struct Sim2RealComparison {
  std::string label_a = "sim", label_b = "real";
  std::vector<Sim2RealPair> pairs;    // in A's task order
  std::vector<std::string> unpaired;  // names present in only one domain
  DomainStats a, b;
  int both_completed = 0;
  // Mean of (B - A) over the pairs both completed.
  double time_difference_mean_s = 0;
  double error_difference_mean_m = 0;
};

// Pairs by task name. Throws std::invalid_argument if no task is in both.
Sim2RealComparison CompareSim2Real(const std::vector<TaskOutcome>& a,
                                   const std::vector<TaskOutcome>& b,
                                   const std::string& label_a = "sim",
                                   const std::string& label_b = "real");

// The table: per task both domains, then the summary rows, beside the paper's numbers.
std::string FormatSim2Real(const Sim2RealComparison& c);

// Two panels (tracking duration, terminal distance with the dashed threshold), a line per pair
// from A to B; written atomically.
void WriteSim2RealPng(const Sim2RealComparison& c, const std::string& path,
                      double threshold_m = 0.25);

}  // namespace autodig::eval

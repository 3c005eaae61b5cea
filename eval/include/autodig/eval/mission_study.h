// The paper's integrated five-scoop operation (Sec. "Integrated Five-Scoop Operation", Table IV
// and the per-scoop payload figure): N continuous missions of a number of scoops each, run i on
// its own reset pile (seed i), every completed scoop weighed. Per run: scoops completed, payload
// per scoop (mean +- SD), net mass, duration (startup to the last stage, the machine clock),
// interventions and the return status; over the runs: payload per scoop (mean +- SD over every
// completed scoop), net mass per run (mean +- SD), duration per scoop, index-wise means.
//
// The mission itself comes in as a callback (the simulated site lives in apps/; the real site
// could run the same protocol): it runs one mission on the pile of `seed` and returns the
// scheduler's report.
//
// An intervention is a stage that failed (a failed or timed-out selection, approach, dig,
// transport or dump, plans included: the scheduler fails a stage that times out): the scheduler
// stops a run there, so each run has at most one, and a run that stops early counts its failed
// stage. A run that completes every scoop has none and returns.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "autodig/mission/scheduler.h"

namespace autodig::eval {

// One row of Table IV.
struct MissionRunRow {
  int run = 0;  // 1-based ("S1")
  std::uint64_t seed = 0;
  int scoops = 0;                   // planned
  int scoops_completed = 0;         // weighed
  std::vector<double> payloads_kg;  // each completed scoop's payload, in scoop order [kg]
  double payload_mean_kg = 0;       // NaN without a completed scoop
  double payload_sd_kg = 0;         // sample SD; NaN with fewer than two
  double net_kg = 0;                // the run's total on the scale [kg]
  double duration_s = 0;            // the whole run, machine clock [s]
  double duration_per_scoop_s = 0;  // duration / completed scoops (NaN without one)
  int interventions = 0;
  // Each intervention as "scoop K STAGE: why".
  std::vector<std::string> failed;
  bool returned = false;  // every scoop completed (the machine back over the truck)
  std::string status;     // "returned" or "stopped at scoop K (STAGE)"
};

struct MissionStudy {
  std::string dig, motion;  // labels (table and figure titles)
  int scoops = 0;           // planned per run
  std::vector<MissionRunRow> rows;
  std::vector<mission::MissionReport> reports;  // as the runner returned them
  // Over all runs.
  int scoops_completed = 0;
  double total_kg = 0;
  double payload_mean_kg = 0, payload_sd_kg = 0;  // over every completed scoop
  double run_mean_kg = 0, run_sd_kg = 0;          // net mass per run
  double duration_per_scoop_s = 0;                // total duration / completed scoops
  double duration_per_scoop_min_s = 0, duration_per_scoop_max_s = 0;  // over runs
  std::vector<double> index_mean_kg;  // mean payload at scoop index k (completed scoops) [kg]
  int interventions = 0;
  int runs_returned = 0;
};

// The row of one run's report (`scoops` planned).
MissionRunRow SummarizeMissionRun(int run, std::uint64_t seed, int scoops,
                                  const mission::MissionReport& report);
// The study of runs 1..N from their reports (run i on seed first_seed + i - 1).
MissionStudy SummarizeMissionStudy(const std::vector<mission::MissionReport>& reports, int scoops,
                                   std::uint64_t first_seed = 1);

// Runs one mission on the pile of `seed` (1-based run index `run`).
using MissionRunner = std::function<mission::MissionReport(int run, std::uint64_t seed)>;

struct MissionStudyConfig {
  int runs = 3;
  int scoops = 5;
  std::uint64_t first_seed = 1;
  std::string dig = "reference", motion = "scripted";  // labels only
};

// Runs config.runs missions through `runner` (run i on seed first_seed + i - 1) and summarizes
// them; `on_run` (optional) sees each row as its run ends. Throws std::invalid_argument for
// runs < 1 or scoops < 1; the runner's exceptions pass through.
MissionStudy RunMissionStudy(const MissionStudyConfig& config, const MissionRunner& runner,
                             const std::function<void(const MissionRunRow&)>& on_run = {});

// Table IV as text: a header, one line per run, the total line, the aggregate line, the
// index-wise means and each intervention; then the paper's real-machine values for reference.
std::string FormatMissionTable(const MissionStudy& study);

// The per-scoop figure (the paper's Fig. "Per-scoop payload"): payload per scoop [kg] against
// the scoop index, a thin line per run, the index-wise mean thick with points, the paper's
// human references dashed (professional demonstrations 6.95 kg, teleoperation 5.15 kg); a
// legend and `title`. kMissionPngWidth x kMissionPngHeight pixels.
constexpr int kMissionPngWidth = 1000, kMissionPngHeight = 560;
void WriteMissionPng(const MissionStudy& study, const std::string& path, const std::string& title);

}  // namespace autodig::eval

// The RL Tracker's evaluation protocols in simulation, once for every command that runs them
// (`eval tracker`, `eval motion`, the seed study of `train tracker --seeds`):
//  - held-out random tasks from the training sampler (a seed disjoint from training), at the
//    tolerances a caller sets (the paper's 40/25 cm, or a tighter 10/5 cm);
//  - a task file (P01-P10) from its initial joints, deterministic hydraulics;
//  - Table II: five 10-cm moves at 45 deg upward from matched initial states, RL Tracker against
//    the damped-least-squares baseline, success within 2 cm.
#pragma once

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "autodig/envs/tracker_env.h"
#include "autodig/planning/task_file.h"
#include "autodig/policy/mlp.h"

namespace autodig::eval {

struct EpisodeResult {
  std::string name;
  bool transport = false;
  bool success = false;
  double time_s = 0;            // tracking time (to completion, or the whole episode)
  double terminal_error_m = 0;  // distance to the final waypoint at the end
  double pitch_change_rad = 0;  // |pitch_end - pitch_start|
};

double Mean(const std::vector<double>& v);      // NaN when empty
double SampleSd(const std::vector<double>& v);  // NaN with fewer than two values

// Runs the policy (deterministic: the network's mean) on one episode until completion or the
// env's time limit; `on_step` (optional) sees the env after the reset and after every step.
EpisodeResult RunPolicyEpisode(envs::TrackerEnv& env, policy::Mlp& mlp,
                               const envs::EpisodeSpec& spec, std::mt19937_64& rng,
                               const std::function<void(const envs::TrackerEnv&)>& on_step = {});

// A task file's task as an episode: its initial joints (or IK of its initial tip), waypoints,
// mode, pitch and tolerances; nominal hydraulics; 6.5 kg in a transport.
envs::EpisodeSpec SpecFromTask(const planning::WaypointTask& task,
                               const hydraulics::MachineParams& machine);

// `episodes` random tasks drawn with `seed`, every task at the given tolerances [m].
std::vector<EpisodeResult> RunHeldOut(const envs::TrackerEnvConfig& cfg, policy::Mlp& mlp,
                                      int episodes, std::uint64_t seed, double intermediate_tol_m,
                                      double endpoint_tol_m,
                                      const std::function<void(int done)>& on_episode = {});

// Every task of the file, `timeout_s` of tracking each; `on_step` (optional) sees task `index`'s
// env after its reset and after every step.
std::vector<EpisodeResult> RunTaskFile(
    envs::TrackerEnvConfig cfg, policy::Mlp& mlp, const planning::TaskFile& tasks, double timeout_s,
    const std::function<void(int index, const envs::TrackerEnv&)>& on_step = {});

struct SuccessSummary {
  int episodes = 0, successes = 0;
  double rate() const { return episodes ? double(successes) / episodes : 0.0; }
  double time_mean_s = 0, time_sd_s = 0;  // over successes
  double terminal_error_mean_m = 0;
};
SuccessSummary Summarize(const std::vector<EpisodeResult>& results);

// Table II.
struct MotionSummary {
  int successes = 0, trials = 0;
  std::vector<double> times, errors_cm, pitch_deg;  // times of successes only
  double time_mean_s() const { return Mean(times); }
  double time_sd_s() const { return SampleSd(times); }
  double error_mean_cm() const { return Mean(errors_cm); }
  double pitch_change_mean_deg() const { return Mean(pitch_deg); }
};
// One trial's course, a sample per control period.
struct MotionTrace {
  std::vector<double> t_s, distance_m, pitch_change_deg;
  std::vector<Eigen::Vector3d> tip;
  // One sample: time, the tip's distance to `target` and its pitch change from `pitch0_rad`.
  void Add(double t, const core::MachineState& s, const Eigen::Vector3d& target, double pitch0_rad);
};
struct MotionResult {
  MotionSummary rl, dls;
  std::vector<MotionTrace> rl_traces, dls_traces;  // per trial
  double tolerance_m = 0.02;
};
// The five trials' initial joints: boom, stick and swing spread over the digging region, the
// bucket set so the tip holds `pitch_rad` (the approach pitch), clamped to the joint ranges.
std::vector<core::JointArray> MotionTrialStarts(const hydraulics::Linkage& linkage,
                                                double pitch_rad);
MotionResult RunMotionProtocol(envs::TrackerEnvConfig cfg, policy::Mlp& mlp, double tolerance_m,
                               double timeout_s);
// One row per trial: distance to the target and pitch change against time, RL and DLS in each
// panel, the success radius marked; the tip paths (radial-vertical) on the right.
void WriteMotionPng(const MotionResult& r, const std::string& path, const std::string& title);

}  // namespace autodig::eval

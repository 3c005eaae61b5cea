// Waypoint-tracking environment of the RL Tracker on sim::SimMachine (hydraulics in the loop),
// and the vectorized pool that runs N of them over a fixed thread pool.
//
// Episode: a random three-point task across the workspace (approach: empty bucket, target
// pitch 70 deg; transport: loaded bucket, 180 deg), hydraulic parameters randomized within the
// configured ranges, 20 Hz policy over 0.01 s physics. Reward: Eq. (2) of the paper with its
// settings (RewardConfig). Ends on completion (success) or at the time limit (truncated).
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "autodig/hydraulics/machine_params.h"
#include "autodig/policy/tracker.h"
#include "autodig/sim/sim_machine.h"

namespace autodig::envs {

// Eq. (2) weights and settings (paper, "Motion policy").
struct RewardConfig {
  double progress = 5.0;
  double distance = 0.3;
  double distance_norm_m = 1.13;
  // The paper gives 0.5. With the 4-cm tube that weight makes standing still score higher than
  // any tracker on this plant (measured: DLS -143 vs still -85 per episode, envs_test), and PPO
  // settles on standing still (10% success after 2M steps); 0.05 keeps the term and learns.
  double path = 0.05;
  double path_tube_m = 0.04;
  double pitch = 0.2;
  double pitch_norm_rad = 3.141592653589793;
  double action_change = 0.05;
  double action_magnitude = 0.01;
  double step_cost = 0.001;
  double dead_zone = 0.03;
  double dead_zone_margin = 1.1;  // D = min(1.1 d_dz, 1)
  double stop_radius_m = 0.5;
  double stop_velocity = 0.20;
  double stop_command = 0.10;
  double arrival_bonus = 1.0;
  double completion_bonus = 10.0;
  template <class A>
  void Serialize(A* a) {
    a->Visit("progress", &progress, 0.0, 100.0);
    a->Visit("distance", &distance, 0.0, 100.0);
    a->Visit("distance_norm_m", &distance_norm_m, 1e-3, 10.0);
    a->Visit("path", &path, 0.0, 100.0);
    a->Visit("path_tube_m", &path_tube_m, 1e-3, 1.0);
    a->Visit("pitch", &pitch, 0.0, 100.0);
    a->Visit("pitch_norm_rad", &pitch_norm_rad, 1e-3, 10.0);
    a->Visit("action_change", &action_change, 0.0, 100.0);
    a->Visit("action_magnitude", &action_magnitude, 0.0, 100.0);
    a->Visit("step_cost", &step_cost, 0.0, 10.0);
    a->Visit("dead_zone", &dead_zone, 0.0, 10.0);
    a->Visit("dead_zone_margin", &dead_zone_margin, 1.0, 3.0);
    a->Visit("stop_radius_m", &stop_radius_m, 1e-3, 5.0);
    a->Visit("stop_velocity", &stop_velocity, 0.0, 10.0);
    a->Visit("stop_command", &stop_command, 0.0, 10.0);
    a->Visit("arrival_bonus", &arrival_bonus, 0.0, 1000.0);
    a->Visit("completion_bonus", &completion_bonus, 0.0, 1000.0);
  }
};

// Per-episode domain randomization: each factor drawn uniformly from [1 - r, 1 + r].
struct RandomizationConfig {
  double dead_zone = 0.15;
  double speed_limit = 0.10;
  double lag = 0.25;
  template <class A>
  void Serialize(A* a) {
    a->Visit("dead_zone", &dead_zone, 0.0, 0.9);
    a->Visit("speed_limit", &speed_limit, 0.0, 0.9);
    a->Visit("lag", &lag, 0.0, 0.9);
  }
};

struct TaskSamplerConfig {
  double transport_probability = 0.5;
  double approach_pitch_deg = 70.0;
  double transport_pitch_deg = 180.0;
  // An approach's target pitch is drawn within +- this of approach_pitch_deg, so the policy
  // holds whatever pitch a task asks for (Table II keeps the initial pitch); transport keeps
  // transport_pitch_deg, the retaining pose.
  double approach_pitch_spread_deg = 30.0;
  // Goal pitch drawn within +- this of the task's target pitch (keeps goals orientable).
  double goal_pitch_spread_deg = 20.0;
  double min_distance_m = 0.30;
  double max_distance_m = 0.9;
  double max_yaw_change_deg = 100.0;
  double tip_z_min_m = -0.80;
  double tip_z_max_m = 0.25;
  double min_radius_m = 0.40;  // from the swing axis
  // Joint configurations are drawn this fraction of each joint's range away from its ends.
  double joint_margin_fraction = 0.10;
  double payload_min_kg = 3.0;
  double payload_max_kg = 8.0;
  double intermediate_tol_m = 0.40;
  double endpoint_tol_m = 0.25;
  // Both tolerances are scaled per episode by U(tolerance_scale_min, 1): a tracker trained only
  // at 40 cm cuts corners it must not cut when a task asks for 10 cm.
  double tolerance_scale_min = 0.25;
  // A share of episodes are short local moves that ask for a precise stop (the 2-cm
  // local-motion protocol of Table II).
  double precise_probability = 0.45;
  double precise_tol_m = 0.02;
  double precise_min_distance_m = 0.05;
  double precise_max_distance_m = 0.25;
  // A share of episodes are long swings across the workspace, like the mission's approach from
  // the truck to the pile and loaded transport back (P01-P10).
  double long_probability = 0.0;  // off by default: it costs the 2-cm precision (Table II)
  double long_min_distance_m = 0.9;
  double long_max_distance_m = 2.3;
  double long_max_yaw_change_deg = 170.0;
  // A share of episodes are the mission's own legs: loaded transport from a curled post-dig
  // pose over the pile to the unloading point, and the empty approach back from the unloading
  // point to a pre-dig pose over the pile (P01-P10 are such tasks). The unloading end lies
  // within site_point_radius_m of unload_xyz_m; the pile end in the box below. Off by default:
  // measured on seeds 1 and 3 at 0.2, Table II fell from 5/5 and 5/5 to 3/5 and 1/5 while
  // P01-P10 stayed 10/10 without them.
  double site_probability = 0.0;
  std::array<double, 3> unload_xyz_m{-0.2, -0.9, 0.1};
  double site_point_radius_m = 0.08;
  std::array<double, 2> pile_x_m{0.85, 1.5};
  std::array<double, 2> pile_y_m{-0.7, 1.2};
  std::array<double, 2> pile_z_m{-0.45, -0.1};
  // Pitch of the post-dig start of a site transport at least this (the dig ends curled; over
  // the pile the real linkage curls to about 115-135 deg at most).
  double site_carry_min_pitch_deg = 110.0;
  template <class A>
  void Serialize(A* a) {
    a->Visit("transport_probability", &transport_probability, 0.0, 1.0);
    a->Visit("approach_pitch_deg", &approach_pitch_deg, -180.0, 180.0);
    a->Visit("transport_pitch_deg", &transport_pitch_deg, -180.0, 180.0);
    a->Visit("approach_pitch_spread_deg", &approach_pitch_spread_deg, 0.0, 180.0);
    a->Visit("goal_pitch_spread_deg", &goal_pitch_spread_deg, 0.0, 180.0);
    a->Visit("min_distance_m", &min_distance_m, 0.0, 3.0);
    a->Visit("max_distance_m", &max_distance_m, 0.01, 3.0);
    a->Visit("max_yaw_change_deg", &max_yaw_change_deg, 0.0, 220.0);
    a->Visit("tip_z_min_m", &tip_z_min_m, -2.0, 2.0);
    a->Visit("tip_z_max_m", &tip_z_max_m, -2.0, 2.0);
    a->Visit("min_radius_m", &min_radius_m, 0.0, 2.0);
    a->Visit("joint_margin_fraction", &joint_margin_fraction, 0.0, 0.45);
    a->Visit("payload_min_kg", &payload_min_kg, 0.0, 20.0);
    a->Visit("payload_max_kg", &payload_max_kg, 0.0, 20.0);
    a->Visit("intermediate_tol_m", &intermediate_tol_m, 0.001, 2.0);
    a->Visit("endpoint_tol_m", &endpoint_tol_m, 0.001, 2.0);
    a->Visit("tolerance_scale_min", &tolerance_scale_min, 0.01, 1.0);
    a->Visit("precise_probability", &precise_probability, 0.0, 1.0);
    a->Visit("precise_tol_m", &precise_tol_m, 0.001, 1.0);
    a->Visit("precise_min_distance_m", &precise_min_distance_m, 0.0, 3.0);
    a->Visit("precise_max_distance_m", &precise_max_distance_m, 0.01, 3.0);
    a->Visit("long_probability", &long_probability, 0.0, 1.0);
    a->Visit("long_min_distance_m", &long_min_distance_m, 0.0, 5.0);
    a->Visit("long_max_distance_m", &long_max_distance_m, 0.01, 5.0);
    a->Visit("long_max_yaw_change_deg", &long_max_yaw_change_deg, 0.0, 220.0);
    a->Visit("site_probability", &site_probability, 0.0, 1.0);
    a->Visit("unload_xyz_m", &unload_xyz_m, -5.0, 5.0);
    a->Visit("site_point_radius_m", &site_point_radius_m, 0.0, 1.0);
    a->Visit("pile_x_m", &pile_x_m, -5.0, 5.0);
    a->Visit("pile_y_m", &pile_y_m, -5.0, 5.0);
    a->Visit("pile_z_m", &pile_z_m, -5.0, 5.0);
    a->Visit("site_carry_min_pitch_deg", &site_carry_min_pitch_deg, -360.0, 360.0);
  }
};

struct TrackerEnvConfig {
  std::string machine = "machines/training.yaml";  // relative to assets/ unless absolute
  sim::SimConfig sim;
  double episode_time_s = 20.0;
  // Time limit of an episode [s]; 0: episode_time_s (training). Evaluation protocols may run
  // longer (the machine's catalogs allow 60 s of tracking); the episode-progress feature then
  // stays at 1 after episode_time_s, as the runtime clamps it.
  double timeout_s = 0.0;
  double action_smoothing = 0.6;
  RewardConfig reward;
  RandomizationConfig randomization;
  TaskSamplerConfig tasks;
  template <class A>
  void Serialize(A* a) {
    a->Visit("machine", &machine);
    a->Visit("sim", &sim);
    a->Visit("episode_time_s", &episode_time_s, 0.1, 600.0);
    a->Visit("timeout_s", &timeout_s, 0.0, 600.0);
    a->Visit("action_smoothing", &action_smoothing, 0.01, 1.0);
    a->Visit("reward", &reward);
    a->Visit("randomization", &randomization);
    a->Visit("tasks", &tasks);
  }
};

// Reward terms of one step, for tests and logs (reward = sum with signs of Eq. 2).
struct RewardTerms {
  double progress = 0, distance = 0, path = 0, pitch = 0, action = 0, step = 0, dead_zone = 0,
         stop = 0, bonus = 0;
  double total() const {
    return progress - distance - path - pitch - action - step - dead_zone - stop + bonus;
  }
};

// An initial state and task (what a task file or the sampler provides).
struct EpisodeSpec {
  core::JointArray q0{};
  policy::TrackerTask task;
  double payload_kg = 0.0;
  bool randomize = true;  // draw hydraulic parameters
};

class TrackerEnv {
 public:
  TrackerEnv(std::shared_ptr<const sim::SimWorld> world, const hydraulics::MachineParams& params,
             const TrackerEnvConfig& cfg);

  // Draws a random episode with rng and resets to it.
  void Reset(std::mt19937_64& rng);
  void Reset(const EpisodeSpec& spec, std::mt19937_64& rng);
  EpisodeSpec SampleEpisode(std::mt19937_64& rng) const;
  // One policy step. Returns the reward; `done` on success or time limit.
  double Step(const float* action);

  const float* observation() const { return obs_; }
  bool done() const { return done_; }
  bool success() const { return progress_.done(); }
  bool truncated() const { return done_ && !progress_.done(); }
  int steps() const { return steps_; }
  int max_steps() const { return max_steps_; }
  const RewardTerms& last_terms() const { return terms_; }
  const policy::TrackerTask& task() const { return task_; }
  const policy::TrackerProgress& progress() const { return progress_; }
  const core::MachineState& state() const { return state_; }
  sim::SimMachine& machine() { return *machine_; }

  // Reward of one step from its ingredients (exposed for per-term tests).
  static RewardTerms ComputeReward(const RewardConfig& r, const policy::TrackerTask& task,
                                   int arrivals, bool completed, double rho_gain,
                                   double target_distance, double path_distance, double pitch,
                                   const core::AxisArray& action,
                                   const core::AxisArray& prev_action,
                                   const core::AxisArray& dz_pos, const core::AxisArray& dz_neg,
                                   bool final_transport_leg, double final_distance,
                                   double swing_velocity_norm);

 private:
  void MakeObservation();
  // One draw of SampleEpisode; nullopt (and why) when its rejection sampler finds no fit.
  std::optional<EpisodeSpec> TrySampleEpisode(std::mt19937_64& rng, std::string* why) const;

  TrackerEnvConfig cfg_;
  hydraulics::MachineParams nominal_;
  std::unique_ptr<sim::SimMachine> machine_;
  policy::TrackerObsConfig obs_cfg_;
  policy::ActionFilter filter_;
  core::AxisArray dz_pos_{}, dz_neg_{};
  policy::TrackerTask task_;
  policy::TrackerProgress progress_;
  core::MachineState state_;
  core::AxisArray prev_action_{};
  float obs_[policy::kTrackerObsDim] = {};
  RewardTerms terms_;
  int steps_ = 0, max_steps_ = 400, timeout_steps_ = 400;
  bool done_ = false;
};

// N environments stepped in parallel over a fixed pool of threads; env i is seeded with
// seed + i at Reset and keeps its own generator, so results do not depend on the thread count.
class TrackerEnvPool {
 public:
  TrackerEnvPool(int num_envs, int num_threads, const TrackerEnvConfig& cfg,
                 const hydraulics::MachineParams& params);
  ~TrackerEnvPool();

  int num_envs() const { return int(envs_.size()); }
  void Reset(std::uint64_t seed);
  // actions: num_envs x 4. Auto-resets finished envs (observations() then holds the new first
  // observation, terminal_observations() the last one of the finished episode).
  void Step(const float* actions);

  const float* observations() const { return obs_.data(); }
  const float* terminal_observations() const { return terminal_obs_.data(); }
  const float* rewards() const { return rewards_.data(); }
  const std::uint8_t* dones() const { return dones_.data(); }
  const std::uint8_t* truncated() const { return truncated_.data(); }
  const std::uint8_t* successes() const { return successes_.data(); }
  TrackerEnv& env(int i) { return *envs_[i]; }

 private:
  void RunParallel(const std::function<void(int)>& fn);
  void WorkerLoop(int worker);

  std::vector<std::unique_ptr<TrackerEnv>> envs_;
  std::vector<std::mt19937_64> rngs_;
  std::vector<float> obs_, terminal_obs_, rewards_;
  std::vector<std::uint8_t> dones_, truncated_, successes_;
  const float* actions_ = nullptr;
  // Thread pool: workers take contiguous blocks of envs.
  std::vector<std::thread> workers_;
  int num_threads_ = 1;  // workers_ + the calling thread
  std::mutex mu_;
  std::condition_variable cv_start_, cv_done_;
  const std::function<void(int)>* job_ = nullptr;
  // Published under mu_; read without it by the short spin that precedes blocking.
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  bool stop_ = false;
};

// Loads a TrackerEnvConfig (YAML, validated) and the machine parameters it names.
TrackerEnvConfig LoadTrackerEnvConfig(const std::string& path);
hydraulics::MachineParams LoadEnvMachine(const TrackerEnvConfig& cfg);

}  // namespace autodig::envs

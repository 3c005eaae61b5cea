// Native PPO (clipped surrogate, GAE, separate policy and value MLPs, state-independent Gaussian
// log-std, running observation normalization) on a VecEnv. The learner runs on at most two
// threads (policy and value networks in parallel); results do not depend on the thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "autodig/policy/checkpoint.h"
#include "autodig/policy/mlp.h"
#include "autodig/training/ppo_config.h"
#include "autodig/training/vec_env.h"

namespace autodig::training {

// One row of progress, reported after every PPO update (one rollout + its epochs).
struct TrainProgress {
  long long steps = 0;        // env steps so far (all envs)
  long long total_steps = 0;  // target
  long long update = 0;       // updates so far
  double elapsed_s = 0;       // wall time of the whole run (resumed runs include earlier time)
  double steps_per_s = 0;     // end-to-end (rollout + learning), this session
  double eta_s = 0;
  // Over the episodes that ended during the last rollout (NaN if none ended).
  double mean_return = 0;
  double success_rate = 0;
  double mean_episode_length = 0;  // policy steps
  long long episodes = 0;          // episodes that ended in the last rollout
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  double grad_norm = 0;   // before clipping, mean over minibatches
  double action_std = 0;  // mean exp(log_std)
  double rollout_s = 0, update_s = 0;
  double learner_samples_per_s = 0;  // minibatch samples × epochs / update time
};

struct TrainOptions {
  std::uint64_t seed = 0;
  // Learner threads (1 or 2; more are clamped to 2): the policy and value nets are trained in
  // parallel. Measured on the 2-vCPU dev machine the two vCPUs share one core's FMA units, so 2
  // threads gave no gain there (81k vs 78k samples/s); hence the default of 1.
  int threads = 1;
  // Output folder for config.yaml, progress.csv, learning_curve.png, checkpoint.bin (resume)
  // and policy.bin (final export). Empty: write nothing.
  std::string out_dir;
  // Resume checkpoint every N updates (0: only at the end); learning curve every N updates.
  // The envs also restart every checkpoint_every updates (written or not), so that a resumed
  // run is bit-identical to an uninterrupted one: the interval is part of a run's recipe.
  int checkpoint_every = 20;
  int plot_every = 5;
  // Observation contract stamped into exported policies.
  std::string contract_name = "tracker_obs.v2";
  // Called after every update (e.g. a ProgressPrinter).
  std::function<void(const TrainProgress&)> on_progress;
};

class PpoTrainer {
 public:
  // `env` must outlive the trainer and have config.num_envs envs. Throws std::invalid_argument
  // on inconsistent settings (env count, minibatch larger than the rollout).
  PpoTrainer(const PpoConfig& config, VecEnv* env, const TrainOptions& options);
  ~PpoTrainer();
  PpoTrainer(const PpoTrainer&) = delete;
  PpoTrainer& operator=(const PpoTrainer&) = delete;

  // Runs updates until config.total_steps env steps; writes the outputs named in TrainOptions.
  void Train();
  // One rollout (buffer_size samples) and its epochs; returns the progress row.
  TrainProgress Update();

  // Resume checkpoint (policy + value nets, Adam moments, counters, RNG, normalizer, history).
  // LoadPolicy() also reads it as a policy. Written atomically.
  void SaveCheckpoint(const std::string& path) const;
  // Throws policy::CheckpointError if the file does not match this trainer's networks.
  void LoadCheckpoint(const std::string& path);
  // The deployable policy (frozen normalization, mean action).
  policy::Checkpoint ExportPolicyCheckpoint() const;
  void ExportPolicy(const std::string& path) const;

  // Deterministic actions of the current policy (clipped Gaussian mean) for `n` raw observations
  // (n × obs_dim, row-major) into `actions` (n × act_dim), with the current normalization.
  void Act(const float* obs, int n, float* actions);

  long long steps() const;
  // The run's seed (a resumed run's: the one its checkpoint was trained with).
  std::uint64_t seed() const;
  int rollout_steps_per_env() const;
  const std::vector<TrainProgress>& history() const;
  const PpoConfig& config() const;

  // Learner throughput on synthetic data of this trainer's sizes: runs `minibatches` gradient
  // steps on a scratch copy of the parameters; returns samples per second.
  double BenchmarkLearner(int minibatches);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace autodig::training

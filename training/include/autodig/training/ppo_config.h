// PPO settings. Defaults are the paper's (Sec. IV: two-layer 256-unit MLP, observation
// normalization, batch/buffer 1024/10240, lr 1e-4, clip 0.2, GAE 0.95, gamma 0.99, 3 epochs,
// horizon 128, 2M steps); the rest are common PPO choices the paper does not state.
#pragma once

#include <string>

namespace autodig::training {

struct PpoConfig {
  // Number of parallel environments; the rollout per env is buffer_size / num_envs steps.
  int num_envs = 16;
  // Total environment steps (summed over envs).
  long long total_steps = 2'000'000;
  // Rollout buffer, samples (all envs together).
  int buffer_size = 10240;
  // Minibatch, samples.
  int minibatch_size = 1024;
  int epochs = 3;
  double learning_rate = 1e-4;
  double clip_range = 0.2;
  double gae_lambda = 0.95;
  double gamma = 0.99;
  // Episode length cap of the environment, policy steps. The trainer does not cut episodes
  // itself: it reads the env's truncation flags and bootstraps from terminal observations.
  int horizon = 128;
  // Separate policy and value networks, each `hidden_layers` tanh layers of `hidden_units`.
  int hidden_layers = 2;
  int hidden_units = 256;
  double ent_coef = 0.0;
  double vf_coef = 0.5;
  // Global gradient-norm clip over all parameters (policy, log-std, value).
  double max_grad_norm = 0.5;
  // Initial state-independent log standard deviation of the Gaussian, normalized action units.
  double log_std_init = -0.5;
  // Ceiling on the log standard deviation at the end of training: after every update the
  // log std is held at or below a bound that falls linearly from log_std_init to this value
  // over total_steps (the policy may learn to be more certain than the bound). Equal to
  // log_std_init: no schedule.
  double log_std_final = -0.5;
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_eps = 1e-5;
  bool normalize_advantage = true;
  bool normalize_observations = true;
  // Divide rewards by the running std of the discounted return (per-env running returns), so
  // that value targets stay O(1) whatever the reward's scale; keeps the shared grad-norm clip
  // from being spent on the value loss.
  bool normalize_rewards = true;
  // Observation normalizer: clip in standard deviations, variance epsilon.
  double obs_clip = 10.0;
  double obs_norm_eps = 1e-8;

  template <class A>
  void Serialize(A* a) {
    a->Visit("num_envs", &num_envs, 1, 4096);
    a->Visit("total_steps", &total_steps, 1LL, 1'000'000'000'000LL);
    a->Visit("buffer_size", &buffer_size, 1, 1 << 24);
    a->Visit("minibatch_size", &minibatch_size, 1, 1 << 24);
    a->Visit("epochs", &epochs, 1, 1000);
    a->Visit("learning_rate", &learning_rate, 0.0, 1.0);
    a->Visit("clip_range", &clip_range, 0.0, 10.0);
    a->Visit("gae_lambda", &gae_lambda, 0.0, 1.0);
    a->Visit("gamma", &gamma, 0.0, 1.0);
    a->Visit("horizon", &horizon, 1, 1 << 24);
    a->Visit("hidden_layers", &hidden_layers, 0, 16);
    a->Visit("hidden_units", &hidden_units, 1, 1 << 14);
    a->Visit("ent_coef", &ent_coef, 0.0, 1.0);
    a->Visit("vf_coef", &vf_coef, 0.0, 100.0);
    a->Visit("max_grad_norm", &max_grad_norm, 0.0, 1e6);
    a->Visit("log_std_init", &log_std_init, -10.0, 2.0);
    a->Visit("log_std_final", &log_std_final, -10.0, 2.0);
    a->Visit("adam_beta1", &adam_beta1, 0.0, 0.999999);
    a->Visit("adam_beta2", &adam_beta2, 0.0, 0.999999999);
    a->Visit("adam_eps", &adam_eps, 1e-12, 1.0);
    a->Visit("normalize_advantage", &normalize_advantage);
    a->Visit("normalize_observations", &normalize_observations);
    a->Visit("normalize_rewards", &normalize_rewards);
    a->Visit("obs_clip", &obs_clip, 1e-3, 1e6);
    a->Visit("obs_norm_eps", &obs_norm_eps, 0.0, 1.0);
  }
};

// Loads the shipped defaults (assets/training/tracker_ppo.yaml) or a user file.
PpoConfig LoadPpoConfig(const std::string& path);

}  // namespace autodig::training

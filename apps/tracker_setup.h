// Shared set-up of the RL Tracker commands: the training config (PPO + environment), the env
// pool as a training::VecEnv, and policy rollouts on single environments.
#pragma once

#include <string>

#include "autodig/envs/tracker_env.h"
#include "autodig/policy/mlp.h"
#include "autodig/training/ppo_config.h"
#include "autodig/training/vec_env.h"

namespace autodig::apps {

// assets/training/tracker.yaml: everything a training run needs, saved beside each run.
struct TrackerTrainConfig {
  training::PpoConfig ppo;
  envs::TrackerEnvConfig env;
  int threads = 2;
  template <class A>
  void Serialize(A* a) {
    a->Visit("ppo", &ppo);
    a->Visit("env", &env);
    a->Visit("threads", &threads, 1, 256);
  }
};

TrackerTrainConfig LoadTrackerTrainConfig(const std::string& path);

// The env pool behind the trainer's interface.
class TrackerVecEnv : public training::VecEnv {
 public:
  TrackerVecEnv(int num_envs, int threads, const envs::TrackerEnvConfig& cfg,
                const hydraulics::MachineParams& params)
      : pool_(num_envs, threads, cfg, params) {}
  int num_envs() const override { return pool_.num_envs(); }
  int obs_dim() const override { return policy::kTrackerObsDim; }
  int act_dim() const override { return policy::kTrackerActDim; }
  void Reset(std::uint64_t seed) override { pool_.Reset(seed); }
  const float* observations() const override { return pool_.observations(); }
  void Step(const float* actions) override { pool_.Step(actions); }
  const float* rewards() const override { return pool_.rewards(); }
  const std::uint8_t* dones() const override { return pool_.dones(); }
  const std::uint8_t* truncated() const override { return pool_.truncated(); }
  const std::uint8_t* successes() const override { return pool_.successes(); }
  const float* terminal_observations() const override { return pool_.terminal_observations(); }
  envs::TrackerEnvPool& pool() { return pool_; }

 private:
  envs::TrackerEnvPool pool_;
};

// Loads a tracker policy checkpoint and checks its observation contract.
policy::Mlp LoadTrackerPolicy(const std::string& path);

}  // namespace autodig::apps

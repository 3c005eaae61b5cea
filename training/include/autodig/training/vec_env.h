// The vectorized environment interface the PPO trainer consumes (EnvPool-style: preallocated
// output slots, per-env seeds seed + env_id, auto-reset on done).
#pragma once

#include <cstdint>

namespace autodig::training {

class VecEnv {
 public:
  virtual ~VecEnv() = default;
  virtual int num_envs() const = 0;
  virtual int obs_dim() const = 0;
  virtual int act_dim() const = 0;
  // Resets every env; env i is seeded with seed + i.
  virtual void Reset(std::uint64_t seed) = 0;
  // num_envs × obs_dim, row-major (env-major). Valid until the next Step()/Reset().
  virtual const float* observations() const = 0;
  // Applies actions (num_envs × act_dim, row-major, already clipped to [-1, 1]) and steps all
  // envs; fills rewards, dones (terminal or truncated), truncated flags and successes (1 if the
  // episode that just ended succeeded). Envs auto-reset on done: observations() then holds the
  // first obs of the new episode and terminal_observations() the final obs of the old one.
  virtual void Step(const float* actions) = 0;
  virtual const float* rewards() const = 0;
  virtual const std::uint8_t* dones() const = 0;
  virtual const std::uint8_t* truncated() const = 0;
  virtual const std::uint8_t* successes() const = 0;
  // num_envs × obs_dim; rows are meaningful only where dones() is set.
  virtual const float* terminal_observations() const = 0;
};

}  // namespace autodig::training

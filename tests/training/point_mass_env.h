// A tiny VecEnv for trainer tests: a damped 2-D point mass must reach a random goal.
// obs = [goal - pos (2), velocity (2)], action = velocity command in [-1, 1]^2.
// Terminal on reaching the goal (success), truncated after `horizon` steps.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "autodig/training/vec_env.h"

namespace autodig::training::testing {

class PointMassEnv : public VecEnv {
 public:
  static constexpr int kObs = 4, kAct = 2;
  static constexpr double kSpeed = 0.05;  // position change per step at full velocity, m
  static constexpr double kReach = 0.1;   // goal radius, m

  explicit PointMassEnv(int n, int horizon = 128) : n_(n), horizon_(horizon) {
    states_.resize(std::size_t(n));
    obs_.resize(std::size_t(n) * kObs);
    term_obs_.resize(obs_.size());
    rew_.resize(std::size_t(n));
    done_.resize(std::size_t(n));
    trunc_.resize(std::size_t(n));
    succ_.resize(std::size_t(n));
  }
  int num_envs() const override { return n_; }
  int obs_dim() const override { return kObs; }
  int act_dim() const override { return kAct; }
  void Reset(std::uint64_t seed) override {
    for (int i = 0; i < n_; ++i) {
      states_[std::size_t(i)].rng.seed(seed + std::uint64_t(i));
      NewEpisode(i);
      WriteObs(i, obs_.data());
    }
  }
  const float* observations() const override { return obs_.data(); }
  void Step(const float* a) override {
    for (int i = 0; i < n_; ++i) {
      State& s = states_[std::size_t(i)];
      const double d0 = Dist(s);
      for (int k = 0; k < 2; ++k) {
        const double cmd = std::clamp(double(a[i * kAct + k]), -1.0, 1.0);
        s.vel[k] = 0.5 * s.vel[k] + 0.5 * cmd;
        s.pos[k] += kSpeed * s.vel[k];
      }
      s.t += 1;
      const double d1 = Dist(s);
      const bool reached = d1 < kReach;
      const bool timeout = !reached && s.t >= horizon_;
      rew_[std::size_t(i)] = float(10.0 * (d0 - d1) - 0.01 + (reached ? 10.0 : 0.0));
      done_[std::size_t(i)] = reached || timeout;
      trunc_[std::size_t(i)] = timeout;
      succ_[std::size_t(i)] = reached;
      if (reached || timeout) {
        WriteObs(i, term_obs_.data());
        NewEpisode(i);
      }
      WriteObs(i, obs_.data());
    }
  }
  const float* rewards() const override { return rew_.data(); }
  const std::uint8_t* dones() const override { return done_.data(); }
  const std::uint8_t* truncated() const override { return trunc_.data(); }
  const std::uint8_t* successes() const override { return succ_.data(); }
  const float* terminal_observations() const override { return term_obs_.data(); }

 private:
  struct State {
    std::mt19937_64 rng;
    double pos[2] = {0, 0}, vel[2] = {0, 0}, goal[2] = {0, 0};
    int t = 0;
  };
  static double Dist(const State& s) {
    return std::hypot(s.goal[0] - s.pos[0], s.goal[1] - s.pos[1]);
  }
  void NewEpisode(int i) {
    State& s = states_[std::size_t(i)];
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    do {
      for (int k = 0; k < 2; ++k) {
        s.pos[k] = u(s.rng);
        s.goal[k] = u(s.rng);
        s.vel[k] = 0;
      }
    } while (Dist(s) < 3 * kReach);
    s.t = 0;
  }
  void WriteObs(int i, float* dst) const {
    const State& s = states_[std::size_t(i)];
    float* o = dst + std::size_t(i) * kObs;
    o[0] = float(s.goal[0] - s.pos[0]);
    o[1] = float(s.goal[1] - s.pos[1]);
    o[2] = float(s.vel[0]);
    o[3] = float(s.vel[1]);
  }

  int n_, horizon_;
  std::vector<State> states_;
  std::vector<float> obs_, term_obs_, rew_;
  std::vector<std::uint8_t> done_, trunc_, succ_;
};

}  // namespace autodig::training::testing

// Feed-forward policy network for deployment (batch-1 inference, no allocation on the control
// path). The same parameter layout is produced by the PPO trainer, so exporting a trained policy
// is a copy of its flat parameter vector.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace autodig::policy {

// Observation normalization frozen at export: x' = clamp((x - mean) / sqrt(var + eps), ±clip).
// mean/var are in the observation's own units (one entry per observation element).
struct ObsNormalization {
  std::vector<float> mean;  // size obs_dim; empty = identity (mean 0, var 1)
  std::vector<float> var;   // size obs_dim, >= 0
  float eps = 1e-8f;
  float clip = 10.0f;  // applied after normalization, in standard deviations
};

// A Gaussian policy's mean network: tanh hidden layers, linear output; the deterministic action
// is the mean, clipped to [-1, 1]. layer_sizes = [obs_dim, hidden..., act_dim].
//
// Flat parameter layout (shared with training::DenseNet): for each layer l, W_l (out × in,
// column-major) then b_l (out).
//
// Thread safety: Forward() uses internal scratch, so one Mlp instance serves one thread.
class Mlp {
 public:
  Mlp() = default;
  // Zero weights, identity normalization, log-std 0.
  explicit Mlp(std::vector<int> layer_sizes);

  // Number of flat parameters for the given layer sizes.
  static std::size_t NumParams(const std::vector<int>& layer_sizes);

  int obs_dim() const { return sizes_.empty() ? 0 : sizes_.front(); }
  int act_dim() const { return sizes_.empty() ? 0 : sizes_.back(); }
  const std::vector<int>& layer_sizes() const { return sizes_; }

  std::span<float> params() { return params_; }
  std::span<const float> params() const { return params_; }
  // Replaces all weights; throws std::invalid_argument if the size is wrong.
  void SetParams(std::span<const float> flat);

  ObsNormalization& normalization() { return norm_; }
  const ObsNormalization& normalization() const { return norm_; }
  // Validates sizes (mean/var empty or obs_dim) and precomputes 1/sqrt(var+eps).
  void SetNormalization(ObsNormalization norm);

  // State-independent log standard deviation of the Gaussian policy (act_dim), natural log of
  // the std in normalized action units. Kept for completeness; Forward() ignores it.
  std::vector<float>& log_std() { return log_std_; }
  const std::vector<float>& log_std() const { return log_std_; }

  // Deterministic action: normalizes `obs` (obs_dim raw values), runs the net and clips the mean
  // to [-1, 1] into `action` (act_dim). Does not allocate.
  void Forward(const float* obs, float* action) const;
  // Net output (unclipped Gaussian mean) for an already normalized observation. No allocation.
  void ForwardNormalized(const float* normalized_obs, float* mean) const;
  // Applies the frozen normalization: out[i] = clamp((obs[i]-mean[i])*inv_std[i], ±clip).
  void Normalize(const float* obs, float* out) const;

 private:
  void AllocateScratch();

  std::vector<int> sizes_;
  std::vector<float> params_;
  std::vector<float> log_std_;
  ObsNormalization norm_;
  std::vector<float> inv_std_;
  // Two ping-pong buffers sized to the widest layer, plus the normalized input.
  mutable std::vector<float> buf_a_, buf_b_, buf_in_;
};

}  // namespace autodig::policy

// The learner's numerics, hand-written on Eigen: a dense tanh network over whole minibatches
// with backprop, the PPO clipped-surrogate / value / entropy losses with their gradients, and
// Adam. Templated on the scalar so the gradient test can run in double; the trainer uses float.
// Explicitly instantiated for float and double in ppo_math.cc (keeps this header light).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace autodig::training {

// Architecture only (sizes and offsets); parameters live in a flat array owned by the caller, in
// policy::Mlp's layout: per layer W (out × in, column-major) then b (out). Hidden layers tanh,
// output linear. Data matrices are features × batch (one sample per column).
template <class T>
class DenseNet {
 public:
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  // Activations of one forward pass, kept for the backward pass; reused across calls (allocates
  // only when the batch size changes).
  struct Workspace {
    std::vector<Mat> act;  // act[l] = output of layer l (l = 0..L-1)
    Mat delta, delta_in;
  };

  DenseNet() = default;
  explicit DenseNet(std::vector<int> sizes);

  const std::vector<int>& sizes() const { return sizes_; }
  int in_dim() const { return sizes_.front(); }
  int out_dim() const { return sizes_.back(); }
  std::size_t num_params() const { return num_params_; }

  // Orthogonal init (gain sqrt(2) for hidden layers, `output_gain` for the last), zero biases.
  void Init(T* params, std::mt19937_64* rng, T output_gain) const;
  // x: in_dim × B. Result in ws->act.back() (out_dim × B).
  void Forward(const T* params, const Eigen::Ref<const Mat>& x, Workspace* ws) const;
  // d_out: dLoss/dOutput (out_dim × B) for the last Forward(x) on `ws`. Overwrites `grad`
  // (num_params) with dLoss/dParams.
  void Backward(const T* params, const Eigen::Ref<const Mat>& x, const Mat& d_out, Workspace* ws,
                T* grad) const;

 private:
  std::vector<int> sizes_;
  std::vector<std::size_t> offsets_;  // start of W_l in the flat array
  std::size_t num_params_ = 0;
};

// One minibatch, features × batch, in the learner's (normalized) observation space.
template <class T>
struct PpoMinibatch {
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using Vec = Eigen::Matrix<T, Eigen::Dynamic, 1>;
  Mat obs;       // obs_dim × B, normalized observations
  Mat actions;   // act_dim × B, the sampled (unclipped) Gaussian actions
  Vec old_logp;  // B, log-probability under the rollout policy
  Vec adv;       // B, advantages (normalized by the caller if configured)
  Vec returns;   // B, value targets (GAE returns)
};

template <class T>
struct PolicyLossStats {
  T loss = 0;           // surrogate - ent_coef * entropy (what the gradient is of)
  T surrogate = 0;      // -mean(min(r A, clip(r) A))
  T entropy = 0;        // Gaussian entropy per sample (sum over action dims)
  T approx_kl = 0;      // mean((r - 1) - log r), always >= 0
  T clip_fraction = 0;  // fraction of samples with |r - 1| > clip
};

// Gaussian log-density of a (act_dim) under N(mu, exp(log_std)^2), summed over dims.
template <class T>
T GaussianLogProb(const T* a, const T* mu, const T* log_std, int act_dim);

// Clipped-surrogate policy loss (mean over the minibatch) minus the entropy bonus; writes its
// gradient with respect to the policy net's parameters and the log-std.
template <class T>
PolicyLossStats<T> PolicyLossAndGrad(const DenseNet<T>& net, const T* params, const T* log_std,
                                     const PpoMinibatch<T>& mb, T clip_range, T ent_coef,
                                     typename DenseNet<T>::Workspace* ws, T* grad_params,
                                     T* grad_log_std);

// vf_coef * mean((V - returns)^2); writes its gradient w.r.t. the value net's parameters.
// Returns the unscaled mean squared error.
template <class T>
T ValueLossAndGrad(const DenseNet<T>& net, const T* params, const PpoMinibatch<T>& mb, T vf_coef,
                   typename DenseNet<T>::Workspace* ws, T* grad_params);

// Standard normal sample from a 64-bit engine (Box-Muller, one value per call, no hidden state:
// the stream is fully described by the engine's state, so resume is exact).
inline double StdNormal(std::mt19937_64* rng) {
  constexpr double kTwoPi = 6.283185307179586;
  const double u1 = (double((*rng)() >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
  const double u2 = double((*rng)() >> 11) * 0x1.0p-53;          // [0, 1)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

// Adam over a flat parameter vector (bias-corrected, as in Kingma & Ba).
struct Adam {
  double lr = 1e-4, beta1 = 0.9, beta2 = 0.999, eps = 1e-5;
  std::uint64_t t = 0;
  std::vector<float> m, v;
  void Resize(std::size_t n) {
    m.assign(n, 0.0f);
    v.assign(n, 0.0f);
    t = 0;
  }
  void Step(float* params, const float* grad, std::size_t n);
};

// Scales `grad` so that its L2 norm is at most max_norm (if max_norm > 0); returns the norm
// before clipping.
double ClipGradNorm(float* grad, std::size_t n, double max_norm);

// Running mean/variance of observations (parallel Welford, double). Starts with a tiny prior
// count so that the first normalization is defined.
struct RunningMeanStd {
  std::vector<double> mean, var;
  double count = 1e-4;
  void Resize(int n) {
    mean.assign(std::size_t(n), 0.0);
    var.assign(std::size_t(n), 1.0);
    count = 1e-4;
  }
  // rows × dim, row-major.
  void Update(const float* x, int rows, int dim);
};

}  // namespace autodig::training

#include "autodig/training/ppo_math.h"

#include <Eigen/QR>
#include <cmath>
#include <stdexcept>

namespace autodig::training {

template <class T>
DenseNet<T>::DenseNet(std::vector<int> sizes) : sizes_(std::move(sizes)) {
  if (sizes_.size() < 2) throw std::invalid_argument("DenseNet: need at least two sizes");
  for (std::size_t l = 1; l < sizes_.size(); ++l) {
    offsets_.push_back(num_params_);
    num_params_ += std::size_t(sizes_[l]) * std::size_t(sizes_[l - 1] + 1);
  }
}

template <class T>
void DenseNet<T>::Init(T* params, std::mt19937_64* rng, T output_gain) const {
  const std::size_t layers = sizes_.size() - 1;
  for (std::size_t l = 0; l < layers; ++l) {
    const int ni = sizes_[l], no = sizes_[l + 1];
    const int rows = std::max(ni, no), cols = std::min(ni, no);
    Eigen::MatrixXd g(rows, cols);
    for (int j = 0; j < cols; ++j)
      for (int i = 0; i < rows; ++i) g(i, j) = StdNormal(rng);
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
    Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, cols);
    // Sign fix makes the distribution uniform over orthogonal matrices.
    Eigen::MatrixXd r = qr.matrixQR();
    for (int j = 0; j < cols; ++j)
      if (r(j, j) < 0) q.col(j) *= -1.0;
    const double gain = (l + 1 == layers) ? double(output_gain) : std::sqrt(2.0);
    Eigen::Map<Mat> W(params + offsets_[l], no, ni);
    if (no >= ni)
      W = (gain * q).template cast<T>();
    else
      W = (gain * q.transpose()).template cast<T>();
    Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>>(params + offsets_[l] + std::size_t(no) * ni, no)
        .setZero();
  }
}

template <class T>
void DenseNet<T>::Forward(const T* params, const Eigen::Ref<const Mat>& x, Workspace* ws) const {
  const std::size_t layers = sizes_.size() - 1;
  ws->act.resize(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    const int ni = sizes_[l], no = sizes_[l + 1];
    Eigen::Map<const Mat> W(params + offsets_[l], no, ni);
    Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>> b(
        params + offsets_[l] + std::size_t(no) * ni, no);
    Mat& out = ws->act[l];
    if (l == 0)
      out.noalias() = W * x;
    else
      out.noalias() = W * ws->act[l - 1];
    out.colwise() += b;
    // Separate pass: fused with the broadcast, Eigen falls back to a scalar tanh.
    if (l + 1 < layers) out.array() = out.array().tanh();
  }
}

template <class T>
void DenseNet<T>::Backward(const T* params, const Eigen::Ref<const Mat>& x, const Mat& d_out,
                           Workspace* ws, T* grad) const {
  const std::size_t layers = sizes_.size() - 1;
  ws->delta = d_out;
  for (std::size_t l = layers; l-- > 0;) {
    const int ni = sizes_[l], no = sizes_[l + 1];
    Eigen::Map<Mat> dW(grad + offsets_[l], no, ni);
    Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>> db(grad + offsets_[l] + std::size_t(no) * ni,
                                                       no);
    if (l == 0)
      dW.noalias() = ws->delta * x.transpose();
    else
      dW.noalias() = ws->delta * ws->act[l - 1].transpose();
    db = ws->delta.rowwise().sum();
    if (l > 0) {
      Eigen::Map<const Mat> W(params + offsets_[l], no, ni);
      ws->delta_in.noalias() = W.transpose() * ws->delta;
      const Mat& h = ws->act[l - 1];
      ws->delta = ws->delta_in.cwiseProduct((T(1) - h.array().square()).matrix());
    }
  }
}

template <class T>
T GaussianLogProb(const T* a, const T* mu, const T* log_std, int act_dim) {
  constexpr T kHalfLog2Pi = T(0.91893853320467274178);
  T s = 0;
  for (int j = 0; j < act_dim; ++j) {
    const T z = (a[j] - mu[j]) * std::exp(-log_std[j]);
    s += T(-0.5) * z * z - log_std[j] - kHalfLog2Pi;
  }
  return s;
}

template <class T>
PolicyLossStats<T> PolicyLossAndGrad(const DenseNet<T>& net, const T* params, const T* log_std,
                                     const PpoMinibatch<T>& mb, T clip_range, T ent_coef,
                                     typename DenseNet<T>::Workspace* ws, T* grad_params,
                                     T* grad_log_std) {
  using Mat = typename DenseNet<T>::Mat;
  constexpr T kHalfLog2PiE = T(1.41893853320467274178);  // 0.5 * (1 + log(2 pi))
  const int B = int(mb.obs.cols());
  const int A = net.out_dim();
  net.Forward(params, mb.obs, ws);
  const Mat& mu = ws->act.back();
  std::vector<T> inv_var(static_cast<std::size_t>(A));
  for (int j = 0; j < A; ++j) {
    inv_var[std::size_t(j)] = std::exp(T(-2) * log_std[j]);
    grad_log_std[j] = 0;
  }
  Mat d_mu(A, B);
  PolicyLossStats<T> st;
  T surr = 0, kl = 0;
  int clipped = 0;
  const T inv_b = T(1) / T(B);
  for (int i = 0; i < B; ++i) {
    const T logp = GaussianLogProb(mb.actions.col(i).data(), mu.col(i).data(), log_std, A);
    const T log_ratio = logp - mb.old_logp[i];
    const T r = std::exp(log_ratio);
    const T adv = mb.adv[i];
    const T rc = std::min(std::max(r, T(1) - clip_range), T(1) + clip_range);
    const T unclipped = r * adv, clipped_term = rc * adv;
    surr += std::min(unclipped, clipped_term);
    kl += (r - T(1)) - log_ratio;
    if (std::abs(r - T(1)) > clip_range) ++clipped;
    // dL/dlogp_i: the unclipped branch is the active one (or both are equal).
    const T g = unclipped <= clipped_term ? -inv_b * adv * r : T(0);
    for (int j = 0; j < A; ++j) {
      const T diff = mb.actions(j, i) - mu(j, i);
      d_mu(j, i) = g * diff * inv_var[std::size_t(j)];
      grad_log_std[j] += g * (diff * diff * inv_var[std::size_t(j)] - T(1));
    }
  }
  T entropy = 0;
  for (int j = 0; j < A; ++j) {
    entropy += log_std[j] + kHalfLog2PiE;
    grad_log_std[j] -= ent_coef;
  }
  net.Backward(params, mb.obs, d_mu, ws, grad_params);
  st.surrogate = -surr * inv_b;
  st.entropy = entropy;
  st.loss = st.surrogate - ent_coef * entropy;
  st.approx_kl = kl * inv_b;
  st.clip_fraction = T(clipped) * inv_b;
  return st;
}

template <class T>
T ValueLossAndGrad(const DenseNet<T>& net, const T* params, const PpoMinibatch<T>& mb, T vf_coef,
                   typename DenseNet<T>::Workspace* ws, T* grad_params) {
  using Mat = typename DenseNet<T>::Mat;
  const int B = int(mb.obs.cols());
  net.Forward(params, mb.obs, ws);
  const Mat& v = ws->act.back();
  Mat d_v(1, B);
  T mse = 0;
  for (int i = 0; i < B; ++i) {
    const T e = v(0, i) - mb.returns[i];
    mse += e * e;
    d_v(0, i) = T(2) * vf_coef * e / T(B);
  }
  net.Backward(params, mb.obs, d_v, ws, grad_params);
  return mse / T(B);
}

void Adam::Step(float* params, const float* grad, std::size_t n) {
  ++t;
  const double c1 = 1.0 - std::pow(beta1, double(t));
  const double c2 = 1.0 - std::pow(beta2, double(t));
  const float step = float(lr / c1);
  const float inv_c2 = float(1.0 / c2);
  const float b1 = float(beta1), b2 = float(beta2), e = float(eps);
  for (std::size_t i = 0; i < n; ++i) {
    const float g = grad[i];
    m[i] = b1 * m[i] + (1.0f - b1) * g;
    v[i] = b2 * v[i] + (1.0f - b2) * g * g;
    params[i] -= step * m[i] / (std::sqrt(v[i] * inv_c2) + e);
  }
}

double ClipGradNorm(float* grad, std::size_t n, double max_norm) {
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) s += double(grad[i]) * grad[i];
  const double norm = std::sqrt(s);
  if (max_norm > 0 && norm > max_norm) {
    const float k = float(max_norm / (norm + 1e-6));
    for (std::size_t i = 0; i < n; ++i) grad[i] *= k;
  }
  return norm;
}

void RunningMeanStd::Update(const float* x, int rows, int dim) {
  if (rows <= 0) return;
  for (int j = 0; j < dim; ++j) {
    double m = 0;
    for (int i = 0; i < rows; ++i) m += x[std::size_t(i) * dim + j];
    m /= rows;
    double v = 0;
    for (int i = 0; i < rows; ++i) {
      const double d = x[std::size_t(i) * dim + j] - m;
      v += d * d;
    }
    v /= rows;
    const double n = count + rows;
    const double delta = m - mean[std::size_t(j)];
    const double m2 = var[std::size_t(j)] * count + v * rows + delta * delta * count * rows / n;
    mean[std::size_t(j)] += delta * rows / n;
    var[std::size_t(j)] = m2 / n;
  }
  count += rows;
}

#define AUTODIG_INSTANTIATE(T)                                                                \
  template class DenseNet<T>;                                                                 \
  template T GaussianLogProb<T>(const T*, const T*, const T*, int);                           \
  template PolicyLossStats<T> PolicyLossAndGrad<T>(const DenseNet<T>&, const T*, const T*,    \
                                                   const PpoMinibatch<T>&, T, T,              \
                                                   typename DenseNet<T>::Workspace*, T*, T*); \
  template T ValueLossAndGrad<T>(const DenseNet<T>&, const T*, const PpoMinibatch<T>&, T,     \
                                 typename DenseNet<T>::Workspace*, T*);
AUTODIG_INSTANTIATE(float)
AUTODIG_INSTANTIATE(double)
#undef AUTODIG_INSTANTIATE

}  // namespace autodig::training

#include "autodig/policy/mlp.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace autodig::policy {

namespace {
using MatMap = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>>;
using VecMap = Eigen::Map<const Eigen::VectorXf>;
using VecOut = Eigen::Map<Eigen::VectorXf>;
}  // namespace

Mlp::Mlp(std::vector<int> layer_sizes) : sizes_(std::move(layer_sizes)) {
  if (sizes_.size() < 2) throw std::invalid_argument("Mlp: need at least input and output sizes");
  for (int s : sizes_)
    if (s <= 0) throw std::invalid_argument("Mlp: layer sizes must be positive");
  params_.assign(NumParams(sizes_), 0.0f);
  log_std_.assign(std::size_t(act_dim()), 0.0f);
  SetNormalization({});
  AllocateScratch();
}

std::size_t Mlp::NumParams(const std::vector<int>& s) {
  std::size_t n = 0;
  for (std::size_t l = 1; l < s.size(); ++l) n += std::size_t(s[l]) * (std::size_t(s[l - 1]) + 1);
  return n;
}

void Mlp::SetParams(std::span<const float> flat) {
  if (flat.size() != params_.size())
    throw std::invalid_argument("Mlp::SetParams: expected " + std::to_string(params_.size()) +
                                " parameters, got " + std::to_string(flat.size()));
  std::copy(flat.begin(), flat.end(), params_.begin());
}

void Mlp::SetNormalization(ObsNormalization norm) {
  const std::size_t n = std::size_t(obs_dim());
  if (!norm.mean.empty() && norm.mean.size() != n)
    throw std::invalid_argument("Mlp: normalization mean has wrong size");
  if (norm.var.size() != norm.mean.size())
    throw std::invalid_argument("Mlp: normalization var and mean sizes differ");
  if (norm.mean.empty()) {
    norm.mean.assign(n, 0.0f);
    norm.var.assign(n, 1.0f);
  }
  norm_ = std::move(norm);
  inv_std_.resize(n);
  for (std::size_t i = 0; i < n; ++i) inv_std_[i] = 1.0f / std::sqrt(norm_.var[i] + norm_.eps);
}

void Mlp::AllocateScratch() {
  int widest = *std::max_element(sizes_.begin(), sizes_.end());
  buf_a_.assign(std::size_t(widest), 0.0f);
  buf_b_.assign(std::size_t(widest), 0.0f);
  buf_in_.assign(std::size_t(obs_dim()), 0.0f);
}

void Mlp::Normalize(const float* obs, float* out) const {
  const float c = norm_.clip;
  for (int i = 0; i < obs_dim(); ++i)
    out[i] = std::clamp((obs[i] - norm_.mean[std::size_t(i)]) * inv_std_[std::size_t(i)], -c, c);
}

void Mlp::ForwardNormalized(const float* x, float* mean) const {
  const float* p = params_.data();
  const float* in = x;
  const std::size_t layers = sizes_.size() - 1;
  for (std::size_t l = 0; l < layers; ++l) {
    const int ni = sizes_[l], no = sizes_[l + 1];
    MatMap W(p, no, ni);
    VecMap b(p + std::size_t(no) * std::size_t(ni), no);
    p += std::size_t(no) * std::size_t(ni + 1);
    const bool last = l + 1 == layers;
    float* out_ptr = last ? mean : ((l % 2 == 0) ? buf_a_.data() : buf_b_.data());
    VecOut out(out_ptr, no);
    out.noalias() = W * VecMap(in, ni);
    out += b;
    if (!last) out = out.array().tanh();
    in = out_ptr;
  }
}

void Mlp::Forward(const float* obs, float* action) const {
  Normalize(obs, buf_in_.data());
  ForwardNormalized(buf_in_.data(), action);
  for (int i = 0; i < act_dim(); ++i) action[i] = std::clamp(action[i], -1.0f, 1.0f);
}

}  // namespace autodig::policy

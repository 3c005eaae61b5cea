#include "autodig/act/act_policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "autodig/act/act_net.h"

namespace autodig::act {

struct ActPolicy::Impl {
  ActModelConfig cfg;
  ActNormalization norm;
  ActNet net{nullptr};
  torch::Tensor qpos_mean, qpos_std;  // [1, qpos_dim]
};

ActPolicy::ActPolicy(const ActCheckpoint& ckpt, const ActRunConfig& run)
    : impl_(std::make_unique<Impl>()), run_(run) {
  if (ckpt.model.action_dim != kActActionDim)
    throw std::invalid_argument("ActPolicy: the checkpoint's action_dim is " +
                                std::to_string(ckpt.model.action_dim) + ", expected " +
                                std::to_string(kActActionDim) + " [boom, stick, bucket, swing]");
  if (!run.temporal_ensemble &&
      (run.execute_steps < 1 || run.execute_steps > ckpt.model.chunk_size))
    throw std::invalid_argument("ActRunConfig.execute_steps: expected 1.." +
                                std::to_string(ckpt.model.chunk_size) + " (chunk_size), got " +
                                std::to_string(run.execute_steps));
  if (run.max_steps < 1) throw std::invalid_argument("ActRunConfig.max_steps: must be positive");
  if (!(run.inactive_threshold >= 0) || !(run.ensemble_decay >= 0))
    throw std::invalid_argument(
        "ActRunConfig.inactive_threshold/ensemble_decay: must be finite and >= 0");
  impl_->cfg = ckpt.model;
  impl_->norm = ckpt.norm;
  impl_->net = ActNet(ckpt.model);
  // The CVAE encoder is not used at run time but its weights are part of the file: load them
  // anyway so that every tensor of the checkpoint is checked.
  ImportTensors(*impl_->net, ckpt, "ACT checkpoint");
  impl_->net->eval();
  const int q = ckpt.model.qpos_dim;
  impl_->qpos_mean = torch::from_blob(impl_->norm.qpos_mean.data(), {1, q}).clone();
  impl_->qpos_std = torch::from_blob(impl_->norm.qpos_std.data(), {1, q}).clone();
  Reset();
}

ActPolicy ActPolicy::Load(const std::string& path, const ActRunConfig& run) {
  ActCheckpoint c = ReadActCheckpoint(path);
  try {
    return ActPolicy(c, run);
  } catch (const CheckpointError& e) {
    // ImportTensors names a placeholder; name the file.
    std::string msg = e.what();
    const std::string ph = "ACT checkpoint";
    if (msg.rfind(ph, 0) == 0) msg = path + msg.substr(ph.size());
    throw CheckpointError(msg);
  }
}

ActPolicy::ActPolicy(ActPolicy&&) noexcept = default;
ActPolicy& ActPolicy::operator=(ActPolicy&&) noexcept = default;
ActPolicy::~ActPolicy() = default;

const ActModelConfig& ActPolicy::model_config() const { return impl_->cfg; }

void ActPolicy::Reset() {
  chunk_.assign(std::size_t(impl_->cfg.chunk_size) * kActActionDim, 0.0f);
  ens_chunks_.clear();
  ens_start_.clear();
  chunk_pos_ = 0;
  have_chunk_ = false;
  steps_ = 0;
  queries_ = 0;
  inactive_ = false;
  refused_ = false;
}

std::vector<float> ActPolicy::PredictChunk(const std::uint8_t* rgb, int height, int width,
                                           const float* qpos) {
  if (rgb == nullptr || qpos == nullptr || height <= 0 || width <= 0)
    throw std::invalid_argument("ActPolicy: null image/qpos or non-positive image size");
  const ActModelConfig& c = impl_->cfg;
  torch::NoGradGuard no_grad;
  torch::Tensor frame =
      torch::from_blob(const_cast<std::uint8_t*>(rgb), {1, height, width, 3}, torch::kUInt8);
  torch::Tensor q = torch::from_blob(const_cast<float*>(qpos), {1, c.qpos_dim}, torch::kFloat32);
  q = (q - impl_->qpos_mean) / impl_->qpos_std;
  torch::Tensor a = impl_->net->forward(PrepareImages(frame, c), q).actions.contiguous();
  const float* p = a.data_ptr<float>();
  std::vector<float> out(std::size_t(c.chunk_size) * c.action_dim);
  for (int t = 0; t < c.chunk_size; ++t)
    for (int j = 0; j < c.action_dim; ++j) {
      const std::size_t i = std::size_t(t) * c.action_dim + j;
      out[i] = p[i] * impl_->norm.action_std[j] + impl_->norm.action_mean[j];
    }
  return out;
}

ActAction ActPolicy::Step(const std::uint8_t* rgb, int height, int width, const float* qpos) {
  ActAction cmd{0, 0, 0, 0};
  if (done()) return cmd;
  const ActModelConfig& c = impl_->cfg;
  refused_ = rgb == nullptr || qpos == nullptr || height <= 0 || width <= 0;
  for (int i = 0; !refused_ && i < c.qpos_dim; ++i)
    if (!std::isfinite(qpos[i])) refused_ = true;
  ++steps_;
  if (refused_) {
    // The stale chunk is not trusted either: query again as soon as the input is valid.
    have_chunk_ = false;
    ens_chunks_.clear();
    ens_start_.clear();
    return cmd;
  }
  const int step = steps_ - 1;
  const int k = c.chunk_size, A = kActActionDim;
  const bool query = run_.temporal_ensemble || !have_chunk_ || chunk_pos_ >= run_.execute_steps;
  if (query) {
    chunk_ = PredictChunk(rgb, height, width, qpos);
    ++queries_;
    have_chunk_ = true;
    chunk_pos_ = 0;
    inactive_ = true;
    for (float v : chunk_)
      if (!(std::fabs(v) < run_.inactive_threshold)) inactive_ = false;  // NaN counts as active
    if (run_.temporal_ensemble) {
      ens_chunks_.push_back(chunk_);
      ens_start_.push_back(step);
      while (!ens_start_.empty() && ens_start_.front() + k <= step) {
        ens_chunks_.erase(ens_chunks_.begin());
        ens_start_.erase(ens_start_.begin());
      }
    }
  }
  if (run_.temporal_ensemble) {
    // Oldest first: weight exp(-m * i); non-finite predictions are left out.
    double sum[kActActionDim] = {0, 0, 0, 0}, wsum[kActActionDim] = {0, 0, 0, 0};
    for (std::size_t n = 0; n < ens_chunks_.size(); ++n) {
      const int off = step - ens_start_[n];
      const double w = std::exp(-run_.ensemble_decay * double(n));
      for (int j = 0; j < A; ++j) {
        const float v = ens_chunks_[n][std::size_t(off) * A + j];
        if (std::isfinite(v)) {
          sum[j] += w * v;
          wsum[j] += w;
        }
      }
    }
    for (int j = 0; j < A; ++j) cmd[j] = wsum[j] > 0 ? float(sum[j] / wsum[j]) : 0.0f;
  } else {
    for (int j = 0; j < A; ++j) cmd[j] = chunk_[std::size_t(chunk_pos_) * A + j];
    ++chunk_pos_;
  }
  for (float& v : cmd) v = std::isfinite(v) ? std::clamp(v, -1.0f, 1.0f) : 0.0f;
  return cmd;
}

}  // namespace autodig::act

#include "autodig/training/act_trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <stdexcept>

#include "autodig/act/act_net.h"
#include "autodig/core/config.h"
#include "autodig/training/progress.h"

namespace autodig::training {

namespace {

using act::ActCheckpoint;
using act::CheckpointError;

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string EpisodeName(const DemoEpisode& e, int i) {
  return "episode " + std::to_string(i) + " (seed " + std::to_string(e.seed) + ")";
}

}  // namespace

std::string FormatActProgress(const ActTrainProgress& p) {
  return "step " + std::to_string(p.step) + "/" + std::to_string(p.total_steps) + "  " +
         Fmt("%.2f", p.steps_per_s) + " steps/s  ETA " + FormatDuration(p.eta_s) + "  loss " +
         Fmt("%.4f", p.loss) + " (l1 " + Fmt("%.4f", p.l1) + ", kl " + Fmt("%.4f", p.kl) + ")";
}

void ValidateDemoEpisode(const DemoEpisode& e, int i) {
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("ACT training data: " + EpisodeName(e, i) + ": " + what);
  };
  if (e.actions.empty() || e.actions.size() % kDemoActionDim != 0)
    fail("actions has " + std::to_string(e.actions.size()) +
         " values, expected a positive multiple of " + std::to_string(kDemoActionDim));
  const std::size_t T = std::size_t(e.steps());
  if (e.width <= 0 || e.height <= 0)
    fail("image size " + std::to_string(e.width) + "x" + std::to_string(e.height) +
         ", expected positive width and height");
  if (e.images.size() != T * e.height * e.width * 3)
    fail("images has " + std::to_string(e.images.size()) + " bytes, expected " +
         std::to_string(T * e.height * e.width * 3) + " (steps " + std::to_string(T) + " x " +
         std::to_string(e.height) + " x " + std::to_string(e.width) + " x 3)");
  if (e.qpos.size() != T * kDemoProprioDim)
    fail("qpos has " + std::to_string(e.qpos.size()) + " values, expected " +
         std::to_string(T * kDemoProprioDim) + " (steps " + std::to_string(T) + " x " +
         std::to_string(kDemoProprioDim) + ")");
  for (std::size_t k = 0; k < e.qpos.size(); ++k)
    if (!std::isfinite(e.qpos[k]))
      fail("qpos at step " + std::to_string(k / kDemoProprioDim) + ", index " +
           std::to_string(k % kDemoProprioDim) + " is not finite");
  for (std::size_t k = 0; k < e.actions.size(); ++k)
    if (!(e.actions[k] >= -1.0f && e.actions[k] <= 1.0f))
      fail("action at step " + std::to_string(k / kDemoActionDim) + ", axis " +
           std::to_string(k % kDemoActionDim) + " is " + std::to_string(e.actions[k]) +
           ", expected a finite value in [-1, 1]");
}

struct ActTrainer::Impl {
  act::ActModelConfig mcfg;
  ActTrainConfig cfg;
  const std::vector<DemoEpisode>& eps;
  torch::Device device{torch::kCPU};
  mutable act::ActNet net{nullptr};  // const methods run it in eval mode
  act::ActNormalization norm;
  torch::Tensor qpos_mean, qpos_std, act_mean, act_std;  // [1, D] on device
  std::vector<std::pair<std::string, torch::Tensor>> params;
  std::vector<torch::Tensor> adam_m, adam_v;
  long long step = 0;
  std::mt19937_64 rng;
  // Cumulative frame counts: sampling a frame uniformly over all episodes.
  std::vector<long long> cum_frames;

  Impl(const act::ActModelConfig& m, const ActTrainConfig& c, const std::vector<DemoEpisode>& e)
      : mcfg(m), cfg(c), eps(e), rng(std::uint64_t(c.seed)) {}

  void SetNormTensors() {
    auto t = [&](std::vector<float>& v) {
      return torch::from_blob(v.data(), {1, std::int64_t(v.size())}).clone().to(device);
    };
    qpos_mean = t(norm.qpos_mean);
    qpos_std = t(norm.qpos_std);
    act_mean = t(norm.action_mean);
    act_std = t(norm.action_std);
  }

  struct Batch {
    torch::Tensor images, qpos, actions, is_pad;
  };

  // The frames (each episode's through PrepareImages, as at run time), normalized qpos and
  // normalized next-chunk actions with the padding mask past the episode's end.
  Batch Make(const std::vector<std::pair<int, int>>& picks,
             const std::vector<DemoEpisode>& from) const {
    const int B = int(picks.size()), k = mcfg.chunk_size, A = kDemoActionDim, Q = kDemoProprioDim;
    torch::Tensor qpos = torch::empty({B, Q});
    torch::Tensor acts = torch::zeros({B, k, A});
    torch::Tensor pad = torch::ones({B, k}, torch::kBool);
    std::vector<torch::Tensor> imgs;
    auto qa = qpos.accessor<float, 2>();
    auto aa = acts.accessor<float, 3>();
    auto pa = pad.accessor<bool, 2>();
    for (int b = 0; b < B; ++b) {
      const DemoEpisode& d = from[picks[b].first];
      const int t0 = picks[b].second;
      for (int j = 0; j < Q; ++j) qa[b][j] = d.qpos_at(t0)[j];
      for (int s = 0; s < k && t0 + s < d.steps(); ++s) {
        for (int j = 0; j < A; ++j) aa[b][s][j] = d.action_at(t0 + s)[j];
        pa[b][s] = false;
      }
      imgs.push_back(torch::from_blob(const_cast<std::uint8_t*>(d.image(t0)),
                                      {1, d.height, d.width, 3}, torch::kUInt8));
    }
    // One PrepareImages call for the batch when the frames share a size (the usual case).
    bool same = true;
    for (const auto& f : imgs) same = same && f.sizes() == imgs[0].sizes();
    if (same) {
      imgs = {act::PrepareImages(torch::cat(imgs, 0), mcfg)};
    } else {
      for (auto& f : imgs) f = act::PrepareImages(f, mcfg);
    }
    Batch out;
    out.images = torch::cat(imgs, 0).to(device);
    out.qpos = (qpos.to(device) - qpos_mean) / qpos_std;
    out.actions = (acts.to(device) - act_mean.unsqueeze(1)) / act_std.unsqueeze(1);
    out.actions = out.actions.masked_fill(pad.to(device).unsqueeze(-1), 0.0);
    out.is_pad = pad.to(device);
    return out;
  }

  // Random shift (replicated border) and brightness/contrast jitter, per sample.
  torch::Tensor Augment(torch::Tensor x) const {
    const int s = cfg.augment_shift_px;
    const int64_t B = x.size(0), H = x.size(2), W = x.size(3);
    if (s > 0) {
      namespace F = torch::nn::functional;
      torch::Tensor p = F::pad(x, F::PadFuncOptions({s, s, s, s}).mode(torch::kReplicate));
      torch::Tensor off = torch::randint(0, 2 * s + 1, {B, 2}, torch::kLong);
      std::vector<torch::Tensor> out;
      for (int64_t b = 0; b < B; ++b) {
        const int64_t dy = off[b][0].item<int64_t>(), dx = off[b][1].item<int64_t>();
        out.push_back(p[b].slice(1, dy, dy + H).slice(2, dx, dx + W).unsqueeze(0));
      }
      x = torch::cat(out, 0);
    }
    const double j = cfg.augment_jitter;
    if (j > 0) {
      torch::Tensor gain = 1.0 + (torch::rand({B, 1, 1, 1}) * 2 - 1) * j;
      torch::Tensor bias = (torch::rand({B, 1, 1, 1}) * 2 - 1) * j * 4;  // ~ j of the range
      x = x * gain.to(x.device()) + bias.to(x.device());
    }
    return x;
  }

  std::vector<std::pair<int, int>> Sample() {
    std::uniform_int_distribution<long long> u(0, cum_frames.back() - 1);
    std::vector<std::pair<int, int>> picks;
    for (int b = 0; b < cfg.batch_size; ++b) {
      const long long f = u(rng);
      const int e =
          int(std::upper_bound(cum_frames.begin(), cum_frames.end(), f) - cum_frames.begin());
      const long long before = e == 0 ? 0 : cum_frames[e - 1];
      picks.emplace_back(e, int(f - before));
    }
    return picks;
  }

  // One optimizer step; returns (loss, l1, kl).
  std::array<double, 3> TrainStep() {
    // Dropout, the CVAE's noise and augmentation: a function of (seed, step) only.
    torch::manual_seed(std::uint64_t(cfg.seed) * 1000003ull + std::uint64_t(step));
    auto picks = Sample();
    Batch b = Make(picks, eps);
    if (cfg.augment) b.images = Augment(b.images);
    net->train();
    act::ActNetOutput o = net->forward(b.images, b.qpos, b.actions, b.is_pad);
    torch::Tensor valid = (~b.is_pad).unsqueeze(-1).to(torch::kFloat32);
    torch::Tensor l1 = ((o.actions - b.actions).abs() * valid).sum() /
                       (valid.sum() * mcfg.action_dim).clamp_min(1.0);
    torch::Tensor kl = (-0.5 * (1 + o.logvar - o.mu.pow(2) - o.logvar.exp())).sum(1).mean(0);
    torch::Tensor loss = l1 + cfg.kl_weight * kl;
    for (auto& [n, p] : params)
      if (p.grad().defined()) p.grad().zero_();
    loss.backward();
    if (cfg.max_grad_norm > 0) {
      std::vector<torch::Tensor> ps;
      for (auto& [n, p] : params) ps.push_back(p);
      torch::nn::utils::clip_grad_norm_(ps, cfg.max_grad_norm);
    }
    ++step;
    AdamW();
    return {loss.item<double>(), l1.item<double>(), kl.item<double>()};
  }

  void AdamW() {
    torch::NoGradGuard no_grad;
    const double b1 = cfg.adam_beta1, b2 = cfg.adam_beta2, lr = cfg.learning_rate;
    const double bc1 = 1 - std::pow(b1, double(step)), bc2 = 1 - std::pow(b2, double(step));
    for (std::size_t i = 0; i < params.size(); ++i) {
      torch::Tensor& p = params[i].second;
      if (!p.grad().defined()) continue;
      const torch::Tensor& g = p.grad();
      if (p.is_cpu() && p.is_contiguous() && g.is_contiguous() && adam_m[i].is_contiguous() &&
          adam_v[i].is_contiguous()) {
        // One fused pass (torch's per-op dispatch costs more than the arithmetic here).
        float* pp = p.data_ptr<float>();
        const float* gp = g.data_ptr<float>();
        float* mp = adam_m[i].data_ptr<float>();
        float* vp = adam_v[i].data_ptr<float>();
        const float decay = float(1 - lr * cfg.weight_decay), fb1 = float(b1), fb2 = float(b2);
        const float step_size = float(lr / bc1), inv_sqrt_bc2 = float(1 / std::sqrt(bc2));
        const float eps = float(cfg.adam_eps);
        const std::int64_t n = p.numel();
        for (std::int64_t j = 0; j < n; ++j) {
          mp[j] = fb1 * mp[j] + (1 - fb1) * gp[j];
          vp[j] = fb2 * vp[j] + (1 - fb2) * gp[j] * gp[j];
          pp[j] = pp[j] * decay - step_size * mp[j] / (std::sqrt(vp[j]) * inv_sqrt_bc2 + eps);
        }
        continue;
      }
      if (cfg.weight_decay > 0) p.mul_(1 - lr * cfg.weight_decay);
      adam_m[i].mul_(b1).add_(g, 1 - b1);
      adam_v[i].mul_(b2).addcmul_(g, g, 1 - b2);
      torch::Tensor denom = (adam_v[i].sqrt() / std::sqrt(bc2)).add_(cfg.adam_eps);
      p.addcdiv_(adam_m[i], denom, -lr / bc1);
    }
  }

  std::string TrainerSection() const {
    policy::ByteWriter w;
    w.U64(std::uint64_t(step));
    std::ostringstream r;
    r << rng;
    w.Str(r.str());
    w.Str(core::ConfigToYaml(cfg));
    return w.bytes();
  }

  std::string AdamSection() const {
    policy::ByteWriter w;
    w.U64(params.size());
    for (std::size_t i = 0; i < params.size(); ++i) {
      w.Str(params[i].first);
      w.Vec(act::FromTensor("", adam_m[i]).data);
      w.Vec(act::FromTensor("", adam_v[i]).data);
    }
    return w.bytes();
  }
};

ActTrainer::ActTrainer(const act::ActModelConfig& model, const ActTrainConfig& config,
                       const std::vector<DemoEpisode>& episodes)
    : impl_(std::make_unique<Impl>(model, config, episodes)) {
  Impl& m = *impl_;
  act::ValidateModelConfig(model);
  if (model.qpos_dim != kDemoProprioDim || model.action_dim != kDemoActionDim)
    throw std::invalid_argument(
        "ActTrainer: model qpos_dim/action_dim " + std::to_string(model.qpos_dim) + "/" +
        std::to_string(model.action_dim) + ", the demonstrations have " +
        std::to_string(kDemoProprioDim) + "/" + std::to_string(kDemoActionDim));
  if (config.batch_size < 1) throw std::invalid_argument("ActTrainConfig.batch_size: must be >= 1");
  if (config.threads < 1) throw std::invalid_argument("ActTrainConfig.threads: must be >= 1");
  if (episodes.empty()) throw std::invalid_argument("ACT training data: no episodes");
  long long total = 0;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    ValidateDemoEpisode(episodes[i], int(i));
    total += episodes[i].steps();
    m.cum_frames.push_back(total);
  }
  if (config.device == "cuda") {
    if (!torch::cuda::is_available())
      throw std::invalid_argument("ActTrainConfig.device: 'cuda' but this libtorch has no GPU");
    m.device = torch::Device(torch::kCUDA);
  } else if (config.device != "cpu") {
    throw std::invalid_argument("ActTrainConfig.device: '" + config.device +
                                "' is not one of: cpu, cuda");
  }
  torch::set_num_threads(config.threads);

  // Normalization over every frame (std floored).
  auto stats = [&](int dim, auto get, std::vector<float>* mean, std::vector<float>* stdv) {
    std::vector<double> s(dim, 0.0), s2(dim, 0.0);
    for (const auto& e : episodes)
      for (int t = 0; t < e.steps(); ++t)
        for (int j = 0; j < dim; ++j) {
          const double v = get(e, t)[j];
          s[j] += v;
          s2[j] += v * v;
        }
    mean->resize(dim);
    stdv->resize(dim);
    for (int j = 0; j < dim; ++j) {
      const double mu = s[j] / double(total);
      const double var = std::max(0.0, s2[j] / double(total) - mu * mu);
      (*mean)[j] = float(mu);
      (*stdv)[j] = float(std::max(std::sqrt(var), config.std_floor));
    }
  };
  stats(
      kDemoProprioDim, [](const DemoEpisode& e, int t) { return e.qpos_at(t); }, &m.norm.qpos_mean,
      &m.norm.qpos_std);
  stats(
      kDemoActionDim, [](const DemoEpisode& e, int t) { return e.action_at(t); },
      &m.norm.action_mean, &m.norm.action_std);
  m.SetNormTensors();

  torch::manual_seed(std::uint64_t(config.seed));
  m.net = act::ActNet(model);
  m.net->to(m.device);
  for (auto& p : m.net->named_parameters(true)) {
    m.params.emplace_back(p.key(), p.value());
    m.adam_m.push_back(torch::zeros_like(p.value()));
    m.adam_v.push_back(torch::zeros_like(p.value()));
  }
}

ActTrainer::~ActTrainer() = default;

void ActTrainer::Train(const std::function<void(const ActTrainProgress&)>& progress,
                       long long steps) {
  Impl& m = *impl_;
  torch::set_num_threads(m.cfg.threads);
  const long long end = steps < 0 ? m.cfg.total_steps : std::min(m.cfg.total_steps, m.step + steps);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const long long s0 = m.step;
  double sum[3] = {0, 0, 0};
  int n = 0;
  auto report = [&]() {
    if (!progress || n == 0) return;
    ActTrainProgress p;
    p.step = m.step;
    p.total_steps = m.cfg.total_steps;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
    p.steps_per_s = p.elapsed_s > 0 ? double(m.step - s0) / p.elapsed_s : 0;
    p.eta_s = p.steps_per_s > 0 ? double(m.cfg.total_steps - m.step) / p.steps_per_s : -1;
    p.loss = sum[0] / n;
    p.l1 = sum[1] / n;
    p.kl = sum[2] / n;
    progress(p);
    sum[0] = sum[1] = sum[2] = 0;
    n = 0;
  };
  const bool ckpts = !m.cfg.checkpoint_dir.empty() && m.cfg.checkpoint_every > 0;
  if (ckpts) std::filesystem::create_directories(m.cfg.checkpoint_dir);
  while (m.step < end) {
    auto r = m.TrainStep();
    if (!std::isfinite(r[0]))
      throw std::runtime_error("ActTrainer: loss is not finite at step " + std::to_string(m.step) +
                               " (lower learning_rate?)");
    for (int i = 0; i < 3; ++i) sum[i] += r[i];
    ++n;
    if (m.step % m.cfg.log_every == 0) report();
    if (ckpts && m.step % m.cfg.checkpoint_every == 0) {
      char name[64];
      std::snprintf(name, sizeof name, "act_step_%08lld.ckpt", m.step);
      const std::filesystem::path dir(m.cfg.checkpoint_dir);
      SaveCheckpoint((dir / name).string());
      SaveCheckpoint((dir / "act_latest.ckpt").string());
    }
  }
  report();
}

ActCheckpoint ActTrainer::MakeCheckpoint(bool training_state) const {
  const Impl& m = *impl_;
  ActCheckpoint c;
  c.model = m.mcfg;
  c.norm = m.norm;
  c.tensors = act::ExportTensors(*m.net);
  if (training_state) {
    c.sections["trainer"] = m.TrainerSection();
    c.sections["adamw"] = m.AdamSection();
  }
  return c;
}

void ActTrainer::SaveCheckpoint(const std::string& path, bool training_state) const {
  act::SaveActCheckpoint(path, MakeCheckpoint(training_state));
}

void ActTrainer::Resume(const std::string& path) {
  Impl& m = *impl_;
  ActCheckpoint c = act::ReadActCheckpoint(path);
  if (core::ConfigToYaml(c.model) != core::ConfigToYaml(m.mcfg))
    throw CheckpointError(path + ": its model config differs from the trainer's:\n" +
                          core::ConfigToYaml(c.model) + "vs\n" + core::ConfigToYaml(m.mcfg));
  auto ti = c.sections.find("trainer"), ai = c.sections.find("adamw");
  if (ti == c.sections.end() || ai == c.sections.end())
    throw CheckpointError(path +
                          ": no training state (sections 'trainer' and 'adamw'): an "
                          "exported policy cannot be resumed");
  act::ImportTensors(*m.net, c, path);
  policy::ByteReader tr(ti->second, path + ", section trainer");
  const long long step = (long long)tr.U64();
  std::istringstream rs(tr.Str());
  std::mt19937_64 rng;
  rs >> rng;
  if (rs.fail()) tr.Fail("bad RNG state");
  policy::ByteReader ar(ai->second, path + ", section adamw");
  const std::uint64_t np = ar.U64();
  if (np != m.params.size())
    ar.Fail("moments of " + std::to_string(np) + " parameters, the model has " +
            std::to_string(m.params.size()));
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < m.params.size(); ++i) {
    const std::string name = ar.Str();
    if (name != m.params[i].first)
      ar.Fail("parameter " + std::to_string(i) + " is '" + name + "', expected '" +
              m.params[i].first + "'");
    for (torch::Tensor* dst : {&m.adam_m[i], &m.adam_v[i]}) {
      std::vector<float> v = ar.Vec<float>();
      if (std::int64_t(v.size()) != dst->numel())
        ar.Fail("moment of '" + name + "' has " + std::to_string(v.size()) + " values, expected " +
                std::to_string(dst->numel()));
      dst->copy_(torch::from_blob(v.data(), dst->sizes()).to(dst->device()));
    }
  }
  m.norm = c.norm;
  m.SetNormTensors();
  m.step = step;
  m.rng = rng;
}

double ActTrainer::EvaluateL1(const std::vector<DemoEpisode>& episodes, int stride) const {
  const Impl& m = *impl_;
  torch::NoGradGuard no_grad;
  m.net->eval();
  stride = std::max(1, stride);
  for (std::size_t i = 0; i < episodes.size(); ++i) ValidateDemoEpisode(episodes[i], int(i));
  double err = 0, count = 0;
  std::vector<std::pair<int, int>> picks;
  auto flush = [&]() {
    if (picks.empty()) return;
    Impl::Batch b = m.Make(picks, episodes);
    torch::Tensor pred = m.net->forward(b.images, b.qpos).actions;
    // Raw action units.
    torch::Tensor sd = m.act_std.unsqueeze(1);
    torch::Tensor diff = ((pred - b.actions) * sd).abs();
    torch::Tensor valid = (~b.is_pad).unsqueeze(-1).to(torch::kFloat32);
    err += (diff * valid).sum().item<double>();
    count += valid.sum().item<double>() * m.mcfg.action_dim;
    picks.clear();
  };
  for (std::size_t e = 0; e < episodes.size(); ++e)
    for (int t = 0; t < episodes[e].steps(); t += stride) {
      picks.emplace_back(int(e), t);
      if (picks.size() >= 32) flush();
    }
  flush();
  return count > 0 ? err / count : 0.0;
}

long long ActTrainer::step() const { return impl_->step; }
const act::ActNormalization& ActTrainer::normalization() const { return impl_->norm; }
const act::ActModelConfig& ActTrainer::model_config() const { return impl_->mcfg; }
const ActTrainConfig& ActTrainer::config() const { return impl_->cfg; }

}  // namespace autodig::training

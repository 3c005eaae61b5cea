#include "autodig/training/ppo_trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <thread>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/training/ppo_math.h"
#include "autodig/training/progress.h"

namespace autodig::training {

PpoConfig LoadPpoConfig(const std::string& path) { return core::LoadConfig<PpoConfig>(path); }

namespace {

using Clock = std::chrono::steady_clock;
using MatF = Eigen::MatrixXf;
using VecF = Eigen::VectorXf;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::vector<int> NetSizes(int in, const PpoConfig& c, int out) {
  std::vector<int> s{in};
  for (int i = 0; i < c.hidden_layers; ++i) s.push_back(c.hidden_units);
  s.push_back(out);
  return s;
}

// Fields of TrainProgress in a fixed order (history section of the checkpoint).
constexpr int kProgressFields = 22;
void ProgressToArray(const TrainProgress& p, double* a) {
  double v[kProgressFields] = {double(p.steps),
                               double(p.total_steps),
                               double(p.update),
                               p.elapsed_s,
                               p.steps_per_s,
                               p.eta_s,
                               p.mean_return,
                               p.success_rate,
                               p.mean_episode_length,
                               double(p.episodes),
                               p.policy_loss,
                               p.value_loss,
                               p.entropy,
                               p.approx_kl,
                               p.clip_fraction,
                               p.grad_norm,
                               p.action_std,
                               p.rollout_s,
                               p.update_s,
                               p.learner_samples_per_s,
                               0,
                               0};
  std::copy(v, v + kProgressFields, a);
}
TrainProgress ProgressFromArray(const double* a) {
  TrainProgress p;
  p.steps = (long long)a[0];
  p.total_steps = (long long)a[1];
  p.update = (long long)a[2];
  p.elapsed_s = a[3];
  p.steps_per_s = a[4];
  p.eta_s = a[5];
  p.mean_return = a[6];
  p.success_rate = a[7];
  p.mean_episode_length = a[8];
  p.episodes = (long long)a[9];
  p.policy_loss = a[10];
  p.value_loss = a[11];
  p.entropy = a[12];
  p.approx_kl = a[13];
  p.clip_fraction = a[14];
  p.grad_norm = a[15];
  p.action_std = a[16];
  p.rollout_s = a[17];
  p.update_s = a[18];
  p.learner_samples_per_s = a[19];
  return p;
}

// Running mean/std statistics as a checkpoint section.
std::string EncodeRms(const RunningMeanStd& r) {
  policy::ByteWriter w;
  w.Vec(r.mean);
  w.Vec(r.var);
  w.F64(r.count);
  return w.bytes();
}

RunningMeanStd DecodeRms(std::string_view bytes, const std::string& what) {
  policy::ByteReader rr(bytes, what);
  RunningMeanStd r;
  r.mean = rr.Vec<double>();
  r.var = rr.Vec<double>();
  r.count = rr.F64();
  return r;
}

}  // namespace

struct PpoTrainer::Impl {
  PpoConfig cfg;
  TrainOptions opt;
  VecEnv* env;
  int E, D, A, n_steps, N;
  DenseNet<float> pi_net, v_net;
  // All trainable parameters: [policy net | log_std | value net]; Adam and the grad-norm clip
  // act on this one vector.
  // Aligned to Eigen's vector width: the networks' Eigen maps over these peel a number of
  // leading elements that depends on the address, and so does the summation order. A plain
  // std::vector made two identical runs in one process differ in the last bits.
  std::vector<float, Eigen::aligned_allocator<float>> theta, grad;
  std::size_t off_logstd, off_v;
  Adam adam;
  RunningMeanStd rms;
  // Discounted-return statistics for reward normalization, and each env's running return.
  RunningMeanStd ret_rms;
  std::vector<double> disc_return;
  std::mt19937_64 rng;

  // Rollout buffer (sample index = t * E + env).
  MatF obs_buf, act_buf;
  VecF logp_buf, val_buf, rew_buf, adv_buf, ret_buf;
  std::vector<std::uint8_t> done_buf;
  MatF obs_step, obs_term;
  std::vector<float> act_clip;
  std::vector<float> norm_mean, norm_inv_std;
  DenseNet<float>::Workspace ws_pi_roll, ws_v_roll, ws_pi, ws_v;
  PpoMinibatch<float> mb;
  std::vector<int> perm;

  // Episode accounting (not checkpointed: envs restart on resume).
  std::vector<double> ep_return;
  std::vector<int> ep_len;

  long long steps = 0, updates = 0;
  double elapsed_before = 0;  // from earlier sessions (resume)
  bool env_started = false;
  std::vector<TrainProgress> history;

  Impl(const PpoConfig& c, VecEnv* e, const TrainOptions& o) : cfg(c), opt(o), env(e), rng(o.seed) {
    if (!env) throw std::invalid_argument("PpoTrainer: env is null");
    E = env->num_envs();
    D = env->obs_dim();
    A = env->act_dim();
    if (E <= 0 || D <= 0 || A <= 0) throw std::invalid_argument("PpoTrainer: empty env");
    if (E != cfg.num_envs)
      throw std::invalid_argument("PpoTrainer: config num_envs " + std::to_string(cfg.num_envs) +
                                  " but the env has " + std::to_string(E));
    opt.threads = std::clamp(opt.threads, 1, 2);
    n_steps = std::max(1, cfg.buffer_size / E);
    N = n_steps * E;
    if (cfg.minibatch_size > N)
      throw std::invalid_argument("PpoTrainer: minibatch_size " +
                                  std::to_string(cfg.minibatch_size) + " exceeds the rollout of " +
                                  std::to_string(N) + " samples");
    pi_net = DenseNet<float>(NetSizes(D, cfg, A));
    v_net = DenseNet<float>(NetSizes(D, cfg, 1));
    off_logstd = pi_net.num_params();
    off_v = off_logstd + std::size_t(A);
    theta.assign(off_v + v_net.num_params(), 0.0f);
    grad.assign(theta.size(), 0.0f);
    // SB3-style gains: small policy output (near-zero initial mean), unit value output.
    pi_net.Init(theta.data(), &rng, 0.01f);
    v_net.Init(theta.data() + off_v, &rng, 1.0f);
    for (int j = 0; j < A; ++j) theta[off_logstd + std::size_t(j)] = float(cfg.log_std_init);
    adam.lr = cfg.learning_rate;
    adam.beta1 = cfg.adam_beta1;
    adam.beta2 = cfg.adam_beta2;
    adam.eps = cfg.adam_eps;
    adam.Resize(theta.size());
    rms.Resize(D);
    ret_rms.Resize(1);
    disc_return.assign(std::size_t(E), 0.0);

    obs_buf.resize(D, N);
    act_buf.resize(A, N);
    logp_buf.resize(N);
    val_buf.resize(N);
    rew_buf.resize(N);
    adv_buf.resize(N);
    ret_buf.resize(N);
    done_buf.assign(std::size_t(N), 0);
    obs_step.resize(D, E);
    act_clip.resize(std::size_t(E) * A);
    norm_mean.resize(std::size_t(D));
    norm_inv_std.resize(std::size_t(D));
    perm.resize(std::size_t(N));
    ep_return.assign(std::size_t(E), 0.0);
    ep_len.assign(std::size_t(E), 0);
  }

  void RefreshNormalization() {
    for (int i = 0; i < D; ++i) {
      const double m = cfg.normalize_observations ? rms.mean[std::size_t(i)] : 0.0;
      const double v = cfg.normalize_observations ? rms.var[std::size_t(i)] : 1.0;
      norm_mean[std::size_t(i)] = float(m);
      // Same float arithmetic as policy::Mlp, so the exported policy matches exactly.
      norm_inv_std[std::size_t(i)] = 1.0f / std::sqrt(float(v) + float(cfg.obs_norm_eps));
    }
  }
  // rows of `raw` (row-major, n × D) → columns of `out` (D × n).
  void Normalize(const float* raw, int n, float* out) const {
    const float c = float(cfg.obs_clip);
    for (int e = 0; e < n; ++e)
      for (int i = 0; i < D; ++i) {
        const std::size_t k = std::size_t(e) * D + i;
        out[k] =
            std::clamp((raw[k] - norm_mean[std::size_t(i)]) * norm_inv_std[std::size_t(i)], -c, c);
      }
  }

  struct RolloutStats {
    double ret_sum = 0, len_sum = 0;
    long long episodes = 0, successes = 0;
  };

  RolloutStats Collect() {
    RolloutStats rs;
    if (!env_started) {
      env->Reset(opt.seed + std::uint64_t(updates) * 1000003ull);
      std::fill(ep_return.begin(), ep_return.end(), 0.0);
      std::fill(ep_len.begin(), ep_len.end(), 0);
      std::fill(disc_return.begin(), disc_return.end(), 0.0);
      env_started = true;
    }
    const float* log_std = theta.data() + off_logstd;
    std::vector<float> stdv(static_cast<std::size_t>(A));
    for (int j = 0; j < A; ++j) stdv[std::size_t(j)] = std::exp(log_std[j]);
    std::vector<int> trunc_ids;
    for (int t = 0; t < n_steps; ++t) {
      const float* raw = env->observations();
      if (cfg.normalize_observations) rms.Update(raw, E, D);
      RefreshNormalization();
      const int base = t * E;
      Normalize(raw, E, obs_buf.col(base).data());
      auto obs_blk = obs_buf.middleCols(base, E);
      pi_net.Forward(theta.data(), obs_blk, &ws_pi_roll);
      v_net.Forward(theta.data() + off_v, obs_blk, &ws_v_roll);
      const MatF& mu = ws_pi_roll.act.back();
      for (int e = 0; e < E; ++e) {
        float* a = act_buf.col(base + e).data();
        for (int j = 0; j < A; ++j) {
          a[j] = mu(j, e) + stdv[std::size_t(j)] * float(StdNormal(&rng));
          act_clip[std::size_t(e) * A + j] = std::clamp(a[j], -1.0f, 1.0f);
        }
        logp_buf[base + e] = GaussianLogProb(a, mu.col(e).data(), log_std, A);
        val_buf[base + e] = ws_v_roll.act.back()(0, e);
      }
      env->Step(act_clip.data());
      const float* r = env->rewards();
      const std::uint8_t* d = env->dones();
      const std::uint8_t* tr = env->truncated();
      const std::uint8_t* su = env->successes();
      trunc_ids.clear();
      float rew_scale = 1.0f;
      if (cfg.normalize_rewards) {
        std::vector<float> dr(static_cast<std::size_t>(E));
        for (int e = 0; e < E; ++e) {
          disc_return[std::size_t(e)] = disc_return[std::size_t(e)] * cfg.gamma + r[e];
          dr[std::size_t(e)] = float(disc_return[std::size_t(e)]);
        }
        ret_rms.Update(dr.data(), E, 1);
        rew_scale = float(1.0 / std::sqrt(ret_rms.var[0] + 1e-8));
        for (int e = 0; e < E; ++e)
          if (d[e]) disc_return[std::size_t(e)] = 0.0;
      }
      for (int e = 0; e < E; ++e) {
        rew_buf[base + e] = r[e] * rew_scale;
        done_buf[std::size_t(base + e)] = d[e] ? 1 : 0;
        ep_return[std::size_t(e)] += r[e];
        ep_len[std::size_t(e)] += 1;
        if (d[e]) {
          if (tr[e]) trunc_ids.push_back(e);
          rs.ret_sum += ep_return[std::size_t(e)];
          rs.len_sum += ep_len[std::size_t(e)];
          rs.episodes += 1;
          rs.successes += su[e] ? 1 : 0;
          ep_return[std::size_t(e)] = 0;
          ep_len[std::size_t(e)] = 0;
        }
      }
      // Truncated episodes did not end in the MDP: bootstrap from the final observation.
      if (!trunc_ids.empty()) {
        const int k = int(trunc_ids.size());
        const float* term = env->terminal_observations();
        obs_term.resize(D, k);
        for (int q = 0; q < k; ++q)
          Normalize(term + std::size_t(trunc_ids[std::size_t(q)]) * D, 1, obs_term.col(q).data());
        v_net.Forward(theta.data() + off_v, obs_term, &ws_v_roll);
        for (int q = 0; q < k; ++q)
          rew_buf[base + trunc_ids[std::size_t(q)]] +=
              float(cfg.gamma) * ws_v_roll.act.back()(0, q);
      }
    }
    // Values of the observations after the last step, for GAE.
    Normalize(env->observations(), E, obs_step.data());
    v_net.Forward(theta.data() + off_v, obs_step, &ws_v_roll);
    VecF last_v = ws_v_roll.act.back().row(0).transpose();
    std::vector<float> gae(std::size_t(E), 0.0f);
    const float g = float(cfg.gamma), lam = float(cfg.gae_lambda);
    for (int t = n_steps - 1; t >= 0; --t)
      for (int e = 0; e < E; ++e) {
        const int i = t * E + e;
        const float next_v = (t == n_steps - 1) ? last_v[e] : val_buf[i + E];
        const float nonterm = done_buf[std::size_t(i)] ? 0.0f : 1.0f;
        const float delta = rew_buf[i] + g * next_v * nonterm - val_buf[i];
        gae[std::size_t(e)] = delta + g * lam * nonterm * gae[std::size_t(e)];
        adv_buf[i] = gae[std::size_t(e)];
        ret_buf[i] = adv_buf[i] + val_buf[i];
      }
    steps += N;
    return rs;
  }

  struct LearnStats {
    double pl = 0, vl = 0, ent = 0, kl = 0, clip = 0, gn = 0;
    int n = 0;
  };

  void Gather(int start, int count) {
    mb.obs.resize(D, count);
    mb.actions.resize(A, count);
    mb.old_logp.resize(count);
    mb.adv.resize(count);
    mb.returns.resize(count);
    for (int k = 0; k < count; ++k) {
      const int i = perm[std::size_t(start + k)];
      mb.obs.col(k) = obs_buf.col(i);
      mb.actions.col(k) = act_buf.col(i);
      mb.old_logp[k] = logp_buf[i];
      mb.adv[k] = adv_buf[i];
      mb.returns[k] = ret_buf[i];
    }
    if (cfg.normalize_advantage && count > 1) {
      const double m = mb.adv.cast<double>().mean();
      const double var = (mb.adv.cast<double>().array() - m).square().sum() / (count - 1);
      mb.adv = ((mb.adv.array() - float(m)) / float(std::sqrt(var) + 1e-8)).matrix();
    }
  }

  // One gradient step on the gathered minibatch.
  void Step(LearnStats* ls) {
    PolicyLossStats<float> ps;
    float vl = 0;
    auto policy_part = [&] {
      ps = PolicyLossAndGrad(pi_net, theta.data(), theta.data() + off_logstd, mb,
                             float(cfg.clip_range), float(cfg.ent_coef), &ws_pi, grad.data(),
                             grad.data() + off_logstd);
    };
    auto value_part = [&] {
      vl = ValueLossAndGrad(v_net, theta.data() + off_v, mb, float(cfg.vf_coef), &ws_v,
                            grad.data() + off_v);
    };
    // The two networks are independent until the clip: same arithmetic on 1 or 2 threads.
    if (opt.threads >= 2) {
      std::thread worker(value_part);
      policy_part();
      worker.join();
    } else {
      policy_part();
      value_part();
    }
    ls->gn += ClipGradNorm(grad.data(), grad.size(), cfg.max_grad_norm);
    adam.Step(theta.data(), grad.data(), theta.size());
    CapLogStd();
    ls->pl += ps.surrogate;
    ls->vl += vl;
    ls->ent += ps.entropy;
    ls->kl += ps.approx_kl;
    ls->clip += ps.clip_fraction;
    ls->n += 1;
  }

  // Holds the log std at or below the schedule's bound for the steps collected so far.
  void CapLogStd() {
    if (!(cfg.log_std_final < cfg.log_std_init)) return;
    const double f = std::clamp(double(steps) / double(cfg.total_steps), 0.0, 1.0);
    const float cap = float(cfg.log_std_init + f * (cfg.log_std_final - cfg.log_std_init));
    for (int j = 0; j < A; ++j) {
      float& ls = theta[off_logstd + std::size_t(j)];
      ls = std::min(ls, cap);
    }
  }

  LearnStats Learn() {
    LearnStats ls;
    for (int i = 0; i < N; ++i) perm[std::size_t(i)] = i;
    const int M = cfg.minibatch_size;
    for (int epoch = 0; epoch < cfg.epochs; ++epoch) {
      // Fisher-Yates with the engine directly (std::shuffle is implementation-defined).
      for (int i = N - 1; i > 0; --i) std::swap(perm[std::size_t(i)], perm[rng() % (i + 1)]);
      for (int start = 0; start < N; start += M) {
        const int count = std::min(M, N - start);
        if (count < 2) continue;
        Gather(start, count);
        Step(&ls);
      }
    }
    return ls;
  }

  policy::Checkpoint Export() const {
    policy::Checkpoint c;
    c.contract = {opt.contract_name, D, A};
    c.layer_sizes = pi_net.sizes();
    c.params.assign(theta.begin(), theta.begin() + std::ptrdiff_t(off_logstd));
    c.log_std.assign(theta.begin() + std::ptrdiff_t(off_logstd),
                     theta.begin() + std::ptrdiff_t(off_v));
    c.normalization.eps = float(cfg.obs_norm_eps);
    c.normalization.clip = float(cfg.obs_clip);
    for (int i = 0; i < D; ++i) {
      c.normalization.mean.push_back(cfg.normalize_observations ? float(rms.mean[std::size_t(i)])
                                                                : 0.0f);
      c.normalization.var.push_back(cfg.normalize_observations ? float(rms.var[std::size_t(i)])
                                                               : 1.0f);
    }
    return c;
  }
};

PpoTrainer::PpoTrainer(const PpoConfig& config, VecEnv* env, const TrainOptions& options)
    : impl_(std::make_unique<Impl>(config, env, options)) {}
PpoTrainer::~PpoTrainer() = default;

void PpoTrainer::Act(const float* obs, int n, float* actions) {
  Impl& m = *impl_;
  m.RefreshNormalization();
  MatF x(m.D, n);
  m.Normalize(obs, n, x.data());
  DenseNet<float>::Workspace ws;
  m.pi_net.Forward(m.theta.data(), x, &ws);
  for (int e = 0; e < n; ++e)
    for (int j = 0; j < m.A; ++j)
      actions[std::size_t(e) * m.A + j] = std::clamp(ws.act.back()(j, e), -1.0f, 1.0f);
}

std::uint64_t PpoTrainer::seed() const { return impl_->opt.seed; }
long long PpoTrainer::steps() const { return impl_->steps; }
int PpoTrainer::rollout_steps_per_env() const { return impl_->n_steps; }
const std::vector<TrainProgress>& PpoTrainer::history() const { return impl_->history; }
const PpoConfig& PpoTrainer::config() const { return impl_->cfg; }

TrainProgress PpoTrainer::Update() {
  Impl& m = *impl_;
  const auto t0 = Clock::now();
  Impl::RolloutStats rs = m.Collect();
  const auto t1 = Clock::now();
  Impl::LearnStats ls = m.Learn();
  const auto t2 = Clock::now();
  m.updates += 1;
  // Every checkpoint interval is an episode boundary for all envs: they restart from a seed
  // derived from the update count, as a resumed run does after loading that checkpoint. So a
  // run killed and resumed ends bit-identical to one never interrupted (no env, MuJoCo or
  // filter state needs saving), whether or not checkpoints are written.
  if (m.opt.checkpoint_every > 0 && m.updates % m.opt.checkpoint_every == 0) m.env_started = false;

  TrainProgress p;
  p.steps = m.steps;
  p.total_steps = m.cfg.total_steps;
  p.update = m.updates;
  p.rollout_s = Seconds(t0, t1);
  p.update_s = Seconds(t1, t2);
  const double prev_elapsed = m.history.empty() ? m.elapsed_before : m.history.back().elapsed_s;
  p.elapsed_s = prev_elapsed + p.rollout_s + p.update_s;
  p.steps_per_s = double(m.N) / std::max(1e-9, p.rollout_s + p.update_s);
  // Smooth the rate over the session's updates for a steadier ETA.
  if (!m.history.empty() && m.history.back().steps_per_s > 0)
    p.steps_per_s = 0.8 * m.history.back().steps_per_s + 0.2 * p.steps_per_s;
  p.eta_s = double(std::max(0LL, p.total_steps - p.steps)) / std::max(1e-9, p.steps_per_s);
  p.episodes = rs.episodes;
  p.mean_return = rs.episodes ? rs.ret_sum / double(rs.episodes) : kNaN;
  p.success_rate = rs.episodes ? double(rs.successes) / double(rs.episodes) : kNaN;
  p.mean_episode_length = rs.episodes ? rs.len_sum / double(rs.episodes) : kNaN;
  const double n = std::max(1, ls.n);
  p.policy_loss = ls.pl / n;
  p.value_loss = ls.vl / n;
  p.entropy = ls.ent / n;
  p.approx_kl = ls.kl / n;
  p.clip_fraction = ls.clip / n;
  p.grad_norm = ls.gn / n;
  double sd = 0;
  for (int j = 0; j < m.A; ++j) sd += std::exp(m.theta[m.off_logstd + std::size_t(j)]);
  p.action_std = sd / m.A;
  const long long samples = (long long)m.cfg.epochs *
                            ((long long)(m.N / m.cfg.minibatch_size) * m.cfg.minibatch_size +
                             (m.N % m.cfg.minibatch_size >= 2 ? m.N % m.cfg.minibatch_size : 0));
  p.learner_samples_per_s = double(samples) / std::max(1e-9, p.update_s);
  m.history.push_back(p);
  return p;
}

void PpoTrainer::Train() {
  Impl& m = *impl_;
  const std::string& dir = m.opt.out_dir;
  auto path = [&](const char* f) { return (std::filesystem::path(dir) / f).string(); };
  if (!dir.empty()) {
    std::filesystem::create_directories(dir);
    core::SaveConfig(m.cfg, path("config.yaml"));
  }
  while (m.steps < m.cfg.total_steps) {
    TrainProgress p = Update();
    const bool last = m.steps >= m.cfg.total_steps;
    if (!dir.empty()) {
      WriteProgressCsv(path("progress.csv"), m.history);
      if (last || (m.opt.plot_every > 0 && m.updates % m.opt.plot_every == 0))
        WriteLearningCurvePng(path("learning_curve.png"), m.history);
      if (last || (m.opt.checkpoint_every > 0 && m.updates % m.opt.checkpoint_every == 0))
        SaveCheckpoint(path("checkpoint.bin"));
      if (last) ExportPolicy(path("policy.bin"));
    }
    if (m.opt.on_progress) m.opt.on_progress(p);
  }
}

policy::Checkpoint PpoTrainer::ExportPolicyCheckpoint() const { return impl_->Export(); }

void PpoTrainer::ExportPolicy(const std::string& path) const {
  policy::SaveCheckpoint(path, impl_->Export());
}

void PpoTrainer::SaveCheckpoint(const std::string& path) const {
  const Impl& m = *impl_;
  policy::Checkpoint c = m.Export();
  {
    policy::ByteWriter w;
    w.Vec(m.v_net.sizes());
    w.Vec(std::vector<float>(m.theta.begin() + std::ptrdiff_t(m.off_v), m.theta.end()));
    c.sections["ppo.value_net"] = w.bytes();
  }
  {
    policy::ByteWriter w;
    w.U64(m.adam.t);
    w.Vec(m.adam.m);
    w.Vec(m.adam.v);
    c.sections["ppo.adam"] = w.bytes();
  }
  {
    policy::ByteWriter w;
    w.U64(std::uint64_t(m.steps));
    w.U64(std::uint64_t(m.updates));
    w.F64(m.history.empty() ? m.elapsed_before : m.history.back().elapsed_s);
    c.sections["ppo.counters"] = w.bytes();
  }
  {
    std::ostringstream s;
    s << m.rng;
    c.sections["ppo.rng"] = s.str();
  }
  {
    policy::ByteWriter w;
    w.U64(m.opt.seed);  // the envs' restart seeds derive from it
    c.sections["ppo.seed"] = w.bytes();
  }
  c.sections["ppo.obs_rms"] = EncodeRms(m.rms);
  c.sections["ppo.ret_rms"] = EncodeRms(m.ret_rms);
  {
    policy::ByteWriter w;
    w.U64(m.history.size());
    w.U32(kProgressFields);
    double row[kProgressFields];
    for (const auto& p : m.history) {
      ProgressToArray(p, row);
      w.Raw(row, sizeof row);
    }
    c.sections["ppo.history"] = w.bytes();
  }
  c.sections["ppo.config"] = core::ConfigToYaml(m.cfg);
  policy::SaveCheckpoint(path, c);
}

void PpoTrainer::LoadCheckpoint(const std::string& path) {
  Impl& m = *impl_;
  policy::Checkpoint c = policy::ReadCheckpoint(path);
  auto fail = [&](const std::string& what) {
    throw policy::CheckpointError(path + ": cannot resume: " + what);
  };
  auto section = [&](const char* name) -> const std::string& {
    auto it = c.sections.find(name);
    if (it == c.sections.end())
      fail(std::string("missing section '") + name +
           "' (a policy export, not a training checkpoint?)");
    return it->second;
  };
  if (c.contract.name != m.opt.contract_name || c.contract.obs_dim != m.D ||
      c.contract.act_dim != m.A)
    fail("observation contract '" + c.contract.name + "' (" + std::to_string(c.contract.obs_dim) +
         "→" + std::to_string(c.contract.act_dim) + ") does not match this trainer's '" +
         m.opt.contract_name + "' (" + std::to_string(m.D) + "→" + std::to_string(m.A) + ")");
  if (c.layer_sizes != m.pi_net.sizes()) fail("policy layer sizes differ from the config");
  policy::ByteReader vr(section("ppo.value_net"), path + ", section ppo.value_net");
  if (vr.Vec<int>() != m.v_net.sizes()) fail("value layer sizes differ from the config");
  std::vector<float> vparams = vr.Vec<float>();
  if (vparams.size() != m.v_net.num_params()) fail("value parameter count");
  policy::ByteReader ar(section("ppo.adam"), path + ", section ppo.adam");
  const std::uint64_t t = ar.U64();
  std::vector<float> am = ar.Vec<float>(), av = ar.Vec<float>();
  if (am.size() != m.theta.size() || av.size() != m.theta.size()) fail("Adam moment sizes");
  policy::ByteReader cr(section("ppo.counters"), path + ", section ppo.counters");
  const long long steps = (long long)cr.U64(), updates = (long long)cr.U64();
  const double elapsed = cr.F64();
  std::mt19937_64 rng;
  {
    std::istringstream s(section("ppo.rng"));
    s >> rng;
    if (!s) fail("unreadable RNG state");
  }
  std::uint64_t seed = m.opt.seed;  // checkpoints before the seed was saved: the caller's
  if (c.sections.count("ppo.seed")) {
    policy::ByteReader sr(c.sections.at("ppo.seed"), path + ", section ppo.seed");
    seed = sr.U64();
  }
  RunningMeanStd obs_rms = DecodeRms(section("ppo.obs_rms"), path + ", section ppo.obs_rms");
  if (obs_rms.mean.size() != std::size_t(m.D) || obs_rms.var.size() != std::size_t(m.D))
    fail("normalizer sizes");
  // Reward normalization came later: checkpoints without it keep the fresh statistics.
  RunningMeanStd ret_rms = m.ret_rms;
  if (c.sections.count("ppo.ret_rms")) {
    ret_rms = DecodeRms(c.sections.at("ppo.ret_rms"), path + ", section ppo.ret_rms");
    if (ret_rms.mean.size() != 1 || ret_rms.var.size() != 1) fail("return normalizer sizes");
  }
  policy::ByteReader hr(section("ppo.history"), path + ", section ppo.history");
  const std::uint64_t rows = hr.U64();
  if (hr.U32() != std::uint32_t(kProgressFields)) fail("history layout");
  std::vector<TrainProgress> hist;
  double row[kProgressFields];
  for (std::uint64_t i = 0; i < rows; ++i) {
    hr.Raw(row, sizeof row);
    hist.push_back(ProgressFromArray(row));
  }

  // All read and checked: commit.
  std::copy(c.params.begin(), c.params.end(), m.theta.begin());
  std::copy(c.log_std.begin(), c.log_std.end(), m.theta.begin() + std::ptrdiff_t(m.off_logstd));
  std::copy(vparams.begin(), vparams.end(), m.theta.begin() + std::ptrdiff_t(m.off_v));
  m.adam.t = t;
  m.adam.m = std::move(am);
  m.adam.v = std::move(av);
  m.steps = steps;
  m.updates = updates;
  m.elapsed_before = elapsed;
  m.rng = rng;
  m.opt.seed = seed;
  m.rms = std::move(obs_rms);
  m.ret_rms = std::move(ret_rms);
  m.history = std::move(hist);
  m.env_started = false;  // envs restart from a fresh seed derived from the update count
}

double PpoTrainer::BenchmarkLearner(int minibatches) {
  Impl& m = *impl_;
  const auto saved = m.theta;
  const Adam saved_adam = m.adam;
  std::mt19937_64 rng(12345);
  const int B = m.cfg.minibatch_size;
  for (int i = 0; i < m.N; ++i) m.perm[std::size_t(i)] = i;
  for (int i = 0; i < B; ++i) {
    for (int k = 0; k < m.D; ++k) m.obs_buf(k, i) = float(StdNormal(&rng));
    for (int j = 0; j < m.A; ++j) m.act_buf(j, i) = float(0.5 * StdNormal(&rng));
    m.logp_buf[i] = -3.0f;
    m.adv_buf[i] = float(StdNormal(&rng));
    m.ret_buf[i] = float(StdNormal(&rng));
  }
  Impl::LearnStats ls;
  m.Gather(0, B);
  m.Step(&ls);  // warm-up (allocations)
  const auto t0 = Clock::now();
  for (int k = 0; k < minibatches; ++k) {
    m.Gather(0, B);
    m.Step(&ls);
  }
  const double s = Seconds(t0, Clock::now());
  m.theta = saved;
  m.adam = saved_adam;
  return double(minibatches) * B / std::max(1e-9, s);
}

}  // namespace autodig::training

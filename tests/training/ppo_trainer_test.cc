// Tests training/ppo_trainer.h end to end on a toy point-mass VecEnv: learning, thread-count
// independence, resume checkpoints, exported policies, config loading and progress outputs.
#include "autodig/training/ppo_trainer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/training/ppo_math.h"
#include "autodig/training/progress.h"
#include "point_mass_env.h"

namespace autodig::training {
namespace {

using testing::PointMassEnv;

// Small and fast: 8 envs × 128 steps per rollout, 64-unit nets, a larger lr than the paper's.
PpoConfig ToyConfig() {
  PpoConfig c;
  c.num_envs = 8;
  c.buffer_size = 1024;
  c.minibatch_size = 256;
  c.hidden_units = 64;
  c.learning_rate = 1e-3;
  c.total_steps = 60 * 1024;
  return c;
}

class TempDir {
 public:
  TempDir() {
    static int n = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("autodig_ppo_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string operator/(const std::string& f) const { return (path_ / f).string(); }
  std::string str() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

// Success rate of a deterministic (exported) policy on fresh episodes.
double EvaluatePolicy(const policy::Mlp& mlp, std::uint64_t seed, int episodes) {
  PointMassEnv env(8);
  env.Reset(seed);
  int done = 0, succ = 0;
  std::vector<float> act(8 * 2);
  while (done < episodes) {
    for (int e = 0; e < 8; ++e) mlp.Forward(env.observations() + e * 4, act.data() + e * 2);
    env.Step(act.data());
    for (int e = 0; e < 8; ++e)
      if (env.dones()[e]) {
        ++done;
        succ += env.successes()[e];
      }
  }
  return double(succ) / done;
}

TEST(PpoTrainerTest, LearnsToReachGoals) {
  TempDir dir;
  PpoConfig cfg = ToyConfig();
  PointMassEnv env(cfg.num_envs);
  TrainOptions opt;
  opt.seed = 1;
  opt.out_dir = dir.str();
  PpoTrainer trainer(cfg, &env, opt);
  EXPECT_EQ(trainer.rollout_steps_per_env(), 128);
  trainer.Train();
  const auto& h = trainer.history();
  ASSERT_EQ(h.size(), 60u);
  EXPECT_EQ(trainer.steps(), 60 * 1024);
  auto mean_success = [&](std::size_t a, std::size_t b) {
    double s = 0;
    int n = 0;
    for (std::size_t i = a; i < b; ++i)
      if (std::isfinite(h[i].success_rate)) s += h[i].success_rate, ++n;
    return n ? s / n : 0.0;
  };
  const double early = mean_success(0, 3), late = mean_success(h.size() - 5, h.size());
  std::printf("success early %.3f late %.3f, return early %.2f late %.2f, learner %.0f samples/s\n",
              early, late, h[0].mean_return, h.back().mean_return, h.back().learner_samples_per_s);
  EXPECT_LT(early, 0.4);
  EXPECT_GT(late, 0.85);
  EXPECT_GT(h.back().mean_return, h[0].mean_return);

  // Outputs: effective config, CSV, curve, resume checkpoint, exported policy.
  for (const char* f :
       {"config.yaml", "progress.csv", "learning_curve.png", "checkpoint.bin", "policy.bin"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  EXPECT_EQ(core::LoadConfig<PpoConfig>(dir / "config.yaml").hidden_units, 64);
  cv::Mat png = cv::imread(dir / "learning_curve.png");
  EXPECT_EQ(png.cols, 900);
  EXPECT_EQ(png.rows, 640);

  // The exported deterministic policy works on held-out episodes.
  policy::Mlp mlp = policy::LoadPolicy(dir / "policy.bin", {"tracker_obs.v2", 4, 2});
  const double eval = EvaluatePolicy(mlp, 777, 200);
  std::printf("exported policy success on held-out episodes: %.3f\n", eval);
  EXPECT_GT(eval, 0.9);
}

// A 38-D, 4-action stand-in for the tracker env: the paper-sized nets end to end.
class Wide : public VecEnv {
 public:
  static constexpr int kN = 16;
  Wide() : obs_(kN * 38), rew_(kN), flags_(kN), k_(0) {}
  int num_envs() const override { return kN; }
  int obs_dim() const override { return 38; }
  int act_dim() const override { return 4; }
  void Reset(std::uint64_t seed) override {
    rng_.seed(seed);
    Fill();
  }
  const float* observations() const override { return obs_.data(); }
  void Step(const float* a) override {
    for (int e = 0; e < kN; ++e)
      rew_[std::size_t(e)] = -std::abs(a[e * 4] - obs_[std::size_t(e) * 38]);
    ++k_;
    std::fill(flags_.begin(), flags_.end(), std::uint8_t(k_ % 128 == 0));
    Fill();
  }
  const float* rewards() const override { return rew_.data(); }
  const std::uint8_t* dones() const override { return flags_.data(); }
  const std::uint8_t* truncated() const override { return flags_.data(); }
  const std::uint8_t* successes() const override { return flags_.data(); }
  const float* terminal_observations() const override { return obs_.data(); }

 private:
  void Fill() {
    // Offsets and scales per element so that the normalizer has something to do.
    for (std::size_t i = 0; i < obs_.size(); ++i)
      obs_[i] = float((i % 38) * 0.5 + (1 + i % 38) * 0.3 * StdNormalF());
  }
  double StdNormalF() { return std::normal_distribution<double>()(rng_); }
  std::vector<float> obs_, rew_;
  std::vector<std::uint8_t> flags_;
  long long k_;
  std::mt19937_64 rng_;
};

TEST(PpoTrainerTest, PaperSizedExportMatchesTrainer) {
  TempDir dir;
  PpoConfig cfg;  // paper defaults: 38-256-256-4, buffer 10240, minibatch 1024
  Wide env;
  PpoTrainer t(cfg, &env, TrainOptions{});
  EXPECT_EQ(t.rollout_steps_per_env(), 640);
  TrainProgress p = t.Update();
  EXPECT_EQ(p.steps, 10240);
  EXPECT_GT(p.approx_kl, 0.0);
  std::printf("paper-sized update: rollout %.3f s, learn %.3f s (%.0f samples/s)\n", p.rollout_s,
              p.update_s, p.learner_samples_per_s);
  t.ExportPolicy(dir / "policy.bin");
  policy::Mlp mlp = policy::LoadPolicy(dir / "policy.bin", {"tracker_obs.v2", 38, 4});
  EXPECT_EQ(mlp.layer_sizes(), (std::vector<int>{38, 256, 256, 4}));
  std::vector<float> batch(env.observations(), env.observations() + 16 * 38), a_t(16 * 4);
  t.Act(batch.data(), 16, a_t.data());
  double worst = 0;
  for (int e = 0; e < 16; ++e) {
    float a[4];
    mlp.Forward(batch.data() + e * 38, a);
    for (int j = 0; j < 4; ++j)
      worst = std::max(worst, double(std::abs(a[j] - a_t[std::size_t(e * 4 + j)])));
  }
  // Same normalization arithmetic; only GEMM vs GEMV summation order differs (~1e-7).
  EXPECT_LT(worst, 1e-5);
}

// One env replaying a fixed five-step script: observation x_t before step t, reward r_t, and
// at t = 1 a termination, at t = 3 a truncation (final observation 4.0), each followed by a
// new episode. The actions do not matter.
class ScriptedEnv : public VecEnv {
 public:
  static constexpr int kSteps = 5;
  int num_envs() const override { return 1; }
  int obs_dim() const override { return 1; }
  int act_dim() const override { return 1; }
  void Reset(std::uint64_t) override {
    t_ = 0;
    obs_ = kObs[0];
  }
  const float* observations() const override { return &obs_; }
  void Step(const float*) override {
    rew_ = kRew[t_];
    done_ = t_ == 1 || t_ == 3;
    trunc_ = t_ == 3;
    term_obs_ = t_ == 1 ? 5.0f : t_ == 3 ? 4.0f : 0.0f;
    ++t_;
    obs_ = kObs[t_];
  }
  const float* rewards() const override { return &rew_; }
  const std::uint8_t* dones() const override { return &done_; }
  const std::uint8_t* truncated() const override { return &trunc_; }
  const std::uint8_t* successes() const override { return &done_; }
  const float* terminal_observations() const override { return &term_obs_; }

 private:
  // kObs[5] is the observation after the last step (the rollout's bootstrap).
  static constexpr float kObs[kSteps + 1] = {1.0f, 2.0f, 0.5f, 1.5f, 3.0f, 2.0f};
  static constexpr float kRew[kSteps] = {1.0f, 3.0f, -1.0f, 0.5f, 1.0f};
  int t_ = 0;
  float obs_ = 0, rew_ = 0, term_obs_ = 0;
  std::uint8_t done_ = 0, trunc_ = 0;
};

// GAE and the value targets against a rollout computed by hand. The value net is made linear
// (no hidden layers) and set to V(x) = x through a resume checkpoint; with a zero learning rate
// nothing moves during the epoch, so the update's losses are functions of the rollout's
// advantages A and returns R alone: surrogate = -mean(A) (ratio 1, no advantage normalization)
// and value loss = mean((V - R)^2).
TEST(PpoTrainerTest, GaeAndReturnsMatchAHandComputedRollout) {
  TempDir dir;
  PpoConfig cfg;
  cfg.num_envs = 1;
  cfg.buffer_size = ScriptedEnv::kSteps;
  cfg.minibatch_size = ScriptedEnv::kSteps;
  cfg.epochs = 1;
  cfg.learning_rate = 0.0;
  cfg.gamma = 0.9;
  cfg.gae_lambda = 0.5;
  cfg.hidden_layers = 0;
  cfg.ent_coef = 0.0;
  cfg.normalize_advantage = false;
  cfg.normalize_observations = false;
  cfg.normalize_rewards = false;
  cfg.obs_norm_eps = 0.0;  // unit normalizer: the nets see the raw observations
  ScriptedEnv env;
  PpoTrainer t(cfg, &env, TrainOptions{});
  t.SaveCheckpoint(dir / "init.bin");
  policy::Checkpoint c = policy::ReadCheckpoint(dir / "init.bin");
  policy::ByteWriter w;
  w.Vec(std::vector<int>{1, 1});
  w.Vec(std::vector<float>{1.0f, 0.0f});  // W = 1, b = 0: V(x) = x
  c.sections["ppo.value_net"] = w.bytes();
  policy::SaveCheckpoint(dir / "v.bin", c);
  t.LoadCheckpoint(dir / "v.bin");
  const TrainProgress p = t.Update();

  // By hand, gamma 0.9, lambda 0.5 (gamma * lambda = 0.45), V_t = x_t = 1, 2, 0.5, 1.5, 3 and
  // V(after the last step) = 2; delta_t = r_t + 0.9 * V_next * (not done) - V_t, plus the
  // truncation's bootstrap 0.9 * V(final obs 4) added to its reward:
  //   t=4 running:    delta = 1 + 0.9 * 2 - 3          = -0.2;  A = -0.2
  //   t=3 truncated:  delta = 0.5 + 0.9 * 4 - 1.5      =  2.6;  A =  2.6
  //   t=2:            delta = -1 + 0.9 * 1.5 - 0.5     = -0.15; A = -0.15 + 0.45 * 2.6 = 1.02
  //   t=1 terminated: delta = 3 - 2                    =  1.0;  A =  1.0
  //   t=0:            delta = 1 + 0.9 * 2 - 1          =  1.8;  A =  1.8 + 0.45 * 1.0 = 2.25
  // R = A + V = 3.25, 3.0, 1.52, 4.1, 2.8; V - R = -A.
  const double adv[5] = {2.25, 1.0, 1.02, 2.6, -0.2};
  double sum = 0, sq = 0;
  for (double a : adv) {
    sum += a;
    sq += a * a;
  }
  EXPECT_NEAR(p.policy_loss, -sum / 5, 1e-5);  // -1.334
  EXPECT_NEAR(p.value_loss, sq / 5, 1e-5);     // 2.78058
  EXPECT_EQ(p.episodes, 2);
  // The reported episode returns are the env's undiscounted rewards (1 + 3 and -1 + 0.5).
  EXPECT_NEAR(p.mean_return, (4.0 - 0.5) / 2, 1e-6);
}

TEST(PpoTrainerTest, ResultsDoNotDependOnThreadCount) {
  PpoConfig cfg = ToyConfig();
  std::vector<float> params[2];
  for (int threads : {1, 2}) {
    PointMassEnv env(cfg.num_envs);
    TrainOptions opt;
    opt.seed = 5;
    opt.threads = threads;
    PpoTrainer t(cfg, &env, opt);
    t.Update();
    t.Update();
    params[threads - 1] = t.ExportPolicyCheckpoint().params;
  }
  EXPECT_EQ(params[0], params[1]);
}

TEST(PpoTrainerTest, CheckpointRoundTripRestoresEverything) {
  TempDir dir;
  PpoConfig cfg = ToyConfig();
  PointMassEnv env(cfg.num_envs);
  TrainOptions opt;
  opt.seed = 3;
  PpoTrainer a(cfg, &env, opt);
  a.Update();
  a.Update();
  a.SaveCheckpoint(dir / "a.bin");

  PointMassEnv env2(cfg.num_envs);
  PpoTrainer b(cfg, &env2, opt);
  b.LoadCheckpoint(dir / "a.bin");
  EXPECT_EQ(b.steps(), a.steps());
  EXPECT_EQ(b.history().size(), 2u);
  // Parameters, Adam moments, counters, RNG, normalizer and history all survive: re-saving
  // gives the same bytes.
  b.SaveCheckpoint(dir / "b.bin");
  EXPECT_EQ(core::ReadFile(dir / "a.bin"), core::ReadFile(dir / "b.bin"));
  // Training continues from there.
  TrainProgress p = b.Update();
  EXPECT_EQ(p.steps, 3 * 1024);
  EXPECT_EQ(p.update, 3);
  // A resume checkpoint is also a loadable policy.
  EXPECT_NO_THROW(policy::LoadPolicy(dir / "a.bin", {"tracker_obs.v2", 4, 2}));
}

TEST(PpoTrainerTest, ResumedRunEndsBitIdenticalToAnUninterruptedOne) {
  TempDir dir;
  PpoConfig cfg = ToyConfig();
  TrainOptions opt;
  opt.seed = 11;
  opt.checkpoint_every = 2;
  // Uninterrupted: six updates.
  PointMassEnv env(cfg.num_envs);
  PpoTrainer full(cfg, &env, opt);
  for (int i = 0; i < 6; ++i) full.Update();
  // Interrupted after the checkpoint of update 4 (what a kill leaves), resumed by a process
  // that does not know the seed: the checkpoint carries it.
  {
    PointMassEnv env1(cfg.num_envs);
    PpoTrainer first(cfg, &env1, opt);
    for (int i = 0; i < 4; ++i) first.Update();
    first.SaveCheckpoint(dir / "c.bin");
    first.Update();  // progress after the checkpoint is lost
  }
  PointMassEnv env2(cfg.num_envs);
  TrainOptions other = opt;
  other.seed = 0;
  PpoTrainer resumed(cfg, &env2, other);
  resumed.LoadCheckpoint(dir / "c.bin");
  EXPECT_EQ(resumed.seed(), 11u);
  resumed.Update();
  resumed.Update();
  EXPECT_EQ(resumed.steps(), full.steps());
  EXPECT_EQ(resumed.ExportPolicyCheckpoint().params, full.ExportPolicyCheckpoint().params);
  EXPECT_EQ(resumed.ExportPolicyCheckpoint().log_std, full.ExportPolicyCheckpoint().log_std);
  // Without the restart at the checkpoint the envs' episodes would run on in one and restart
  // in the other; the same run with restarts off must differ (the test can fail).
  TrainOptions no_restart = opt;
  no_restart.checkpoint_every = 0;
  PointMassEnv env3(cfg.num_envs);
  PpoTrainer plain(cfg, &env3, no_restart);
  for (int i = 0; i < 6; ++i) plain.Update();
  EXPECT_NE(plain.ExportPolicyCheckpoint().params, full.ExportPolicyCheckpoint().params);
}

TEST(PpoTrainerTest, ResumeRejectsMismatchedCheckpoints) {
  TempDir dir;
  PpoConfig cfg = ToyConfig();
  PointMassEnv env(cfg.num_envs);
  TrainOptions opt;
  PpoTrainer a(cfg, &env, opt);
  a.ExportPolicy(dir / "export.bin");
  a.SaveCheckpoint(dir / "full.bin");
  auto expect_error = [&](PpoTrainer& t, const std::string& path, const std::string& what) {
    try {
      t.LoadCheckpoint(path);
      FAIL() << "no error, expected: " << what;
    } catch (const policy::CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  PpoTrainer same(cfg, &env, opt);
  expect_error(same, dir / "export.bin", "missing section");
  PpoConfig wide = cfg;
  wide.hidden_units = 32;
  PpoTrainer other(wide, &env, opt);
  expect_error(other, dir / "full.bin", "layer sizes");
  TrainOptions other_contract = opt;
  other_contract.contract_name = "dig_obs.v1";
  PpoTrainer c(cfg, &env, other_contract);
  expect_error(c, dir / "full.bin", "observation contract");
  EXPECT_THROW(policy::LoadPolicy(dir / "export.bin", {"tracker_obs.v2", 38, 4}),
               policy::CheckpointError);
}

TEST(PpoTrainerTest, ShippedConfigHasThePapersSettings) {
  PpoConfig c = LoadPpoConfig(core::AssetPath("training/tracker_ppo.yaml"));
  EXPECT_EQ(c.minibatch_size, 1024);
  EXPECT_EQ(c.buffer_size, 10240);
  EXPECT_EQ(c.learning_rate, 1e-4);
  EXPECT_EQ(c.clip_range, 0.2);
  EXPECT_EQ(c.gae_lambda, 0.95);
  EXPECT_EQ(c.gamma, 0.99);
  EXPECT_EQ(c.epochs, 3);
  EXPECT_EQ(c.horizon, 128);
  EXPECT_EQ(c.total_steps, 2'000'000);
  EXPECT_EQ(c.hidden_layers, 2);
  EXPECT_EQ(c.hidden_units, 256);
  // Defaults in the struct equal the shipped file.
  EXPECT_EQ(core::ConfigToYaml(c), core::ConfigToYaml(PpoConfig{}));
  EXPECT_THROW(core::LoadConfigFromString<PpoConfig>("clip_range: -1", "x.yaml"),
               core::ConfigError);
  try {
    core::LoadConfigFromString<PpoConfig>("batch: 3", "x.yaml");
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("x.yaml: key 'batch'"), std::string::npos) << e.what();
  }
}

TEST(PpoTrainerTest, RejectsMinibatchLargerThanRollout) {
  PpoConfig cfg = ToyConfig();
  cfg.minibatch_size = 4096;
  PointMassEnv env(cfg.num_envs);
  EXPECT_THROW(PpoTrainer(cfg, &env, TrainOptions{}), std::invalid_argument);
}

TEST(PpoTrainerTest, RejectsEnvCountDifferentFromConfig) {
  PpoConfig cfg = ToyConfig();
  PointMassEnv env(cfg.num_envs + 1);
  EXPECT_THROW(PpoTrainer(cfg, &env, TrainOptions{}), std::invalid_argument);
}

TEST(ProgressTest, PlainAndTtyModes) {
  TrainProgress p;
  p.total_steps = 1000;
  p.steps_per_s = 250;
  p.mean_return = 1.5;
  p.success_rate = 0.25;
  std::string plain, tty;
  for (bool is_tty : {false, true}) {
    char* buf = nullptr;
    std::size_t len = 0;
    std::FILE* f = open_memstream(&buf, &len);
    ProgressPrinter pr(f, 2, is_tty);
    for (int u = 1; u <= 4; ++u) {
      p.update = u;
      p.steps = 250 * u;
      p.eta_s = (1000 - p.steps) / 250.0;
      pr(p);
    }
    std::fclose(f);
    (is_tty ? tty : plain) = std::string(buf, len);
    std::free(buf);
  }
  // Plain: the first update, every 2nd, and the last -> updates 1, 2, 4.
  EXPECT_EQ(std::count(plain.begin(), plain.end(), '\n'), 3) << plain;
  EXPECT_EQ(plain.find('\r'), std::string::npos);
  EXPECT_NE(plain.find("250 steps/s"), std::string::npos) << plain;
  EXPECT_NE(plain.find("success 25%"), std::string::npos) << plain;
  // TTY: redrawn in place four times, one newline at the end.
  EXPECT_EQ(std::count(tty.begin(), tty.end(), '\r'), 4);
  EXPECT_EQ(std::count(tty.begin(), tty.end(), '\n'), 1);
  EXPECT_NE(tty.find("100%"), std::string::npos);
  EXPECT_EQ(FormatDuration(3725), "1h02m");
  EXPECT_EQ(FormatDuration(185), "3m05s");
}

TEST(ProgressTest, CsvHasOneRowPerUpdate) {
  std::vector<TrainProgress> h(3);
  for (int i = 0; i < 3; ++i) h[std::size_t(i)].update = i + 1;
  std::string csv = ProgressCsv(h);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  EXPECT_EQ(csv.rfind("update,steps,", 0), 0u);
}

}  // namespace
}  // namespace autodig::training

// training/act_trainer: learning on synthetic demonstrations, determinism, resume, checkpoints,
// data validation.
#include "autodig/training/act_trainer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "autodig/act/act_policy.h"
#include "synthetic_demos.h"

namespace autodig::training {
namespace {

using act::testing::SyntheticDemos;
using act::testing::TrivialL1;

act::ActModelConfig TinyModel() {
  act::ActModelConfig m;
  m.image_height = 24;
  m.image_width = 32;
  m.chunk_size = 10;
  m.d_model = 32;
  m.num_heads = 2;
  m.ff_dim = 64;
  m.encoder_layers = 1;
  m.decoder_layers = 1;
  m.cvae_layers = 1;
  m.latent_dim = 8;
  m.backbone_channels = 8;
  m.backbone_stages = 3;
  m.dropout = 0.0;
  return m;
}

ActTrainConfig FastConfig() {
  ActTrainConfig c;
  c.batch_size = 16;
  c.learning_rate = 2e-3;
  c.weight_decay = 0;
  c.kl_weight = 1.0;
  c.log_every = 50;
  c.seed = 7;
  c.threads = 1;  // robust timing on a shared 2-core machine (OpenMP barriers stall under load)
  return c;
}

std::string TempDir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           ("autodig_act_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

std::vector<act::NamedTensor> Weights(const ActTrainer& t) {
  return t.MakeCheckpoint(false).tensors;
}

TEST(ActTrainer, ReproducesSyntheticActionsFromImageAndQpos) {
  const auto train = SyntheticDemos(16, 40, 24, 32, 1);
  const auto held_out = SyntheticDemos(4, 40, 24, 32, 1000);
  ActTrainConfig cfg = FastConfig();
  cfg.total_steps = 300;
  ActTrainer trainer(TinyModel(), cfg, train);
  const double trivial = TrivialL1(held_out);
  const double before = trainer.EvaluateL1(held_out, 4);
  std::vector<ActTrainProgress> reports;
  const auto t0 = std::chrono::steady_clock::now();
  trainer.Train([&](const ActTrainProgress& p) { reports.push_back(p); });
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double after = trainer.EvaluateL1(held_out, 4);
  std::printf("trivial L1 %.3f, before %.3f, after %.3f; %.1f ms/step; %s\n", trivial, before,
              after, 1000 * secs / cfg.total_steps, FormatActProgress(reports.back()).c_str());
  EXPECT_EQ(trainer.step(), 300);
  ASSERT_EQ(reports.size(), 6u);
  EXPECT_EQ(reports.back().step, 300);
  EXPECT_GT(reports.back().steps_per_s, 0);
  EXPECT_LT(reports.back().l1, reports.front().l1);
  EXPECT_LT(after, 0.35 * trivial);

  // The deployed path (ActPolicy, chunk mode) on a held-out episode reproduces its actions.
  act::ActRunConfig run;
  run.execute_steps = 4;
  run.max_steps = 1000;
  act::ActPolicy policy(trainer.MakeCheckpoint(false), run);
  double err = 0;
  int n = 0;
  for (const auto& e : held_out) {
    policy.Reset();
    for (int t = 0; t < e.steps(); ++t) {
      act::ActAction a = policy.Step(e.image(t), e.height, e.width, e.qpos_at(t));
      for (int j = 0; j < 4; ++j, ++n) err += std::fabs(a[j] - e.action_at(t)[j]);
    }
    EXPECT_FALSE(policy.inactive());
  }
  EXPECT_LT(err / n, 0.35 * trivial) << "policy L1 " << err / n;
}

TEST(ActTrainer, SameSeedSameWeightsAndResumeContinuesExactly) {
  const auto demos = SyntheticDemos(4, 20, 24, 32, 3);
  ActTrainConfig cfg = FastConfig();
  cfg.total_steps = 6;
  cfg.augment = true;  // augmentation draws from torch's RNG too
  ActTrainer a(TinyModel(), cfg, demos), b(TinyModel(), cfg, demos);
  a.Train();
  b.Train({}, 3);
  EXPECT_EQ(b.step(), 3);
  const std::string dir = TempDir("resume");
  const std::string path = dir + "/mid.ckpt";
  b.SaveCheckpoint(path);
  ActTrainer c(TinyModel(), cfg, demos);
  c.Resume(path);
  EXPECT_EQ(c.step(), 3);
  c.Train();
  EXPECT_EQ(c.step(), 6);
  auto wa = Weights(a), wc = Weights(c);
  ASSERT_EQ(wa.size(), wc.size());
  for (std::size_t i = 0; i < wa.size(); ++i) EXPECT_EQ(wa[i].data, wc[i].data) << wa[i].name;

  ActTrainer again(TinyModel(), cfg, demos);
  again.Train();
  EXPECT_EQ(Weights(again)[0].data, wa[0].data);
  ActTrainConfig other = cfg;
  other.seed = 8;
  ActTrainer d(TinyModel(), other, demos);
  d.Train();
  EXPECT_NE(Weights(d)[0].data, wa[0].data);

  // An exported policy has no training state.
  a.SaveCheckpoint(dir + "/export.ckpt", false);
  try {
    c.Resume(dir + "/export.ckpt");
    ADD_FAILURE();
  } catch (const act::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("no training state"), std::string::npos) << e.what();
  }
  // A different model config cannot resume.
  act::ActModelConfig m2 = TinyModel();
  m2.latent_dim = 4;
  ActTrainer e(m2, cfg, demos);
  EXPECT_THROW(e.Resume(path), act::CheckpointError);
  std::filesystem::remove_all(dir);
}

TEST(ActTrainer, WritesPeriodicCheckpointsThatLoadAsPolicies) {
  const auto demos = SyntheticDemos(2, 12, 24, 32, 5);
  ActTrainConfig cfg = FastConfig();
  cfg.total_steps = 4;
  cfg.checkpoint_every = 2;
  cfg.checkpoint_dir = TempDir("periodic");
  ActTrainer t(TinyModel(), cfg, demos);
  t.Train();
  namespace fs = std::filesystem;
  EXPECT_TRUE(fs::exists(cfg.checkpoint_dir + "/act_step_00000002.ckpt"));
  EXPECT_TRUE(fs::exists(cfg.checkpoint_dir + "/act_step_00000004.ckpt"));
  act::ActPolicy p = act::ActPolicy::Load(cfg.checkpoint_dir + "/act_latest.ckpt");
  const auto& e = demos[0];
  act::ActAction a = p.Step(e.image(0), e.height, e.width, e.qpos_at(0));
  for (float v : a) EXPECT_TRUE(std::isfinite(v));
  // The stored normalization is the data's.
  act::ActCheckpoint c = act::ReadActCheckpoint(cfg.checkpoint_dir + "/act_latest.ckpt");
  EXPECT_NEAR(c.norm.action_mean[2], 0.0, 1e-6);  // one red (+0.6), one blue (-0.6) episode
  EXPECT_NEAR(c.norm.action_std[2], 0.6, 1e-5);
  EXPECT_FLOAT_EQ(c.norm.qpos_std[3], float(cfg.std_floor));  // the constant channel
  fs::remove_all(cfg.checkpoint_dir);
}

TEST(ActTrainer, MalformedDemonstrationsNameEpisodeAndField) {
  auto demos = SyntheticDemos(3, 10, 24, 32, 9);
  auto expect = [&](std::vector<DemoEpisode> d, const std::string& what) {
    try {
      ActTrainer t(TinyModel(), FastConfig(), d);
      ADD_FAILURE() << "no error for " << what;
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("episode 1"), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  auto d = demos;
  d[1].qpos.pop_back();
  expect(d, "qpos");
  d = demos;
  d[1].actions[5] = 1.5f;
  expect(d, "axis 1");
  d = demos;
  d[1].images.resize(10);
  expect(d, "images");
  d = demos;
  d[1].qpos[3] = std::nanf("");
  expect(d, "not finite");
  EXPECT_THROW(ActTrainer(TinyModel(), FastConfig(), {}), std::invalid_argument);
  act::ActModelConfig m = TinyModel();
  m.qpos_dim = 9;
  EXPECT_THROW(ActTrainer(m, FastConfig(), demos), std::invalid_argument);
}

}  // namespace
}  // namespace autodig::training

namespace autodig::training {
namespace {

// Cost measurement, not a check: run with --gtest_also_run_disabled_tests. Default (paper-sized
// chunk, CPU-sized network) model, batch 8, 96x128 frames from 480x640 camera images.
TEST(ActTrainer, DISABLED_StepCostOfDefaultModel) {
  const auto demos = SyntheticDemos(4, 30, 480, 640, 11);
  ActTrainConfig cfg;
  cfg.total_steps = 1'000'000;
  ActTrainer t(act::ActModelConfig{}, cfg, demos);
  t.Train({}, 3);  // warm-up
  auto t0 = std::chrono::steady_clock::now();
  t.Train({}, 20);
  const double train_ms =
      1000 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 20;
  act::ActPolicy p(t.MakeCheckpoint(false));
  const auto& e = demos[0];
  p.PredictChunk(e.image(0), e.height, e.width, e.qpos_at(0));
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 20; ++i) p.PredictChunk(e.image(i), e.height, e.width, e.qpos_at(i));
  const double infer_ms =
      1000 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 20;
  std::printf(
      "default ACT model: train step (batch 8) %.1f ms, inference (batch 1, 480x640 "
      "frame) %.1f ms\n",
      train_ms, infer_ms);
}

}  // namespace
}  // namespace autodig::training

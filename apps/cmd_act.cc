// autodig train act | eval act: the ACT digging policy from demonstrations.
//  - train act: loads the episodes of `autodig record demos` (HDF5, ACT's layout) and trains the
//    ACT model (policy/act, libtorch) with the ACT trainer (training/act_trainer.h): progress
//    lines, periodic checkpoints, resume, the final policy file.
//  - eval act: ACT in the dig environment (the pre-dig pose of a random target on a reset pile,
//    the front camera and the 11-D proprioception, joystick actions, the 130-step cap or an
//    inactive chunk) against the scripted demonstrator on the same seeds; payload per episode.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "act_train_file.h"
#include "autodig/act/act_policy.h"
#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/envs/dig_demonstrator.h"
#include "autodig/envs/dig_env.h"
#include "autodig/training/act_trainer.h"
#include "autodig/training/demo_dataset.h"
#include "cli.h"
#include "json.h"

namespace autodig::apps {
namespace {

int TrainAct(const std::vector<std::string>& argv) {
  Args args(
      "train act",
      "Trains the ACT digging policy on demonstrations (a folder written by `autodig record\n"
      "demos`). Writes OUT/act_latest.ckpt (resumable, every --checkpoint-every steps and at\n"
      "the end) and OUT/act_policy.ckpt (the policy, for `eval act`, `mission run --act`).");
  args.Opt("data", "runs/demos", "demonstration folder (episode_NNNNNN.hdf5)")
      .Opt("out", "runs/act", "output folder")
      .Opt("config", core::AssetPath("training/act.yaml"), "model and trainer config")
      .Opt("steps", "", "optimizer steps (default: the config's total_steps)")
      .Opt("seed", "", "seed (default: the config's)")
      .Opt("checkpoint-every", "", "checkpoint period in steps (default: the config's)")
      .Bool("resume", "continue from OUT/act_latest.ckpt");
  if (!args.Parse(argv)) return 0;
  ActTrainFile cfg = core::LoadConfig<ActTrainFile>(args.Get("config"));
  if (args.Has("steps")) cfg.train.total_steps = args.GetInt("steps");
  if (args.Has("seed")) cfg.train.seed = args.GetInt("seed");
  if (args.Has("checkpoint-every")) cfg.train.checkpoint_every = args.GetInt("checkpoint-every");
  const std::string out = args.Get("out");
  std::filesystem::create_directories(out);
  cfg.train.checkpoint_dir = out;
  const std::vector<std::string> files = training::ListDemos(args.Get("data"));
  if (files.empty())
    throw std::runtime_error(args.Get("data") +
                             ": no episode_NNNNNN.hdf5 files (record some with "
                             "`autodig record demos`)");
  std::vector<training::DemoEpisode> episodes;
  long long samples = 0;
  for (const auto& f : files) {
    episodes.push_back(training::ReadDemo(f));
    samples += episodes.back().steps();
  }
  std::printf("train act: %zu episodes, %lld steps of data, %dx%d frames -> %s\n", episodes.size(),
              samples, episodes[0].width, episodes[0].height, out.c_str());
  training::ActTrainer trainer(cfg.model, cfg.train, episodes);
  const std::string latest = out + "/act_latest.ckpt";
  if (args.GetBool("resume")) {
    trainer.Resume(latest);
    std::printf("resumed at step %lld\n", trainer.step());
  }
  trainer.Train([](const training::ActTrainProgress& p) {
    std::printf("%s\n", training::FormatActProgress(p).c_str());
    std::fflush(stdout);
  });
  trainer.SaveCheckpoint(latest, true);
  trainer.SaveCheckpoint(out + "/act_policy.ckpt", false);
  const double l1 = trainer.EvaluateL1(episodes, 5);
  std::printf("trained %lld steps; chunk L1 on the demonstrations %.4f (joystick units)\n",
              trainer.step(), l1);
  std::printf("policy:     %s/act_policy.ckpt\ncheckpoint: %s\n", out.c_str(), latest.c_str());
  return 0;
}

int EvalAct(const std::vector<std::string>& argv) {
  Args args("eval act",
            "ACT in the dig environment against the scripted demonstrator on the same seeds: the\n"
            "pre-dig pose of a random target on a reset pile, the front camera and the 11-D\n"
            "proprioception, joystick actions until an inactive chunk or the 130-step cap; the\n"
            "bucket's payload at the end of each episode.");
  args.Opt("policy", "runs/act/act_policy.ckpt", "ACT policy checkpoint")
      .Opt("episodes", "10", "episodes")
      .Opt("seed", "1000001", "seed of the first episode (held out from `record demos`' seeds)")
      .Opt("json", "", "write the results as JSON");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  act::ActPolicy policy = act::ActPolicy::Load(args.Get("policy"));
  envs::DigEnv env;
  envs::DigDemonstrator demo(env.machine_params());
  const int n = int(args.GetInt("episodes"));
  const std::uint64_t seed0 = std::uint64_t(args.GetInt("seed"));
  std::vector<double> act_kg, demo_kg;
  std::vector<int> act_steps;
  int inactive_ends = 0;
  std::printf("%-8s %12s %8s %14s\n", "episode", "ACT kg", "steps", "demonstrator");
  for (int i = 0; i < n; ++i) {
    const std::uint64_t seed = seed0 + std::uint64_t(i);
    const envs::DemoRollout d = envs::RunDemonstration(&env, &demo, seed);
    const envs::DigObservation* obs = &env.Reset(seed);
    policy.Reset();
    while (!env.done() && !policy.done()) {
      float q[act::kActQposDim];
      for (int k = 0; k < act::kActQposDim; ++k) q[k] = float(obs->proprio[k]);
      const act::ActAction a =
          policy.Step(obs->image.rgb.data(), obs->image.height, obs->image.width, q);
      obs = &env.Step({a[0], a[1], a[2], a[3]});
    }
    inactive_ends += policy.inactive();
    act_kg.push_back(env.payload_kg());
    act_steps.push_back(env.steps());
    demo_kg.push_back(d.payload_kg);
    std::printf("%-8llu %9.2f kg %8d %11.2f kg\n", (unsigned long long)seed, act_kg.back(),
                act_steps.back(), demo_kg.back());
    std::fflush(stdout);
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / v.size();
  };
  std::printf(
      "ACT %.2f kg per episode (%d of %d ended on an inactive chunk), demonstrator %.2f "
      "kg (paper, real machine: ACT 6.52 kg per completed cycle)\n",
      mean(act_kg), inactive_ends, n, mean(demo_kg));
  if (args.Has("json")) {
    Json j;
    j.Begin()
        .Vec("act_kg", act_kg)
        .Vec("demonstrator_kg", demo_kg)
        .Num("act_mean_kg", mean(act_kg))
        .Num("demonstrator_mean_kg", mean(demo_kg))
        .Int("inactive_ends", inactive_ends)
        .Int("episodes", n)
        .End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
// bench act: inference per chunk and training steps/s of the ACT model on this CPU.

std::vector<training::DemoEpisode> BenchDemos(int episodes, int steps, int height, int width) {
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> px(0, 255);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<training::DemoEpisode> out(static_cast<std::size_t>(episodes));
  for (auto& e : out) {
    e.width = width;
    e.height = height;
    e.images.resize(std::size_t(steps) * height * width * 3);
    for (auto& b : e.images) b = std::uint8_t(px(rng));
    e.qpos.resize(std::size_t(steps) * training::kDemoProprioDim);
    for (auto& q : e.qpos) q = u(rng);
    e.actions.resize(std::size_t(steps) * training::kDemoActionDim);
    for (auto& a : e.actions) a = u(rng);
  }
  return out;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::size_t(std::lround(p * double(v.size() - 1)))];
}

int BenchAct(const std::vector<std::string>& argv) {
  Args args("bench act",
            "The ACT model of the training config on this CPU: one network query (a camera frame\n"
            "+ 11-D proprioception -> a chunk of actions) timed many times, median, p99 and max\n"
            "against the 20-Hz dig loop's 50-ms period; and training steps/s at the config's\n"
            "batch. Synthetic inputs of the camera's size (the cost does not depend on values);\n"
            "--policy times a trained checkpoint instead of a freshly initialized model.");
  args.Opt("config", core::AssetPath("training/act.yaml"), "ACT model and training config")
      .Opt("policy", "", "ACT checkpoint to time (default: the config's model, initialized)")
      .Opt("queries", "200", "timed network queries")
      .Opt("train-steps", "10", "timed training steps (0: skip)")
      .Opt("frame", "640 480", "camera frame width and height [px] (the front camera's)", 2)
      .Opt("json", "", "write the figures as JSON");
  if (!args.Parse(argv)) return 0;
  const ActTrainFile cfg = core::LoadConfig<ActTrainFile>(args.Get("config"));
  const auto frame = args.GetAll("frame");
  const int fw = std::stoi(frame[0]), fh = std::stoi(frame[1]);
  const int queries = std::max(1, int(args.GetInt("queries")));
  const int train_steps = std::max(0, int(args.GetInt("train-steps")));
  const auto demos = BenchDemos(2, 40, fh, fw);
  training::ActTrainConfig tc = cfg.train;
  tc.total_steps = 1'000'000'000;
  std::unique_ptr<training::ActTrainer> trainer;
  double train_steps_per_s = 0;
  if (train_steps > 0 || args.Get("policy").empty())
    trainer = std::make_unique<training::ActTrainer>(cfg.model, tc, demos);
  if (train_steps > 0) {
    trainer->Train({}, 2);  // warm-up
    const double t0 = NowSeconds();
    trainer->Train({}, train_steps);
    train_steps_per_s = train_steps / std::max(1e-9, NowSeconds() - t0);
  }
  act::ActPolicy policy = args.Get("policy").empty()
                              ? act::ActPolicy(trainer->MakeCheckpoint(false))
                              : act::ActPolicy::Load(args.Get("policy"));
  const auto& e = demos[0];
  for (int i = 0; i < 3; ++i) policy.PredictChunk(e.image(i), e.height, e.width, e.qpos_at(i));
  std::vector<double> ms;
  for (int i = 0; i < queries; ++i) {
    const int t = i % e.steps();
    const double t0 = NowSeconds();
    policy.PredictChunk(e.image(t), e.height, e.width, e.qpos_at(t));
    ms.push_back(1e3 * (NowSeconds() - t0));
  }
  const double med = Percentile(ms, 0.5), p99 = Percentile(ms, 0.99),
               mx = *std::max_element(ms.begin(), ms.end());
  const auto& m = policy.model_config();
  const int late = int(std::count_if(ms.begin(), ms.end(), [](double x) { return x > 50.0; }));
  std::printf("ACT model %dx%d input, chunk %d, d_model %d (%s)\n", m.image_width, m.image_height,
              m.chunk_size, m.d_model,
              args.Get("policy").empty() ? "initialized" : args.Get("policy").c_str());
  std::printf("  inference per chunk (%dx%d frame + qpos -> %d actions), %d queries:\n", fw, fh,
              m.chunk_size, queries);
  std::printf("    median %.2f ms   p99 %.2f ms   max %.2f ms   over the 50-ms period: %d\n", med,
              p99, mx, late);
  if (train_steps > 0)
    std::printf("  training: %.2f steps/s at batch %d (%d timed steps)\n", train_steps_per_s,
                tc.batch_size, train_steps);
  if (!args.Get("json").empty()) {
    Json j;
    j.Begin()
        .Num("inference_median_ms", med)
        .Num("inference_p99_ms", p99)
        .Num("inference_max_ms", mx)
        .Int("queries", queries)
        .Int("queries_over_50ms", late)
        .Num("train_steps_per_s", train_steps_per_s)
        .Int("batch_size", tc.batch_size)
        .End();
    core::WriteFileAtomic(args.Get("json"), j.str());
  }
  return 0;
}

Register reg_train_act("train act", "train the ACT digging policy on demonstrations", TrainAct);
Register reg_bench_act("bench act", "ACT inference per chunk (median, p99) and training steps/s",
                       BenchAct);
Register reg_eval_act("eval act", "ACT vs the scripted demonstrator in the dig environment",
                      EvalAct);

}  // namespace
}  // namespace autodig::apps

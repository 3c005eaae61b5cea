// ACT trainer (behaviour cloning of the digging skill from demonstrations, Zhao et al. 2023):
// samples (frame, qpos, the next chunk_size actions) from DemoEpisodes, normalizes qpos and
// actions by the data's mean/std (stored in the checkpoint), and minimizes the masked L1 of the
// predicted chunk plus kl_weight * KL of the CVAE latent with AdamW. Torch-free header (pimpl).
//
// Determinism: for a given seed, thread count and device, the run is bit-identical, and a run
// resumed from a checkpoint continues exactly as the uninterrupted one (the sampler's RNG and
// AdamW's moments are in the checkpoint; torch's RNG is reseeded from (seed, step) every step).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "autodig/act/act_checkpoint.h"
#include "autodig/act/act_config.h"
#include "autodig/training/demo.h"

namespace autodig::training {

struct ActTrainConfig {
  // Optimizer steps in all (the paper deploys the 400,000-step checkpoint).
  long long total_steps = 400'000;
  int batch_size = 8;
  // AdamW. ACT uses 1e-5 with a pretrained ResNet-18; the small backbone here is trained from
  // scratch and needs a larger rate.
  double learning_rate = 1e-4;
  double weight_decay = 1e-4;
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_eps = 1e-8;
  // Weight of the KL term (ACT's default 10).
  double kl_weight = 10.0;
  // Global gradient-norm clip; 0 = off (ACT does not clip).
  double max_grad_norm = 0.0;
  // Floors of the normalization std (a constant qpos channel would otherwise blow up).
  double std_floor = 1e-2;
  // Periodic checkpoints into checkpoint_dir (act_step_<N>.ckpt and act_latest.ckpt); empty dir
  // or 0 = none.
  std::string checkpoint_dir;
  long long checkpoint_every = 10'000;
  // A progress report every log_every steps (and at the last).
  int log_every = 100;
  long long seed = 0;
  // torch intra-op threads (the machine's 2 cores).
  int threads = 2;
  // "cpu" or "cuda" (when this libtorch has CUDA); results are bit-reproducible on the CPU.
  std::string device = "cpu";
  // Image augmentation (off by default): random shift by up to augment_shift_px (replicated
  // border) and a brightness/contrast jitter of +-augment_jitter.
  bool augment = false;
  int augment_shift_px = 4;
  double augment_jitter = 0.1;

  template <class A>
  void Serialize(A* a) {
    a->Visit("total_steps", &total_steps, 1LL, 1'000'000'000LL);
    a->Visit("batch_size", &batch_size, 1, 4096);
    a->Visit("learning_rate", &learning_rate, 0.0, 1.0);
    a->Visit("weight_decay", &weight_decay, 0.0, 1.0);
    a->Visit("adam_beta1", &adam_beta1, 0.0, 0.999999);
    a->Visit("adam_beta2", &adam_beta2, 0.0, 0.999999999);
    a->Visit("adam_eps", &adam_eps, 1e-12, 1.0);
    a->Visit("kl_weight", &kl_weight, 0.0, 1e6);
    a->Visit("max_grad_norm", &max_grad_norm, 0.0, 1e6);
    a->Visit("std_floor", &std_floor, 1e-8, 1e3);
    a->Visit("checkpoint_dir", &checkpoint_dir);
    a->Visit("checkpoint_every", &checkpoint_every, 0LL, 1'000'000'000LL);
    a->Visit("log_every", &log_every, 1, 1'000'000'000);
    a->Visit("seed", &seed, 0LL, (1LL << 62));
    a->Visit("threads", &threads, 1, 256);
    a->Visit("device", &device, std::vector<std::string>{"cpu", "cuda"});
    a->Visit("augment", &augment);
    a->Visit("augment_shift_px", &augment_shift_px, 0, 64);
    a->Visit("augment_jitter", &augment_jitter, 0.0, 1.0);
  }
};

struct ActTrainProgress {
  long long step = 0, total_steps = 0;
  double steps_per_s = 0, elapsed_s = 0, eta_s = 0;
  // Means over the steps since the last report.
  double loss = 0, l1 = 0, kl = 0;
};
// "step 1200/400000  3.1 steps/s  ETA 35h40m  loss 0.2310 (l1 0.2101, kl 0.0021)".
std::string FormatActProgress(const ActTrainProgress& p);

class ActTrainer {
 public:
  // `episodes` must outlive the trainer (frames are read from it, never copied). Throws
  // std::invalid_argument naming the episode and field for malformed data (sizes, non-finite
  // values, actions outside [-1, 1]) or a model whose qpos/action sizes are not the demo's.
  ActTrainer(const act::ActModelConfig& model, const ActTrainConfig& config,
             const std::vector<DemoEpisode>& episodes);
  ~ActTrainer();
  ActTrainer(const ActTrainer&) = delete;
  ActTrainer& operator=(const ActTrainer&) = delete;

  // Trains until total_steps, or for at most `steps` more steps when steps >= 0. Calls
  // `progress` every log_every steps and at the end of the call; writes periodic checkpoints.
  void Train(const std::function<void(const ActTrainProgress&)>& progress = {},
             long long steps = -1);

  // The model, its normalization and, with `training_state`, the sections needed to resume
  // ("trainer": step, RNG, configs; "adamw": moments).
  act::ActCheckpoint MakeCheckpoint(bool training_state = true) const;
  void SaveCheckpoint(const std::string& path, bool training_state = true) const;
  // Continues from a checkpoint written by SaveCheckpoint: the model config must match; the
  // checkpoint's normalization is kept. Throws CheckpointError naming the file.
  void Resume(const std::string& path);

  // Mean absolute error, raw action units, of the current model's chunks (z = 0, eval mode)
  // against the recorded next chunk_size actions (steps past an episode's end excluded), at
  // every `stride`-th start of every episode.
  double EvaluateL1(const std::vector<DemoEpisode>& episodes, int stride = 1) const;

  long long step() const;
  const act::ActNormalization& normalization() const;
  const act::ActModelConfig& model_config() const;
  const ActTrainConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Checks one episode against the demo contract; throws std::invalid_argument naming
// `episode_index`, the field and what was expected.
void ValidateDemoEpisode(const DemoEpisode& e, int episode_index);

}  // namespace autodig::training

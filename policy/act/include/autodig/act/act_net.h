// The ACT network as libtorch modules. INTERNAL: this header includes torch (about 27 s per
// translation unit); only act's own sources and the ACT trainer include it. Everything else uses
// act_policy.h / act_checkpoint.h, which are torch-free.
//
// Architecture (Zhao et al. 2023, DETR-style post-norm transformer, positions added to queries
// and keys in every attention layer):
//   CVAE encoder (training only): [CLS, qpos, a_1..a_k] tokens + sinusoidal positions ->
//     transformer encoder -> CLS output -> (mu, logvar) of the latent z (latent_dim).
//   Policy: backbone(image) -> 1x1 conv to d_model -> HW tokens with 2-D sinusoidal positions;
//     plus two tokens z and qpos with learned positions -> transformer encoder (memory);
//     decoder with k learned queries cross-attending to memory -> linear head -> k actions.
//   At inference z = 0 (the prior's mean). Loss: L1 over non-padded chunk steps + kl_weight * KL.
#pragma once

#include <torch/torch.h>

#include <string>

#include "autodig/act/act_checkpoint.h"
#include "autodig/act/act_config.h"

namespace autodig::act {

struct ActNetOutput {
  torch::Tensor actions;  // [B, k, action_dim], normalized action units
  torch::Tensor mu;       // [B, latent_dim] (zeros at inference)
  torch::Tensor logvar;   // [B, latent_dim]
};

class ActNetImpl : public torch::nn::Module {
 public:
  explicit ActNetImpl(const ActModelConfig& config);

  // images: [B, 3, H, W] float, already through PrepareImages (config's size, normalized).
  // qpos: [B, qpos_dim] normalized. actions: [B, k, action_dim] normalized and is_pad [B, k]
  // bool (true = padding past the episode end) for training; undefined tensors at inference
  // (then z = 0).
  ActNetOutput forward(const torch::Tensor& images, const torch::Tensor& qpos,
                       const torch::Tensor& actions = {}, const torch::Tensor& is_pad = {});

  const ActModelConfig& config() const { return cfg_; }

 private:
  ActModelConfig cfg_;
  // Backbone.
  torch::nn::Sequential backbone_{nullptr};
  torch::nn::Conv2d input_proj_{nullptr};
  // CVAE encoder.
  torch::nn::Embedding cls_embed_{nullptr};
  torch::nn::Linear cvae_action_proj_{nullptr}, cvae_qpos_proj_{nullptr}, latent_proj_{nullptr};
  torch::nn::ModuleList cvae_layers_{nullptr};
  // Policy transformer.
  torch::nn::Linear qpos_proj_{nullptr}, latent_out_proj_{nullptr};
  torch::nn::Embedding extra_pos_{nullptr}, query_embed_{nullptr};
  torch::nn::ModuleList encoder_layers_{nullptr}, decoder_layers_{nullptr};
  torch::nn::LayerNorm decoder_norm_{nullptr};
  torch::nn::Linear action_head_{nullptr};
  // Fixed sinusoidal tables (buffers: saved with the weights, not trained).
  torch::Tensor cvae_pos_;   // [k + 2, 1, d]
  torch::Tensor image_pos_;  // [HW, 1, d]
};
TORCH_MODULE(ActNet);

// uint8 frames [B, h, w, 3] (any h, w) -> float [B, 3, H, W] at the config's size, normalized
// by ImageNet's mean/std. Area averaging when the frame is at least the network's size
// (adaptive-average-pool semantics, no aliasing), bilinear when smaller. The one image path of
// training and inference.
torch::Tensor PrepareImages(const torch::Tensor& frames_u8, const ActModelConfig& config);

// Parameters and buffers, named as in the checkpoint.
std::vector<NamedTensor> ExportTensors(ActNetImpl& net);
// Copies the checkpoint's tensors into `net`; every parameter and buffer must be present with the
// right shape and no extra tensor may be left over (tensors whose name starts with one of
// `ignore_prefixes` are skipped). Throws CheckpointError naming `file`.
void ImportTensors(ActNetImpl& net, const ActCheckpoint& ckpt, const std::string& file,
                   const std::vector<std::string>& ignore_prefixes = {});

torch::Tensor ToTensor(const NamedTensor& t);
NamedTensor FromTensor(const std::string& name, const torch::Tensor& t);

}  // namespace autodig::act

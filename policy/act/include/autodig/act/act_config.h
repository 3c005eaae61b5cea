// Settings of the ACT digging policy (Action Chunking with Transformers, Zhao et al. 2023): the
// network (ActModelConfig, stored in every checkpoint) and how it is run (ActRunConfig).
//
// The network is standard ACT at a size a 2-core CPU can train: a small strided-conv backbone
// instead of ResNet-18, d_model 128 instead of 512. The paper's chunk settings are the defaults:
// 20-action chunks, ten commands executed before the next query, no temporal ensembling, and a
// 130-step cap or an inactive chunk ending the stage.
#pragma once

#include <string>

namespace autodig::act {

inline constexpr int kActQposDim = 11;   // sim/proprioception.h kActProprioNames
inline constexpr int kActActionDim = 4;  // [boom, stick, bucket, swing], normalized joystick

struct ActModelConfig {
  // Network input image size [px]; camera frames of any size are resized to it (bilinear).
  int image_height = 96;
  int image_width = 128;
  int qpos_dim = kActQposDim;
  int action_dim = kActActionDim;
  // Actions predicted per query (the paper's H = 20).
  int chunk_size = 20;
  int d_model = 128;
  int num_heads = 4;
  int ff_dim = 512;
  // Transformer encoder / decoder layers of the policy, and layers of the CVAE's encoder.
  int encoder_layers = 2;
  int decoder_layers = 2;
  int cvae_layers = 2;
  int latent_dim = 32;
  // Backbone: `backbone_stages` stride-2 3x3 conv + GroupNorm + ReLU stages, the first with
  // `backbone_channels` channels, doubling per stage up to d_model; the feature map's cells
  // are the image tokens (96x128 with 4 stages: 6x8 = 48 tokens).
  int backbone_channels = 32;
  int backbone_stages = 4;
  double dropout = 0.1;

  template <class A>
  void Serialize(A* a) {
    a->Visit("image_height", &image_height, 8, 2048);
    a->Visit("image_width", &image_width, 8, 2048);
    a->Visit("qpos_dim", &qpos_dim, 1, 1024);
    a->Visit("action_dim", &action_dim, 1, 64);
    a->Visit("chunk_size", &chunk_size, 1, 1000);
    a->Visit("d_model", &d_model, 8, 4096);
    a->Visit("num_heads", &num_heads, 1, 64);
    a->Visit("ff_dim", &ff_dim, 1, 16384);
    a->Visit("encoder_layers", &encoder_layers, 1, 32);
    a->Visit("decoder_layers", &decoder_layers, 1, 32);
    a->Visit("cvae_layers", &cvae_layers, 1, 32);
    a->Visit("latent_dim", &latent_dim, 1, 1024);
    a->Visit("backbone_channels", &backbone_channels, 1, 1024);
    a->Visit("backbone_stages", &backbone_stages, 1, 6);
    a->Visit("dropout", &dropout, 0.0, 0.9);
  }
};

// Throws std::invalid_argument naming the field when the sizes do not fit together (d_model
// divisible by num_heads, the image not smaller than the backbone's total stride).
void ValidateModelConfig(const ActModelConfig& c);

// How ActPolicy runs the network.
//
// Chunk mode (default, the paper's): the net runs at the first step and then every
// `execute_steps` steps; in between the commands come from the last chunk. Temporal ensembling
// (Zhao et al.): the net runs every step and the command for step t is the average of every
// earlier chunk's prediction for t, weighted exp(-ensemble_decay * i), i = 0 the oldest.
struct ActRunConfig {
  // Commands executed from a chunk before the next query (the paper's L = 10); <= chunk_size.
  int execute_steps = 10;
  bool temporal_ensemble = false;
  double ensemble_decay = 0.01;
  // A chunk whose every action (all axes, all chunk steps, after denormalization) has
  // |a| < inactive_threshold is "inactive": the digging stage ends. Normalized joystick units;
  // the machine's dead zones are larger, so such commands would not move it.
  double inactive_threshold = 0.05;
  // Stage cap, policy steps (the paper's 130).
  int max_steps = 130;

  template <class A>
  void Serialize(A* a) {
    a->Visit("execute_steps", &execute_steps, 1, 1000);
    a->Visit("temporal_ensemble", &temporal_ensemble);
    a->Visit("ensemble_decay", &ensemble_decay, 0.0, 10.0);
    a->Visit("inactive_threshold", &inactive_threshold, 0.0, 1.0);
    a->Visit("max_steps", &max_steps, 1, 1000000);
  }
};

}  // namespace autodig::act

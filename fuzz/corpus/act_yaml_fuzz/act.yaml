# The ACT digging policy (policy/act) and its trainer (training/act_trainer.h), for
# `autodig train act`. Loaded with validation: unknown keys and out-of-range values are errors.
# The network is standard ACT at a size this 2-core CPU can train (a strided-conv backbone, not
# ResNet-18; d_model 128, not 512); the chunk settings are the paper's (20-action chunks, 10
# executed per query, 130-step cap or an inactive chunk).
model:
  image_height: 96
  image_width: 128
  chunk_size: 20
  d_model: 128
  num_heads: 4
  ff_dim: 512
  encoder_layers: 2
  decoder_layers: 2
  cvae_layers: 2
  latent_dim: 32
  backbone_channels: 32
  backbone_stages: 4
  dropout: 0.1
train:
  # The paper deploys the 400,000-step checkpoint (hours on a GPU); one step here costs ~80 ms,
  # so the default is what fits in ~10 minutes on 2 cores.
  total_steps: 6000
  batch_size: 8
  learning_rate: 0.0001
  weight_decay: 0.0001
  kl_weight: 10.0
  checkpoint_every: 1000
  log_every: 200
  seed: 0
  threads: 2
  augment: true

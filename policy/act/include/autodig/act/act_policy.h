// ACT digging policy at run time: camera frame + 11-D proprioception in, one normalized
// joystick command [boom, stick, bucket, swing] in [-1, 1] out, once per control period (20 Hz).
// Torch-free header (pimpl); the same class runs in the simulator and the deployment binary.
//
// Scheduling (ActRunConfig): by default the paper's partial-chunk execution, the net queried at
// step 0, L, 2L, ... and the L commands in between taken from the chunk; optionally temporal
// ensembling, the net queried every step. The stage ends (done()) after max_steps steps or when a
// queried chunk is inactive (every action below inactive_threshold in magnitude).
//
// Safety: a non-finite or wrongly sized input is refused: that step returns zeros and the next
// step queries the net again. Every output is finite (non-finite -> 0) and clamped to [-1, 1];
// after done() Step returns zeros.
//
// Cost: a query allocates (torch) and takes ~3 ms for the default model with a 640x480 frame on
// 2 CPU cores; steps between queries only copy from the chunk.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "autodig/act/act_checkpoint.h"
#include "autodig/act/act_config.h"

namespace autodig::act {

using ActAction = std::array<float, kActActionDim>;

class ActPolicy {
 public:
  // Builds the net from a checkpoint (sections ignored). Throws CheckpointError if the tensors do
  // not fit the config, std::invalid_argument for a bad run config (names the field) or a model
  // whose action_dim is not 4.
  ActPolicy(const ActCheckpoint& ckpt, const ActRunConfig& run = {});
  static ActPolicy Load(const std::string& path, const ActRunConfig& run = {});
  ActPolicy(ActPolicy&&) noexcept;
  ActPolicy& operator=(ActPolicy&&) noexcept;
  ~ActPolicy();

  // Starts a new digging stage (clears chunk, ensemble buffer, counters).
  void Reset();
  // One control period. rgb: height*width*3 bytes, RGB, row-major, top row first (any size, it
  // is resized to the network's). qpos: qpos_dim values (kActProprioNames order, SI units).
  ActAction Step(const std::uint8_t* rgb, int height, int width, const float* qpos);

  // One network query without touching the schedule: chunk_size x action_dim denormalized
  // actions (not clamped), row-major. Throws std::invalid_argument on bad sizes.
  std::vector<float> PredictChunk(const std::uint8_t* rgb, int height, int width,
                                  const float* qpos);

  bool inactive() const { return inactive_; }
  bool done() const { return inactive_ || steps_ >= run_.max_steps; }
  bool input_refused() const { return refused_; }
  int steps() const { return steps_; }
  // Network queries since Reset().
  int queries() const { return queries_; }
  // The last queried chunk (denormalized, chunk_size x action_dim).
  const std::vector<float>& last_chunk() const { return chunk_; }
  const ActModelConfig& model_config() const;
  const ActRunConfig& run_config() const { return run_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  ActRunConfig run_;
  std::vector<float> chunk_;
  // Temporal ensembling: the chunks still covering the current step, oldest first, and the
  // step each was queried at.
  std::vector<std::vector<float>> ens_chunks_;
  std::vector<int> ens_start_;
  int chunk_pos_ = 0;  // index into chunk_ of the next command (chunk mode)
  bool have_chunk_ = false;
  int steps_ = 0, queries_ = 0;
  bool inactive_ = false, refused_ = false;
};

}  // namespace autodig::act

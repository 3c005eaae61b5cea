// Versioned ACT checkpoint, torch-free: the network config, normalization statistics, named
// weight tensors and opaque sections for training resume (optimizer moments, counters, RNG).
//
// File layout (little-endian), same framing as policy/checkpoint.h with its own magic:
//   magic "AUTODIGA" (8 bytes) | u32 format version | u64 payload size | payload | u64 FNV-1a
//   checksum of the payload.
// Payload: schema string "autodig_act.v1", model config (YAML text, validated on load),
// normalization (qpos mean/std, action mean/std), tensors (name, shape, float32 data), sections.
// Every load checks magic, version, size, checksum, schema, sizes and that all values are finite;
// any failure is a policy::CheckpointError naming the file.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "autodig/act/act_config.h"
#include "autodig/policy/checkpoint.h"

namespace autodig::act {

inline constexpr std::uint32_t kActCheckpointVersion = 1;
inline constexpr const char* kActSchema = "autodig_act.v1";

using policy::CheckpointError;

// Per-dimension statistics of the training data; the net sees (x - mean) / std.
struct ActNormalization {
  std::vector<float> qpos_mean, qpos_std;      // qpos_dim
  std::vector<float> action_mean, action_std;  // action_dim
};

struct NamedTensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;  // row-major, product(shape) values
};

struct ActCheckpoint {
  ActModelConfig model;
  ActNormalization norm;
  std::vector<NamedTensor> tensors;             // the network's parameters and buffers
  std::map<std::string, std::string> sections;  // training-resume extras (may be empty)

  // The tensor called `name`, or nullptr.
  const NamedTensor* Find(const std::string& name) const;
  NamedTensor* Find(const std::string& name);
};

std::string EncodeActCheckpoint(const ActCheckpoint& c);
// `name` stands for the file in error messages.
ActCheckpoint DecodeActCheckpoint(std::string_view bytes, const std::string& name);
// Writes atomically (core::WriteFileAtomic).
void SaveActCheckpoint(const std::string& path, const ActCheckpoint& c);
ActCheckpoint ReadActCheckpoint(const std::string& path);

}  // namespace autodig::act

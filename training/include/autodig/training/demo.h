// Demonstrations for the ACT digging policy: one episode of digging and lifting as the policy
// sees it (front-camera RGB frames and the 11-D proprioception, sim/proprioception.h
// kActProprioNames) and what the operator commanded (normalized joystick actions, the STM32's
// manual mode: [boom, stick, bucket, swing] in [-1, 1], core::Command's signs), one row per
// 20-Hz control period. On disk: one HDF5 file per episode in ACT's layout (see
// ReadDemo/WriteDemo in demo_dataset.h):
//   /observations/images/<camera>  uint8  [T, H, W, 3]
//   /observations/qpos             float32 [T, 11]
//   /action                        float32 [T, 4]
//   attributes: schema "autodig_act_demo.v1", control_period_s, camera, and the metadata below.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace autodig::training {

inline constexpr const char* kDemoSchema = "autodig_act_demo.v1";
inline constexpr int kDemoProprioDim = 11;
inline constexpr int kDemoActionDim = 4;

struct DemoEpisode {
  int width = 0, height = 0;  // image size [px]
  std::string camera = "front";
  double control_period_s = 0.05;
  std::vector<std::uint8_t> images;  // steps * height * width * 3, RGB, row-major, top row first
  std::vector<float> qpos;           // steps * kDemoProprioDim
  std::vector<float> actions;        // steps * kDemoActionDim, in [-1, 1]
  // Metadata (not needed for training): where the dig was aimed and what it collected.
  double target_x = 0, target_y = 0, surface_z = 0;
  double payload_kg = 0;  // soil in the bucket at the end of the episode [kg]
  std::uint64_t seed = 0;

  int steps() const { return int(actions.size() / kDemoActionDim); }
  const std::uint8_t* image(int t) const {
    return images.data() + std::size_t(t) * height * width * 3;
  }
  const float* qpos_at(int t) const { return qpos.data() + std::size_t(t) * kDemoProprioDim; }
  const float* action_at(int t) const { return actions.data() + std::size_t(t) * kDemoActionDim; }
};

}  // namespace autodig::training

// Demonstrations for the ACT digging policy: one episode of digging and lifting as the policy
// sees it (front-camera RGB frames and the 11-D proprioception, sim/proprioception.h
// kActProprioNames) and what the operator commanded (normalized joystick actions, the STM32's
// manual mode: [boom, stick, bucket, swing] in [-1, 1], core::Command's signs), one row per
// 20-Hz control period. On disk: one HDF5 file per episode in ACT's layout, the datasets and
// the `sim` attribute that ACT's reference loader (tonyzhaozh/act utils.py, EpisodicDataset and
// get_norm_stats) reads, plus our own attributes (see ReadDemo/WriteDemo in demo_dataset.h):
//   /observations/images/<camera>  uint8   [T, H, W, 3]  RGB, top row first
//   /observations/qpos             float32 [T, 11]       the proprioception, kActProprioNames:
//       boom, stick, bucket cylinder position [m] and velocity [m/s], boom, arm, bucket joint
//       angle [rad], swing angle [rad] and swing rate [rad/s]
//   /observations/qvel             float32 [T, 4]        the velocities of the axes in the
//       project's axis order: boom, stick, bucket cylinder velocity [m/s], swing rate [rad/s]
//       (qpos columns kDemoQvelColumns: the same numbers, for loaders that read qvel)
//   /action                        float32 [T, 4]        [boom, stick, bucket, swing] in [-1, 1]
//   attributes: sim (bool, h5py's enum of int8: true for simulated demonstrations; the loader
//     takes action[start_ts:] when sim, action[start_ts - 1:] for real-robot data), schema
//     "autodig_act_demo.v1", control_period_s, camera (fixed-length strings: h5py reads bytes),
//     and the metadata below.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace autodig::training {

inline constexpr const char* kDemoSchema = "autodig_act_demo.v1";
inline constexpr int kDemoProprioDim = 11;
inline constexpr int kDemoActionDim = 4;
inline constexpr int kDemoQvelDim = 4;
// /observations/qvel[t][k] = /observations/qpos[t][kDemoQvelColumns[k]]: boom_vel_mps,
// stick_vel_mps, bucket_vel_mps, swing_vel_radps.
inline constexpr std::array<int, kDemoQvelDim> kDemoQvelColumns = {3, 4, 5, 10};

struct DemoEpisode {
  int width = 0, height = 0;  // image size [px]
  std::string camera = "front";
  double control_period_s = 0.05;
  std::vector<std::uint8_t> images;  // steps * height * width * 3, RGB, row-major, top row first
  std::vector<float> qpos;           // steps * kDemoProprioDim
  std::vector<float> actions;        // steps * kDemoActionDim, in [-1, 1]
  bool sim = true;                   // recorded in simulation (ACT's `sim` attribute)
  // Set by ReadDemo: the file lacks /observations/qvel or the `sim` attribute (written before
  // they existed, so ACT's loader cannot open it); WriteDemo writes both regardless.
  bool lacks_act_fields = false;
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
  // /observations/qvel[t][k] (kDemoQvelColumns of qpos).
  float qvel_at(int t, int k) const { return qpos_at(t)[kDemoQvelColumns[std::size_t(k)]]; }
};

}  // namespace autodig::training

// Synthetic ACT demonstrations whose actions are a known function of the observation: two axes
// follow the phase carried by qpos (sin, cos of a phase advancing 0.15 rad per step, so the
// next chunk is predictable from the current qpos), the bucket axis is the colour of a square in
// the image (red +0.6, blue -0.6) and the swing axis its horizontal position.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "autodig/training/demo.h"

namespace autodig::act::testing {

inline constexpr double kPhaseStep = 0.15;

inline std::vector<training::DemoEpisode> SyntheticDemos(int episodes, int steps, int height,
                                                         int width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<training::DemoEpisode> out;
  const int side = std::max(3, height / 3);
  for (int e = 0; e < episodes; ++e) {
    training::DemoEpisode d;
    d.width = width;
    d.height = height;
    d.seed = seed + e;
    const bool red = e % 2 == 0;
    const int x0 = int(u(rng) * (width - side));
    const int y0 = int(u(rng) * (height - side));
    const double swing = 0.8 * (2.0 * x0 / double(width - side) - 1.0);
    const double phase0 = u(rng) * 2 * M_PI;
    d.images.assign(std::size_t(steps) * height * width * 3, 0);
    for (int t = 0; t < steps; ++t) {
      std::uint8_t* img = d.images.data() + std::size_t(t) * height * width * 3;
      for (int i = 0; i < height * width; ++i) {  // grey background with a little texture
        const std::uint8_t g = std::uint8_t(100 + (i * 7 + t) % 11);
        img[3 * i] = img[3 * i + 1] = img[3 * i + 2] = g;
      }
      for (int y = y0; y < y0 + side; ++y)
        for (int x = x0; x < x0 + side; ++x) {
          std::uint8_t* p = img + (std::size_t(y) * width + x) * 3;
          p[0] = red ? 230 : 20;
          p[1] = 30;
          p[2] = red ? 20 : 230;
        }
      const double ph = phase0 + kPhaseStep * t;
      float q[training::kDemoProprioDim] = {};
      q[0] = float(std::sin(ph));
      q[1] = float(std::cos(ph));
      q[2] = float(0.3 + 0.01 * t);  // a slow drift, like a cylinder position
      q[3] = 0.5f;                   // a constant channel (std floor)
      for (int j = 4; j < training::kDemoProprioDim; ++j) q[j] = float(0.1 * j * std::sin(ph + j));
      d.qpos.insert(d.qpos.end(), q, q + training::kDemoProprioDim);
      const float a[4] = {float(0.8 * std::sin(ph)), float(0.8 * std::cos(ph)), red ? 0.6f : -0.6f,
                          float(swing)};
      d.actions.insert(d.actions.end(), a, a + 4);
    }
    out.push_back(std::move(d));
  }
  return out;
}

// Mean |a - mean(a)| over every action of `eps`: the L1 of the best constant predictor's
// neighbour (the per-axis mean), the "trivial predictor" baseline.
inline double TrivialL1(const std::vector<training::DemoEpisode>& eps) {
  double mean[4] = {0, 0, 0, 0}, n = 0;
  for (const auto& e : eps)
    for (int t = 0; t < e.steps(); ++t, ++n)
      for (int j = 0; j < 4; ++j) mean[j] += e.action_at(t)[j];
  for (double& m : mean) m /= n;
  double err = 0;
  for (const auto& e : eps)
    for (int t = 0; t < e.steps(); ++t)
      for (int j = 0; j < 4; ++j) err += std::fabs(e.action_at(t)[j] - mean[j]);
  return err / (n * 4);
}

}  // namespace autodig::act::testing

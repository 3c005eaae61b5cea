// Tests policy/mlp.h: forward pass against a naive double-precision reference, normalization,
// clipping, and that batch-1 inference does not allocate.
#include "autodig/policy/mlp.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>

namespace {
std::atomic<long> g_allocs{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace autodig::policy {
namespace {

// Reference: per-element loops in double.
std::vector<double> Reference(const Mlp& m, const std::vector<float>& obs) {
  const auto& s = m.layer_sizes();
  const auto& n = m.normalization();
  std::vector<double> x(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    double v = (obs[i] - n.mean[i]) / std::sqrt(double(n.var[i]) + n.eps);
    x[i] = std::clamp(v, -double(n.clip), double(n.clip));
  }
  const float* p = m.params().data();
  for (std::size_t l = 1; l < s.size(); ++l) {
    const int ni = s[l - 1], no = s[l];
    std::vector<double> y(std::size_t(no), 0.0);
    for (int o = 0; o < no; ++o) {
      double acc = p[std::size_t(no) * std::size_t(ni) + std::size_t(o)];  // bias
      for (int i = 0; i < ni; ++i) acc += double(p[std::size_t(i) * no + o]) * x[std::size_t(i)];
      y[std::size_t(o)] = (l + 1 < s.size()) ? std::tanh(acc) : acc;
    }
    p += std::size_t(no) * std::size_t(ni + 1);
    x = y;
  }
  return x;
}

Mlp RandomMlp(std::vector<int> sizes, std::uint64_t seed, float weight_scale) {
  Mlp m(std::move(sizes));
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, weight_scale);
  for (float& w : m.params()) w = g(rng);
  ObsNormalization n;
  for (int i = 0; i < m.obs_dim(); ++i) {
    n.mean.push_back(g(rng));
    n.var.push_back(0.1f + std::abs(g(rng)));
  }
  m.SetNormalization(n);
  return m;
}

TEST(MlpTest, DefaultTrackerSizesParamCount) {
  Mlp m({38, 256, 256, 4});
  EXPECT_EQ(m.params().size(), std::size_t(38 * 256 + 256 + 256 * 256 + 256 + 256 * 4 + 4));
  EXPECT_EQ(m.obs_dim(), 38);
  EXPECT_EQ(m.act_dim(), 4);
}

TEST(MlpTest, ForwardMatchesReference) {
  Mlp m = RandomMlp({38, 256, 256, 4}, 1, 0.08f);
  std::mt19937_64 rng(2);
  std::normal_distribution<float> g(0.0f, 2.0f);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<float> obs(38);
    for (float& o : obs) o = g(rng);
    std::vector<float> mean(4);
    std::vector<float> xn(38);
    m.Normalize(obs.data(), xn.data());
    m.ForwardNormalized(xn.data(), mean.data());
    std::vector<double> ref = Reference(m, obs);
    std::vector<float> act(4);
    m.Forward(obs.data(), act.data());
    for (int i = 0; i < 4; ++i) {
      worst = std::max(worst, std::abs(mean[std::size_t(i)] - ref[std::size_t(i)]));
      EXPECT_FLOAT_EQ(act[std::size_t(i)], std::clamp(mean[std::size_t(i)], -1.0f, 1.0f));
    }
  }
  // Float32 through 256-wide layers: measured worst ~1e-6; Eigen's fast tanh adds a few ulps.
  EXPECT_LT(worst, 2e-5);
}

TEST(MlpTest, ActionIsClippedAndNormalizationIsClipped) {
  Mlp m({2, 3, 1});
  // Output = bias 5 regardless of input: the action must be clipped to 1.
  auto p = m.params();
  p[p.size() - 1] = 5.0f;
  float obs[2] = {0.0f, 0.0f}, act[1];
  m.Forward(obs, act);
  EXPECT_EQ(act[0], 1.0f);
  p[p.size() - 1] = -5.0f;
  m.Forward(obs, act);
  EXPECT_EQ(act[0], -1.0f);

  ObsNormalization n{{1.0f, -2.0f}, {4.0f, 0.0f}, 1e-8f, 10.0f};
  m.SetNormalization(n);
  float in[2] = {3.0f, 5.0f}, out[2];
  m.Normalize(in, out);
  EXPECT_NEAR(out[0], 1.0f, 1e-6);  // (3-1)/2
  EXPECT_EQ(out[1], 10.0f);         // 7/sqrt(1e-8) clipped to +10
}

TEST(MlpTest, ForwardDoesNotAllocate) {
  Mlp m = RandomMlp({38, 256, 256, 4}, 3, 0.05f);
  std::vector<float> obs(38, 0.3f), act(4);
  m.Forward(obs.data(), act.data());  // warm-up
  const long before = g_allocs.load();
  for (int i = 0; i < 100; ++i) m.Forward(obs.data(), act.data());
  EXPECT_EQ(g_allocs.load(), before);
}

TEST(MlpTest, RejectsBadSizes) {
  EXPECT_THROW(Mlp({4}), std::invalid_argument);
  EXPECT_THROW(Mlp({4, 0, 2}), std::invalid_argument);
  Mlp m({3, 2});
  std::vector<float> wrong(5);
  EXPECT_THROW(m.SetParams(wrong), std::invalid_argument);
  EXPECT_THROW(m.SetNormalization({{0.f, 0.f}, {1.f, 1.f}}), std::invalid_argument);
}

}  // namespace
}  // namespace autodig::policy

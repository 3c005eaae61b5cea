// Tests sim/soil/src/terrain.cc: interpolation, dirty rectangle, angle-of-repose relaxation.
#include "autodig/soil/terrain.h"

#include <gtest/gtest.h>

#include <cmath>

namespace autodig::soil {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A square 41 x 41 grid (1.025 m) so a centred spike has all four mirror symmetries.
PoolParams Square() {
  PoolParams p;
  p.x_min = 0.0, p.x_max = 41 * 0.025, p.y_min = -0.5, p.y_max = -0.5 + 41 * 0.025;
  return p;
}

TEST(Terrain, GridMatchesPoolAndHeightfieldLayout) {
  TerrainGrid g(PoolParams{}, 35 * kDeg);
  EXPECT_EQ(g.nx(), 56);
  EXPECT_EQ(g.ny(), 88);
  EXPECT_EQ(g.max_step(), int(std::floor(0.025 * std::tan(35 * kDeg) / 1e-4)));  // 175
  EXPECT_NEAR(g.CellX(0), 0.3625, 1e-12);
  EXPECT_NEAR(g.CellY(87), 1.3375, 1e-12);
  int ix, iy;
  ASSERT_TRUE(g.CellOf(0.36, -0.84, &ix, &iy));
  EXPECT_EQ(ix, 0);
  EXPECT_EQ(iy, 0);
  EXPECT_FALSE(g.Contains(0.34, 0.0));
}

TEST(Terrain, BilinearHeightAndGradient) {
  TerrainGrid g(Square(), 35 * kDeg);
  std::vector<std::int32_t> h(g.size());
  // A plane z = floor + 0.1 x + 0.05 y (in quanta at cell centres) is reproduced exactly.
  for (int iy = 0; iy < g.ny(); ++iy)
    for (int ix = 0; ix < g.nx(); ++ix)
      h[g.Index(ix, iy)] =
          std::int32_t(std::lround((0.1 * g.CellX(ix) + 0.05 * (g.CellY(iy) + 0.5)) / 1e-4));
  g.Assign(h);
  std::array<double, 2> grad;
  const double z = g.HeightAt(0.4012, 0.0371, &grad);
  EXPECT_NEAR(z, g.floor_z() + 0.1 * 0.4012 + 0.05 * (0.0371 + 0.5), 1.5e-4);
  EXPECT_NEAR(grad[0], 0.1, 0.01);
  EXPECT_NEAR(grad[1], 0.05, 0.01);
  EXPECT_NEAR(g.HeightAt(g.CellX(7), g.CellY(9)), g.floor_z() + g.At(7, 9) * 1e-4, 1e-12);
}

TEST(Terrain, DirtyRectangleCoversChanges) {
  TerrainGrid g(PoolParams{}, 35 * kDeg);
  g.TakeDirtyRect();
  EXPECT_TRUE(g.dirty_rect().Empty());
  g.Add(g.Index(3, 5), 10);
  g.Add(g.Index(10, 2), -10);
  const CellRect r = g.TakeDirtyRect();
  EXPECT_EQ(r.ix0, 3);
  EXPECT_EQ(r.ix1, 11);
  EXPECT_EQ(r.iy0, 2);
  EXPECT_EQ(r.iy1, 6);
  EXPECT_TRUE(g.TakeDirtyRect().Empty());
  std::vector<float> hf(g.size(), -1.0f);
  g.WriteNormalized(hf.data(), r, 0.6);
  EXPECT_NEAR(hf[g.Index(3, 5)], 10 * 1e-4 / 0.6, 1e-7);
  EXPECT_EQ(hf[g.Index(10, 2)], 0.0f);   // -10 quanta clamps to the floor
  EXPECT_EQ(hf[g.Index(11, 2)], -1.0f);  // outside the rectangle: untouched
}

TEST(Terrain, SpikeSpreadsUntilStableAndConservesMass) {
  TerrainGrid g(Square(), 35 * kDeg);
  std::vector<std::int32_t> h(g.size(), 1000);
  h[g.Index(20, 20)] += 3000;  // a 30 cm spike on a 10 cm layer
  g.Assign(h);
  const std::int64_t before = g.Sum();
  g.Activate(g.Index(20, 20));
  const int passes = g.RelaxToRest();
  EXPECT_GT(passes, 1);
  EXPECT_EQ(g.Sum(), before);
  EXPECT_LE(g.MaxExcess(), 0);  // every 4-neighbour difference <= dh_max
  EXPECT_LT(g.At(20, 20), 4000);
  // Symmetric input, symmetric output (x and y mirrors and the diagonal).
  for (int iy = 0; iy < g.ny(); ++iy)
    for (int ix = 0; ix < g.nx(); ++ix) {
      ASSERT_EQ(g.At(ix, iy), g.At(40 - ix, iy));
      ASSERT_EQ(g.At(ix, iy), g.At(ix, 40 - iy));
      ASSERT_EQ(g.At(ix, iy), g.At(iy, ix));
    }
  // Deterministic.
  TerrainGrid g2(Square(), 35 * kDeg);
  g2.Assign(h);
  g2.Activate(g2.Index(20, 20));
  g2.RelaxToRest();
  EXPECT_EQ(g.raw(), g2.raw());
}

TEST(Terrain, StableConeIsUnchanged) {
  TerrainGrid g(Square(), 35 * kDeg);
  std::vector<std::int32_t> h(g.size());
  for (int iy = 0; iy < g.ny(); ++iy)
    for (int ix = 0; ix < g.nx(); ++ix) {
      const double r = std::hypot(ix - 20.0, iy - 20.0) * 0.025;
      h[g.Index(ix, iy)] =
          std::int32_t(std::lround(std::max(0.0, 0.3 - 0.5 * std::tan(35 * kDeg) * r) / 1e-4));
    }
  g.Assign(h);
  ASSERT_LE(g.MaxExcess(), 0);
  g.ActivateAll();
  g.RelaxToRest();
  EXPECT_EQ(g.raw(), h);
}

TEST(Terrain, BudgetCarriesLeftoversToLaterCalls) {
  TerrainGrid g(Square(), 35 * kDeg);
  std::vector<std::int32_t> h(g.size(), 0);
  for (int i = 0; i < 10; ++i) h[g.Index(5 + 3 * i, 20)] = 2500;
  g.Assign(h);
  g.ActivateAll();
  g.Relax(1, 50);
  EXPECT_GT(g.active_count(), 0);
  for (int k = 0; k < 100000 && g.active_count() > 0; ++k) g.Relax(2, 64);
  EXPECT_EQ(g.active_count(), 0);
  EXPECT_LE(g.MaxExcess(), 0);
  EXPECT_EQ(g.Sum(), 25000);
}

TEST(Terrain, BlockedCellsDoNotReceive) {
  TerrainGrid g(Square(), 35 * kDeg);
  std::vector<std::int32_t> h(g.size(), 0);
  h[g.Index(20, 20)] = 2000;
  g.Assign(h);
  g.SetBlocked(g.Index(21, 20), true);
  g.Activate(g.Index(20, 20));
  g.Relax(1, 10);
  EXPECT_EQ(g.At(21, 20), 0);
  EXPECT_GT(g.At(19, 20), 0);
}

}  // namespace
}  // namespace autodig::soil

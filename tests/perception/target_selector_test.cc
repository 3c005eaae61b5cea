// Tests perception/target_selector.h: each filter of the spatial stage on hand-made maps, the
// score terms, the temporal stage's confirmation / association / dropout / replacement rules,
// and the three selectors end to end on noisy scans.
#include "autodig/perception/target_selector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "synthetic_pile.h"

namespace autodig::perception {
namespace {

const GridGeometry kGrid = ElevationMapConfig{}.Grid();
constexpr double kFloor = -1.0;

// A ridge along Y, crest at cell column 8 (X = 1.15 m), thickness 0.5 m at the crest, flanks of
// `slope_deg`.
ElevationMap Ridge(double slope_deg) {
  const double k = std::tan(slope_deg * M_PI / 180.0), x0 = kGrid.CellX(8);
  return testing::MakeMap(
      kGrid, [&](double x, double) { return kFloor + std::max(0.0, 0.5 - k * std::abs(x - x0)); });
}

int Count(const std::vector<std::uint8_t>& v) {
  int n = 0;
  for (auto x : v) n += x != 0;
  return n;
}

TEST(HighestSelector, PicksTheHighestValidCell) {
  ElevationMap m = testing::MakeMap(kGrid, [](double x, double y) { return -0.9 + 0.01 * x; });
  m.surface[kGrid.Index(4, 7)] = -0.6;
  m.surface[kGrid.Index(9, 9)] = -0.55;
  m.count[kGrid.Index(9, 9)] = 2;  // too few points: invalid, must be ignored
  UpdateValidity(&m, 3, 0.7);
  HighestSelector h;
  auto t = h.Update(m);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->cell_ix, 4);
  EXPECT_EQ(t->cell_iy, 7);
  EXPECT_NEAR(t->position.x(), kGrid.CellX(4), 1e-12);
  EXPECT_NEAR(t->position.y(), kGrid.CellY(7), 1e-12);
  EXPECT_DOUBLE_EQ(t->position.z(), -0.6);
  EXPECT_FALSE(h.Update(ElevationMap::Empty(kGrid, kFloor)));
}

TEST(Candidates, OpeningRemovesSpecks) {
  ElevationMap m = testing::MakeMap(kGrid, [](double, double) { return kFloor; });
  m.surface[kGrid.Index(5, 5)] = -0.6;  // one tall cell
  for (int ix = 10; ix < 12; ++ix)      // a 2x2 blob
    for (int iy = 10; iy < 12; ++iy) m.surface[kGrid.Index(ix, iy)] = -0.6;
  CandidateDebug d;
  EXPECT_TRUE(ComputeCandidates(m, {}, &d).empty());
  EXPECT_EQ(Count(d.raw_mask), 5);
  EXPECT_EQ(Count(d.mask), 0);
  // Without the opening both survive the mask but fail the component size filter / slope.
  CandidateConfig no_open;
  no_open.open_kernel_cells = 1;
  no_open.close_kernel_cells = 1;
  no_open.min_component_cells = 1;
  ComputeCandidates(m, no_open, &d);
  EXPECT_EQ(Count(d.mask), 5);
}

TEST(Candidates, ClosingFillsAPinhole) {
  ElevationMap m = Ridge(30.0);
  const int hole = kGrid.Index(6, 11);
  m.valid[hole] = 0;  // an unobserved cell inside the pile
  CandidateDebug d;
  ComputeCandidates(m, {}, &d);
  EXPECT_FALSE(d.raw_mask[hole]);
  EXPECT_TRUE(d.mask[hole]);
  EXPECT_FALSE(d.eligible[hole]);  // no height there: never a target
}

TEST(Candidates, ConfidenceAndSupportThresholdsGateTheMask) {
  ElevationMap m = Ridge(30.0);
  for (int ix = 0; ix < 8; ++ix)
    for (int iy = 0; iy < kGrid.ny; ++iy) m.confidence[kGrid.Index(ix, iy)] = 0.65;
  CandidateDebug d;
  const auto c = ComputeCandidates(m, {}, &d);
  ASSERT_FALSE(c.empty());
  for (const Candidate& x : c) EXPECT_GT(x.ix, 8);
  for (int ix = 0; ix < 8; ++ix) EXPECT_FALSE(d.raw_mask[kGrid.Index(ix, 11)]);
  // Point support below 3 also drops cells from the mask (even if marked valid by hand).
  ElevationMap m2 = Ridge(30.0);
  for (auto& n : m2.count) n = 2;
  ComputeCandidates(m2, {}, &d);
  EXPECT_EQ(Count(d.raw_mask), 0);
}

TEST(Candidates, SlopeWindowAdmitsThirtyNotSixtyDegreesOrFlat) {
  CandidateDebug d;
  const auto c30 = ComputeCandidates(Ridge(30.0), {}, &d);
  ASSERT_FALSE(c30.empty());
  for (const Candidate& x : c30) EXPECT_NEAR(x.slope_rad * 180 / M_PI, 30.0, 1e-6);
  // 60-degree flanks: the mask and the interior exist, but no cell passes the slope test.
  const auto c60 = ComputeCandidates(Ridge(60.0), {}, &d);
  EXPECT_GT(Count(d.mask), 0);
  EXPECT_TRUE(c60.empty());
  EXPECT_EQ(Count(d.eligible), 0);
  // A flat plateau 0.3 m thick: a clean pile mask, slope 0 everywhere inside.
  ElevationMap plateau = testing::MakeMap(kGrid, [](double x, double y) {
    return (std::abs(x - 1.15) < 0.36 && std::abs(y - 0.25) < 0.36) ? kFloor + 0.3 : kFloor;
  });
  EXPECT_TRUE(ComputeCandidates(plateau, {}, &d).empty());
  EXPECT_EQ(Count(d.mask), 49);
}

TEST(Candidates, RelativeHeightAndClearanceBounds) {
  CandidateConfig cfg;
  CandidateDebug d;
  const ElevationMap m = Ridge(30.0);
  const auto c = ComputeCandidates(m, cfg, &d);
  ASSERT_FALSE(c.empty());
  for (const Candidate& x : c) {
    EXPECT_GE(x.rel_height, 0.15);
    EXPECT_LE(x.rel_height, 0.80);
    EXPECT_GE(x.clearance_m, 0.15);
    EXPECT_NE(x.ix, 8);  // the crest has relative height 1
  }
  // The mask's outer ring (clearance 0.1 m) and the map's edge rows are never eligible.
  for (int i = 0; i < kGrid.size(); ++i) {
    if (d.mask[i] && d.clearance_m[i] < 0.15) {
      EXPECT_FALSE(d.eligible[i]) << i;
    }
  }
  EXPECT_NEAR(d.clearance_m[kGrid.Index(2, 11)], 0.1, 1e-6);  // first mask column
  for (int ix = 0; ix < kGrid.nx; ++ix) EXPECT_FALSE(d.eligible[kGrid.Index(ix, 0)]);
  // Thickness at column 8 +- 6 is 0.154 m (in the mask), +- 7 is 0.096 m (not).
  EXPECT_TRUE(d.mask[kGrid.Index(2, 11)]);
  EXPECT_FALSE(d.mask[kGrid.Index(1, 11)]);
}

TEST(Candidates, ScoreFollowsTheDocumentedTerms) {
  CandidateConfig cfg;
  const ElevationMap m = Ridge(30.0);
  const auto c = ComputeCandidates(m, cfg);
  // Cell (10, 11): two columns from the crest, on a plane.
  const Candidate* x = nullptr;
  for (const Candidate& k : c) {
    if (k.ix == 10 && k.iy == 11) x = &k;
  }
  ASSERT_NE(x, nullptr);
  const double thick = 0.5 - 0.2 * std::tan(M_PI / 6);
  const double h = thick / 0.5, conf = 0.95;
  const double e = std::min(1.0, x->clearance_m / 0.40);
  const double rel = thick / 0.5;
  const double rh = 1.0 - std::abs(rel - 0.475) / 0.325;
  const double expected = 0.35 * h + 0.25 * conf + 0.20 * e + 0.10 * rh;
  EXPECT_NEAR(x->rel_height, rel, 1e-9);
  EXPECT_NEAR(x->roughness_m, 0.0, 1e-9);
  EXPECT_NEAR(x->score, expected, 1e-9);
  EXPECT_NEAR(x->position.z(), kFloor + thick, 1e-9);  // plane fit at the centre
  EXPECT_NEAR(x->position.x(), kGrid.CellX(10), 1e-12);
}

TEST(Candidates, RoughnessLowersTheScoreSymmetryOtherwise) {
  ElevationMap m = Ridge(30.0);
  CandidateDebug smooth, rough;
  ComputeCandidates(m, {}, &smooth);
  // Mirror cells (8 - k, iy) and (8 + k, iy) score the same on the clean ridge.
  // (Up to the float32 distance transform behind the clearance.)
  EXPECT_NEAR(smooth.score[kGrid.Index(6, 11)], smooth.score[kGrid.Index(10, 11)], 1e-6);
  for (int ix = 0; ix < 8; ++ix)
    for (int iy = 0; iy < kGrid.ny; ++iy)
      m.surface[kGrid.Index(ix, iy)] += ((ix + iy) % 2 ? 0.02 : -0.02);
  ComputeCandidates(m, {}, &rough);
  EXPECT_LT(rough.score[kGrid.Index(6, 11)], smooth.score[kGrid.Index(6, 11)] - 0.01);
  EXPECT_NEAR(rough.score[kGrid.Index(10, 11)], smooth.score[kGrid.Index(10, 11)], 1e-9);
}

TEST(Candidates, MinScoreFilters) {
  CandidateConfig cfg;
  cfg.min_score = 0.0;
  const auto all = ComputeCandidates(Ridge(30.0), cfg);
  cfg.min_score = 0.70;
  const auto high = ComputeCandidates(Ridge(30.0), cfg);
  EXPECT_LT(high.size(), all.size());
  for (const Candidate& x : high) EXPECT_GE(x.score, 0.70);
}

// --- temporal stage -------------------------------------------------------------------------

Candidate Cand(int ix, int iy, double score) {
  Candidate c;
  c.ix = ix;
  c.iy = iy;
  c.score = score;
  c.position = {kGrid.CellX(ix), kGrid.CellY(iy), -0.8};
  return c;
}

TEST(TemporalTracker, ConfirmsAfterThreeAssociatedFrames) {
  TemporalTracker t;
  EXPECT_FALSE(t.Update({Cand(5, 5, 0.6)}));
  EXPECT_FALSE(t.Update({Cand(6, 6, 0.6)}));  // within three cells: same target
  auto out = t.Update({Cand(5, 6, 0.6)});
  ASSERT_TRUE(out);
  EXPECT_EQ(out->cell_ix, 5);  // the location first proposed
  EXPECT_EQ(out->cell_iy, 5);
  // Alternating far-apart candidates never confirm.
  t.Reset();
  for (int k = 0; k < 10; ++k)
    EXPECT_FALSE(t.Update({k % 2 ? Cand(2, 2, 0.6) : Cand(12, 18, 0.6)}));
}

TEST(TemporalTracker, AssociatedCandidatesKeepTheCellAndRefreshTheScore) {
  TemporalTracker t;
  for (int k = 0; k < 3; ++k) t.Update({Cand(5, 5, 0.6)});
  auto out = t.Update({Cand(6, 7, 0.9)});  // sqrt(5) cells away: associated
  ASSERT_TRUE(out);
  EXPECT_EQ(out->cell_ix, 5);
  EXPECT_EQ(out->cell_iy, 5);
  EXPECT_DOUBLE_EQ(out->score, 0.9);
  EXPECT_EQ(t.dropout_frames(), 0);
  // Exactly three cells is still associated; (8, 6) is sqrt(10) > 3: a dropout frame.
  t.Update({Cand(8, 5, 0.6)});
  EXPECT_EQ(t.dropout_frames(), 0);
  t.Update({Cand(8, 6, 0.6)});
  EXPECT_EQ(t.dropout_frames(), 1);
}

TEST(TemporalTracker, RetainsThroughTenDropoutFramesNotEleven) {
  TemporalTracker t;
  for (int k = 0; k < 3; ++k) t.Update({Cand(5, 5, 0.6)});
  for (int k = 0; k < 10; ++k) {
    auto out = t.Update({});
    ASSERT_TRUE(out) << k;
    EXPECT_EQ(out->cell_ix, 5);
  }
  EXPECT_FALSE(t.Update({}));
  EXPECT_FALSE(t.tracking());
  // Re-acquisition needs confirmation again.
  EXPECT_FALSE(t.Update({Cand(9, 9, 0.6)}));
  EXPECT_FALSE(t.Update({Cand(9, 9, 0.6)}));
  EXPECT_TRUE(t.Update({Cand(9, 9, 0.6)}));
}

TEST(TemporalTracker, ReplacementNeedsMarginAndConfirmation) {
  TemporalTracker t;
  for (int k = 0; k < 3; ++k) t.Update({Cand(5, 5, 0.5)});
  // Only 0.08 better: never replaces.
  for (int k = 0; k < 20; ++k)
    EXPECT_EQ(t.Update({Cand(5, 5, 0.5), Cand(12, 15, 0.58)})->cell_ix, 5);
  // 0.15 better but interrupted after two frames: no switch.
  t.Update({Cand(5, 5, 0.5), Cand(12, 15, 0.65)});
  t.Update({Cand(5, 5, 0.5), Cand(12, 15, 0.65)});
  t.Update({Cand(5, 5, 0.5)});
  t.Update({Cand(5, 5, 0.5), Cand(12, 15, 0.65)});
  EXPECT_EQ(t.Update({Cand(5, 5, 0.5), Cand(12, 15, 0.65)})->cell_ix, 5);
  EXPECT_EQ(t.switches(), 0);
  // Third consecutive frame: replaced, however far away it is.
  auto out = t.Update({Cand(5, 5, 0.5), Cand(12, 15, 0.65)});
  ASSERT_TRUE(out);
  EXPECT_EQ(out->cell_ix, 12);
  EXPECT_EQ(out->cell_iy, 15);
  EXPECT_EQ(t.switches(), 1);
  t.Reset();
  EXPECT_FALSE(t.tracking());
  EXPECT_EQ(t.switches(), 0);
}

// --- selectors on noisy scans ---------------------------------------------------------------

TEST(Selectors, NoisyPileSequence) {
  ElevationMapConfig mc;
  ElevationMapBuilder builder(mc);
  testing::PileSpec pile;
  testing::ScanNoise noise;
  std::mt19937_64 rng(11);
  HighestSelector h;
  SpatialOnlySelector s;
  TemporalTargetSelector f;
  int h_out = 0, s_out = 0, f_out = 0;
  std::optional<Target> first_f;
  double max_f_xy_move = 0.0;
  for (int k = 0; k < 30; ++k) {
    const ElevationMap m = builder.Build(testing::SampleCloud(pile, mc.Grid(), noise, rng));
    h_out += h.Update(m).has_value();
    s_out += s.Update(m).has_value();
    auto t = f.Update(m);
    if (k < 2) {
      EXPECT_FALSE(t) << "confirmation takes three frames";
    }
    if (!t) continue;
    ++f_out;
    if (!first_f) first_f = t;
    max_f_xy_move = std::max(max_f_xy_move, (t->position - first_f->position).head<2>().norm());
    // The target lies on the pile's flank, its height near the true surface.
    EXPECT_NEAR(t->position.z(), pile.SurfaceZ(t->position.x(), t->position.y()), 0.03);
  }
  EXPECT_EQ(h_out, 30);
  EXPECT_EQ(s_out, 30);
  EXPECT_EQ(f_out, 28);
  EXPECT_EQ(max_f_xy_move, 0.0);
  f.Reset();
  EXPECT_FALSE(f.tracker().tracking());
}

TEST(SelectorConfig, ShippedYamlEqualsDefaultsAndErrorsNameTheKey) {
  const SelectorConfig c = LoadSelectorConfig(core::AssetPath("perception/selector.yaml"));
  EXPECT_EQ(core::ConfigToYaml(c), core::ConfigToYaml(SelectorConfig{}));
  try {
    core::LoadConfigFromString<SelectorConfig>("candidates:\n  min_scor: 0.5\n", "sel.yaml");
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("candidates.min_scor"), std::string::npos) << e.what();
  }
  EXPECT_THROW(core::LoadConfigFromString<SelectorConfig>("temporal:\n  confirm_frames: 0\n"),
               core::ConfigError);
  CandidateConfig even;
  even.open_kernel_cells = 4;
  EXPECT_THROW(even.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace autodig::perception

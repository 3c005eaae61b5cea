// Tests eval/target_study.h on synthetic static sequences: a noisy pile (Gaussian mounds, range
// noise, occlusions, spikes) where Highest and Spatial Only jump often and the temporal
// selector rarely; the jump metric on hand-made targets; JSON, table and plot outputs.
#include "autodig/eval/target_study.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <sstream>

#include "../perception/synthetic_pile.h"
#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::eval {
namespace {

using perception::ElevationMapBuilder;
using perception::ElevationMapConfig;
using perception::Sequence;
namespace pt = perception::testing;

// "Reset" r in {0, 1, 2}, surface initial or depressed (a dent in the pile's top).
Sequence SyntheticSequence(int reset, bool depressed, int frames, std::uint64_t seed) {
  ElevationMapConfig cfg;
  ElevationMapBuilder builder(cfg);
  const char* tag = depressed ? "C" : "I";
  Sequence s = Sequence::For(cfg, builder.ground(),
                             "R" + std::to_string(reset + 1) + " " + tag + " (synthetic)");
  pt::PileSpec pile;
  pile.mounds = {pt::Mound{1.05 + 0.1 * reset, 0.1 + 0.15 * reset, 0.38 + 0.03 * reset, 0.33},
                 pt::Mound{1.5, -0.3 + 0.2 * reset, 0.22, 0.25}};
  if (depressed) pile.mounds.push_back(pt::Mound{pile.mounds[0].x, pile.mounds[0].y, -0.15, 0.15});
  pt::ScanNoise noise;
  std::mt19937_64 rng(seed);
  for (int k = 0; k < frames; ++k) {
    perception::SequenceFrame f;
    f.stamp_s = 0.15 * k;
    f.map = builder.Build(pt::SampleCloud(pile, cfg.Grid(), noise, rng), f.stamp_s);
    s.frames.push_back(std::move(f));
  }
  return s;
}

std::vector<Sequence> SixSequences(int frames) {
  std::vector<Sequence> v;
  for (int r = 0; r < 3; ++r)
    for (bool d : {false, true}) v.push_back(SyntheticSequence(r, d, frames, 100 + 2 * r + d));
  return v;
}

TEST(TargetStudy, TemporalSelectorJumpsFarLessThanBaselines) {
  constexpr int kFrames = 120;
  const auto seqs = SixSequences(kFrames);
  const StudyResult r = RunTargetStudy(seqs, StudyOptions{});
  std::ostringstream table;
  PrintTable(r, table);
  std::printf("%s", table.str().c_str());
  ASSERT_EQ(r.sequences.size(), 6u);
  EXPECT_EQ(r.total_frames, 6 * kFrames);
  // The baselines answer every frame: pairs = frames - 1 per sequence.
  EXPECT_EQ(r.total[kHighest].outputs, 6 * kFrames);
  EXPECT_EQ(r.total[kHighest].pairs, 6 * (kFrames - 1));
  EXPECT_EQ(r.total[kSpatial].pairs, 6 * (kFrames - 1));
  // The temporal selector misses its two confirmation frames per sequence, little else.
  EXPECT_LE(r.total[kTemporal].outputs, 6 * (kFrames - 2));
  EXPECT_GE(r.total[kTemporal].OutputFraction(), 0.95);
  // Stability: the baselines jump in a large share of pairs, the temporal selector almost never.
  EXPECT_GT(r.total[kHighest].jumps, r.total[kHighest].pairs / 10);
  EXPECT_GT(r.total[kSpatial].jumps, r.total[kSpatial].pairs / 10);
  EXPECT_LE(r.total[kTemporal].jumps, 3);
  EXPECT_GT(r.total[kHighest].jumps, 20 * (r.total[kTemporal].jumps + 1));
  // Sixteen variants, all close to the base setting's output fraction.
  ASSERT_EQ(r.variants.size(), 16u);
  for (const VariantResult& v : r.variants) {
    EXPECT_EQ(v.frames, 6 * kFrames);
    EXPECT_GE(v.OutputFraction(), 0.9) << v.label;
    EXPECT_EQ(v.sequence_mean_xyz_m.size(), 6u);
    EXPECT_LT(v.mean_xyz_m, 0.05) << v.label;
  }
  // Well under a millisecond per frame on 17 x 23 maps.
  for (int m = 0; m < kNumMethods; ++m) {
    EXPECT_LT(r.total[m].MedianTimeUs(), 1000.0) << kMethodNames[m];
    EXPECT_EQ(int(r.total[m].frame_time_us.size()), 6 * kFrames);
  }
}

TEST(TargetStudy, HistoryResetsPerSequence) {
  const Sequence a = SyntheticSequence(0, false, 40, 1), b = SyntheticSequence(1, true, 40, 2);
  const StudyResult both = RunTargetStudy(std::vector<Sequence>{a, b}, StudyOptions{});
  const StudyResult alone = RunTargetStudy(std::vector<Sequence>{b}, StudyOptions{});
  for (int m = 0; m < kNumMethods; ++m) {
    EXPECT_EQ(both.sequences[1].targets[m], alone.sequences[0].targets[m]) << kMethodNames[m];
    EXPECT_EQ(both.sequences[1].method[m].jumps, alone.sequences[0].method[m].jumps);
  }
  EXPECT_EQ(both.variants[5].sequence_mean_xyz_m[1], alone.variants[5].sequence_mean_xyz_m[0]);
}

// Highest on maps whose single high cell moves by hand: the metric counts XY changes above
// 0.1 m between consecutive frames that both have an output, and never bridges a gap.
TEST(TargetStudy, JumpMetricOnHandMadeTargets) {
  ElevationMapConfig cfg;
  const auto g = cfg.Grid();
  Sequence s = Sequence::For(cfg, perception::GroundModel(cfg), "hand");
  // Cell of the peak per frame; -1 = empty map (no output).
  const std::vector<std::pair<int, int>> peaks = {{5, 5}, {6, 5}, {6, 5}, {8, 5}, {-1, 0},
                                                  {2, 2}, {2, 3}, {9, 9}, {9, 9}};
  for (auto [ix, iy] : peaks) {
    perception::SequenceFrame f;
    f.map = ix < 0 ? perception::ElevationMap::Empty(g, -1.0)
                   : pt::MakeMap(g, [](double, double) { return -0.9; });
    if (ix >= 0) f.map.surface[g.Index(ix, iy)] = -0.6;
    s.frames.push_back(f);
  }
  StudyOptions o;
  o.run_variants = false;
  const StudyResult r = RunTargetStudy(std::vector<Sequence>{s}, o);
  const MethodStats& h = r.sequences[0].method[kHighest];
  EXPECT_EQ(h.outputs, 8);
  EXPECT_EQ(h.pairs, 6);  // the empty frame breaks (8,5)->(2,2)
  // 0.1 m (adjacent cells) is not above the threshold; 0.2 m and the 0.92 m move are.
  EXPECT_EQ(h.jumps, 2);
  EXPECT_EQ(h.large_jumps, 1);
  EXPECT_TRUE(r.variants.empty());
}

TEST(TargetStudy, WritesJsonTableAndPlots) {
  const auto seqs = SixSequences(24);
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("autodig_study_" + std::to_string(::getpid())))
          .string();
  std::filesystem::create_directories(dir);
  std::vector<std::string> files;
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    files.push_back(dir + "/seq" + std::to_string(i) + ".adseq");
    perception::WriteSequence(seqs[i], files.back());
  }
  const StudyResult r = RunTargetStudy(files, StudyOptions{});
  EXPECT_EQ(r.sequences[2].file, files[2]);
  WriteJson(r, dir + "/study.json");
  const std::string json = core::ReadFile(dir + "/study.json");
  for (const char* key :
       {"\"sequences\"", "\"total\"", "\"frames\"", "\"h_jumps\"", "\"s_jumps\"", "\"f_jumps\"",
        "\"h_pairs\"", "\"s_pairs\"", "\"f_pairs\"", "\"f_outputs\"", "\"variants\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  const std::size_t total = json.find("\"total\"");
  EXPECT_NE(json.find("\"h_jumps\": " + std::to_string(r.total[kHighest].jumps), total),
            std::string::npos);
  EXPECT_NE(json.find("\"f_outputs\": " + std::to_string(r.total[kTemporal].outputs), total),
            std::string::npos);
  std::ostringstream table;
  PrintTable(r, table);
  EXPECT_NE(table.str().find("Paper total"), std::string::npos);
  EXPECT_NE(table.str().find("R3 C (synthetic)"), std::string::npos);
  const std::string png = WritePlots(r, files, dir + "/plots");
  const std::string bytes = core::ReadFile(png);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  if (const char* keep = std::getenv("AUTODIG_KEEP_PLOTS"))
    std::filesystem::copy_file(png, keep, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(WritePlots(r, std::vector<Sequence>{}, dir), std::invalid_argument);
}

TEST(TargetStudy, OptionsLoadFromShippedYaml) {
  const StudyOptions o = LoadStudyOptions(core::AssetPath("perception/target_study.yaml"),
                                          core::AssetPath("perception/selector.yaml"));
  EXPECT_DOUBLE_EQ(o.jump_threshold_m, 0.10);
  EXPECT_DOUBLE_EQ(o.max_jump_m, 0.30);
  EXPECT_EQ(o.selector.temporal.confirm_frames, 3);
  EXPECT_THROW(LoadStudyOptions("/nonexistent.yaml", ""), core::ConfigError);
}

}  // namespace
}  // namespace autodig::eval

namespace autodig::eval {
namespace {
TEST(MethodStats, TimeStatistics) {
  MethodStats s;
  s.frame_time_us = {5, 1, 3, 2, 4};
  EXPECT_DOUBLE_EQ(s.MedianTimeUs(), 3);
  EXPECT_DOUBLE_EQ(s.MaxTimeUs(), 5);
  EXPECT_DOUBLE_EQ(s.PercentileTimeUs(0.99), 5);
  EXPECT_DOUBLE_EQ(s.PercentileTimeUs(0.0), 1);
  EXPECT_DOUBLE_EQ(s.PercentileTimeUs(0.4), 2);
  s.frame_time_us.push_back(10);
  EXPECT_DOUBLE_EQ(s.MedianTimeUs(), 3.5);
}
}  // namespace
}  // namespace autodig::eval

// Tests perception/sequence.h: round trip, and clear errors for damaged files.
#include "autodig/perception/sequence.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "autodig/core/files.h"
#include "synthetic_pile.h"

namespace autodig::perception {
namespace {

Sequence MakeSequence(int frames) {
  ElevationMapConfig cfg;
  ElevationMapBuilder builder(cfg);
  Sequence s = Sequence::For(cfg, builder.ground(), "R1 I test seed=5");
  s.ground[3] = -0.97;
  testing::PileSpec pile;
  testing::ScanNoise noise;
  noise.cell_dropout = 0.2;  // plenty of empty (NaN) cells
  std::mt19937_64 rng(5);
  for (int k = 0; k < frames; ++k) {
    SequenceFrame f;
    f.stamp_s = 0.15 * k;
    f.joints = {0.1 * k, -0.2, 0.3, -0.4};
    f.tip = {1.0, 0.1 * k, -0.5};
    f.map = builder.Build(testing::SampleCloud(pile, cfg.Grid(), noise, rng), f.stamp_s);
    f.map.ground = s.ground;
    s.frames.push_back(std::move(f));
  }
  return s;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "." + std::to_string(::getpid()) + ".adseq"))
      .string();
}

void ExpectSameBits(double a, double b) {
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << a << " vs " << b;
}

TEST(Sequence, RoundTripIsExact) {
  const Sequence s = MakeSequence(4);
  const std::string path = TempPath("roundtrip");
  WriteSequence(s, path);
  const Sequence r = ReadSequence(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.name, s.name);
  EXPECT_TRUE(r.grid == s.grid);
  EXPECT_EQ(r.min_points, s.min_points);
  EXPECT_EQ(r.min_confidence, s.min_confidence);
  EXPECT_EQ(r.ground, s.ground);
  ASSERT_EQ(r.frames.size(), s.frames.size());
  int nan_cells = 0;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const SequenceFrame &a = s.frames[k], &b = r.frames[k];
    EXPECT_EQ(a.stamp_s, b.stamp_s);
    EXPECT_EQ(a.joints, b.joints);
    EXPECT_EQ(a.tip, b.tip);
    EXPECT_EQ(b.map.stamp_s, a.stamp_s);
    EXPECT_EQ(a.map.count, b.map.count);
    EXPECT_EQ(a.map.valid, b.map.valid);
    EXPECT_EQ(a.map.confidence, b.map.confidence);
    EXPECT_EQ(b.map.ground, s.ground);
    for (std::size_t i = 0; i < a.map.surface.size(); ++i) {
      ExpectSameBits(a.map.surface[i], b.map.surface[i]);
      nan_cells += std::isnan(b.map.surface[i]);
    }
  }
  EXPECT_GT(nan_cells, 0);
}

std::string ErrorOf(const std::string& bytes) {
  try {
    DecodeSequence(bytes, "/data/r1_i.adseq");
  } catch (const SequenceError& e) {
    return e.what();
  }
  return "";
}

TEST(Sequence, DamagedFilesGiveClearErrors) {
  const std::string good = EncodeSequence(MakeSequence(3));
  EXPECT_EQ(ErrorOf(good), "");
  // Truncated in the middle of frame 2.
  std::string e = ErrorOf(good.substr(0, good.size() - 5000));
  EXPECT_NE(e.find("/data/r1_i.adseq"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  // Truncated inside the header.
  e = ErrorOf(good.substr(0, 30));
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("header"), std::string::npos) << e;
  // Bad magic.
  std::string bad = good;
  bad[0] = 'X';
  e = ErrorOf(bad);
  EXPECT_NE(e.find("bad magic"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("").find("bad magic"), std::string::npos);
  // Wrong version.
  bad = good;
  bad[8] = 7;
  e = ErrorOf(bad);
  EXPECT_NE(e.find("version 7"), std::string::npos) << e;
  // A damaged frame tag.
  const std::size_t frame0 = good.find("FRAM");
  ASSERT_NE(frame0, std::string::npos);
  bad = good;
  bad[frame0] = 'Z';
  e = ErrorOf(bad);
  EXPECT_NE(e.find("frame 0"), std::string::npos) << e;
  // Extra bytes after the trailer.
  e = ErrorOf(good + "xx");
  EXPECT_NE(e.find("after the trailer"), std::string::npos) << e;
  // A missing file names the path.
  try {
    ReadSequence("/nonexistent/seq.adseq");
    FAIL();
  } catch (const SequenceError& err) {
    EXPECT_NE(std::string(err.what()).find("/nonexistent/seq.adseq"), std::string::npos);
  }
}

// Found by fuzz/sequence_fuzz: a NaN grid origin (or cell, or map setting) was read without
// complaint, giving a sequence whose frames fail EncodeSequence's grid check and whose cell
// lookups are meaningless. The header's doubles must be finite.
TEST(Sequence, NonFiniteHeaderValuesAreRejected) {
  const std::string good = EncodeSequence(MakeSequence(1));
  const double nan = std::nan(""), inf = HUGE_VAL;
  // Offsets in the header: x_min 16, y_min 24, cell 32, z_min 48, z_max 56, min_confidence 68.
  const std::pair<std::size_t, double> cases[] = {{16, nan}, {24, nan},  {32, inf},
                                                  {48, nan}, {56, -inf}, {68, nan}};
  for (const auto& [offset, value] : cases) {
    std::string bad = good;
    std::memcpy(bad.data() + offset, &value, sizeof value);
    const std::string e = ErrorOf(bad);
    EXPECT_NE(e.find("/data/r1_i.adseq"), std::string::npos) << offset << ": " << e;
    EXPECT_NE(e.find("finite"), std::string::npos) << offset << ": " << e;
  }
}

TEST(Sequence, WriterRejectsMismatchedFrames) {
  Sequence s = MakeSequence(2);
  s.frames[1].map.grid.nx = 5;
  EXPECT_THROW(EncodeSequence(s), SequenceError);
  s = MakeSequence(2);
  s.frames[0].map.count.pop_back();
  EXPECT_THROW(EncodeSequence(s), SequenceError);
}

}  // namespace
}  // namespace autodig::perception

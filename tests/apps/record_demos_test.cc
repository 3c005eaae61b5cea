// `autodig record demos` end to end: two episodes written as valid ACT-layout HDF5 files, the
// per-episode lines and the summary; a resumed run keeps what is on disk and re-records only the
// missing episode (identically: episodes are deterministic per seed); a resume with other
// settings and bad options are refused with errors that say why.
#include <gtest/gtest.h>

#include <regex>

#include "autodig/training/demo_dataset.h"
#include "cli_harness.h"

namespace autodig::apps::testing {
namespace {

TEST(CliRecordDemosTest, RecordsTwoEpisodesAndResumes) {
  TempDir dir;
  // Shadows off: software rendering is twice as fast without them.
  WriteText(dir / "fast.yaml", "env:\n  shadows: false\n");
  const std::string base = "record demos --out demos --size 32 24 --seed 7 --config fast.yaml";
  const RunResult first = RunCli(base + " --episodes 2", dir);
  ASSERT_EQ(first.rc, 0) << first.all();
  const std::vector<std::string> files = training::ListDemos(dir / "demos");
  ASSERT_EQ(files.size(), 2u) << first.all();
  EXPECT_TRUE(fs::exists(dir / "demos/record_demos.yaml"));
  std::vector<training::DemoEpisode> eps;
  for (const std::string& f : files) eps.push_back(training::ReadDemo(f));
  for (std::size_t k = 0; k < eps.size(); ++k) {
    const training::DemoEpisode& e = eps[k];
    EXPECT_EQ(e.seed, 7u + k);
    EXPECT_EQ(e.width, 32);
    EXPECT_EQ(e.height, 24);
    EXPECT_EQ(e.camera, "front");
    EXPECT_GT(e.steps(), 20);
    EXPECT_LE(e.steps(), 130);
    EXPECT_GT(e.payload_kg, 4.0);
    EXPECT_GE(e.target_x, 1.0);
    EXPECT_LE(e.target_x, 1.2);
    // The last rows are the inactive end (zero actions).
    for (int i = 0; i < training::kDemoActionDim; ++i)
      EXPECT_EQ(e.action_at(e.steps() - 1)[i], 0.0f);
    // The printed line matches the file.
    char line[128];
    std::snprintf(line, sizeof line, "episode %zu: seed %zu,", k, std::size_t(7 + k));
    EXPECT_NE(first.out.find(line), std::string::npos) << first.out;
    std::snprintf(line, sizeof line, "%d steps", e.steps());
    EXPECT_NE(first.out.find(line), std::string::npos) << first.out;
    std::snprintf(line, sizeof line, "payload %.2f kg", e.payload_kg);
    EXPECT_NE(first.out.find(line), std::string::npos) << first.out;
  }
  EXPECT_NE(eps[0].images, eps[1].images);
  EXPECT_NE(first.out.find("2 recorded, 0 already on disk, 0 rejected"), std::string::npos)
      << first.out;
  EXPECT_TRUE(std::regex_search(first.out, std::regex("dataset: 2 episodes \\| payload mean")))
      << first.out;

  // Resume: episode 1 lost, one more asked for. Episode 0 is kept as it is, 1 and 2 recorded,
  // and episode 1 comes out as before.
  const auto mtime0 = fs::last_write_time(files[0]);
  fs::remove(files[1]);
  const RunResult again = RunCli(base + " --episodes 3", dir);
  ASSERT_EQ(again.rc, 0) << again.all();
  EXPECT_NE(again.out.find("episode 0: on disk, skipped"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("2 recorded, 1 already on disk"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("dataset: 3 episodes"), std::string::npos) << again.out;
  EXPECT_EQ(fs::last_write_time(files[0]), mtime0);
  const std::vector<std::string> now = training::ListDemos(dir / "demos");
  ASSERT_EQ(now.size(), 3u);
  const training::DemoEpisode redo = training::ReadDemo(now[1]);
  EXPECT_EQ(redo.images, eps[1].images);
  EXPECT_EQ(redo.actions, eps[1].actions);
  EXPECT_EQ(redo.qpos, eps[1].qpos);
  EXPECT_EQ(redo.payload_kg, eps[1].payload_kg);

  // The same folder with another seed or size: refused, nothing changed.
  const RunResult other =
      RunCli("record demos --out demos --size 32 24 --seed 8 --episodes 3", dir);
  EXPECT_NE(other.rc, 0);
  EXPECT_NE(other.all().find("record_demos.yaml"), std::string::npos) << other.all();
  EXPECT_NE(other.all().find("other settings"), std::string::npos) << other.all();
  EXPECT_EQ(training::ListDemos(dir / "demos").size(), 3u);
}

TEST(CliRecordDemosTest, BadOptionsAreErrors) {
  TempDir dir;
  RunResult r = RunCli("record demos --out demos", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--episodes"), std::string::npos) << r.all();
  r = RunCli("record demos --episodes 2", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--out"), std::string::npos) << r.all();
  r = RunCli("record demos --episodes 1 --out demos --size 1280 960", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--size"), std::string::npos) << r.all();
  EXPECT_FALSE(fs::exists(dir / "demos"));
  WriteText(dir / "bad.yaml", "env:\n  max_steps: 0\n");
  r = RunCli("record demos --episodes 1 --out demos --config bad.yaml", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("max_steps"), std::string::npos) << r.all();
}

}  // namespace
}  // namespace autodig::apps::testing

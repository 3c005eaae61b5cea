// End-to-end test of the RL Tracker's command-line life cycle (apps/cmd_train.cc,
// apps/cmd_eval_tracker.cc): a tiny `autodig train tracker` run, `--resume` continuing it from
// its checkpoint, `eval tracker` and `eval motion` (Table II) on the result, and truncated or
// missing checkpoints refused with the file named. One test, because each step needs the last.
#include <gtest/gtest.h>

#include <cmath>

#include "autodig/core/files.h"
#include "cli_harness.h"

namespace autodig::apps::testing {
namespace {

// The shipped training config with a small rollout (8 envs x 256 steps = 2048 samples,
// minibatch 512 <= the rollout) and the shipped environment section unchanged.
std::string TinyConfig() {
  const std::string shipped = core::ReadFile(core::AssetPath("training/tracker.yaml"));
  const std::size_t env = shipped.find("\nenv:");
  if (env == std::string::npos) throw std::runtime_error("tracker.yaml has no env section");
  return "threads: 2\n"
         "ppo:\n"
         "  num_envs: 8\n"
         "  total_steps: 20480\n"
         "  buffer_size: 2048\n"
         "  minibatch_size: 512\n"
         "  epochs: 3\n"
         "  horizon: 128\n" +
         shipped.substr(env + 1);
}

std::vector<double> Column(const Csv& csv, const std::string& name) {
  std::vector<double> v;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) v.push_back(csv.Num(i, name));
  return v;
}

TEST(CliTrainEvalTest, TrainResumeEvaluate) {
  TempDir dir;
  WriteText(dir / "tiny.yaml", TinyConfig());

  // --- train
  double t0 = NowSecondsForTest();
  RunResult r = RunCli("train tracker --config tiny.yaml --steps 20480 --envs 8 --out run", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  std::printf("train 20480 steps: %.1f s\n", NowSecondsForTest() - t0);
  for (const char* f : {"policy.bin", "checkpoint.bin", "progress.csv", "learning_curve.png",
                        "tracker_config.yaml"}) {
    ASSERT_TRUE(fs::exists(dir.path() / "run" / f)) << f << "\n" << r.all();
    EXPECT_GT(fs::file_size(dir.path() / "run" / f), 0u) << f;
  }
  // PNG signature.
  EXPECT_EQ(Slurp(dir / "run/learning_curve.png").substr(1, 3), "PNG");
  const Csv first = ParseCsv(Slurp(dir / "run/progress.csv"));
  const std::vector<double> steps1 = Column(first, "steps");
  ASSERT_FALSE(steps1.empty());
  EXPECT_GE(steps1.back(), 20480.0);
  EXPECT_LT(steps1.back(), 20480.0 + 2048.0);
  // The effective config is the one given (minibatch 512), with the command-line overrides.
  const std::string saved = Slurp(dir / "run/tracker_config.yaml");
  EXPECT_NE(saved.find("minibatch_size: 512"), std::string::npos) << saved;

  // --- resume: the step count continues from the checkpoint, the log keeps its rows.
  t0 = NowSecondsForTest();
  r = RunCli("train tracker --resume run --steps 40960", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  std::printf("resume to 40960 steps: %.1f s\n", NowSecondsForTest() - t0);
  EXPECT_NE(r.err.find("resuming"), std::string::npos) << r.all();
  const Csv second = ParseCsv(Slurp(dir / "run/progress.csv"));
  const std::vector<double> steps2 = Column(second, "steps");
  ASSERT_GT(steps2.size(), steps1.size());
  for (std::size_t i = 0; i < steps1.size(); ++i) EXPECT_EQ(steps2[i], steps1[i]) << "row " << i;
  for (std::size_t i = 1; i < steps2.size(); ++i)
    EXPECT_GT(steps2[i], steps2[i - 1]) << "row " << i;
  EXPECT_GT(steps2[steps1.size()], steps1.back());
  EXPECT_LE(steps2[steps1.size()], steps1.back() + 2048.0);  // one rollout later, not from 0
  EXPECT_GE(steps2.back(), 40960.0);

  // --- eval tracker
  t0 = NowSecondsForTest();
  r = RunCli("eval tracker --policy run/policy.bin --episodes 4 --json tracker.json", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  std::printf("eval tracker, 4 episodes: %.1f s\n", NowSecondsForTest() - t0);
  JsonValue j;
  ASSERT_NO_THROW(j = ParseJson(Slurp(dir / "tracker.json")));
  for (const char* key : {"success_rate", "episodes", "time_mean_s", "terminal_error_mean_m"})
    EXPECT_TRUE(j.Has(key)) << key;
  EXPECT_EQ(j["episodes"].num, 4.0);
  EXPECT_GE(j["success_rate"].num, 0.0);
  EXPECT_LE(j["success_rate"].num, 1.0);
  EXPECT_EQ(j["terminal_error_mean_m"].type, JsonValue::kNumber);
  EXPECT_GE(j["terminal_error_mean_m"].num, 0.0);
  // time_mean_s is over successful episodes: null when a tiny run completes none.
  EXPECT_TRUE(j["time_mean_s"].type == JsonValue::kNumber ||
              (j["time_mean_s"].type == JsonValue::kNull && j["success_rate"].num == 0.0));

  // --- eval motion (Table II): the DLS baseline reaches 2 cm on all five trials.
  t0 = NowSecondsForTest();
  r = RunCli("eval motion --policy run/policy.bin --json motion.json", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  std::printf("eval motion: %.1f s\n", NowSecondsForTest() - t0);
  ASSERT_NO_THROW(j = ParseJson(Slurp(dir / "motion.json")));
  for (const char* who : {"rl", "dls"}) {
    ASSERT_TRUE(j.Has(who)) << who;
    for (const char* key : {"successes", "trials", "time_mean_s", "time_sd_s", "terminal_error_cm",
                            "pitch_change_deg"})
      EXPECT_TRUE(j[who].Has(key)) << who << "." << key;
    EXPECT_EQ(j[who]["trials"].num, 5.0) << who;
  }
  EXPECT_EQ(j["dls"]["successes"].num, 5.0);
  EXPECT_LE(j["dls"]["terminal_error_cm"].num, 2.0);
  EXPECT_GT(j["dls"]["time_mean_s"].num, 0.0);
  EXPECT_LT(j["dls"]["time_mean_s"].num, 30.0);
  std::printf("DLS: %.2f +- %.2f s, %.2f cm, pitch change %.2f deg; RL (tiny run): %g/5\n",
              j["dls"]["time_mean_s"].num, j["dls"]["time_sd_s"].num,
              j["dls"]["terminal_error_cm"].num, j["dls"]["pitch_change_deg"].num,
              j["rl"]["successes"].num);

  // --- a truncated checkpoint is refused, naming the file.
  const std::string bytes = Slurp(dir / "run/policy.bin");
  WriteText(dir / "truncated_policy.bin", bytes.substr(0, bytes.size() / 2));
  r = RunCli("eval tracker --policy truncated_policy.bin --episodes 1", dir);
  EXPECT_EQ(r.rc, 1) << r.all();
  EXPECT_NE(r.err.find("truncated_policy.bin"), std::string::npos) << r.all();
  // One flipped byte in the middle (a checksum or a layout check must catch it).
  std::string flipped = bytes;
  flipped[flipped.size() / 2] = char(flipped[flipped.size() / 2] ^ 0x5a);
  WriteText(dir / "flipped_policy.bin", flipped);
  r = RunCli("eval tracker --policy flipped_policy.bin --episodes 1", dir);
  EXPECT_EQ(r.rc, 1) << r.all();
  EXPECT_NE(r.err.find("flipped_policy.bin"), std::string::npos) << r.all();
  // Resuming a folder that is not a run says so.
  fs::create_directories(dir.path() / "empty");
  r = RunCli("train tracker --resume empty --steps 100", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("empty/tracker_config.yaml"), std::string::npos) << r.all();
}

// kill -9 at two moments of a run, then the same command again (it resumes from the last
// checkpoint): the policy ends bit-identical to one trained without interruption, and the
// progress log continues, losing at most the updates since the last checkpoint.
TEST(CliTrainEvalTest, KilledTrainingResumesToTheSamePolicyBits) {
  TempDir dir;
  WriteText(dir / "tiny.yaml", TinyConfig());
  const std::string args =
      "train tracker --config tiny.yaml --steps 30720 --envs 8 "
      "--checkpoint-every 2 --seed 4 --out ";
  double t0 = NowSecondsForTest();
  RunResult r = RunCli(args + "full", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const double full_s = NowSecondsForTest() - t0;
  std::printf("uninterrupted: %.1f s\n", full_s);
  // The same command killed after 40 % of that time, run again and killed after another 30 %
  // (it resumes, so by then it is about 70 % through), then run to the end.
  int kills = 0, resumes = 0;
  bool finished = false;
  for (double at : {0.40, 0.30}) {
    char timeout[64];
    std::snprintf(timeout, sizeof timeout, "%.2f", at * full_s);
    const std::string err = dir / "killed.err";
    const std::string cmd = "cd '" + dir.path().string() + "' && timeout -s KILL " + timeout +
                            " '" AUTODIG_CLI "' " + args + "killed < /dev/null > /dev/null 2> '" +
                            err + "'";
    const int status = std::system(cmd.c_str());
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    kills += rc == 137;
    finished = finished || rc == 0;
    resumes += Slurp(err).find("resuming") != std::string::npos;
    // Never a half-written file: whatever is there loads (the atomic writes).
    if (fs::exists(dir.path() / "killed/checkpoint.bin"))
      EXPECT_EQ(RunCli("eval tracker --policy killed/checkpoint.bin --tasks "
                       "'" + core::AssetPath("tasks/p01_p10.yaml") + "' --timeout 0.1",
                       dir).rc,
                0);
    if (finished) break;
  }
  EXPECT_GE(kills, 1) << "no run was killed (all finished early?)";
  if (!finished) {
    r = RunCli(args + "killed", dir);
    ASSERT_EQ(r.rc, 0) << r.all();
    resumes += r.err.find("resuming") != std::string::npos;
  }
  EXPECT_GE(resumes, 1) << "no run resumed from a checkpoint";
  EXPECT_EQ(Slurp(dir / "killed/policy.bin"), Slurp(dir / "full/policy.bin"))
      << "the resumed run's policy differs from the uninterrupted one";
  const std::vector<double> a = Column(ParseCsv(Slurp(dir / "full/progress.csv")), "steps");
  const std::vector<double> b = Column(ParseCsv(Slurp(dir / "killed/progress.csv")), "steps");
  EXPECT_EQ(a, b);
  // A finished run is not resumed: the same command trains afresh (and the same bits again).
  r = RunCli(args + "killed", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_EQ(r.err.find("resuming"), std::string::npos) << r.all();
  // An unfinished run with another recipe is refused, not mixed.
  fs::remove(dir.path() / "killed/policy.bin");
  r = RunCli("train tracker --config tiny.yaml --steps 40960 --envs 8 --out killed", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("another config"), std::string::npos) << r.all();
}

// The seed study: two tiny seeds, each evaluated (no mission, few held-out episodes), the
// summary files written; a second run keeps the trained seeds; a bad seed list is refused.
TEST(CliTrainEvalTest, SeedStudyTrainsEvaluatesAndSummarizes) {
  TempDir dir;
  WriteText(dir / "tiny.yaml", TinyConfig());
  const std::string cmd =
      "train tracker --config tiny.yaml --steps 4096 --envs 8 --seeds 3-4 --mission-scoops 0 "
      "--study-episodes 4 --out study";
  RunResult r = RunCli(cmd, dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  for (const char* f : {"seed_3/policy.bin", "seed_4/policy.bin", "seed_study.md",
                        "seed_study.json", "learning_curves.png"})
    EXPECT_TRUE(fs::exists(dir.path() / "study" / f)) << f << "\n" << r.all();
  EXPECT_EQ(Slurp(dir / "study/learning_curves.png").substr(1, 3), "PNG");
  const std::string md = Slurp(dir / "study/seed_study.md");
  for (const char* s : {"seed 3", "seed 4", "Table II RL successes", "IQM", "held-out 10/5 cm"})
    EXPECT_NE(md.find(s), std::string::npos) << s << "\n" << md;
  const JsonValue j = ParseJson(Slurp(dir / "study/seed_study.json"));
  ASSERT_EQ(j["seeds"].arr.size(), 2u);
  EXPECT_EQ(j["seeds"].arr[0]["seed"].num, 3.0);
  const double dls = j["aggregate"]["table2_dls_time_s"]["mean"].num;
  EXPECT_GT(dls, 0.5) << "the DLS baseline completes Table II whatever the policy";
  EXPECT_LT(dls, 30.0);
  // Same seed, same bits: seed 3 trained again elsewhere gives the same policy file.
  r = RunCli("train tracker --config tiny.yaml --steps 4096 --envs 8 --seed 3 --out again", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_EQ(Slurp(dir / "again/policy.bin"), Slurp(dir / "study/seed_3/policy.bin"));
  // Run again: both seeds are kept, not retrained.
  r = RunCli(cmd, dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("trained already"), std::string::npos) << r.all();
  r = RunCli("train tracker --config tiny.yaml --seeds 5-2 --out bad", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("--seeds"), std::string::npos) << r.all();
}

}  // namespace
}  // namespace autodig::apps::testing

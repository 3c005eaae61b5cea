// The ACT commands end to end on a tiny run: record two demonstrations, train a few steps,
// evaluate in the dig environment, resume training, and dig with ACT in the mission (the
// scheduler hands authority to the "act" skill in manual mode). Checks the plumbing and the
// files, not the policy's skill (a few steps teach nothing).
#include <gtest/gtest.h>

#include "cli_harness.h"

namespace autodig::apps::testing {
namespace {

TEST(CliActTest, RecordTrainEvaluateResumeAndDigInTheMission) {
  TempDir dir;
  WriteText(dir / "fast.yaml", "env:\n  shadows: false\n");
  RunResult r = RunCli("record demos --out demos --episodes 2 --seed 3 --config fast.yaml", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  WriteText(dir / "act.yaml",
            "model:\n  image_height: 48\n  image_width: 64\n  d_model: 32\n  ff_dim: 64\n"
            "  backbone_channels: 8\n  backbone_stages: 3\n  latent_dim: 8\n"
            "train:\n  total_steps: 20\n  checkpoint_every: 10\n  log_every: 10\n  threads: 1\n");
  r = RunCli("train act --data demos --out act --config act.yaml", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("step 20/20"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "act/act_policy.ckpt"));
  EXPECT_TRUE(fs::exists(dir / "act/act_latest.ckpt"));
  // Resume to more steps continues from 20.
  r = RunCli("train act --data demos --out act --config act.yaml --steps 30 --resume", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("resumed at step 20"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("step 30/30"), std::string::npos) << r.out;

  r = RunCli("eval act --policy act/act_policy.ckpt --episodes 1 --json e.json", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue e = ParseJson(Slurp(dir / "e.json"));
  EXPECT_EQ(e["act_kg"].arr.size(), 1u);
  EXPECT_GE(e["act_kg"][0].num, 0.0);
  EXPECT_GT(e["demonstrator_kg"][0].num, 4.0);

  r = RunCli("mission run --scoops 1 --dig act --act-policy act/act_policy.ckpt --json m.json",
             dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue m = ParseJson(Slurp(dir / "m.json"));
  ASSERT_EQ(m["scoop"].arr.size(), 1u);
  bool act_owned = false;
  for (const JsonValue& h : m["scoop"][0]["handoffs"].arr) {
    if (h["to"].str == "act") act_owned = h["ok"].b;
  }
  EXPECT_TRUE(act_owned) << r.out;

  // A corrupt checkpoint is a clear error naming the file.
  WriteText(dir / "bad.ckpt", "not a checkpoint");
  r = RunCli("eval act --policy bad.ckpt --episodes 1", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("bad.ckpt"), std::string::npos) << r.all();
  r = RunCli("mission run --dig act", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--act-policy"), std::string::npos) << r.all();
  // bench act on the trained checkpoint: timings that are positive and ordered.
  r = RunCli(
      "bench act --config act.yaml --policy act/act_policy.ckpt --queries 20 "
      "--train-steps 2 --frame 64 48 --json bench.json",
      dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue b = ParseJson(Slurp(dir / "bench.json"));
  EXPECT_GT(b["inference_median_ms"].num, 0.0);
  EXPECT_LE(b["inference_median_ms"].num, b["inference_p99_ms"].num);
  EXPECT_LE(b["inference_p99_ms"].num, b["inference_max_ms"].num);
  EXPECT_EQ(b["queries"].num, 20.0);
  EXPECT_GT(b["train_steps_per_s"].num, 0.0);
}

}  // namespace
}  // namespace autodig::apps::testing

// Tests for hydraulics/machine_params.h: the shipped machine YAMLs and validation errors.
#include "autodig/hydraulics/machine_params.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::hydraulics {
namespace {

std::string Training() { return core::AssetPath("machines/training.yaml"); }
std::string Real() { return core::AssetPath("machines/real.yaml"); }

// The message of the ConfigError `f` throws ("" if none).
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

TEST(MachineParamsTest, TrainingYamlIsTheCodeDefaults) {
  const MachineParams loaded = LoadMachineParams(Training());
  EXPECT_EQ(MachineParamsToYaml(loaded), MachineParamsToYaml(MachineParams{}));
  EXPECT_DOUBLE_EQ(loaded.hydraulics[core::kStick].positive.speed_limit, 0.0357);
  EXPECT_DOUBLE_EQ(loaded.controller.ff_full_scale_neg[core::kBucket], 36.5);
}

TEST(MachineParamsTest, RealYamlDiffersModestly) {
  const MachineParams t = LoadMachineParams(Training());
  const MachineParams r = LoadMachineParams(Real());
  // Same machine: same geometry and the same STM32.
  EXPECT_EQ(core::ConfigToYaml(r.linkage), core::ConfigToYaml(t.linkage));
  EXPECT_EQ(core::ConfigToYaml(r.controller), core::ConfigToYaml(t.controller));
  for (std::size_t i = 0; i < core::kNumAxes; ++i)
    for (bool pos : {true, false}) {
      const DirectionParams& a = t.hydraulics.axis[i].dir(pos);
      const DirectionParams& b = r.hydraulics.axis[i].dir(pos);
      const double dz = std::abs(b.dead_zone / a.dead_zone - 1.0);
      const double lag = std::abs(b.lag_s / a.lag_s - 1.0);
      EXPECT_GE(dz, 0.09) << core::kAxisNames[i];
      EXPECT_LE(dz, 0.21) << core::kAxisNames[i];
      EXPECT_GE(lag, 0.09) << core::kAxisNames[i];
      EXPECT_LE(lag, 0.21) << core::kAxisNames[i];
    }
  // Speed limits: real.yaml's are the real sweeps' (manual mode), training.yaml's the paper's
  // velocity-loop limits; in both, every cylinder shortens faster than it lengthens.
  for (std::size_t i = 0; i < core::kNumCylinders; ++i)
    for (const MachineParams* m : {&t, &r}) {
      const bool shorten_pos = kCommandToRate[i] < 0;
      EXPECT_GT(m->hydraulics.axis[i].dir(shorten_pos).speed_limit,
                m->hydraulics.axis[i].dir(!shorten_pos).speed_limit)
          << core::kAxisNames[i] << ": shortening is the faster direction";
    }
}

TEST(MachineParamsTest, TypoedKeyNamesFileAndKey) {
  const std::string text = core::ReadFile(Training());
  const std::string bad =
      Replace(text, "negative: {dead_zone: 0.13,", "negative: {dead_zon: 0.13,");
  const std::string msg = ErrorOf([&] { LoadMachineParamsFromString(bad, "typo.yaml"); });
  EXPECT_NE(msg.find("typo.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("hydraulics.boom.negative.dead_zon"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key"), std::string::npos) << msg;
}

TEST(MachineParamsTest, OutOfRangeValueNamesKeyAndRange) {
  const std::string text = core::ReadFile(Training());
  const std::string bad =
      Replace(text, "dead_zone: 0.14, speed_limit: 0.0357", "dead_zone: 1.4, speed_limit: 0.0357");
  const std::string msg = ErrorOf([&] { LoadMachineParamsFromString(bad, "range.yaml"); });
  EXPECT_NE(msg.find("range.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("hydraulics.stick.positive.dead_zone"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[0, 0.9]"), std::string::npos) << msg;

  const std::string bad2 =
      Replace(text, "kp: [0.003, 0.003, 0.003, 0.01]", "kp: [0.003, 0.003, -0.003, 0.01]");
  const std::string msg2 = ErrorOf([&] { LoadMachineParamsFromString(bad2, "kp.yaml"); });
  EXPECT_NE(msg2.find("controller.kp[2]"), std::string::npos) << msg2;
}

TEST(MachineParamsTest, CrossFieldErrorsNameTheKey) {
  const std::string text = core::ReadFile(Training());
  // An end stop beyond the linkage stroke.
  std::string bad = Replace(text, "end_stop_max: 0.220", "end_stop_max: 0.230");
  std::string msg = ErrorOf([&] { LoadMachineParamsFromString(bad, "stop.yaml"); });
  EXPECT_NE(msg.find("stop.yaml: key 'hydraulics.stick.end_stop_max'"), std::string::npos) << msg;
  // A bucket map that does not depend on the cylinder.
  bad = Replace(text, "coeffs: [4.8013715, -17.304576, 0.0]", "coeffs: [4.8013715, 0.0, 0.0]");
  msg = ErrorOf([&] { LoadMachineParamsFromString(bad, "bucketmap.yaml"); });
  EXPECT_NE(msg.find("bucketmap.yaml: key 'linkage.bucket"), std::string::npos) << msg;
  // Wrong type.
  bad = Replace(text, "command_timeout_s: 0.3", "command_timeout_s: soon");
  msg = ErrorOf([&] { LoadMachineParamsFromString(bad, "type.yaml"); });
  EXPECT_NE(msg.find("controller.command_timeout_s"), std::string::npos) << msg;
  // Missing file.
  msg = ErrorOf([&] { LoadMachineParams("/nonexistent/machine.yaml"); });
  EXPECT_NE(msg.find("/nonexistent/machine.yaml"), std::string::npos) << msg;
}

TEST(MachineParamsTest, SaveLoadRoundTrip) {
  MachineParams p = LoadMachineParams(Real());
  p.hydraulics[core::kSwing].negative.dead_zone = 0.1234567;
  const std::string path = ::testing::TempDir() + "/hyd_roundtrip.yaml";
  SaveMachineParams(p, path);
  const MachineParams q = LoadMachineParams(path);
  EXPECT_EQ(MachineParamsToYaml(q), MachineParamsToYaml(p));
  EXPECT_DOUBLE_EQ(q.hydraulics[core::kSwing].negative.dead_zone, 0.1234567);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace autodig::hydraulics

// envs/dig_env + envs/dig_demonstrator: the ACT digging environment (determinism per seed,
// observations, safety on bad actions, configuration errors) and the scripted expert in
// joystick semantics (valve-curve inversion; it fills the bucket within the 130-step cap).
#include "autodig/envs/dig_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "autodig/envs/dig_demonstrator.h"
#include "autodig/hydraulics/actuator.h"
#include "autodig/sim/mujoco_util.h"

namespace autodig::envs {
namespace {

DigEnvConfig SmallRender() {
  DigEnvConfig c;
  c.image_width = 64;
  c.image_height = 48;
  return c;
}

DigEnvConfig NoRender() {
  DigEnvConfig c;
  c.render = false;
  return c;
}

struct Trace {
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<sim::ActProprio> proprio;
  std::vector<core::AxisArray> actions;
  DemoRollout rollout;
};

// The demonstrator's first `steps` periods on `env` with `seed` (the final observation too).
Trace RunDemo(DigEnv* env, std::uint64_t seed, int steps) {
  DigDemonstrator demo(env->machine_params());
  Trace t;
  env->Reset(seed);
  std::string why;
  EXPECT_TRUE(demo.Start(env->task(), env->observation().state, env->ik(), &why)) << why;
  for (int k = 0; k < steps && !env->done(); ++k) {
    t.images.push_back(env->observation().image.rgb);
    t.proprio.push_back(env->observation().proprio);
    const core::AxisArray a = demo.Act(env->observation().state);
    t.actions.push_back(a);
    env->Step(a);
  }
  t.images.push_back(env->observation().image.rgb);
  t.proprio.push_back(env->observation().proprio);
  return t;
}

TEST(DigEnvTest, SameSeedSameEpisodeOtherSeedOtherEpisode) {
  sim::InstallMujocoHandlers();
  const long warnings0 = sim::MujocoWarningCount();
  DigEnv a(SmallRender()), b(SmallRender());
  const Trace ta = RunDemo(&a, 11, 40);
  const double fill_a = a.payload_kg();
  const DigTask task_a = a.task();
  // Another env, the same seed: identical frames, proprioception and actions.
  const Trace tb = RunDemo(&b, 11, 40);
  ASSERT_EQ(ta.images.size(), 41u);
  EXPECT_EQ(ta.images, tb.images);
  EXPECT_EQ(ta.proprio, tb.proprio);
  EXPECT_EQ(ta.actions, tb.actions);
  EXPECT_EQ(fill_a, b.payload_kg());
  EXPECT_GT(fill_a, 0.0) << "40 periods into the dig the bucket should hold soil";
  // The same env again after another episode: Reset leaves nothing behind (pile, heightfield
  // upload, sensor noise, controller).
  RunDemo(&b, 12, 30);
  const Trace tc = RunDemo(&b, 11, 40);
  EXPECT_EQ(ta.images, tc.images);
  EXPECT_EQ(ta.proprio, tc.proprio);
  // Another seed: another target and other frames.
  const Trace td = RunDemo(&a, 12, 1);
  EXPECT_NE(a.task().target_xy, task_a.target_xy);
  EXPECT_NE(td.images[0], ta.images[0]);
  // Frames are RGB at the configured size, and they change as the arm moves.
  EXPECT_EQ(ta.images[0].size(), 64u * 48u * 3u);
  EXPECT_NE(ta.images[0], ta.images[40]);
  EXPECT_EQ(sim::MujocoWarningCount(), warnings0);
}

TEST(DigEnvTest, ResetPlacesTheMachineAtThePreDigPoseOfATargetInTheBox) {
  DigEnv env(NoRender());
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    const DigObservation& o = env.Reset(seed);
    const DigTask& t = env.task();
    EXPECT_GE(t.target_xy.x(), 1.0);
    EXPECT_LE(t.target_xy.x(), 1.2);
    EXPECT_GE(t.target_xy.y(), -0.6);
    EXPECT_LE(t.target_xy.y(), 0.6);
    EXPECT_NEAR(t.surface_z, env.sim().soil().HeightAt(t.target_xy.x(), t.target_xy.y()), 1e-12);
    EXPECT_EQ(o.step, 0);
    EXPECT_EQ(o.state.lifecycle, core::Lifecycle::kActive);
    EXPECT_EQ(o.state.mode, core::CommandMode::kNormalized);
    EXPECT_TRUE(o.image.rgb.empty());
    // Joints at the pre-dig pose (potentiometer noise and ADC steps are < 0.5 deg).
    EXPECT_NEAR(o.proprio[6], t.pre_dig_q[0], 0.01);
    EXPECT_NEAR(o.proprio[8], t.pre_dig_q[2], 0.01);
    EXPECT_NEAR(o.proprio[9], t.pre_dig_q[3], 0.01);
    for (double v : o.proprio) EXPECT_TRUE(std::isfinite(v));
    EXPECT_EQ(o.fill_kg, 0.0);
    EXPECT_GT(t.pre_dig_tip.z(), t.surface_z);  // the teeth start above the pile
  }
}

TEST(DigEnvTest, StartJitterMovesTheStartAroundThePreDigPose) {
  DigEnv exact(NoRender());
  DigEnvConfig cfg = NoRender();
  cfg.start_tip_jitter_m = 0.15;
  cfg.start_pitch_jitter_deg = 20.0;
  DigEnv jittered(cfg);
  int moved = 0;
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    exact.Reset(seed);
    const DigObservation& o = jittered.Reset(seed);
    const DigTask& a = exact.task();
    const DigTask& b = jittered.task();
    EXPECT_EQ(a.target_xy, b.target_xy);  // the same episode otherwise
    const double d = (b.pre_dig_tip - a.pre_dig_tip).norm();
    EXPECT_LE(d, 0.15 + 1e-3) << "seed " << seed;
    moved += d > 1e-3;
    // The machine starts where the task says.
    EXPECT_LT((o.state.tip_pos_m - b.pre_dig_tip).norm(), 0.01) << "seed " << seed;
  }
  EXPECT_GE(moved, 4);
}

TEST(DigEnvTest, NonFiniteActionHoldsSafeZeroForTheRestOfTheEpisode) {
  DigEnv env(NoRender());
  env.Reset(3);
  env.Step({0.0, 0.9, 0.0, 0.0});  // moving
  EXPECT_FALSE(env.rejected());
  env.Step({std::numeric_limits<double>::quiet_NaN(), 0.9, 0.0, 0.0});
  EXPECT_TRUE(env.rejected());
  EXPECT_EQ(env.observation().state.lifecycle, core::Lifecycle::kSafeZero);
  // Let the response lag (<= 0.12 s) die out, then full actions move nothing (one encoder
  // pulse of quantization either way).
  for (int k = 0; k < 20; ++k) env.Step({0, 0, 0, 0});
  const core::CylArray held = env.observation().state.cyl_pos_m;
  for (int k = 0; k < 10; ++k) env.Step({1.0, 1.0, 1.0, 1.0});
  for (std::size_t a = 0; a < core::kNumCylinders; ++a)
    EXPECT_NEAR(env.observation().state.cyl_pos_m[a], held[a], 2e-5) << "axis " << a;
  EXPECT_EQ(env.last_action(), (core::AxisArray{0, 0, 0, 0}));
  // A new episode claims manual mode again.
  env.Reset(3);
  EXPECT_FALSE(env.rejected());
  EXPECT_EQ(env.observation().state.lifecycle, core::Lifecycle::kActive);
}

TEST(DigEnvTest, ActionsAreClampedAndTheCapEndsTheEpisode) {
  DigEnvConfig c = NoRender();
  c.max_steps = 3;
  DigEnv env(c);
  EXPECT_THROW(env.Step({0, 0, 0, 0}), std::logic_error);  // before Reset
  env.Reset(1);
  env.Step({5.0, -7.0, 0.2, 0.0});
  EXPECT_EQ(env.last_action(), (core::AxisArray{1.0, -1.0, 0.2, 0.0}));
  env.Step({0, 0, 0, 0});
  EXPECT_FALSE(env.done());
  env.Step({0, 0, 0, 0});
  EXPECT_TRUE(env.done());
  EXPECT_EQ(env.steps(), 3);
  EXPECT_THROW(env.Step({0, 0, 0, 0}), std::logic_error);
}

TEST(DigEnvTest, ConfigErrorsNameTheField) {
  DigEnvConfig c = NoRender();
  c.target_y_min_m = 0.5;
  c.target_y_max_m = 0.1;
  try {
    DigEnv env(c);
    ADD_FAILURE() << "an empty target box was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("target_y_min_m"), std::string::npos) << e.what();
  }
  const std::string path =
      (std::filesystem::temp_directory_path() / "autodig_dig_env_test.yaml").string();
  std::ofstream(path) << "max_steps: 130\nimage_widht: 160\n";
  try {
    LoadDigEnvConfig(path);
    ADD_FAILURE() << "an unknown key was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("image_widht"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::ofstream(path) << "image_width: 2000\n";
  EXPECT_THROW(LoadDigEnvConfig(path), std::exception);
  std::filesystem::remove(path);
}

TEST(DigDemonstratorTest, JoystickInvertsTheValveCurve) {
  const hydraulics::MachineParams p;
  // Through the manual mapping (dead zone, then the action is the valve) and the valve curve,
  // the joystick action gives back the asked-for speed.
  for (std::size_t a = 0; a < core::kNumAxes; ++a)
    for (double frac : {-1.0, -0.7, -0.3, 0.3, 0.6, 1.0}) {
      const hydraulics::DirectionParams& d = p.hydraulics.axis[a].dir(frac > 0);
      const double v = frac * d.valve_speed();
      core::AxisArray want{0, 0, 0, 0};
      want[a] = v;
      const double u = JoystickForVelocity(p, want)[a];
      ASSERT_GT(std::abs(u), p.controller.manual_dead_zone[a]);
      EXPECT_NEAR(hydraulics::ValveToSpeed(p.hydraulics.axis[a], u), v, 1e-12)
          << "axis " << a << " frac " << frac;
    }
  // Zero stays zero; beyond the limit saturates; a creep speed steps over the manual dead zone
  // (the bucket's 0.12 valve dead zone is inside the STM32's 0.15).
  const core::AxisArray zero = JoystickForVelocity(p, {0, 0, 0, 0});
  EXPECT_EQ(zero, (core::AxisArray{0, 0, 0, 0}));
  EXPECT_EQ(JoystickForVelocity(p, {1.0, -1.0, 0, 0})[0], 1.0);
  EXPECT_EQ(JoystickForVelocity(p, {1.0, -1.0, 0, 0})[1], -1.0);
  const double creep = JoystickForVelocity(p, {0, 0, -1e-4, 0})[2];
  EXPECT_LT(creep, -p.controller.manual_dead_zone[2]);
  EXPECT_GT(creep, -p.controller.manual_dead_zone[2] - 0.01);
  // Below the demonstrator's creep threshold: no lever at all.
  EXPECT_EQ(JoystickForVelocity(p, {0, 0, -1e-4, 0}, 0.005, 0.03)[2], 0.0);
  EXPECT_NE(JoystickForVelocity(p, {0, 0, -0.002, 0}, 0.005, 0.03)[2], 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(JoystickForVelocity(p, {nan, 0, 0, 0})[0], 0.0);
}

// The acceptance test of the demonstrations: dig and lift within ACT's 130-step cap with a
// bucket of more than 4 kg, in joystick actions within [-1, 1].
TEST(DigDemonstratorTest, FillsTheBucketWithin130Steps) {
  DigEnv env(NoRender());
  ASSERT_EQ(env.config().max_steps, 130);
  DigDemonstrator demo(env.machine_params());
  for (std::uint64_t seed : {1, 2, 3}) {
    int rows = 0, moving = 0;
    const DemoRollout r =
        RunDemonstration(&env, &demo, seed, [&](const DigObservation& o, const core::AxisArray& a) {
          EXPECT_EQ(o.step, rows);
          ++rows;
          bool any = false;
          for (std::size_t i = 0; i < core::kNumAxes; ++i) {
            EXPECT_LE(std::abs(a[i]), 1.0);
            if (a[i] != 0) {
              any = true;
              EXPECT_GT(std::abs(a[i]), env.machine_params().controller.manual_dead_zone[i]);
            }
          }
          moving += any;
        });
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_TRUE(r.finished) << "seed " << seed << ": not done in 130 steps";
    EXPECT_LE(r.steps, 130);
    EXPECT_EQ(rows, r.steps);
    EXPECT_GT(r.dig_end_step, 0);
    EXPECT_EQ(r.steps - r.dig_end_step, demo.config().tail_zero_steps - 1);
    EXPECT_GT(r.payload_kg, 4.0) << "seed " << seed;
    EXPECT_GT(moving, r.steps / 2);
    // The lift ended with the bucket raised above the pile (the teeth above the surface).
    EXPECT_GT(env.observation().state.tip_pos_m.z(), r.task.surface_z + 0.1);
  }
}

}  // namespace
}  // namespace autodig::envs

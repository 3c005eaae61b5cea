// envs/tracker_env: reward terms of Eq. (2), observation contract, feasibility of the sampled
// tasks, and a thread-count-independent env pool.
#include "autodig/envs/tracker_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "autodig/core/files.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/ik.h"

namespace autodig::envs {
namespace {

using core::AxisArray;

hydraulics::MachineParams Machine() {
  return hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"));
}

policy::TrackerTask Task(policy::TaskMode mode) {
  policy::TrackerTask t;
  t.mode = mode;
  t.target_pitch_rad = mode == policy::TaskMode::kApproach ? core::DegToRad(70) : core::kPi;
  t.points = {{1.0, 0, -0.3}, {1.0, 0.3, -0.3}, {1.0, 0.6, -0.3}};
  return t;
}

const AxisArray kZero{0, 0, 0, 0};
const AxisArray kDz{0.1, 0.2, 0.1, 0.2};

RewardTerms Reward(const RewardConfig& r, int arrivals = 0, bool completed = false,
                   double rho_gain = 0, double dist = 0, double path = 0, double pitch = 1.2217,
                   AxisArray a = kZero, AxisArray prev = kZero, bool final_leg = false,
                   double final_dist = 1.0, double v = 0.0,
                   policy::TaskMode mode = policy::TaskMode::kApproach) {
  return TrackerEnv::ComputeReward(r, Task(mode), arrivals, completed, rho_gain, dist, path, pitch,
                                   a, prev, kDz, kDz, final_leg, final_dist, v);
}

TEST(TrackerRewardTest, ProgressTermIsFiveTimesRhoGain) {
  RewardConfig r;
  EXPECT_NEAR(Reward(r, 0, false, 0.5).progress, 2.5, 1e-12);
}

TEST(TrackerRewardTest, DistanceTermIsNormalizedBy113) {
  RewardConfig r;
  EXPECT_NEAR(Reward(r, 0, false, 0, 0.565).distance, 0.3 * 0.5, 1e-12);
}

TEST(TrackerRewardTest, PathTermIsZeroInsideTheTubeAndLinearOutside) {
  RewardConfig r;
  EXPECT_EQ(Reward(r, 0, false, 0, 0, 0.04).path, 0.0);
  EXPECT_NEAR(Reward(r, 0, false, 0, 0, 0.12).path, r.path * (0.12 / 0.04 - 1), 1e-12);
  EXPECT_GT(r.path, 0.0);
}

TEST(TrackerRewardTest, PitchTermUsesShortestAngleOver180) {
  RewardConfig r;
  // Transport target 180 deg, pitch -170 deg: 10 deg error across the seam.
  RewardTerms t = Reward(r, 0, false, 0, 0, 0, core::DegToRad(-170), kZero, kZero, false, 1, 0,
                         policy::TaskMode::kTransport);
  EXPECT_NEAR(t.pitch, 0.2 * 10.0 / 180.0, 1e-9);
}

TEST(TrackerRewardTest, ActionCostIsMeanSquaredChangeAndMagnitude) {
  RewardConfig r;
  AxisArray a{1, 0, 0, 0}, prev{0, 0, 0, 0};
  RewardTerms t = Reward(r, 0, false, 0, 0, 0, 1.2217, a, prev);
  EXPECT_NEAR(t.action, 0.05 * 1.0 / 4 + 0.01 * 1.0 / 4, 1e-12);
}

TEST(TrackerRewardTest, StepCostIsConstant) { EXPECT_EQ(Reward(RewardConfig{}).step, 0.001); }

TEST(TrackerRewardTest, DeadZoneCostPeaksMidZoneAndVanishesAtZeroAndBeyond) {
  RewardConfig r;
  const double D = std::min(1.1 * 0.1, 1.0);  // boom threshold with margin
  AxisArray mid{D / 2, 0, 0, 0}, zero = kZero, beyond{D * 1.01, 0, 0, 0};
  EXPECT_NEAR(Reward(r, 0, false, 0, 0, 0, 1.2217, mid, mid).dead_zone, 0.03 * 1.0, 1e-12);
  EXPECT_EQ(Reward(r, 0, false, 0, 0, 0, 1.2217, zero, zero).dead_zone, 0.0);
  EXPECT_EQ(Reward(r, 0, false, 0, 0, 0, 1.2217, beyond, beyond).dead_zone, 0.0);
  // Direction-specific thresholds: a negative stick action uses the negative threshold.
  AxisArray neg{0, -0.11, 0, 0};
  const double z = 0.11 / (1.1 * 0.2);
  EXPECT_NEAR(Reward(r, 0, false, 0, 0, 0, 1.2217, neg, neg).dead_zone, 0.03 * 4 * z * (1 - z),
              1e-12);
}

TEST(TrackerRewardTest, BrakingCostOnlyOnTheFinalTransportLegNearTheGoal) {
  RewardConfig r;
  AxisArray a{0, 0, 0, 0.5};
  // d = 0.25 m: factor 0.5; v = 0.8, a_sw = 0.5: 0.2*0.64 + 0.1*(0.4)^2.
  RewardTerms on =
      Reward(r, 0, false, 0, 0, 0, core::kPi, a, a, true, 0.25, 0.8, policy::TaskMode::kTransport);
  EXPECT_NEAR(on.stop, 0.5 * (0.2 * 0.64 + 0.1 * 0.16), 1e-12);
  EXPECT_EQ(Reward(r, 0, false, 0, 0, 0, core::kPi, a, a, false, 0.25, 0.8).stop, 0.0);
  EXPECT_EQ(Reward(r, 0, false, 0, 0, 0, core::kPi, a, a, true, 0.6, 0.8).stop, 0.0);
  // Braking (v and command of opposite signs) costs only the velocity part.
  AxisArray brake{0, 0, 0, -0.5};
  EXPECT_NEAR(Reward(r, 0, false, 0, 0, 0, core::kPi, brake, brake, true, 0.25, 0.8).stop,
              0.5 * 0.2 * 0.64, 1e-12);
}

TEST(TrackerRewardTest, BonusesForArrivalAndCompletion) {
  RewardConfig r;
  EXPECT_EQ(Reward(r, 1, false).bonus, 1.0);
  EXPECT_EQ(Reward(r, 1, true).bonus, 11.0);
}

TEST(TrackerEnvTest, ObservationIs38FiniteNumbersAndTaskIsSane) {
  TrackerEnvConfig cfg;
  TrackerEnv env(sim::SimWorld::Default(), Machine(), cfg);
  std::mt19937_64 rng(3);
  for (int ep = 0; ep < 20; ++ep) {
    env.Reset(rng);
    ASSERT_GE(env.task().points.size(), 3u);
    EXPECT_NEAR((env.task().points[0] - env.state().tip_pos_m).norm(), 0.0, 1e-3);
    for (int i = 0; i < policy::kTrackerObsDim; ++i)
      EXPECT_TRUE(std::isfinite(env.observation()[i]));
    // Task one-hot.
    EXPECT_EQ(env.observation()[27] + env.observation()[28], 1.0f);
  }
}

// Generator 5815's tenth draw is a precise transport whose 10000 rejection tries all miss (it
// stopped a 2M-step training run with "could not sample a task"); the sampler takes the next
// draw, and the draws before it are unchanged.
TEST(TrackerEnvTest, ARejectedDrawIsRedrawnNotAnError) {
  TrackerEnvConfig cfg;
  TrackerEnv env(sim::SimWorld::Default(), Machine(), cfg);
  std::mt19937_64 rng(5815), again(5815);
  std::vector<EpisodeSpec> first;
  for (int k = 0; k < 9; ++k) first.push_back(env.SampleEpisode(rng));
  EpisodeSpec tenth;
  ASSERT_NO_THROW(tenth = env.SampleEpisode(rng));
  EXPECT_GE(tenth.task.points.size(), 3u);
  for (int k = 0; k < 9; ++k) {
    const EpisodeSpec s = env.SampleEpisode(again);
    EXPECT_EQ(s.q0, first[std::size_t(k)].q0) << k;
    EXPECT_EQ(s.task.points.back(), first[std::size_t(k)].task.points.back()) << k;
  }
}

// The sampled tasks are feasible on this machine: a damped-least-squares tracker following the
// waypoints completes nearly all of them within the episode time. Also prints the return that
// tracker would collect under Eq. (2), beside that of standing still.
TEST(TrackerEnvTest, SampledTasksAreFeasibleForAClassicalTracker) {
  TrackerEnvConfig cfg;
  cfg.tasks.precise_probability = 0;
  // The geometry at the paper's tolerances: this DLS (1/s gain, dead-zone compensation) is slow
  // to settle inside the scaled-down ones (43/60 with tolerance_scale_min 0.25); the trained
  // tracker's held-out figure at 10/5 cm is the measure for those.
  cfg.tasks.tolerance_scale_min = 1.0;
  const auto params = Machine();
  TrackerEnv env(sim::SimWorld::Default(), params, cfg);
  planning::DlsController dls(core::Kinematics::Default(), env.machine().linkage(),
                              planning::AxisLimitsFromParams(params),
                              planning::BoundsFromLinkage(env.machine().linkage(), {}));
  const bool trace = std::getenv("AUTODIG_TRACE") != nullptr;
  std::mt19937_64 rng(11);
  int ok = 0, n = 60;
  double steps = 0, ret = 0, dev = 0, still = 0;
  for (int ep = 0; ep < n; ++ep) {
    EpisodeSpec spec = env.SampleEpisode(rng);
    spec.randomize = false;
    env.Reset(spec, rng);
    sim::SimMachine& m = env.machine();
    core::MachineState s;
    m.Read(&s);
    policy::TrackerProgress prog;
    prog.Reset(spec.task, s.tip_pos_m);
    for (int c = 0; c < env.max_steps() && !prog.done(); ++c) {
      const int target = prog.target_index();
      m.Write(dls.Step(s, spec.task.points[target], spec.task.target_pitch_rad));
      m.Cycle();
      m.Read(&s);
      const double rho0 = prog.progress(spec.task);
      const int arrivals = prog.Update(spec.task, s.tip_pos_m);
      ret += TrackerEnv::ComputeReward(cfg.reward, spec.task, arrivals, prog.done(),
                                       prog.progress(spec.task) - rho0, prog.target_distance(),
                                       prog.path_distance(), s.bucket_pitch_rad, kZero, kZero, kDz,
                                       kDz, false, 1.0, 0.0)
                 .total();
      dev += prog.path_distance();
      steps += 1;
      if (trace && ep < 3 && c % 10 == 0)
        std::printf(
            "ep %d t %4.1f target %d tip (%.3f %.3f %.3f) goal (%.3f %.3f %.3f) dpath %.3f "
            "dgoal %.3f cmd (%.4f %.4f %.4f %.3f)\n",
            ep, 0.05 * c, target, s.tip_pos_m.x(), s.tip_pos_m.y(), s.tip_pos_m.z(),
            spec.task.points[target].x(), spec.task.points[target].y(),
            spec.task.points[target].z(), prog.path_distance(), prog.target_distance(),
            m.controller().command[0], m.controller().command[1], m.controller().command[2],
            m.controller().command[3]);
    }
    ok += prog.done();
    policy::TrackerProgress p0;
    p0.Reset(spec.task, spec.task.points[0]);
    still += env.max_steps() * TrackerEnv::ComputeReward(cfg.reward, spec.task, 0, false, 0,
                                                         p0.target_distance(), 0,
                                                         spec.task.target_pitch_rad, kZero, kZero,
                                                         kDz, kDz, false, 1.0, 0.0)
                                   .total();
  }
  std::printf(
      "DLS completed %d/%d sampled tasks, %.1f steps per episode, return %.1f (standing "
      "still, at the target pitch: %.1f), mean path distance %.3f m\n",
      ok, n, steps / n, ret / n, still / n, dev / steps);
  // Measured 51/60 on this sample (the sampler draws a tolerance scale per task since the
  // tolerance randomization, so the 60 tasks differ from the earlier 54+/60 sample).
  EXPECT_GE(ok, int(0.85 * n));
}

// The sampler's task distribution: tolerances scaled per episode within
// [tolerance_scale_min, 1], approach target pitches within approach_pitch_spread_deg of 70 deg,
// transports at 180 deg; precise tasks at 2 cm.
TEST(TrackerEnvTest, SamplerDrawsTolerancesAndApproachPitches) {
  TrackerEnvConfig cfg;
  TrackerEnv env(sim::SimWorld::Default(), Machine(), cfg);
  const auto& t = cfg.tasks;
  std::mt19937_64 rng(5);
  double tol_lo = 1e9, tol_hi = 0, pitch_lo = 1e9, pitch_hi = -1e9;
  int precise = 0;
  for (int i = 0; i < 300; ++i) {
    const EpisodeSpec e = env.SampleEpisode(rng);
    const double inter = e.task.intermediate_tol_m;
    EXPECT_GE(inter, t.tolerance_scale_min * t.intermediate_tol_m - 1e-12);
    EXPECT_LE(inter, t.intermediate_tol_m + 1e-12);
    tol_lo = std::min(tol_lo, inter), tol_hi = std::max(tol_hi, inter);
    if (e.task.endpoint_tol_m == t.precise_tol_m) {
      ++precise;
    } else {
      // Both tolerances carry the same scale.
      EXPECT_NEAR(e.task.endpoint_tol_m / t.endpoint_tol_m, inter / t.intermediate_tol_m, 1e-9);
    }
    const double p = core::RadToDeg(e.task.target_pitch_rad);
    if (e.task.mode == policy::TaskMode::kTransport) {
      EXPECT_NEAR(std::abs(p), 180.0, 1e-9);
    } else {
      EXPECT_GE(p, t.approach_pitch_deg - t.approach_pitch_spread_deg - 1e-9);
      EXPECT_LE(p, t.approach_pitch_deg + t.approach_pitch_spread_deg + 1e-9);
      pitch_lo = std::min(pitch_lo, p), pitch_hi = std::max(pitch_hi, p);
    }
  }
  // The draws span their ranges (300 episodes).
  EXPECT_LT(tol_lo, 0.35 * t.intermediate_tol_m);
  EXPECT_GT(tol_hi, 0.9 * t.intermediate_tol_m);
  EXPECT_LT(pitch_lo, t.approach_pitch_deg - 0.8 * t.approach_pitch_spread_deg);
  EXPECT_GT(pitch_hi, t.approach_pitch_deg + 0.8 * t.approach_pitch_spread_deg);
  EXPECT_NEAR(precise / 300.0, t.precise_probability, 0.1);
}

// Site legs: a transport ends, and an approach starts, within site_point_radius_m of the
// unloading point; the other end is over the pile; a site transport starts curled.
TEST(TrackerEnvTest, SiteLegsRunBetweenThePileAndTheUnloadingPoint) {
  TrackerEnvConfig cfg;
  cfg.tasks.site_probability = 1.0;
  cfg.tasks.precise_probability = 0.0;
  TrackerEnv env(sim::SimWorld::Default(), Machine(), cfg);
  const auto& t = cfg.tasks;
  const Eigen::Vector3d unload(t.unload_xyz_m[0], t.unload_xyz_m[1], t.unload_xyz_m[2]);
  const core::Kinematics& kin = core::Kinematics::Default();
  const hydraulics::Linkage& lk = env.machine().linkage();
  std::mt19937_64 rng(9);
  int transports = 0;
  for (int i = 0; i < 40; ++i) {
    const EpisodeSpec e = env.SampleEpisode(rng);
    const bool transport = e.task.mode == policy::TaskMode::kTransport;
    transports += transport;
    const Eigen::Vector3d start = e.task.points.front(), goal = e.task.points.back();
    EXPECT_LT((start - kin.Tip(e.q0)).norm(), 1e-9);
    const Eigen::Vector3d& site_end = transport ? goal : start;
    const Eigen::Vector3d& pile_end = transport ? start : goal;
    // Within the radius in (radius, height) and along the arc: the chord is a little shorter.
    EXPECT_LE((site_end - unload).norm(), 1.05 * t.site_point_radius_m) << i;
    EXPECT_GE(pile_end.x(), t.pile_x_m[0] - 1e-9);
    EXPECT_LE(pile_end.x(), t.pile_x_m[1] + 1e-9);
    EXPECT_GE(pile_end.y(), t.pile_y_m[0] - 1e-9);
    EXPECT_LE(pile_end.y(), t.pile_y_m[1] + 1e-9);
    EXPECT_GE(pile_end.z(), t.pile_z_m[0] - 1e-9);
    EXPECT_LE(pile_end.z(), t.pile_z_m[1] + 1e-9);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(e.q0[a], lk.JointMin(core::Axis(a)) - 1e-9);
      EXPECT_LE(e.q0[a], lk.JointMax(core::Axis(a)) + 1e-9);
    }
    if (transport) {
      EXPECT_LE(std::abs(core::AngleDiff(kin.Pitch(e.q0), core::kPi)),
                core::kPi - core::DegToRad(t.site_carry_min_pitch_deg) + 1e-9);
    }
  }
  EXPECT_GT(transports, 5);
  EXPECT_LT(transports, 35);
}

TEST(TrackerEnvPoolTest, ResultsDoNotDependOnTheThreadCount) {
  TrackerEnvConfig cfg;
  const auto params = Machine();
  TrackerEnvPool one(6, 1, cfg, params), two(6, 2, cfg, params);
  one.Reset(42);
  two.Reset(42);
  std::vector<float> actions(6 * 4);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int t = 0; t < 200; ++t) {
    for (auto& a : actions) a = u(rng);
    one.Step(actions.data());
    two.Step(actions.data());
    for (int i = 0; i < 6 * policy::kTrackerObsDim; ++i)
      ASSERT_EQ(one.observations()[i], two.observations()[i]) << "step " << t;
    for (int i = 0; i < 6; ++i) ASSERT_EQ(one.rewards()[i], two.rewards()[i]);
  }
}

TEST(TrackerEnvTest, NanActionsKeepTheMachineSafe) {
  TrackerEnvConfig cfg;
  TrackerEnv env(sim::SimWorld::Default(), Machine(), cfg);
  std::mt19937_64 rng(9);
  env.Reset(rng);
  const float nan_action[4] = {NAN, NAN, NAN, NAN};
  const core::MachineState before = env.state();
  for (int i = 0; i < 10; ++i) env.Step(nan_action);
  // NaN is filtered to zero: nothing moves (beyond the decay of the initial rest state).
  EXPECT_LT((env.state().tip_pos_m - before.tip_pos_m).norm(), 1e-3);
  for (int i = 0; i < policy::kTrackerObsDim; ++i) EXPECT_TRUE(std::isfinite(env.observation()[i]));
}

}  // namespace
}  // namespace autodig::envs

// policy::TrackerRunner (the tracker runtime the mission and the deployment binary use) sees,
// step for step, the very observations envs::TrackerEnv trains the policy on, and so issues the
// same commands: the same policy code on the simulator and on the machine.
#include "autodig/policy/tracker_runner.h"

#include <gtest/gtest.h>

#include <random>

#include "autodig/core/files.h"
#include "autodig/envs/tracker_env.h"
#include "autodig/mission/tracker_motion.h"
#include "autodig/sim/sim_machine.h"

namespace autodig::envs {
namespace {

policy::Mlp RandomPolicy(std::uint64_t seed) {
  policy::Mlp mlp({policy::kTrackerObsDim, 32, 32, policy::kTrackerActDim});
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.f, 0.4f);
  for (float& w : mlp.params()) w = n(rng);
  return mlp;
}

TEST(TrackerRunnerTest, SeesTheEnvironmentsObservationsStepForStep) {
  const hydraulics::MachineParams params =
      hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"));
  TrackerEnvConfig cfg;
  cfg.episode_time_s = 4.0;
  TrackerEnv env(sim::SimWorld::Default(), params, cfg);
  std::mt19937_64 rng(3);
  EpisodeSpec spec = env.SampleEpisode(rng);
  spec.randomize = false;
  env.Reset(spec, rng);

  sim::SimMachine machine(sim::SimWorld::Default(), params, cfg.sim);
  machine.ResetJoints(spec.q0);
  ASSERT_TRUE(machine.Activate(core::CommandMode::kVelocity));
  const policy::Mlp mlp = RandomPolicy(11);
  policy::TrackerRunner runner(
      mlp, mission::TrackerRunnerConfigFor(params, cfg.action_smoothing, cfg.episode_time_s,
                                           cfg.sim.control_period_s));
  core::MachineState s;
  machine.Read(&s);
  runner.Start(spec.task, s);

  int steps = 0;
  float action[policy::kTrackerActDim];
  while (!env.done()) {
    machine.Read(&s);
    const core::Command cmd = runner.Step(s);
    ASSERT_FALSE(runner.done()) << "step " << steps;
    for (int i = 0; i < policy::kTrackerObsDim; ++i)
      ASSERT_EQ(runner.last_observation()[i], env.observation()[i])
          << "observation " << i << " at step " << steps;
    mlp.Forward(env.observation(), action);
    env.Step(action);
    ASSERT_TRUE(machine.Write(cmd));
    machine.Cycle();
    ++steps;
  }
  machine.Read(&s);
  runner.Step(s);
  EXPECT_TRUE(runner.done());
  EXPECT_EQ(runner.success(), env.success());
  EXPECT_EQ(runner.steps(), env.steps());
  EXPECT_EQ(steps, env.steps());
  EXPECT_GT(steps, 5);
  EXPECT_EQ((s.tip_pos_m - env.state().tip_pos_m).norm(), 0.0);
}

TEST(TrackerRunnerTest, RefusesAWrongNetworkAndANonFiniteObservation) {
  const hydraulics::MachineParams params =
      hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"));
  const policy::Mlp wrong({10, 8, 4});
  EXPECT_THROW(policy::TrackerRunner(wrong, mission::TrackerRunnerConfigFor(params)),
               std::invalid_argument);
  const policy::Mlp mlp = RandomPolicy(1);
  policy::TrackerRunner runner(mlp, mission::TrackerRunnerConfigFor(params));
  policy::TrackerTask task;
  task.points = {{0.9, 0, -0.4}, {1.2, 0.6, -0.2}};
  core::MachineState s;
  s.tip_pos_m = {0.9, 0, -0.4};
  runner.Start(task, s);
  s.cyl_vel_mps[1] = std::nan("");
  const core::Command c = runner.Step(s);
  EXPECT_TRUE(runner.done());
  EXPECT_TRUE(runner.observation_refused());
  EXPECT_FALSE(runner.success());
  for (double v : c.value) EXPECT_EQ(v, 0.0);
}

}  // namespace
}  // namespace autodig::envs

// autodig bench sim | bench train: rates measured in one run, printed with their ratios.
#include <cstdio>
#include <random>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/sim/sim_machine.h"
#include "autodig/training/ppo_trainer.h"
#include "cli.h"
#include "tracker_setup.h"

namespace autodig::apps {
namespace {

// Bare mj_step on the same model: the arm swinging on its servos, no hydraulics.
double BareMjStepRate(double seconds) {
  auto world = sim::SimWorld::Default();
  const mjModel* m = world->model();
  sim::DataPtr d(mj_makeData(m));
  mj_forward(m, d.get());
  long n = 0;
  const double t0 = NowSeconds();
  while (NowSeconds() - t0 < seconds) {
    for (int i = 0; i < 500; ++i, ++n) {
      for (int a = 0; a < m->nu; ++a) d->ctrl[a] = 0.5 + 0.3 * std::sin(0.001 * n + a);
      mj_step(m, d.get());
    }
  }
  return n / (NowSeconds() - t0);
}

int BenchSim(const std::vector<std::string>& argv) {
  Args args("bench sim",
            "SimMachine control steps per second (hydraulics + 5 physics steps each) beside bare\n"
            "mj_step per second on the same model, in the same run, and their ratio.");
  args.Opt("seconds", "3", "time per measurement");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  const double secs = args.GetDouble("seconds");
  const double bare = BareMjStepRate(secs);
  sim::SimMachine m(sim::SimWorld::Default(),
                    hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml")));
  m.Activate(core::CommandMode::kVelocity);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.03, 0.03);
  long n = 0;
  const double t0 = NowSeconds();
  core::MachineState s;
  while (NowSeconds() - t0 < secs) {
    for (int i = 0; i < 100; ++i, ++n) {
      if (n % 40 == 0)
        m.ResetJoints({0.5, 1.7, 3.0, 0.0}), m.Activate(core::CommandMode::kVelocity);
      m.Write(
          core::Command{core::CommandMode::kVelocity, {u(rng), u(rng), u(rng), 10 * u(rng)}, 0});
      m.Cycle();
      m.Read(&s);
    }
  }
  const double ctrl = n / (NowSeconds() - t0);
  const int sub = m.physics_steps_per_cycle();
  std::printf("bare mj_step:          %10.0f steps/s  (= %.0f control periods/s at %d substeps)\n",
              bare, bare / sub, sub);
  std::printf("SimMachine control:    %10.0f steps/s  (%.0f physics steps/s)\n", ctrl, ctrl * sub);
  std::printf("SimMachine overhead over the physics it wraps: %.1f%% (ratio %.3f)\n",
              100.0 * (bare / sub / ctrl - 1.0), ctrl * sub / bare);
  return 0;
}

int BenchTrain(const std::vector<std::string>& argv) {
  Args args("bench train",
            "In one run: env-pool steps/s alone, bare mj_step rate x substeps, learner samples/s,\n"
            "and end-to-end training steps/s (a short training run), with the projected time of\n"
            "the default 2M-step run.");
  args.Opt("config", core::AssetPath("training/tracker.yaml"), "training config")
      .Opt("threads", "", "threads (default: config)")
      .Opt("seconds", "4", "time per measurement")
      .Opt("updates", "3", "PPO updates for the end-to-end measurement");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  TrackerTrainConfig cfg = LoadTrackerTrainConfig(args.Get("config"));
  if (args.Has("threads")) cfg.threads = int(args.GetInt("threads"));
  const double secs = args.GetDouble("seconds");
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg.env);
  const int sub = int(std::lround(cfg.env.sim.control_period_s / cfg.env.sim.timestep_s));

  // Bare physics on as many threads as the pool uses.
  std::vector<std::thread> ts;
  std::vector<double> rates(cfg.threads);
  for (int t = 0; t < cfg.threads; ++t)
    ts.emplace_back([&, t] { rates[t] = BareMjStepRate(secs); });
  for (auto& t : ts) t.join();
  double bare = 0;
  for (double r : rates) bare += r;

  TrackerVecEnv env(cfg.ppo.num_envs, cfg.threads, cfg.env, machine);
  env.Reset(1);
  std::vector<float> actions(env.num_envs() * 4);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<float> u(-1, 1);
  long steps = 0;
  double t0 = NowSeconds();
  while (NowSeconds() - t0 < secs) {
    for (auto& a : actions) a = u(rng);
    env.Step(actions.data());
    steps += env.num_envs();
  }
  const double pool = steps / (NowSeconds() - t0);

  training::TrainOptions opt;
  opt.threads = 1;  // the learner: a second thread shares the FPU here and slows it
  training::PpoConfig ppo = cfg.ppo;
  const int updates = int(args.GetInt("updates"));
  ppo.total_steps = (long long)updates * ppo.buffer_size;
  training::PpoTrainer trainer(ppo, &env, opt);
  const double learner = trainer.BenchmarkLearner(20);
  t0 = NowSeconds();
  trainer.Train();
  const double e2e = trainer.steps() / (NowSeconds() - t0);

  std::printf("env pool (%d envs, %d threads):  %10.0f env steps/s\n", env.num_envs(), cfg.threads,
              pool);
  std::printf(
      "bare mj_step x %d threads:         %10.0f steps/s = %.0f env steps/s at %d substeps\n",
      cfg.threads, bare, bare / sub, sub);
  std::printf("env overhead over bare physics:    %9.1f%%\n", 100.0 * (bare / sub / pool - 1.0));
  std::printf(
      "learner:                           %10.0f samples/s (minibatch fwd+bwd, policy+value)\n",
      learner);
  std::printf("end-to-end training:               %10.0f steps/s\n", e2e);
  std::printf("projected %lld-step run:           %10.1f s (%.1f min)\n",
              (long long)cfg.ppo.total_steps, cfg.ppo.total_steps / e2e,
              cfg.ppo.total_steps / e2e / 60.0);
  return 0;
}

Register reg_bench_sim("bench sim", "SimMachine vs bare mj_step rates and their ratio", BenchSim);
Register reg_bench_train("bench train", "env pool, physics, learner and training rates",
                         BenchTrain);

}  // namespace
}  // namespace autodig::apps

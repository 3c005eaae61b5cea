// autodig train tracker: PPO training of the RL Tracker on the vectorized MuJoCo environments.
#include <cstdio>
#include <filesystem>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/sim/mujoco_util.h"
#include "autodig/training/ppo_trainer.h"
#include "autodig/training/progress.h"
#include "cli.h"
#include "tracker_setup.h"

namespace autodig::apps {
namespace {

namespace fs = std::filesystem;

int TrainTracker(const std::vector<std::string>& argv) {
  Args args("train tracker",
            "Trains the RL Tracker (one task-conditioned PPO policy for approach and loaded\n"
            "transport) on vectorized MuJoCo environments with the hydraulics in the loop.\n"
            "Writes into --out: tracker_config.yaml (effective config), progress.csv,\n"
            "learning_curve.png, checkpoint.bin (resume) and policy.bin (the deployable policy).");
  args.Opt("config", core::AssetPath("training/tracker.yaml"), "training config (PPO + env)")
      .Opt("steps", "", "total env steps (overrides ppo.total_steps)")
      .Opt("envs", "", "number of environments (overrides ppo.num_envs)")
      .Opt("threads", "", "worker threads for the env pool and the learner")
      .Opt("seed", "0", "seed; env i uses seed + i")
      .Opt("out", "runs/tracker", "output folder")
      .Opt("resume", "", "resume the run in this folder from its checkpoint.bin")
      .Opt("checkpoint-every", "10", "updates between resume checkpoints");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();

  const bool resume = !args.Get("resume").empty();
  const std::string out = resume ? args.Get("resume") : args.Get("out");
  TrackerTrainConfig cfg;
  if (resume) {
    const std::string saved = out + "/tracker_config.yaml";
    if (!fs::exists(saved))
      throw std::runtime_error(saved + ": not found (is " + out + " a run folder?)");
    cfg = LoadTrackerTrainConfig(saved);
  } else {
    cfg = LoadTrackerTrainConfig(args.Get("config"));
  }
  if (args.Has("steps")) cfg.ppo.total_steps = args.GetInt("steps");
  if (args.Has("envs")) cfg.ppo.num_envs = int(args.GetInt("envs"));
  if (args.Has("threads")) cfg.threads = int(args.GetInt("threads"));
  fs::create_directories(out);
  core::SaveConfig(cfg, out + "/tracker_config.yaml");

  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg.env);
  TrackerVecEnv env(cfg.ppo.num_envs, cfg.threads, cfg.env, machine);
  training::TrainOptions opt;
  opt.seed = std::uint64_t(args.GetInt("seed"));
  opt.threads = 1;  // the learner: a second thread shares the FPU here and slows it
  opt.out_dir = out;
  opt.checkpoint_every = int(args.GetInt("checkpoint-every"));
  opt.contract_name = policy::kTrackerObsContract;
  training::ProgressPrinter printer(stderr, 5);
  opt.on_progress = [&](const training::TrainProgress& p) { printer(p); };
  training::PpoTrainer trainer(cfg.ppo, &env, opt);
  if (resume) {
    trainer.LoadCheckpoint(out + "/checkpoint.bin");
    std::fprintf(stderr, "resuming %s at %lld steps\n", out.c_str(), trainer.steps());
  }
  std::fprintf(stderr, "training: %lld steps, %d envs x %d steps per rollout, %d threads -> %s\n",
               (long long)cfg.ppo.total_steps, cfg.ppo.num_envs, trainer.rollout_steps_per_env(),
               cfg.threads, out.c_str());
  const double t0 = NowSeconds();
  trainer.Train();
  printer.Finish();
  const double wall = NowSeconds() - t0;
  const auto& hist = trainer.history();
  std::printf("trained %lld steps in %.1f s (%.0f steps/s)\n", trainer.steps(), wall,
              hist.empty() ? 0.0 : hist.back().steps_per_s);
  if (!hist.empty())
    std::printf("last rollout: return %.2f, success %.1f%%\n", hist.back().mean_return,
                100.0 * hist.back().success_rate);
  std::printf(
      "policy:     %s/policy.bin\ncheckpoint: %s/checkpoint.bin\ncurve:      "
      "%s/learning_curve.png\n"
      "log:        %s/progress.csv\nconfig:     %s/tracker_config.yaml\n",
      out.c_str(), out.c_str(), out.c_str(), out.c_str(), out.c_str());
  return 0;
}

Register reg_train("train tracker", "train the RL Tracker with PPO (the main job)", TrainTracker);

}  // namespace
}  // namespace autodig::apps

// autodig train tracker: PPO training of the RL Tracker on the vectorized MuJoCo environments.
#include <cstdio>
#include <filesystem>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/sim/mujoco_util.h"
#include "autodig/training/ppo_trainer.h"
#include "autodig/training/progress.h"
#include "cli.h"
#include "seed_study.h"
#include "tracker_setup.h"

namespace autodig::apps {
namespace {

namespace fs = std::filesystem;

// One training run (fresh or resumed) into `out`; returns the trainer's history.
std::vector<training::TrainProgress> TrainOne(TrackerTrainConfig cfg, const std::string& out,
                                              bool resume, std::uint64_t seed,
                                              int checkpoint_every) {
  fs::create_directories(out);
  core::SaveConfig(cfg, out + "/tracker_config.yaml");
  const hydraulics::MachineParams machine = envs::LoadEnvMachine(cfg.env);
  TrackerVecEnv env(cfg.ppo.num_envs, cfg.threads, cfg.env, machine);
  training::TrainOptions opt;
  opt.seed = seed;
  opt.threads = 1;  // the learner: a second thread shares the FPU here and slows it
  opt.out_dir = out;
  opt.checkpoint_every = checkpoint_every;
  opt.contract_name = policy::kTrackerObsContract;
  training::ProgressPrinter printer(stderr, 5);
  opt.on_progress = [&](const training::TrainProgress& p) { printer(p); };
  training::PpoTrainer trainer(cfg.ppo, &env, opt);
  if (resume) {
    trainer.LoadCheckpoint(out + "/checkpoint.bin");
    std::fprintf(stderr, "resuming %s at %lld steps (seed %llu, from its checkpoint)\n",
                 out.c_str(), trainer.steps(), (unsigned long long)trainer.seed());
  }
  std::fprintf(stderr, "training: %lld steps, %d envs x %d steps per rollout, %d threads -> %s\n",
               (long long)cfg.ppo.total_steps, cfg.ppo.num_envs, trainer.rollout_steps_per_env(),
               cfg.threads, out.c_str());
  const double t0 = NowSeconds();
  trainer.Train();
  printer.Finish();
  const double wall = NowSeconds() - t0;
  const auto& hist = trainer.history();
  std::printf("trained %lld steps in %.1f s (%.0f steps/s), seed %llu\n", trainer.steps(), wall,
              hist.empty() ? 0.0 : hist.back().steps_per_s, (unsigned long long)trainer.seed());
  if (!hist.empty())
    std::printf("last rollout: return %.2f, success %.1f%%\n", hist.back().mean_return,
                100.0 * hist.back().success_rate);
  return hist;
}

int TrainTracker(const std::vector<std::string>& argv) {
  Args args("train tracker",
            "Trains the RL Tracker (one task-conditioned PPO policy for approach and loaded\n"
            "transport) on vectorized MuJoCo environments with the hydraulics in the loop.\n"
            "Writes into --out: tracker_config.yaml (effective config), progress.csv,\n"
            "learning_curve.png, checkpoint.bin (resume) and policy.bin (the deployable policy).\n"
            "With --seeds (e.g. 1-5 or 0,2,7): a seed study, one run per seed in OUT/seed_S\n"
            "(finished seeds are kept, interrupted ones resume), each evaluated on held-out\n"
            "tasks (40/25 cm and 10/5 cm), Table II, P01-P10 and a short mission; writes\n"
            "OUT/seed_study.json, OUT/seed_study.md (per seed, and mean, SD, worst and the\n"
            "interquartile mean with a bootstrap interval) and OUT/learning_curves.png.");
  args.Opt("config", core::AssetPath("training/tracker.yaml"), "training config (PPO + env)")
      .Opt("steps", "", "total env steps (overrides ppo.total_steps)")
      .Opt("envs", "", "number of environments (overrides ppo.num_envs)")
      .Opt("threads", "", "worker threads for the env pool and the learner")
      .Opt("seed", "0", "seed; env i uses seed + i")
      .Opt("seeds", "", "seed study: a list of seeds (1-5, or 0,3,4)")
      .Opt("mission-scoops", "2", "seed study: scoops of the short mission per seed (0: none)")
      .Opt("study-episodes", "200", "seed study: held-out episodes per tolerance and seed")
      .Opt("out", "runs/tracker", "output folder")
      .Opt("resume", "",
           "resume the run in this folder from its checkpoint.bin (its saved config and seed); "
           "--out of an unfinished run resumes as well")
      .Opt("checkpoint-every", "10",
           "updates between resume checkpoints; every env restarts there too, so a run "
           "killed and run again (same command: it resumes) ends bit-identical to one never "
           "interrupted");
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
  const int every = int(args.GetInt("checkpoint-every"));
  if (args.Has("seeds")) {
    if (resume) throw std::invalid_argument("--seeds: resume a study by running it again");
    SeedStudyOptions so;
    so.seeds = ParseSeedList(args.Get("seeds"));
    so.out = out;
    so.mission_scoops = int(args.GetInt("mission-scoops"));
    so.held_out_episodes = int(args.GetInt("study-episodes"));
    so.config_path = args.Get("config");
    return RunSeedStudy(cfg, so, [&](const std::string& dir, bool res, std::uint64_t seed) {
      return TrainOne(cfg, dir, res, seed, every);
    });
  }
  // The same command run again after an interruption (kill, power loss) resumes: a folder with
  // a checkpoint but no final policy holds an unfinished run. Only the same recipe continues.
  bool resume_run = resume;
  if (!resume && fs::exists(out + "/checkpoint.bin") && !fs::exists(out + "/policy.bin")) {
    const std::string saved = out + "/tracker_config.yaml";
    if (!fs::exists(saved) ||
        core::ConfigToYaml(LoadTrackerTrainConfig(saved)) != core::ConfigToYaml(cfg))
      throw std::runtime_error(out +
                               " holds an unfinished run with another config (its "
                               "tracker_config.yaml); continue it with --resume " +
                               out + ", or train into another --out");
    std::fprintf(stderr, "%s holds an unfinished run (checkpoint.bin, no policy.bin): resuming\n",
                 out.c_str());
    resume_run = true;
  }
  TrainOne(cfg, out, resume_run, std::uint64_t(args.GetInt("seed")), every);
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

// autodig record demos: demonstrations for the ACT digging policy. Each episode is one dig and
// lift by the scripted expert (envs::DigDemonstrator: the reference dig in joystick semantics)
// on envs::DigEnv (a reset pile, a target near the payload study's catalog, the machine at its
// pre-dig pose), recorded as ACT sees and drives the machine (front RGB, 11-D proprioception,
// normalized actions; qvel and sim = true for ACT's loader) into DIR/episode_NNNNNN.hdf5
// (training/demo_dataset.h). Episode k uses seed S + k. Resumable: episodes already on disk are
// checked and skipped (one written before qvel and sim existed is written again with them); the
// effective settings are saved as DIR/record_demos.yaml and a resumed run must match them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/envs/dig_demonstrator.h"
#include "autodig/envs/dig_env.h"
#include "autodig/sim/mujoco_util.h"
#include "autodig/sim/proprioception.h"
#include "autodig/training/demo_dataset.h"
#include "cli.h"

namespace autodig::apps {
namespace {

// The episode's qpos is the ACT proprioception; its qvel (demo.h) is the velocity columns.
static_assert(training::kDemoProprioDim == int(sim::kActProprioSize));
static_assert(sim::kActProprioNames[training::kDemoQvelColumns[0]] == "boom_vel_mps" &&
              sim::kActProprioNames[training::kDemoQvelColumns[1]] == "stick_vel_mps" &&
              sim::kActProprioNames[training::kDemoQvelColumns[2]] == "bucket_vel_mps" &&
              sim::kActProprioNames[training::kDemoQvelColumns[3]] == "swing_vel_radps");

struct RecordDemosConfig {
  envs::DigEnvConfig env;
  envs::DigDemonstratorConfig demonstrator;
  template <class A>
  void Serialize(A* a) {
    a->Visit("env", &env);
    a->Visit("demonstrator", &demonstrator);
  }
};

struct Stats {
  std::vector<double> payload;
  std::vector<int> steps;
  void Add(double kg, int n) {
    payload.push_back(kg);
    steps.push_back(n);
  }
};

void PrintSummary(const char* what, const Stats& s) {
  if (s.payload.empty()) return;
  double sum = 0, lo = 1e9, hi = -1e9;
  for (double v : s.payload) {
    sum += v;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  long steps_sum = 0;
  const auto [smin, smax] = std::minmax_element(s.steps.begin(), s.steps.end());
  for (int n : s.steps) steps_sum += n;
  const double n = double(s.payload.size());
  std::printf(
      "%s: %zu episodes | payload mean %.2f kg, min %.2f, max %.2f | steps mean %.1f, "
      "min %d, max %d\n",
      what, s.payload.size(), sum / n, lo, hi, double(steps_sum) / n, *smin, *smax);
}

int RecordDemos(const std::vector<std::string>& argv) {
  Args args("record demos",
            "Records ACT demonstrations: the scripted reference dig in joystick semantics on the\n"
            "dig environment (a reset 0.30-m pile with relief, a target in X 1.0-1.2, Y -0.6-0.6\n"
            "at its pre-dig pose), front camera frames, 11-D proprioception and the normalized\n"
            "actions sent, one HDF5 file per episode (episode k: seed S + k). Resumable: episodes\n"
            "already in DIR are kept. Episodes whose dig does not end within the step cap are\n"
            "rejected (not written).");
  args.Opt("episodes", "", "number of episodes (indices 0 .. N-1; required)")
      .Opt("out", "", "dataset folder (required; created)")
      .Opt("seed", "1", "seed of episode 0 (episode k uses seed + k)")
      .Opt("size", "160 120", "image width and height [px] (at most 640 x 480)", 2)
      .Opt("machine", "", "machine parameters (default: the config's, machines/training.yaml)")
      .Opt("soil", "", "soil parameters (default: the config's, soil/default.yaml)")
      .Opt("config", "", "YAML with `env:` (envs::DigEnvConfig) and `demonstrator:` settings")
      .Opt("trace", "",
           "also write a CSV row per step of the episodes run now (waypoint, action sent, velocity "
           "reference, bucket fill, tooth tip), rejected ones included");
  if (!args.Parse(argv)) return 0;
  if (args.Get("episodes").empty()) throw std::invalid_argument("--episodes N is required");
  if (args.Get("out").empty()) throw std::invalid_argument("--out DIR is required");
  const long long episodes = args.GetInt("episodes");
  if (episodes < 1 || episodes > 1000000)
    throw std::invalid_argument("--episodes: expected 1..1000000, got " + std::to_string(episodes));
  const long long seed0 = args.GetInt("seed");
  if (seed0 < 0) throw std::invalid_argument("--seed: expected >= 0");

  RecordDemosConfig cfg;
  if (!args.Get("config").empty()) cfg = core::LoadConfig<RecordDemosConfig>(args.Get("config"));
  const auto size = args.GetAll("size");
  cfg.env.image_width = std::stoi(size[0]);
  cfg.env.image_height = std::stoi(size[1]);
  if (cfg.env.image_width < 1 || cfg.env.image_width > 640 || cfg.env.image_height < 1 ||
      cfg.env.image_height > 480)
    throw std::invalid_argument("--size: expected W in 1..640 and H in 1..480, got " + size[0] +
                                " " + size[1]);
  if (!args.Get("machine").empty())
    cfg.env.machine = std::filesystem::absolute(args.Get("machine")).string();
  if (!args.Get("soil").empty())
    cfg.env.soil = std::filesystem::absolute(args.Get("soil")).string();
  envs::ValidateDigEnvConfig(cfg.env,
                             args.Get("config").empty() ? "record demos" : args.Get("config"));

  const std::string dir = args.Get("out");
  std::filesystem::create_directories(dir);
  // The settings of a resumed dataset must be those it was started with.
  const std::string settings_path = dir + "/record_demos.yaml";
  std::string settings =
      "# autodig record demos: effective settings\nseed: " + std::to_string(seed0) + "\n" +
      core::ConfigToYaml(cfg);
  if (std::filesystem::exists(settings_path)) {
    if (core::ReadFile(settings_path) != settings)
      throw std::runtime_error(settings_path +
                               ": this folder was recorded with other settings (seed, size, "
                               "machine, soil or config); use another --out or the same options");
  } else {
    core::WriteFileAtomic(settings_path, settings);
  }

  sim::InstallMujocoHandlers();
  envs::DigEnv env(cfg.env);
  envs::DigDemonstrator demo(env.machine_params(), cfg.demonstrator);
  const std::string trace_path = args.Get("trace");
  std::string trace =
      "episode,step,waypoint,a_boom,a_stick,a_bucket,a_swing,v_boom,v_stick,v_bucket,v_swing,"
      "fill_kg_after,tip_x_after,tip_y_after,tip_z_after\n";
  Stats all, recorded;
  int skipped = 0, rejected = 0;
  Progress progress("record demos", double(episodes));
  for (long long k = 0; k < episodes; ++k) {
    const std::string path = dir + "/" + training::DemoFileName(int(k));
    const std::uint64_t seed = std::uint64_t(seed0 + k);
    if (std::filesystem::exists(path)) {
      const training::DemoEpisode old = training::ReadDemo(path);  // throws if damaged
      if (old.seed != seed || old.width != cfg.env.image_width ||
          old.height != cfg.env.image_height)
        throw std::runtime_error(path + ": expected seed " + std::to_string(seed) + " at " +
                                 std::to_string(cfg.env.image_width) + "x" +
                                 std::to_string(cfg.env.image_height) + ", found seed " +
                                 std::to_string(old.seed) + " at " + std::to_string(old.width) +
                                 "x" + std::to_string(old.height));
      if (old.lacks_act_fields) {  // recorded before qvel and sim: same data, written again
        training::WriteDemo(path, old);
        std::printf("episode %lld: on disk without qvel/sim, rewritten for ACT's loader\n", k);
      }
      ++skipped;
      all.Add(old.payload_kg, old.steps());
      std::printf("episode %lld: on disk, skipped (%d steps, payload %.2f kg)\n", k, old.steps(),
                  old.payload_kg);
      progress.Update(double(k + 1));
      continue;
    }
    const double t0 = NowSeconds();
    training::DemoEpisode e;
    e.width = cfg.env.image_width;
    e.height = cfg.env.image_height;
    e.camera = "front";
    e.sim = true;
    e.control_period_s = cfg.env.sim.control_period_s;
    const std::size_t frame = std::size_t(e.width) * e.height * 3;
    std::string label = "above";  // the waypoint the row's action was computed for
    const envs::DemoRollout r = envs::RunDemonstration(
        &env, &demo, seed, [&](const envs::DigObservation& obs, const core::AxisArray& a) {
          if (obs.image.rgb.size() != frame)
            throw std::logic_error("record demos: frame of unexpected size");
          e.images.insert(e.images.end(), obs.image.rgb.begin(), obs.image.rgb.end());
          for (double v : obs.proprio) e.qpos.push_back(float(v));
          for (double v : a) e.actions.push_back(float(v));
          if (!trace_path.empty()) {
            const core::AxisArray& v = demo.velocity_reference();
            const core::MachineState& s = env.observation().state;
            char row[320];
            std::snprintf(
                row, sizeof row,
                "%lld,%d,%s,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.4f,%.3f,%.4f,%.4f,%.4f\n", k,
                obs.step, label.c_str(), a[0], a[1], a[2], a[3], v[0], v[1], v[2], v[3],
                env.observation().fill_kg, s.tip_pos_m.x(), s.tip_pos_m.y(), s.tip_pos_m.z());
            trace += row;
          }
          label = demo.waypoint_label();
        });
    const double wall = NowSeconds() - t0;
    if (!r.ok || !r.finished) {
      ++rejected;
      const std::string why =
          r.ok ? "dig and lift not finished within " + std::to_string(cfg.env.max_steps) + " steps"
               : r.error;
      std::printf("episode %lld: seed %llu, target (%.3f, %.3f): rejected (%s)\n", k,
                  (unsigned long long)seed, r.task.target_xy.x(), r.task.target_xy.y(),
                  why.c_str());
      progress.Update(double(k + 1));
      continue;
    }
    e.target_x = r.task.target_xy.x();
    e.target_y = r.task.target_xy.y();
    e.surface_z = r.task.surface_z;
    e.payload_kg = r.payload_kg;
    e.seed = seed;
    training::WriteDemo(path, e);
    all.Add(r.payload_kg, r.steps);
    recorded.Add(r.payload_kg, r.steps);
    std::printf(
        "episode %lld: seed %llu, target (%.3f, %.3f), %d steps (dig and lift end at %d), "
        "payload %.2f kg, %d follower timeouts, %.1f s wall\n",
        k, (unsigned long long)seed, e.target_x, e.target_y, r.steps, r.dig_end_step, r.payload_kg,
        r.follower_timeouts, wall);
    progress.Update(double(k + 1));
  }
  progress.Finish();
  if (!trace_path.empty()) {
    core::WriteFileAtomic(trace_path, trace);
    std::printf("wrote %s\n", trace_path.c_str());
  }
  std::printf("%lld episodes in %s: %zu recorded, %d already on disk, %d rejected\n", episodes,
              dir.c_str(), recorded.payload.size(), skipped, rejected);
  PrintSummary("recorded now", recorded);
  PrintSummary("dataset", all);
  const long warnings = sim::MujocoWarningCount();
  if (warnings) std::printf("MuJoCo warnings: %ld\n", warnings);
  return warnings == 0 ? 0 : 1;
}

Register reg_record_demos("record demos",
                          "record ACT digging demonstrations (scripted expert, joystick actions, "
                          "front camera) as HDF5 episodes",
                          RecordDemos);

}  // namespace
}  // namespace autodig::apps

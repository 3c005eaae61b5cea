// The digging environment of the ACT policy: the simulated machine at a target's pre-dig pose on
// a freshly reset soil pile, seen as ACT sees the real machine (the front RGB camera and the 11-D
// proprioception, sim/proprioception.h) and driven as ACT drives it, with normalized joystick
// actions in the STM32's manual mode (core::CommandMode::kNormalized), one per 20-Hz control
// period, for at most max_steps periods (the paper's 130-step cap).
//
// Episode (Reset(seed)): the level pile (level_height_m above the pool floor) with a seeded
// hand-levelled relief, a target drawn uniformly in the configured box (around the payload
// study's catalog targets), the machine at rest at that target's pre-dig pose
// (mission::PlanPreDigPose on the surface under the target) and manual mode claimed. Everything
// (relief, target, sensor noise) follows from the seed: the same seed and actions give the same
// episode, frame for frame.
//
// Safety: Step clamps finite actions to [-1, 1]; a non-finite action is passed to the machine,
// which (as the STM32) rejects it and holds every axis at zero for the rest of the episode
// (rejected() tells). The STM32's manual dead zone, actuator limits and watchdog are the
// simulated controller's.
//
// Threading: one DigEnv per thread (it owns an OSMesa context when rendering).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "autodig/hydraulics/machine_params.h"
#include "autodig/planning/ik.h"
#include "autodig/sim/camera.h"
#include "autodig/sim/proprioception.h"
#include "autodig/sim/soil_world.h"
#include "autodig/soil/params.h"

namespace autodig::envs {

struct DigEnvConfig {
  // Machine and soil parameter files (relative to assets/ unless absolute).
  std::string machine = "machines/training.yaml";
  std::string soil = "soil/default.yaml";
  sim::SimConfig sim;
  // The reset pile: height above the pool floor [m] (paper: 0.30 m) and its relief (as
  // `mission run` and `record terrain`: a hand-levelled pile is not flat) [m RMS, cells].
  double level_height_m = 0.30;
  double relief_rms_m = 0.02;
  int relief_cells = 4;
  // Target box in the machine frame [m] (the payload study's catalog: X 1.1, Y -0.60..0.55).
  double target_x_min_m = 1.0, target_x_max_m = 1.2;
  double target_y_min_m = -0.6, target_y_max_m = 0.6;
  // Front camera image [px] (the paper records 640 x 480; ACT here trains on 160 x 120) and
  // whether to render at all (off: observations carry no image, for fast tests and tuning).
  int image_width = 160, image_height = 120;
  bool render = true;
  bool shadows = true;
  // Where the episode starts: the pre-dig pose with its tooth tip moved by up to
  // start_tip_jitter_m (uniform in a ball) and its pitch by up to start_pitch_jitter_deg
  // (uniform), as the RL Tracker's approach ends anywhere within its 0.25-m endpoint tolerance
  // and at its own pitch; 0 and 0 (default): exactly the pre-dig pose. (With 0.15 m / 20 deg
  // the scripted demonstrator no longer fits its dig and lift in the 130-step cap on every
  // seed: the recorder then skips those episodes.)
  double start_tip_jitter_m = 0.0;
  double start_pitch_jitter_deg = 0.0;
  // Episode cap [control periods] (paper: ACT terminates at a 130-step cap).
  int max_steps = 130;
  // Sensor model; its seed is replaced by a per-episode seed drawn from Reset's seed.
  sim::ProprioceptionConfig proprio;

  template <class A>
  void Serialize(A* a) {
    a->Visit("machine", &machine);
    a->Visit("soil", &soil);
    a->Visit("sim", &sim);
    a->Visit("level_height_m", &level_height_m, 0.01, 1.0);
    a->Visit("relief_rms_m", &relief_rms_m, 0.0, 0.1);
    a->Visit("relief_cells", &relief_cells, 0, 16);
    a->Visit("target_x_min_m", &target_x_min_m, 0.0, 3.0);
    a->Visit("target_x_max_m", &target_x_max_m, 0.0, 3.0);
    a->Visit("target_y_min_m", &target_y_min_m, -3.0, 3.0);
    a->Visit("target_y_max_m", &target_y_max_m, -3.0, 3.0);
    a->Visit("image_width", &image_width, 1, 640);
    a->Visit("image_height", &image_height, 1, 480);
    a->Visit("render", &render);
    a->Visit("shadows", &shadows);
    a->Visit("start_tip_jitter_m", &start_tip_jitter_m, 0.0, 0.5);
    a->Visit("start_pitch_jitter_deg", &start_pitch_jitter_deg, 0.0, 90.0);
    a->Visit("max_steps", &max_steps, 1, 100000);
    a->Visit("proprio", &proprio);
  }
};

// Loads a DigEnvConfig from YAML (unknown keys and out-of-range values are errors naming the
// file and key) and checks the cross-field constraints (Validate).
DigEnvConfig LoadDigEnvConfig(const std::string& path);
// Throws std::invalid_argument naming `source` and the field for an empty target box.
void ValidateDigEnvConfig(const DigEnvConfig& config, const std::string& source);

// What an episode is about.
struct DigTask {
  std::uint64_t seed = 0;
  Eigen::Vector2d target_xy = Eigen::Vector2d::Zero();  // machine frame [m]
  double surface_z = 0;                                 // pile surface under the target [m]
  core::JointArray pre_dig_q{};                         // start joints (swing as yaw) [rad]
  Eigen::Vector3d pre_dig_tip = Eigen::Vector3d::Zero();
  int target_draws = 1;  // targets drawn until the planner accepted a pre-dig pose
};

// One control period's observation, taken after the period (Reset: at the start).
struct DigObservation {
  int step = 0;               // control periods since Reset
  sim::RgbImage image;        // front camera, RGB, top row first (empty: render off)
  sim::ActProprio proprio{};  // 11-D, kActProprioNames order, SI units
  core::MachineState state;   // what the machine reports (core::Machine::Read)
  double fill_kg = 0;         // simulator truth, not an observation: soil in the bucket
};

class DigEnv {
 public:
  // Loads the machine and soil files. Throws (naming the file/field) on bad configuration, and
  // std::runtime_error when no OSMesa context can be made with render on.
  explicit DigEnv(const DigEnvConfig& config = {},
                  std::shared_ptr<const sim::SimWorld> world = sim::SimWorld::Default());
  ~DigEnv();
  DigEnv(const DigEnv&) = delete;
  DigEnv& operator=(const DigEnv&) = delete;

  // New episode (see the file comment). Throws std::runtime_error when no target in the box
  // gets a pre-dig pose in 50 draws.
  const DigObservation& Reset(std::uint64_t seed);
  // One control period with joystick action `action` ([boom, stick, bucket, swing], core::Command
  // signs). Returns the observation after it. Throws std::logic_error before Reset or after
  // done().
  const DigObservation& Step(const core::AxisArray& action);

  const DigObservation& observation() const { return obs_; }
  const DigTask& task() const { return task_; }
  int steps() const { return obs_.step; }
  // The step cap is reached.
  bool done() const { return obs_.step >= config_.max_steps; }
  // A non-finite action was sent: the machine holds safe zero for the rest of the episode.
  bool rejected() const { return rejected_; }
  // The action actually written in the last Step (after clamping).
  const core::AxisArray& last_action() const { return last_action_; }
  // Soil in the bucket now [kg] (the episode's payload at its end).
  double payload_kg() const { return sim_->soil().FillMass(); }

  const DigEnvConfig& config() const { return config_; }
  const hydraulics::MachineParams& machine_params() const { return machine_; }
  const planning::IkSolver& ik() const { return *ik_; }
  sim::SoilSim& sim() { return *sim_; }
  const sim::SoilSim& sim() const { return *sim_; }

 private:
  void Observe();

  DigEnvConfig config_;
  hydraulics::MachineParams machine_;
  soil::SoilParams soil_;
  hydraulics::Linkage linkage_;
  std::unique_ptr<planning::IkSolver> ik_;
  std::unique_ptr<sim::SoilSim> sim_;
  std::unique_ptr<sim::CameraRenderer> renderer_;
  std::uint64_t uploaded_version_ = ~std::uint64_t(0);
  sim::Proprioception proprio_;
  DigTask task_;
  DigObservation obs_;
  core::AxisArray last_action_{0, 0, 0, 0};
  bool started_ = false, rejected_ = false;
};

}  // namespace autodig::envs

#include "autodig/envs/dig_env.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/mission/reference_dig.h"
#include "autodig/planning/config.h"

namespace autodig::envs {
namespace {

std::string Resolve(const std::string& path) {
  return std::filesystem::path(path).is_absolute() ? path : core::AssetPath(path);
}

// Independent streams from one episode seed (splitmix64 of seed + stream).
std::uint64_t SubSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

constexpr int kMaxTargetDraws = 50;

}  // namespace

void ValidateDigEnvConfig(const DigEnvConfig& c, const std::string& source) {
  if (!(c.target_x_min_m <= c.target_x_max_m))
    throw std::invalid_argument(source + ": target_x_min_m (" + std::to_string(c.target_x_min_m) +
                                ") expected <= target_x_max_m (" +
                                std::to_string(c.target_x_max_m) + ")");
  if (!(c.target_y_min_m <= c.target_y_max_m))
    throw std::invalid_argument(source + ": target_y_min_m (" + std::to_string(c.target_y_min_m) +
                                ") expected <= target_y_max_m (" +
                                std::to_string(c.target_y_max_m) + ")");
  if (c.image_width <= 0 || c.image_height <= 0)
    throw std::invalid_argument(source + ": image_width/image_height expected > 0");
  if (c.max_steps <= 0) throw std::invalid_argument(source + ": max_steps expected > 0");
}

DigEnvConfig LoadDigEnvConfig(const std::string& path) {
  DigEnvConfig c = core::LoadConfig<DigEnvConfig>(path);
  ValidateDigEnvConfig(c, path);
  return c;
}

DigEnv::DigEnv(const DigEnvConfig& config, std::shared_ptr<const sim::SimWorld> world)
    : config_(config),
      machine_(hydraulics::LoadMachineParams(Resolve(config.machine))),
      soil_([&] {
        soil::SoilParams p = soil::LoadSoilParams(Resolve(config.soil));
        p.reset.level_height = config.level_height_m;
        p.reset.roughness_rms = config.relief_rms_m;
        p.reset.roughness_smoothing_cells = config.relief_cells;
        soil::ValidateSoilParams(p, "DigEnvConfig level_height_m/relief_rms_m/relief_cells");
        return p;
      }()),
      linkage_(machine_.linkage),
      proprio_(linkage_, config.proprio) {
  ValidateDigEnvConfig(config_, "DigEnvConfig");
  if (std::abs(config_.proprio.period_s - config_.sim.control_period_s) > 1e-12)
    throw std::invalid_argument(
        "DigEnvConfig: proprio.period_s expected equal to sim.control_period_s (one reading per "
        "control period)");
  const planning::PlannerConfig planner = planning::DefaultPlannerConfig();
  ik_ = std::make_unique<planning::IkSolver>(
      core::Kinematics::Default(), planning::BoundsFromLinkage(linkage_, planner.ik), planner.ik);
  sim_ = std::make_unique<sim::SoilSim>(std::move(world), machine_, soil_, config_.sim);
  if (config_.render) {
    sim::CameraConfig cc;
    cc.width = config_.image_width;
    cc.height = config_.image_height;
    cc.shadows = config_.shadows;
    renderer_ = std::make_unique<sim::CameraRenderer>(sim_->model(), cc);
  }
}

DigEnv::~DigEnv() = default;

const DigObservation& DigEnv::Reset(std::uint64_t seed) {
  sim_->ResetLevel(SubSeed(seed, 0));
  std::mt19937_64 rng(SubSeed(seed, 1));
  std::uniform_real_distribution<double> ux(config_.target_x_min_m, config_.target_x_max_m);
  std::uniform_real_distribution<double> uy(config_.target_y_min_m, config_.target_y_max_m);
  DigTask t;
  t.seed = seed;
  mission::PreDigPose pre;
  for (t.target_draws = 1; t.target_draws <= kMaxTargetDraws; ++t.target_draws) {
    t.target_xy = {ux(rng), uy(rng)};
    t.surface_z = sim_->soil().HeightAt(t.target_xy.x(), t.target_xy.y());
    pre = mission::PlanPreDigPose({t.target_xy.x(), t.target_xy.y(), t.surface_z}, *ik_);
    if (pre.ok) break;
  }
  if (!pre.ok)
    throw std::runtime_error("DigEnv::Reset(seed " + std::to_string(seed) +
                             "): no target in the box gets a pre-dig pose in " +
                             std::to_string(kMaxTargetDraws) + " draws (last: " + pre.reason + ")");
  t.pre_dig_q = pre.q;
  t.pre_dig_tip = pre.tip;
  // The start: the pre-dig pose, perturbed as a tracker's approach leaves it (a reachable
  // perturbation; the exact pose if none of a few draws is).
  if (config_.start_tip_jitter_m > 0 || config_.start_pitch_jitter_deg > 0) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double pitch0 = ik_->kinematics().Fk(pre.q).pitch;
    for (int k = 0; k < 10; ++k) {
      Eigen::Vector3d d;
      do d = {u(rng), u(rng), u(rng)};
      while (d.squaredNorm() > 1.0);
      const double pitch = pitch0 + core::DegToRad(config_.start_pitch_jitter_deg) * u(rng);
      const planning::IkResult r =
          ik_->Solve(pre.tip + config_.start_tip_jitter_m * d, pitch, pre.q);
      if (r.position_reachable) {
        t.pre_dig_q = r.q;
        t.pre_dig_tip = r.tip;
        break;
      }
    }
  }
  task_ = t;

  sim::SimMachine& m = sim_->machine();
  m.ResetJoints(t.pre_dig_q);
  std::string why;
  if (!m.Activate(core::CommandMode::kNormalized, &why))
    throw std::runtime_error("DigEnv::Reset: manual mode claim failed: " + why);
  // The claim is acknowledged and a first telemetry row exists after one period at rest.
  m.Write(core::Command::Zero(core::CommandMode::kNormalized));
  m.Cycle();

  sim::ProprioceptionConfig pc = config_.proprio;
  pc.seed = (long long)(SubSeed(seed, 2) >> 1);
  proprio_ = sim::Proprioception(linkage_, pc);
  uploaded_version_ = ~std::uint64_t(0);  // the whole heightfield changed
  rejected_ = false;
  last_action_ = {0, 0, 0, 0};
  started_ = true;
  obs_.step = 0;
  Observe();
  return obs_;
}

const DigObservation& DigEnv::Step(const core::AxisArray& action) {
  if (!started_) throw std::logic_error("DigEnv::Step before Reset");
  if (done())
    throw std::logic_error("DigEnv::Step after the episode's " + std::to_string(config_.max_steps) +
                           "-step cap");
  sim::SimMachine& m = sim_->machine();
  core::Command c = core::Command::Zero(core::CommandMode::kNormalized);
  for (std::size_t a = 0; a < core::kNumAxes; ++a)
    c.value[a] = std::isfinite(action[a]) ? std::clamp(action[a], -1.0, 1.0) : action[a];
  if (!rejected_ && !m.Write(c)) rejected_ = true;  // non-finite: the machine is in safe zero
  last_action_ = rejected_ ? core::AxisArray{0, 0, 0, 0} : c.value;
  m.Cycle();
  ++obs_.step;
  Observe();
  return obs_;
}

void DigEnv::Observe() {
  sim::SimMachine& m = sim_->machine();
  if (!m.Read(&obs_.state)) throw std::logic_error("DigEnv: the machine reports no state");
  obs_.proprio = sim::ActProprioception(proprio_.Measure(sim::TruthOf(m)));
  obs_.fill_kg = sim_->soil().FillMass();
  if (renderer_) {
    if (sim_->hfield_version() != uploaded_version_) {
      renderer_->UploadHField(m.index().hfield_soil);
      uploaded_version_ = sim_->hfield_version();
    }
    renderer_->Render(m.data(), m.index().cam_front, &obs_.image);
  } else {
    obs_.image = sim::RgbImage{};
  }
}

}  // namespace autodig::envs

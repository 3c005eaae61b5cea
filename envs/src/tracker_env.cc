#include "autodig/envs/tracker_env.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/mission/tracker_motion.h"
#include "autodig/planning/waypoints.h"

namespace autodig::envs {
namespace {

using core::kBoom;
using core::kBucket;
using core::kStick;
using core::kSwing;

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

hydraulics::MachineParams Randomize(const hydraulics::MachineParams& nominal,
                                    const RandomizationConfig& r, std::mt19937_64& rng) {
  hydraulics::MachineParams p = nominal;
  for (auto& ax : p.hydraulics.axis) {
    for (hydraulics::DirectionParams* d : {&ax.positive, &ax.negative}) {
      d->dead_zone =
          std::clamp(d->dead_zone * Uniform(rng, 1 - r.dead_zone, 1 + r.dead_zone), 0.0, 0.85);
      // The plant's speed, not the command's scale (the controller's limit is the same unit's).
      d->full_valve_speed = d->valve_speed() * Uniform(rng, 1 - r.speed_limit, 1 + r.speed_limit);
      d->lag_s *= Uniform(rng, 1 - r.lag, 1 + r.lag);
    }
  }
  return p;
}

}  // namespace

TrackerEnvConfig LoadTrackerEnvConfig(const std::string& path) {
  return core::LoadConfig<TrackerEnvConfig>(path);
}

hydraulics::MachineParams LoadEnvMachine(const TrackerEnvConfig& cfg) {
  std::string path = cfg.machine;
  if (!std::filesystem::path(path).is_absolute() && !std::filesystem::exists(path))
    path = core::AssetPath(path);
  return hydraulics::LoadMachineParams(path);
}

TrackerEnv::TrackerEnv(std::shared_ptr<const sim::SimWorld> world,
                       const hydraulics::MachineParams& params, const TrackerEnvConfig& cfg)
    : cfg_(cfg),
      nominal_(params),
      machine_(std::make_unique<sim::SimMachine>(world, params, cfg.sim)),
      obs_cfg_(mission::TrackerObsConfigFor(params)),
      filter_(mission::TrackerFilterConfigFor(params, cfg.action_smoothing)) {
  const policy::TrackerSteps steps =
      policy::TrackerStepsFor(cfg_.episode_time_s, cfg_.timeout_s, cfg_.sim.control_period_s);
  max_steps_ = steps.episode;
  timeout_steps_ = steps.timeout;
  dz_pos_ = hydraulics::VelocityModeDeadZone(params.controller, params.hydraulics, true);
  dz_neg_ = hydraulics::VelocityModeDeadZone(params.controller, params.hydraulics, false);
}

EpisodeSpec TrackerEnv::SampleEpisode(std::mt19937_64& rng) const {
  // A draw (mode, kind, pitch, tolerances) is a rejection sampler over joint configurations;
  // rarely (a precise transport: about 1 draw in 60000) none of its 10000 tries fits, and the
  // next draw is taken. Draws that fit consume the generator exactly as before.
  std::string why;
  for (int draw = 0; draw < 50; ++draw)
    if (std::optional<EpisodeSpec> s = TrySampleEpisode(rng, &why)) return *s;
  throw std::runtime_error(why + " (50 draws in a row)");
}

std::optional<EpisodeSpec> TrackerEnv::TrySampleEpisode(std::mt19937_64& rng,
                                                        std::string* why) const {
  const TaskSamplerConfig& t = cfg_.tasks;
  const hydraulics::Linkage& lk = machine_->linkage();
  const core::Kinematics& kin = core::Kinematics::Default();
  const Eigen::Vector3d axis3 = kin.swing_axis();
  const Eigen::Vector2d axis_xy(axis3.x(), axis3.y());
  auto random_q = [&](double yaw_center, double yaw_span, double margin_fraction) {
    core::JointArray q;
    for (int a = 0; a < 3; ++a) {
      const double lo = lk.JointMin(core::Axis(a)), hi = lk.JointMax(core::Axis(a)),
                   m = margin_fraction * (hi - lo);
      q[a] = Uniform(rng, lo + m, hi - m);
    }
    const double lim = lk.StrokeMax(kSwing) - 0.05;
    q[kSwing] = std::clamp(yaw_center + Uniform(rng, -yaw_span, yaw_span), -lim, lim);
    return q;
  };
  auto tip_ok = [&](const Eigen::Vector3d& tip) {
    const double r = (tip - axis3).head<2>().norm();
    return tip.z() >= t.tip_z_min_m && tip.z() <= t.tip_z_max_m && r >= t.min_radius_m;
  };
  EpisodeSpec spec;
  spec.task.mode = Uniform(rng, 0, 1) < t.transport_probability ? policy::TaskMode::kTransport
                                                                : policy::TaskMode::kApproach;
  const bool transport = spec.task.mode == policy::TaskMode::kTransport;
  const double target_pitch =
      core::DegToRad(transport ? t.transport_pitch_deg
                               : t.approach_pitch_deg + Uniform(rng, -t.approach_pitch_spread_deg,
                                                                t.approach_pitch_spread_deg));
  spec.task.target_pitch_rad = core::WrapAngle(target_pitch);
  const double kind = Uniform(rng, 0, 1);
  const bool precise = kind < t.precise_probability;
  const bool long_move = !precise && kind < t.precise_probability + t.long_probability;
  const bool site_leg = !precise && !long_move &&
                        kind < t.precise_probability + t.long_probability + t.site_probability;
  const double dmin =
      precise ? t.precise_min_distance_m : (long_move ? t.long_min_distance_m : t.min_distance_m);
  const double dmax =
      precise ? t.precise_max_distance_m : (long_move ? t.long_max_distance_m : t.max_distance_m);
  const double yaw_span =
      core::DegToRad(long_move ? t.long_max_yaw_change_deg : t.max_yaw_change_deg);
  const double tol_scale = Uniform(rng, t.tolerance_scale_min, 1.0);
  auto finish = [&](const core::JointArray& q0, const Eigen::Vector3d& start,
                    const Eigen::Vector3d& goal) {
    planning::WaypointConfig wc;
    planning::WaypointSet ws = transport ? planning::TransportWaypoints(start, goal, axis_xy, wc)
                                         : planning::ApproachWaypoints(start, goal, axis_xy, wc);
    spec.q0 = q0;
    spec.task.points = ws.points;
    if (spec.task.points.empty() || (spec.task.points.front() - start).norm() > 1e-9)
      spec.task.points.insert(spec.task.points.begin(), start);
    spec.task.intermediate_tol_m = tol_scale * t.intermediate_tol_m;
    spec.task.endpoint_tol_m = precise ? t.precise_tol_m : tol_scale * t.endpoint_tol_m;
    spec.payload_kg = transport ? Uniform(rng, t.payload_min_kg, t.payload_max_kg) : 0.0;
    return spec;
  };
  if (site_leg) {
    // The swing joint's sign: which way a positive joint angle turns the tip about the axis.
    core::JointArray qs = random_q(0.0, 0.0, t.joint_margin_fraction);
    auto azimuth = [&](const Eigen::Vector3d& p) {
      return std::atan2(p.y() - axis3.y(), p.x() - axis3.x());
    };
    const double a0 = azimuth(kin.Tip(qs));
    qs[kSwing] = 0.1;
    const double swing_sign = core::AngleDiff(azimuth(kin.Tip(qs)), a0) > 0 ? 1.0 : -1.0;
    const double swing_lim = lk.StrokeMax(kSwing) - 0.05;
    const Eigen::Vector3d unload(t.unload_xyz_m[0], t.unload_xyz_m[1], t.unload_xyz_m[2]);
    const double r_unload = (unload - axis3).head<2>().norm(), az_unload = azimuth(unload);
    // Joints with the tip at the unloading end (within site_point_radius_m) or over the pile,
    // and the bucket's pitch within `half` of `pitch` (any pitch when half >= pi).
    auto place = [&](bool at_unload, double pitch, double half, core::JointArray* q) {
      for (int attempt = 0; attempt < 20000; ++attempt) {
        // The whole joint range: the unloading point needs the boom near its top.
        *q = random_q(0.0, 0.0, 0.0);
        if (std::abs(core::AngleDiff(kin.Pitch(*q), pitch)) > half) continue;
        const Eigen::Vector3d tip0 = kin.Tip(*q);
        const double r = (tip0 - axis3).head<2>().norm(), z = tip0.z();
        double az;
        if (at_unload) {
          const double d = std::hypot(r - r_unload, z - unload.z());
          if (d > t.site_point_radius_m) continue;
          const double spread = std::sqrt(t.site_point_radius_m * t.site_point_radius_m - d * d);
          az = az_unload + Uniform(rng, -spread, spread) / std::max(r, 0.1);
        } else {
          if (z < t.pile_z_m[0] || z > t.pile_z_m[1]) continue;
          const double y = Uniform(rng, t.pile_y_m[0], t.pile_y_m[1]), dy = y - axis3.y();
          if (std::abs(dy) > r) continue;
          const double x = axis3.x() + std::sqrt(r * r - dy * dy);
          if (x < t.pile_x_m[0] || x > t.pile_x_m[1]) continue;
          az = std::atan2(dy, x - axis3.x());
        }
        (*q)[kSwing] = swing_sign * core::AngleDiff(az, azimuth(tip0));
        if (std::abs((*q)[kSwing]) <= swing_lim) return true;
      }
      return false;
    };
    core::JointArray q0, q1;
    const double any = core::kPi;
    const double carry_min = core::DegToRad(t.site_carry_min_pitch_deg);
    const bool ok =
        transport
            ? place(false, core::kPi, core::kPi - carry_min, &q0) && place(true, 0.0, any, &q1)
            : place(true, 0.0, any, &q0) &&
                  place(false, target_pitch, core::DegToRad(t.goal_pitch_spread_deg), &q1);
    if (!ok) {
      *why = "tracker env: could not sample a site task (check tasks:)";
      return std::nullopt;
    }
    return finish(q0, kin.Tip(q0), kin.Tip(q1));
  }
  for (int attempt = 0; attempt < 10000; ++attempt) {
    core::JointArray q0 = random_q(0.0, core::DegToRad(105), t.joint_margin_fraction);
    const Eigen::Vector3d start = kin.Tip(q0);
    if (!tip_ok(start)) continue;
    core::JointArray q1 = random_q(q0[kSwing], yaw_span, t.joint_margin_fraction);
    // Orient the goal near the task's pitch: pitch falls one for one with the bucket angle.
    const double goal_pitch = target_pitch + core::DegToRad(Uniform(rng, -t.goal_pitch_spread_deg,
                                                                    t.goal_pitch_spread_deg));
    double k = q1[kBucket] + core::AngleDiff(kin.Pitch(q1), goal_pitch);
    const double klo = lk.JointMin(kBucket), khi = lk.JointMax(kBucket);
    while (k < klo) k += 2 * core::kPi;
    while (k > khi) k -= 2 * core::kPi;
    if (k < klo) continue;
    q1[kBucket] = k;
    const Eigen::Vector3d goal = kin.Tip(q1);
    if (!tip_ok(goal)) continue;
    const double dist = (goal - start).norm();
    if (dist < dmin || dist > dmax) continue;
    return finish(q0, start, goal);
  }
  char what[256];
  std::snprintf(what, sizeof what,
                "tracker env: could not sample a task in 10000 tries: %s%s, target pitch %.1f deg, "
                "distance %.2f-%.2f m, yaw change up to %.0f deg (check tasks: limits)",
                transport ? "transport" : "approach", precise ? " (precise)" : "",
                core::RadToDeg(target_pitch), dmin, dmax, core::RadToDeg(yaw_span));
  *why = what;
  return std::nullopt;
}

void TrackerEnv::Reset(std::mt19937_64& rng) { Reset(SampleEpisode(rng), rng); }

void TrackerEnv::Reset(const EpisodeSpec& spec, std::mt19937_64& rng) {
  const hydraulics::MachineParams p =
      spec.randomize ? Randomize(nominal_, cfg_.randomization, rng) : nominal_;
  machine_->set_hydraulics(p.hydraulics, p.controller);
  machine_->set_payload_kg(spec.payload_kg);
  machine_->ResetJoints(spec.q0);
  std::string why;
  if (!machine_->Activate(core::CommandMode::kVelocity, &why))
    throw std::runtime_error("tracker env: " + why);
  machine_->Read(&state_);
  task_ = spec.task;
  progress_.Reset(task_, state_.tip_pos_m);
  filter_.Reset();
  prev_action_ = {0, 0, 0, 0};
  steps_ = 0;
  done_ = false;
  terms_ = RewardTerms{};
  MakeObservation();
}

RewardTerms TrackerEnv::ComputeReward(const RewardConfig& r, const policy::TrackerTask& task,
                                      int arrivals, bool completed, double rho_gain,
                                      double target_distance, double path_distance, double pitch,
                                      const core::AxisArray& a, const core::AxisArray& prev,
                                      const core::AxisArray& dz_pos, const core::AxisArray& dz_neg,
                                      bool final_transport_leg, double final_distance,
                                      double swing_velocity_norm) {
  RewardTerms t;
  t.progress = r.progress * rho_gain;
  t.distance = r.distance * target_distance / r.distance_norm_m;
  t.path = r.path * std::max(path_distance / r.path_tube_m - 1.0, 0.0);
  t.pitch = r.pitch * std::abs(core::AngleDiff(pitch, task.target_pitch_rad)) / r.pitch_norm_rad;
  double change = 0, magnitude = 0, dz = 0;
  for (int i = 0; i < 4; ++i) {
    change += (a[i] - prev[i]) * (a[i] - prev[i]);
    magnitude += a[i] * a[i];
    const double d = std::min(r.dead_zone_margin * (a[i] >= 0 ? dz_pos[i] : dz_neg[i]), 1.0);
    const double mag = std::abs(a[i]);
    if (mag > 0 && mag < d) {
      const double z = mag / d;
      dz += 4 * z * (1 - z);
    }
  }
  t.action = r.action_change * change / 4 + r.action_magnitude * magnitude / 4;
  t.step = r.step_cost;
  t.dead_zone = r.dead_zone * dz;
  if (final_transport_leg) {
    const double v = std::clamp(swing_velocity_norm, -1.0, 1.0), asw = a[kSwing];
    const double push = std::max(v * asw, 0.0);
    t.stop = std::max(1 - final_distance / r.stop_radius_m, 0.0) *
             (r.stop_velocity * v * v + r.stop_command * push * push);
  }
  t.bonus = r.arrival_bonus * arrivals + (completed ? r.completion_bonus : 0.0);
  return t;
}

double TrackerEnv::Step(const float* action) {
  core::AxisArray a;
  for (int i = 0; i < 4; ++i)
    a[i] = std::isfinite(action[i]) ? std::clamp(double(action[i]), -1.0, 1.0) : 0.0;
  const core::Command cmd = filter_.Apply(action);
  machine_->Write(cmd);
  machine_->Cycle();
  machine_->Read(&state_);
  const int last = int(task_.points.size()) - 1;
  const bool was_final_transport =
      task_.mode == policy::TaskMode::kTransport && progress_.target_index() == last;
  const double rho0 = progress_.progress(task_);
  const int arrivals = progress_.Update(task_, state_.tip_pos_m);
  const double rho_gain = progress_.progress(task_) - rho0;
  const double w = state_.swing_rate_radps;
  const double v_norm =
      w / (w >= 0 ? obs_cfg_.rate_limit_pos[kSwing] : obs_cfg_.rate_limit_neg[kSwing]);
  terms_ = ComputeReward(
      cfg_.reward, task_, arrivals, progress_.done(), rho_gain, progress_.target_distance(),
      progress_.path_distance(), state_.bucket_pitch_rad, a, prev_action_, dz_pos_, dz_neg_,
      was_final_transport ||
          (task_.mode == policy::TaskMode::kTransport && progress_.target_index() == last),
      (task_.points[last] - state_.tip_pos_m).norm(), v_norm);
  prev_action_ = a;
  ++steps_;
  done_ = progress_.done() || steps_ >= timeout_steps_;
  MakeObservation();
  return terms_.total();
}

void TrackerEnv::MakeObservation() {
  if (!policy::BuildTrackerObservation(obs_cfg_, state_, task_, progress_,
                                       double(steps_) / max_steps_, prev_action_, obs_))
    throw std::runtime_error("tracker env: non-finite observation");
}

// ---------------------------------------------------------------------------------------------

namespace {
constexpr int kSpinIterations = 2000;
}  // namespace

TrackerEnvPool::TrackerEnvPool(int num_envs, int num_threads, const TrackerEnvConfig& cfg,
                               const hydraulics::MachineParams& params) {
  if (num_envs < 1) throw std::invalid_argument("env pool: --envs must be >= 1");
  auto world = sim::SimWorld::Default();
  for (int i = 0; i < num_envs; ++i)
    envs_.push_back(std::make_unique<TrackerEnv>(world, params, cfg));
  rngs_.resize(num_envs);
  const int n = num_envs * policy::kTrackerObsDim;
  obs_.assign(n, 0.f);
  terminal_obs_.assign(n, 0.f);
  rewards_.assign(num_envs, 0.f);
  dones_.assign(num_envs, 0);
  truncated_.assign(num_envs, 0);
  successes_.assign(num_envs, 0);
  // Set before any worker starts: workers must not read workers_ while it grows.
  num_threads_ = std::clamp(num_threads, 1, num_envs);
  for (int w = 1; w < num_threads_; ++w) workers_.emplace_back([this, w] { WorkerLoop(w); });
}

TrackerEnvPool::~TrackerEnvPool() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_start_.notify_all();
  for (auto& t : workers_) t.join();
}

void TrackerEnvPool::WorkerLoop(int worker) {
  std::uint64_t seen = 0;
  const int nthreads = num_threads_;
  for (;;) {
    const std::function<void(int)>* job;
    // Steps come back to back during a rollout: spin briefly before sleeping, since waking a
    // sleeping thread costs as much as a good share of a step here.
    for (int spin = 0; spin < kSpinIterations && generation_.load() == seen; ++spin)
      std::this_thread::yield();
    {
      std::unique_lock<std::mutex> lk(mu_);
      cv_start_.wait(lk, [&] { return stop_ || generation_.load() != seen; });
      if (stop_) return;
      seen = generation_.load();
      job = job_;
    }
    const int n = num_envs(), begin = n * worker / nthreads, end = n * (worker + 1) / nthreads;
    for (int i = begin; i < end; ++i) (*job)(i);
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (pending_.fetch_sub(1) == 1) cv_done_.notify_one();
    }
  }
}

void TrackerEnvPool::RunParallel(const std::function<void(int)>& fn) {
  const int nthreads = num_threads_;
  {
    std::lock_guard<std::mutex> lk(mu_);
    job_ = &fn;
    pending_ = nthreads - 1;
    ++generation_;
  }
  cv_start_.notify_all();
  const int n = num_envs(), end = n / nthreads;
  for (int i = 0; i < end; ++i) fn(i);
  for (int spin = 0; spin < kSpinIterations && pending_.load() != 0; ++spin)
    std::this_thread::yield();
  std::unique_lock<std::mutex> lk(mu_);
  cv_done_.wait(lk, [&] { return pending_.load() == 0; });
}

void TrackerEnvPool::Reset(std::uint64_t seed) {
  for (int i = 0; i < num_envs(); ++i) rngs_[i].seed(seed + std::uint64_t(i));
  RunParallel([&](int i) {
    envs_[i]->Reset(rngs_[i]);
    std::copy_n(envs_[i]->observation(), policy::kTrackerObsDim, &obs_[i * policy::kTrackerObsDim]);
    dones_[i] = truncated_[i] = successes_[i] = 0;
    rewards_[i] = 0;
  });
}

void TrackerEnvPool::Step(const float* actions) {
  actions_ = actions;
  RunParallel([&](int i) {
    TrackerEnv& e = *envs_[i];
    rewards_[i] = float(e.Step(actions_ + i * policy::kTrackerActDim));
    dones_[i] = e.done();
    truncated_[i] = e.truncated();
    successes_[i] = e.done() && e.success();
    float* o = &obs_[i * policy::kTrackerObsDim];
    std::copy_n(e.observation(), policy::kTrackerObsDim, o);
    if (e.done()) {
      std::copy_n(o, policy::kTrackerObsDim, &terminal_obs_[i * policy::kTrackerObsDim]);
      e.Reset(rngs_[i]);
      std::copy_n(e.observation(), policy::kTrackerObsDim, o);
    }
  });
}

}  // namespace autodig::envs

#include "autodig/sim/proprioception.h"

#include <cmath>

#include "autodig/core/config.h"
#include "autodig/sim/sim_machine.h"

namespace autodig::sim {

ProprioceptionConfig LoadProprioceptionConfig(const std::string& path) {
  return core::LoadConfig<ProprioceptionConfig>(path);
}

ProprioTruth TruthOf(const SimMachine& machine) {
  const SimTruth& t = machine.truth();
  ProprioTruth p;
  p.stamp_s = machine.time_s();
  for (std::size_t a = 0; a < core::kNumCylinders; ++a)
    p.cyl_pos_m[a] = machine.linkage().CylinderFromJoint(core::Axis(a), t.q[a]);
  p.yaw_rad = t.q[core::kSwing];
  p.yaw_rate_radps = t.axis_vel[core::kSwing];
  return p;
}

Proprioception::Proprioception(const hydraulics::Linkage& linkage,
                               const ProprioceptionConfig& config)
    : linkage_(linkage), config_(config) {
  Reset();
}

void Proprioception::Reset() {
  rng_.seed(std::uint64_t(config_.seed));
  normal_.reset();
  has_prev_ = false;
  vel_ = {0, 0, 0};
  seq_ = 0;
}

double Proprioception::Pot(double angle_rad) {
  double deg = core::RadToDeg(angle_rad) + config_.pot_noise_deg * normal_(rng_);
  const double q = config_.pot_resolution_deg;
  if (q > 0) deg = std::round(deg / q) * q;
  return core::DegToRad(deg);
}

ProprioReading Proprioception::Measure(const ProprioTruth& truth) {
  const ProprioceptionConfig& c = config_;
  ProprioReading r;
  r.stamp_s = truth.stamp_s;
  r.sensor_seq = ++seq_;
  const double res = c.encoder_resolution_m;
  for (std::size_t a = 0; a < core::kNumCylinders; ++a) {
    double x = truth.cyl_pos_m[a];
    if (res > 0) {
      const double pulses = x / res + c.encoder_noise_pulses * normal_(rng_);
      x = std::round(pulses) * res;
    }
    r.cyl_pos_m[a] = x;
  }
  const double alpha =
      c.velocity_filter_s > 0 ? c.period_s / (c.period_s + c.velocity_filter_s) : 1.0;
  for (std::size_t a = 0; a < core::kNumCylinders; ++a) {
    const double raw = has_prev_ ? (r.cyl_pos_m[a] - prev_pos_[a]) / c.period_s : 0.0;
    vel_[a] = has_prev_ ? vel_[a] + alpha * (raw - vel_[a]) : 0.0;
    r.cyl_vel_mps[a] = vel_[a];
  }
  prev_pos_ = r.cyl_pos_m;
  has_prev_ = true;
  // The potentiometers look at the joint the (true) cylinder sets.
  r.joint_rad[core::kBoom] = Pot(linkage_.JointFromCylinder(core::kBoom, truth.cyl_pos_m[0]));
  r.joint_rad[core::kStick] = linkage_.JointFromCylinder(core::kStick, r.cyl_pos_m[1]);
  r.joint_rad[core::kBucket] = Pot(linkage_.JointFromCylinder(core::kBucket, truth.cyl_pos_m[2]));
  r.stick_reported_rad = linkage_.StickReportedAngle(r.cyl_pos_m[1]);
  r.swing_rad = truth.yaw_rad + core::DegToRad(c.imu_yaw_noise_deg) * normal_(rng_);
  r.swing_rate_radps =
      truth.yaw_rate_radps + core::DegToRad(c.imu_rate_noise_degps) * normal_(rng_);
  return r;
}

ActProprio ActProprioception(const ProprioReading& r) {
  return {r.cyl_pos_m[0],   r.cyl_pos_m[1],   r.cyl_pos_m[2],    r.cyl_vel_mps[0],
          r.cyl_vel_mps[1], r.cyl_vel_mps[2], r.joint_rad[0],    r.stick_reported_rad,
          r.joint_rad[2],   r.swing_rad,      r.swing_rate_radps};
}

TelemetrySensorColumns TelemetryColumns(const ProprioReading& r) {
  TelemetrySensorColumns t;
  t.sensor_seq = r.sensor_seq;
  t.sensor_stamp_ms = std::llround(r.stamp_s * 1000.0);
  t.boom_pos_mm = core::MToMm(r.cyl_pos_m[0]);
  t.stick_pos_mm = core::MToMm(r.cyl_pos_m[1]);
  t.bucket_pos_mm = core::MToMm(r.cyl_pos_m[2]);
  t.boom_vel_mmps = core::MToMm(r.cyl_vel_mps[0]);
  t.stick_vel_mmps = core::MToMm(r.cyl_vel_mps[1]);
  t.bucket_vel_mmps = core::MToMm(r.cyl_vel_mps[2]);
  t.boom_angle_deg = core::RadToDeg(r.joint_rad[0]);
  t.arm_angle_deg = core::RadToDeg(r.stick_reported_rad);
  t.bucket_angle_deg = core::RadToDeg(r.joint_rad[2]);
  t.swing_angle_deg = core::RadToDeg(r.swing_rad);
  t.swing_vel_degps = core::RadToDeg(r.swing_rate_radps);
  return t;
}

}  // namespace autodig::sim

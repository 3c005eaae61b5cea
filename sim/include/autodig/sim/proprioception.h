// The machine's proprioceptive sensors as the STM32 sees them: cable-displacement encoders on
// the three cylinders (0.0125 mm per pulse) with velocities estimated from successive readings,
// potentiometers on the boom and bucket joints, the stick angle from its encoder through the
// linkage geometry, and an IMU for the swing yaw and rate. One reading feeds both the ACT
// policy's 11-D proprioception and the STM32 telemetry sensor columns, so they cannot disagree.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>

#include "autodig/core/axes.h"
#include "autodig/hydraulics/linkage.h"

namespace autodig::sim {

class SimMachine;

// Sensor imperfections. Values the paper and MACHINE-FACTS do not give are marked "autodig".
struct ProprioceptionConfig {
  // Sensor refresh period [s] (telemetry 20 Hz; STM32-LINK.md).
  double period_s = 0.05;
  // Encoder resolution [m per pulse] (MACHINE-FACTS: 0.0125 mm) and Gaussian noise before
  // quantization [pulses, 1 sigma] (autodig: 0, a cable encoder counts exactly).
  double encoder_resolution_m = 0.0125e-3;
  double encoder_noise_pulses = 0.0;
  // Velocity estimate: (reading_k - reading_{k-1}) / period, then a first-order low-pass with
  // this time constant [s] (0: raw difference, as the STM32 reports).
  double velocity_filter_s = 0.0;
  // Boom and bucket potentiometers: Gaussian noise [deg, 1 sigma] and ADC step [deg]
  // (autodig: 12-bit ADC over 360 deg = 0.088 deg; 0 disables quantization).
  double pot_noise_deg = 0.1;
  double pot_resolution_deg = 360.0 / 4096.0;
  // IMU: yaw and yaw-rate noise [deg, deg/s, 1 sigma] (autodig).
  double imu_yaw_noise_deg = 0.05;
  double imu_rate_noise_degps = 0.2;
  // Noise stream seed.
  long long seed = 1;

  template <class A>
  void Serialize(A* a) {
    a->Visit("period_s", &period_s, 1e-4, 10.0);
    a->Visit("encoder_resolution_m", &encoder_resolution_m, 0.0, 1e-2);
    a->Visit("encoder_noise_pulses", &encoder_noise_pulses, 0.0, 1000.0);
    a->Visit("velocity_filter_s", &velocity_filter_s, 0.0, 10.0);
    a->Visit("pot_noise_deg", &pot_noise_deg, 0.0, 10.0);
    a->Visit("pot_resolution_deg", &pot_resolution_deg, 0.0, 10.0);
    a->Visit("imu_yaw_noise_deg", &imu_yaw_noise_deg, 0.0, 10.0);
    a->Visit("imu_rate_noise_degps", &imu_rate_noise_degps, 0.0, 100.0);
    a->Visit("seed", &seed);
  }
};

ProprioceptionConfig LoadProprioceptionConfig(const std::string& path);

// What the sensors look at (simulator truth).
struct ProprioTruth {
  double stamp_s = 0.0;
  core::CylArray cyl_pos_m{0, 0, 0};  // cylinder positions in encoder coordinates [m]
  double yaw_rad = 0.0;               // swing yaw, positive left [rad]
  double yaw_rate_radps = 0.0;        // [rad/s]
};

// The truth of a simulated machine: the encoder positions of the joints it sits at.
ProprioTruth TruthOf(const SimMachine& machine);

// One sensor reading (SI units).
struct ProprioReading {
  double stamp_s = 0.0;
  std::uint32_t sensor_seq = 0;         // counts readings since Reset()
  core::CylArray cyl_pos_m{0, 0, 0};    // quantized encoder positions [m]
  core::CylArray cyl_vel_mps{0, 0, 0};  // estimated from successive readings [m/s]
  // URDF joint angles [rad]: boom and bucket from the potentiometers, stick from its encoder
  // through the linkage.
  core::CylArray joint_rad{0, 0, 0};
  // The stick angle as the STM32 reports it (180 deg - theta, law of cosines) [rad].
  double stick_reported_rad = 0.0;
  double swing_rad = 0.0;         // IMU yaw [rad]
  double swing_rate_radps = 0.0;  // IMU rate [rad/s]
};

class Proprioception {
 public:
  Proprioception(const hydraulics::Linkage& linkage, const ProprioceptionConfig& config = {});
  // Restarts the velocity estimate, the sequence counter and the noise stream.
  void Reset();
  // One reading of `truth`; call once per period_s. The first reading after Reset() reports
  // zero velocity. Does not allocate.
  ProprioReading Measure(const ProprioTruth& truth);

  const ProprioceptionConfig& config() const { return config_; }

 private:
  double Pot(double angle_rad);

  hydraulics::Linkage linkage_;
  ProprioceptionConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  bool has_prev_ = false;
  core::CylArray prev_pos_{0, 0, 0}, vel_{0, 0, 0};
  std::uint32_t seq_ = 0;
};

// The ACT policy's 11-D proprioception, in this order (SI units): cylinder positions (3) and
// velocities (3) [m, m/s], joint angles boom, stick (as reported), bucket (3) [rad], swing angle
// and rate (2) [rad, rad/s].
inline constexpr int kActProprioSize = 11;
using ActProprio = std::array<double, kActProprioSize>;
inline constexpr std::array<std::string_view, kActProprioSize> kActProprioNames = {
    "boom_pos_m",       "stick_pos_m",     "bucket_pos_m",   "boom_vel_mps",
    "stick_vel_mps",    "bucket_vel_mps",  "boom_angle_rad", "arm_angle_rad",
    "bucket_angle_rad", "swing_angle_rad", "swing_vel_radps"};
ActProprio ActProprioception(const ProprioReading& reading);

// The sensor columns of the STM32 telemetry row (STM32-LINK.md names and units).
struct TelemetrySensorColumns {
  std::uint32_t sensor_seq = 0;
  long long sensor_stamp_ms = 0;
  double boom_pos_mm = 0, stick_pos_mm = 0, bucket_pos_mm = 0;
  double boom_vel_mmps = 0, stick_vel_mmps = 0, bucket_vel_mmps = 0;
  double boom_angle_deg = 0, arm_angle_deg = 0, bucket_angle_deg = 0;
  double swing_angle_deg = 0, swing_vel_degps = 0;
};
TelemetrySensorColumns TelemetryColumns(const ProprioReading& reading);

}  // namespace autodig::sim

// Identification of dead zones and speed limits from displacement-time records (manual mode),
// and a generator of such records from known parameters (tests, CLI demo).
//
// Log format (CSV, one sample of one axis per row, rows of an axis in time order):
//   time_s,axis,action,position
//   0.00,boom,0.0,0.13502
// time_s: seconds on one clock; axis: boom|stick|bucket|swing; action: the normalized manual
// action in force (command direction, [-1, 1]); position: the cylinder encoder [m] (swing: yaw
// [rad]). The header line is required; its four columns may come in any order, extra columns
// are ignored, blank lines and lines starting with '#' are skipped.
//
// Method, per axis: split the record into holds of constant action, drop the first settle_s of
// each (lag transient) and any samples near an end stop, estimate each hold's velocity as the
// least-squares slope of position over time (averages out noise and encoder quantization), then
// fit per command direction the model of ActuatorStep behind the STM32's manual path,
//   v = 0 for |a| <= manual dead zone, else vmax * max(0, |a| - dz) / (1 - dz),
// with NLopt (LN_BOBYQA) on a Huber loss. A direction whose holds all lie well above the dead
// zone (the real sweeps hold |joystick| >= 0.5) says nothing about the dead zone: it is reported
// as not identified, kept at the base machine's value, and only the speed limit is fitted.
//
// The machine's own logs (machine_log.h: the real sweeps, STM32 telemetry) are converted with
// MachineLogSamples; positive / negative are COMMAND directions throughout (for the bucket,
// positive = shortening).
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "autodig/hydraulics/machine_log.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::hydraulics {

struct LogSample {
  double time_s = 0.0;
  core::Axis axis = core::kBoom;
  double action = 0.0;    // normalized manual action, command direction
  double position = 0.0;  // encoder [m] (swing: yaw [rad])
};

// Parses the CSV. Throws std::runtime_error "<name>:<line>: column '<col>': <what>" on malformed
// input (missing header column, wrong field count, non-number, unknown axis, action outside
// [-1, 1], time going backwards within an axis).
std::vector<LogSample> ParseIdentificationLog(const std::string& text, const std::string& name);
std::vector<LogSample> ReadIdentificationLog(const std::string& path);
std::string FormatIdentificationLog(const std::vector<LogSample>& samples);
// Written atomically.
void WriteIdentificationLog(const std::string& path, const std::vector<LogSample>& samples);

// Identification samples from the machine's own logs. Per log, only the axes that move (a
// nonzero manual action somewhere in that log; a single-axis sweep drives one axis, the others
// hold still) give samples, and only from rows whose sensor for that axis was up (encoders_ok
// for the cylinders, imu_ok for the swing). Rows are otherwise kept as logged. The logs are put
// one after the other on one clock (each starts `gap_s` after the previous one's last row), so
// no hold spans two files.
std::vector<LogSample> MachineLogSamples(const std::vector<MachineLog>& logs, double gap_s = 10.0);

struct LogGeneratorOptions {
  // Action magnitudes of the staircase; each is held in both directions.
  std::vector<double> levels{0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
  // Longest hold of one action [s]; a hold ends earlier near an end stop (as an operator would).
  double hold_s = 3.0;
  // Pause with zero action between holds [s].
  double pause_s = 0.5;
  // Distance from an end stop at which a hold is released [m] (swing: scaled by swing_scale).
  double end_margin_m = 0.008;
  // Action used to bring the axis back to the start of its range before each level.
  double reposition_action = 0.7;
  double physics_dt_s = 0.01;
  // Logging period [s] (telemetry at 20 Hz).
  double sample_period_s = 0.05;
  // Encoder quantization [m] (MACHINE-FACTS: 0.0125 mm per pulse) and Gaussian noise [m].
  double encoder_resolution_m = 0.0125e-3;
  double position_noise_m = 0.05e-3;
  // Swing yaw noise [rad] (IMU) and the factor from metres to radians for the swing's margins.
  double swing_noise_rad = 0.002;
  double swing_scale = 10.0;
  // Which axes to record (order boom, stick, bucket, swing).
  std::array<bool, core::kNumAxes> axes{true, true, true, true};
};

// Runs the STM32 manual path (ControllerStep) and ActuatorStep (no load) of `machine` through
// the staircase, one axis after the other, and records samples. Deterministic given the rng.
std::vector<LogSample> GenerateIdentificationLog(const MachineParams& machine,
                                                 const LogGeneratorOptions& options,
                                                 std::mt19937_64* rng);

struct IdentifyOptions {
  // Transient dropped at the start of every hold [s].
  double settle_s = 0.5;
  // A hold needs at least this much usable time and this many samples after settling.
  double min_hold_s = 0.4;
  int min_samples = 6;
  // Samples closer than this to an end stop of the base machine are not used [m] (swing: times
  // swing_scale, in rad).
  double end_margin_m = 0.003;
  double swing_scale = 10.0;
  // A time gap larger than this splits a hold [s].
  double max_gap_s = 0.25;
  // Huber threshold as a fraction of the initial speed-limit estimate.
  double huber_fraction = 0.03;
  // The dead zone of a direction is fitted only if it has a hold at |action| at or below this;
  // otherwise it is not identifiable from the log (kept at the base machine's value) and only the
  // speed limit is fitted, with that dead zone in the model.
  double dead_zone_max_action = 0.35;
};

struct DirectionFit {
  bool ok = false;            // enough data and the optimizer converged
  // False when the log has no hold near the dead zone (dead_zone is then the base's, not fitted).
  bool dead_zone_identified = false;
  double dead_zone = 0.0;     // valve units
  double min_action = 0.0;    // smallest |action| among the holds used
  double speed_limit = 0.0;   // m/s (swing rad/s), magnitude
  int holds = 0;              // holds used
  double rms_residual = 0.0;  // of the hold velocities [m/s] / [rad/s]
};

struct IdentifyResult {
  // [axis][0 = positive, 1 = negative command direction]
  std::array<std::array<DirectionFit, 2>, core::kNumAxes> fit{};
};

// Fits every axis and direction present in the samples. `base` supplies the end stops and the
// software (manual) dead zone of the machine the log was recorded on. Throws
// std::invalid_argument if no axis has usable data.
IdentifyResult Identify(const std::vector<LogSample>& samples, const MachineParams& base,
                        const IdentifyOptions& options = {});

// `base` with the fitted speed limits of every ok fit and the dead zones of those whose dead
// zone was identified; the rest unchanged.
MachineParams ApplyIdentification(const MachineParams& base, const IdentifyResult& result);

// A readable table of the fit (mm/s for cylinders, deg/s for swing).
std::string FormatIdentifyResult(const IdentifyResult& result);

}  // namespace autodig::hydraulics

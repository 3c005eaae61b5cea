// Calibration of the cylinder-to-joint maps from the machine's own single-axis sweep logs
// (MACHINE-FACTS, "From sensors to joint angles"; `autodig calibrate`).
//
// Boom and bucket: the angle the controller reports (potentiometer) against the encoder length
// of the same row, fitted by least squares with a polynomial of degree 1 or 2 (the quadratic
// only where the samples cover the stroke, so it is not extrapolated, and it stays monotonic and
// lowers the RMS), after rejecting
//  - rows whose encoders or ADC were not up (ok flags), or that read an encoder length of 0;
//  - potentiometer readings at their clamps (boom [20, 90] deg, bucket [80, 230] deg) or 0;
//  - rows that repeat the previous row's sample exactly (the sensors refresh at 10 Hz);
//  - glitches: residuals beyond max(k MAD, floor) of a robust refit (three passes).
// Each axis is fitted on the logs that sweep it (the axis whose cylinder moves most relative to
// its stroke). Stick: not fitted (its geometry is published) but checked, the reported angle
// against the law of cosines of `base` (180 deg - theta).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_log.h"

namespace autodig::hydraulics {

struct CalibrationOptions {
  // Potentiometer clamps [deg] and how close to them a reading counts as clamped.
  std::array<double, 2> boom_clamp_deg{20.0, 90.0};
  std::array<double, 2> bucket_clamp_deg{80.0, 230.0};
  double clamp_margin_deg = 0.3;
  // Glitch threshold: k x 1.4826 x median absolute residual, at least floor_deg.
  double glitch_k = 5.0;
  double glitch_floor_deg = 3.0;
  // Highest polynomial degree tried for boom and bucket (1 or 2).
  int max_degree = 2;
  // The quadratic is tried only if the samples reach within this fraction of the stroke of
  // each stroke end (a curved fit extrapolated beyond its data bends where nothing was seen).
  double max_extrapolation_fraction = 0.10;
};

struct AxisCalibration {
  bool fitted = false;                    // boom/bucket: a fit was made; stick: checked only
  int degree = 0;                         // polynomial degree used (0 for the stick)
  std::string degree_why;                 // why this degree
  std::array<double, 3> coeffs{0, 0, 0};  // joint [rad] = c0 + c1 e + c2 e^2, e encoder [m]
  int rows = 0;                           // rows of the logs that sweep this axis
  int used = 0;                           // samples in the final fit / check
  int rejected_sensor = 0;                // ok flag down or encoder 0
  int rejected_clamped = 0;               // potentiometer at a clamp (or 0)
  int rejected_repeat = 0;                // exact repeat of the previous row
  int rejected_glitch = 0;                // robust outliers
  double rms_deg = 0.0;                   // of the used samples
  double max_abs_deg = 0.0;
  double encoder_min_m = 0.0, encoder_max_m = 0.0;  // of the used samples
  std::vector<std::string> logs;                    // the logs this axis was taken from
  int rejected() const {
    return rejected_sensor + rejected_clamped + rejected_repeat + rejected_glitch;
  }
};

struct CalibrationResult {
  // [boom, stick, bucket]
  std::array<AxisCalibration, 3> axis;
  // `base` with the fitted boom and bucket maps.
  LinkageParams linkage;
};

// Throws std::invalid_argument if no log sweeps the boom or the bucket, or a fit is degenerate.
CalibrationResult CalibrateLinkage(const std::vector<MachineLog>& logs, const LinkageParams& base,
                                   const CalibrationOptions& options = {});

// A readable table (deg/mm, RMS, samples used and rejected per axis).
std::string FormatCalibration(const CalibrationResult& result);

}  // namespace autodig::hydraulics

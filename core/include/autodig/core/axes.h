// Axis order, units and the conversions made at the edges of the system.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string_view>

namespace autodig::core {

// Axis order everywhere: [boom, stick, bucket, swing].
enum Axis : std::size_t { kBoom = 0, kStick = 1, kBucket = 2, kSwing = 3 };
inline constexpr std::size_t kNumAxes = 4;
// Hydraulic cylinders are the first three axes; swing is electric.
inline constexpr std::size_t kNumCylinders = 3;
inline constexpr std::array<std::string_view, kNumAxes> kAxisNames = {"boom", "stick", "bucket",
                                                                      "swing"};

using AxisArray = std::array<double, kNumAxes>;
using CylArray = std::array<double, kNumCylinders>;

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double DegToRad(double deg) { return deg * kPi / 180.0; }
inline constexpr double RadToDeg(double rad) { return rad * 180.0 / kPi; }
inline constexpr double MmToM(double mm) { return mm * 1e-3; }
inline constexpr double MToMm(double m) { return m * 1e3; }

// Wraps an angle to (-pi, pi].
inline double WrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0) a += 2.0 * kPi;
  return a - kPi == -kPi ? kPi : a - kPi;
}
// Shortest signed difference a - b, in (-pi, pi].
inline double AngleDiff(double a, double b) { return WrapAngle(a - b); }

}  // namespace autodig::core

#include "autodig/hydraulics/linkage.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace autodig::hydraulics {
namespace {

using core::Axis;

constexpr int kCheckSamples = 400;
// Triangle angle must stay within (10 deg, 170 deg) so dL/dtheta never vanishes.
const double kMinTriangleSin = std::sin(core::DegToRad(10.0));

std::string CheckTriangle(const TriangleLinkageParams& t, const char* key) {
  const std::string k = std::string("linkage.") + key;
  if (t.joint_sign != 1 && t.joint_sign != -1) return k + ".joint_sign: must be +1 or -1";
  if (!(t.stroke_min_m < t.stroke_max_m)) return k + ".stroke_min_m: must be below stroke_max_m";
  for (int i = 0; i <= kCheckSamples; ++i) {
    const double e = t.stroke_min_m + (t.stroke_max_m - t.stroke_min_m) * i / kCheckSamples;
    const double len = t.l0_m + e;
    const double c = (t.a_m * t.a_m + t.b_m * t.b_m - len * len) / (2.0 * t.a_m * t.b_m);
    if (!(c > -1.0 && c < 1.0))
      return k + ": the triangle does not close at encoder " + std::to_string(e) + " m";
    if (std::sqrt(1.0 - c * c) < kMinTriangleSin)
      return k + ": the joint-to-pin angle leaves (10, 170) deg at encoder " + std::to_string(e) +
             " m (near-singular Jacobian)";
  }
  return {};
}

// The fitted maps must stay monotonic this far beyond their stroke (a fraction of the stroke), so
// slightly out-of-stroke queries (end stops, sensor noise) still invert uniquely.
constexpr double kPolyMargin = 0.2;

double PolyJoint(const PolyLinkageParams& p, double e) {
  return p.coeffs[0] + e * (p.coeffs[1] + e * p.coeffs[2]);
}
double PolySlope(const PolyLinkageParams& p, double e) {
  return p.coeffs[1] + 2.0 * p.coeffs[2] * e;
}

// The root of c0 + c1 e + c2 e^2 = q on the branch whose slope has the sign of the map over its
// stroke, in the form that stays exact as c2 -> 0; beyond the vertex, the vertex.
double PolyCylinder(const PolyLinkageParams& p, double q) {
  const double c1 = p.coeffs[1], c2 = p.coeffs[2];
  const double mid = 0.5 * (p.stroke_min_m + p.stroke_max_m);
  const double s = PolySlope(p, mid) >= 0.0 ? 1.0 : -1.0;
  const double disc = std::max(0.0, c1 * c1 - 4.0 * c2 * (p.coeffs[0] - q));
  const double den = c1 + s * std::sqrt(disc);
  if (den == 0.0) return c2 != 0.0 ? -c1 / (2.0 * c2) : mid;
  return 2.0 * (q - p.coeffs[0]) / den;
}

std::string CheckPoly(const PolyLinkageParams& p, const char* key) {
  const std::string k = std::string("linkage.") + key;
  if (!(p.stroke_min_m < p.stroke_max_m)) return k + ".stroke_min_m: must be below stroke_max_m";
  const double span = p.stroke_max_m - p.stroke_min_m;
  const double e0 = p.stroke_min_m - kPolyMargin * span, e1 = p.stroke_max_m + kPolyMargin * span;
  const double s0 = PolySlope(p, e0), s1 = PolySlope(p, e1);
  // Slope in rad/m: at least 1 rad per metre (otherwise the sensor does not see the cylinder).
  if (!(std::abs(s0) >= 1.0 && std::abs(s1) >= 1.0 && (s0 > 0) == (s1 > 0)))
    return k + ".coeffs: the map must be strictly monotonic from " + std::to_string(e0) + " to " +
           std::to_string(e1) + " m (slope " + std::to_string(s0) + " .. " + std::to_string(s1) +
           " rad/m)";
  return {};
}

}  // namespace

std::string Linkage::Check(const LinkageParams& p) {
  if (std::string s = CheckTriangle(p.stick, "stick"); !s.empty()) return s;
  if (std::string s = CheckPoly(p.boom, "boom"); !s.empty()) return s;
  if (std::string s = CheckPoly(p.bucket, "bucket"); !s.empty()) return s;
  for (int i = 0; i < 3; ++i)
    if (!(p.normalized.lo_m[i] < p.normalized.hi_m[i]))
      return "linkage.normalized: lo_m[" + std::to_string(i) + "] must be below hi_m[" +
             std::to_string(i) + "]";
  if (!(p.swing_limit_rad > 0.0)) return "linkage.swing_limit_rad: must be positive";
  return {};
}

Linkage::Linkage(const LinkageParams& params) : p_(params) {
  if (std::string why = Check(p_); !why.empty()) throw std::invalid_argument(why);
  for (Axis a : {core::kBoom, core::kStick, core::kBucket, core::kSwing}) {
    const double j0 = JointFromCylinder(a, StrokeMin(a));
    const double j1 = JointFromCylinder(a, StrokeMax(a));
    joint_min_[a] = std::min(j0, j1);
    joint_max_[a] = std::max(j0, j1);
  }
}

double Linkage::TriangleTheta(const TriangleLinkageParams& t, double cyl_pos_m) const {
  const double len = t.l0_m + cyl_pos_m;
  const double c = (t.a_m * t.a_m + t.b_m * t.b_m - len * len) / (2.0 * t.a_m * t.b_m);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

double Linkage::JointFromCylinder(Axis axis, double x) const {
  switch (axis) {
    case core::kBoom:
      return PolyJoint(p_.boom, x);
    case core::kStick:
      return p_.stick.offset_rad + p_.stick.joint_sign * TriangleTheta(p_.stick, x);
    case core::kBucket:
      return PolyJoint(p_.bucket, x);
    default:
      return x;
  }
}

double Linkage::CylinderFromJoint(Axis axis, double q) const {
  auto tri = [](const TriangleLinkageParams& t, double q) {
    const double theta = (q - t.offset_rad) * t.joint_sign;
    return std::sqrt(std::max(
               0.0, t.a_m * t.a_m + t.b_m * t.b_m - 2.0 * t.a_m * t.b_m * std::cos(theta))) -
           t.l0_m;
  };
  switch (axis) {
    case core::kBoom:
      return PolyCylinder(p_.boom, q);
    case core::kStick:
      return tri(p_.stick, q);
    case core::kBucket:
      return PolyCylinder(p_.bucket, q);
    default:
      return q;
  }
}

double Linkage::DlDq(Axis axis, double q) const {
  // Triangle: dL/dtheta = a b sin(theta) / L, dtheta/dq = joint_sign.
  auto tri = [](const TriangleLinkageParams& t, double q) {
    const double theta = (q - t.offset_rad) * t.joint_sign;
    const double len = std::sqrt(
        std::max(1e-300, t.a_m * t.a_m + t.b_m * t.b_m - 2.0 * t.a_m * t.b_m * std::cos(theta)));
    return t.joint_sign * t.a_m * t.b_m * std::sin(theta) / len;
  };
  switch (axis) {
    case core::kBoom:
      return 1.0 / PolySlope(p_.boom, PolyCylinder(p_.boom, q));
    case core::kStick:
      return tri(p_.stick, q);
    case core::kBucket:
      return 1.0 / PolySlope(p_.bucket, PolyCylinder(p_.bucket, q));
    default:
      return 1.0;
  }
}

double Linkage::StrokeMin(Axis axis) const {
  switch (axis) {
    case core::kBoom:
      return p_.boom.stroke_min_m;
    case core::kStick:
      return p_.stick.stroke_min_m;
    case core::kBucket:
      return p_.bucket.stroke_min_m;
    default:
      return -p_.swing_limit_rad;
  }
}

double Linkage::StrokeMax(Axis axis) const {
  switch (axis) {
    case core::kBoom:
      return p_.boom.stroke_max_m;
    case core::kStick:
      return p_.stick.stroke_max_m;
    case core::kBucket:
      return p_.bucket.stroke_max_m;
    default:
      return p_.swing_limit_rad;
  }
}

double Linkage::StickReportedAngle(double stick_cyl_pos_m) const {
  return core::kPi - TriangleTheta(p_.stick, stick_cyl_pos_m);
}

double Linkage::Normalize(Axis axis, double x) const {
  if (axis == core::kSwing) return std::clamp(x / p_.swing_limit_rad, -1.0, 1.0);
  const double lo = p_.normalized.lo_m[axis], hi = p_.normalized.hi_m[axis];
  return std::clamp(1.0 - 2.0 * (x - lo) / (hi - lo), -1.0, 1.0);
}

double Linkage::Denormalize(Axis axis, double n) const {
  if (axis == core::kSwing) return n * p_.swing_limit_rad;
  const double lo = p_.normalized.lo_m[axis], hi = p_.normalized.hi_m[axis];
  return lo + 0.5 * (1.0 - n) * (hi - lo);
}

double Linkage::NormalizedPerMetre(Axis axis) const {
  if (axis == core::kSwing) return 1.0 / p_.swing_limit_rad;
  return -2.0 / (p_.normalized.hi_m[axis] - p_.normalized.lo_m[axis]);
}

}  // namespace autodig::hydraulics

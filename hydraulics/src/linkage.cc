#include "autodig/hydraulics/linkage.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace autodig::hydraulics {
namespace {

using core::Axis;

struct P2 {
  double x = 0.0, z = 0.0;
};
P2 operator-(P2 a, P2 b) { return {a.x - b.x, a.z - b.z}; }
double Cross(P2 a, P2 b) { return a.x * b.z - a.z * b.x; }
double Dot(P2 a, P2 b) { return a.x * b.x + a.z * b.z; }
double Norm(P2 a) { return std::hypot(a.x, a.z); }
P2 Perp(P2 a) { return {-a.z, a.x}; }

// Intersection of circle(c1, r1) and circle(c2, r2) on the side `branch` = sign of
// cross(c2 - c1, p - c1). Returns the relative half-chord h/min(r1, r2) (<= 0 if the circles do
// not meet; p is then the nearest point on the line of centres).
double Intersect(P2 c1, double r1, P2 c2, double r2, int branch, P2* p) {
  const P2 d = c2 - c1;
  const double dist = Norm(d);
  if (dist <= 0.0) {
    *p = c1;
    return -1.0;
  }
  const double a = (r1 * r1 - r2 * r2 + dist * dist) / (2.0 * dist);
  const double h2 = r1 * r1 - a * a;
  const double h = h2 > 0.0 ? std::sqrt(h2) : 0.0;
  const double ex = d.x / dist, ez = d.z / dist;
  const double s = branch >= 0 ? 1.0 : -1.0;
  p->x = c1.x + a * ex - s * h * ez;
  p->z = c1.z + a * ez + s * h * ex;
  return h2 > 0.0 ? h / std::min(r1, r2) : -1.0;
}

struct FourBarPoints {
  P2 b, c, g;
};
FourBarPoints Points(const FourBarLinkageParams& f) {
  return {{f.bucket_pivot_x_m, f.bucket_pivot_z_m},
          {f.cylinder_base_x_m, f.cylinder_base_z_m},
          {f.rocker_pivot_x_m, f.rocker_pivot_z_m}};
}

// Forward solution of the four-bar for one encoder reading: raw joint angle (not unwrapped),
// the rocker tip R and bucket pin K, and the worst closure margin of the two intersections.
struct FourBarPose {
  double joint_raw = 0.0;
  P2 r, k;
  double closure = 0.0;
};
FourBarPose SolveFourBar(const FourBarLinkageParams& f, double cyl_pos_m) {
  const FourBarPoints pt = Points(f);
  FourBarPose pose;
  const double len = f.l0_m + cyl_pos_m;
  const double c1 = Intersect(pt.c, len, pt.g, f.rocker_length_m, f.rocker_branch, &pose.r);
  const double c2 =
      Intersect(pose.r, f.coupler_length_m, pt.b, f.crank_length_m, f.crank_branch, &pose.k);
  pose.closure = std::min(c1, c2);
  const P2 kb = pose.k - pt.b;
  pose.joint_raw = std::atan2(kb.z, kb.x) - f.crank_angle_offset_rad;
  return pose;
}

// Sines of the three transmission angles at a pose: cylinder-rocker at R, rocker-coupler at R,
// coupler-crank at K. Near zero means a toggle position (the Jacobian vanishes or blows up).
double WorstTransmission(const FourBarLinkageParams& f, const FourBarPose& pose) {
  const FourBarPoints pt = Points(f);
  const P2 rc = pose.r - pt.c, rg = pose.r - pt.g, rk = pose.k - pose.r, kb = pose.k - pt.b;
  const double s1 = std::abs(Cross(rc, rg)) / (Norm(rc) * Norm(rg));
  const double s2 = std::abs(Cross(rk, rg)) / (Norm(rk) * Norm(rg));
  const double s3 = std::abs(Cross(rk, kb)) / (Norm(rk) * Norm(kb));
  return std::min({s1, s2, s3});
}

constexpr int kCheckSamples = 400;
// Transmission below sin(15 deg) is treated as too close to a toggle position.
const double kMinTransmission = std::sin(core::DegToRad(15.0));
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

}  // namespace

std::string Linkage::Check(const LinkageParams& p) {
  if (std::string s = CheckTriangle(p.boom, "boom"); !s.empty()) return s;
  if (std::string s = CheckTriangle(p.stick, "stick"); !s.empty()) return s;
  const FourBarLinkageParams& f = p.bucket;
  const std::string k = "linkage.bucket";
  if (f.rocker_branch != 1 && f.rocker_branch != -1) return k + ".rocker_branch: must be +1 or -1";
  if (f.crank_branch != 1 && f.crank_branch != -1) return k + ".crank_branch: must be +1 or -1";
  if (!(f.stroke_min_m < f.stroke_max_m)) return k + ".stroke_min_m: must be below stroke_max_m";
  double prev = 0.0, prev_step = 0.0;
  for (int i = 0; i <= kCheckSamples; ++i) {
    const double e = f.stroke_min_m + (f.stroke_max_m - f.stroke_min_m) * i / kCheckSamples;
    const FourBarPose pose = SolveFourBar(f, e);
    const std::string at = " at encoder " + std::to_string(e) + " m";
    if (pose.closure < 0.02) return k + ": the four-bar does not close" + at;
    if (WorstTransmission(f, pose) < kMinTransmission)
      return k + ": transmission angle below 15 deg (near a toggle position)" + at;
    if (i > 0) {
      const double step = core::AngleDiff(pose.joint_raw, prev);
      if (step == 0.0 || (i > 1 && (step > 0) != (prev_step > 0)))
        return k + ": the bucket angle is not monotonic in the cylinder position" + at;
      prev_step = step;
    }
    prev = pose.joint_raw;
  }
  if (!(p.swing_limit_rad > 0.0)) return "linkage.swing_limit_rad: must be positive";
  return {};
}

Linkage::Linkage(const LinkageParams& params) : p_(params) {
  if (std::string why = Check(p_); !why.empty()) throw std::invalid_argument(why);
  // Bucket: unwrap the joint along the stroke starting from the (-pi, pi] representation at
  // stroke min, then answer every query relative to the middle of that continuous range.
  const FourBarLinkageParams& f = p_.bucket;
  double q = core::WrapAngle(SolveFourBar(f, f.stroke_min_m).joint_raw);
  const double q_start = q;
  double prev = SolveFourBar(f, f.stroke_min_m).joint_raw;
  for (int i = 1; i <= kCheckSamples; ++i) {
    const double e = f.stroke_min_m + (f.stroke_max_m - f.stroke_min_m) * i / kCheckSamples;
    const double raw = SolveFourBar(f, e).joint_raw;
    q += core::AngleDiff(raw, prev);
    prev = raw;
  }
  bucket_ref_rad_ = 0.5 * (q_start + q);
  const FourBarPose mid = SolveFourBar(f, 0.5 * (f.stroke_min_m + f.stroke_max_m));
  const FourBarPoints pt = Points(f);
  bucket_inverse_branch_ = Cross(pt.g - mid.k, mid.r - mid.k) >= 0.0 ? 1 : -1;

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

double Linkage::BucketJoint(double cyl_pos_m) const {
  const double raw = SolveFourBar(p_.bucket, cyl_pos_m).joint_raw;
  return bucket_ref_rad_ + core::AngleDiff(raw, bucket_ref_rad_);
}

double Linkage::BucketCylinder(double joint_rad) const {
  const FourBarLinkageParams& f = p_.bucket;
  const FourBarPoints pt = Points(f);
  const double phi = joint_rad + f.crank_angle_offset_rad;
  const P2 k{pt.b.x + f.crank_length_m * std::cos(phi), pt.b.z + f.crank_length_m * std::sin(phi)};
  P2 r;
  Intersect(k, f.coupler_length_m, pt.g, f.rocker_length_m, bucket_inverse_branch_, &r);
  return Norm(r - pt.c) - f.l0_m;
}

double Linkage::BucketDlDq(double joint_rad) const {
  const FourBarLinkageParams& f = p_.bucket;
  const FourBarPoints pt = Points(f);
  const double phi = joint_rad + f.crank_angle_offset_rad;
  const P2 k{pt.b.x + f.crank_length_m * std::cos(phi), pt.b.z + f.crank_length_m * std::sin(phi)};
  P2 r;
  Intersect(k, f.coupler_length_m, pt.g, f.rocker_length_m, bucket_inverse_branch_, &r);
  // |R-K| constant: (R-K).(dR - dK) = 0 with dR = dpsi perp(R-G), dK = dq perp(K-B).
  const P2 rk = r - k;
  const double dpsi_dq = Dot(rk, Perp(k - pt.b)) / Dot(rk, Perp(r - pt.g));
  const P2 rc = r - pt.c;
  const double dl_dpsi = Dot(rc, Perp(r - pt.g)) / Norm(rc);
  return dl_dpsi * dpsi_dq;
}

double Linkage::JointFromCylinder(Axis axis, double x) const {
  switch (axis) {
    case core::kBoom:
      return p_.boom.offset_rad + p_.boom.joint_sign * TriangleTheta(p_.boom, x);
    case core::kStick:
      return p_.stick.offset_rad + p_.stick.joint_sign * TriangleTheta(p_.stick, x);
    case core::kBucket:
      return BucketJoint(x);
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
      return tri(p_.boom, q);
    case core::kStick:
      return tri(p_.stick, q);
    case core::kBucket:
      return BucketCylinder(q);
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
      return tri(p_.boom, q);
    case core::kStick:
      return tri(p_.stick, q);
    case core::kBucket:
      return BucketDlDq(q);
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
  const double lo = StrokeMin(axis), hi = StrokeMax(axis);
  return 2.0 * (x - lo) / (hi - lo) - 1.0;
}

double Linkage::Denormalize(Axis axis, double n) const {
  const double lo = StrokeMin(axis), hi = StrokeMax(axis);
  return lo + 0.5 * (n + 1.0) * (hi - lo);
}

}  // namespace autodig::hydraulics

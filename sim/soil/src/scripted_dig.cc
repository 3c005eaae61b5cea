#include "autodig/soil/scripted_dig.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace autodig::soil {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kYawSpeed = 0.5;  // rad/s, swing rate of the scripted paths
using V3 = std::array<double, 3>;

V3 PivotOf(const BucketParams& b, const DigKeyframe& k) {
  return PoseFromTip(b, k.x, k.y, k.z, k.angle, k.yaw).pos;
}
// Tip of a bucket whose pivot is at `pivot`.
V3 TipFromPivot(const BucketParams& b, const V3& pivot, double angle, double yaw) {
  const V3 off = PoseFromTip(b, 0, 0, 0, angle, yaw).pos;  // pivot - tip
  return {pivot[0] - off[0], pivot[1] - off[1], pivot[2] - off[2]};
}
// Angle of the floor's heel -> teeth direction below bucket_link's x axis (rad): at bucket
// angle a the floor points at angle a + FloorOffset below the forward horizontal.
double FloorOffset(const BucketParams& b) {
  return -std::atan2(b.profile_z[0] - b.profile_z[1], b.profile_x[0] - b.profile_x[1]);
}
double CarryAngle(const SoilModel& m) {
  double a = m.capacity().MaxTheta() - 0.5 * kPi;  // theta = angle + 90 deg
  while (a < 0.5 * kPi) a += 2 * kPi;
  while (a > 1.5 * kPi) a -= 2 * kPi;
  return a;
}
}  // namespace

BucketPose PoseFromTip(const BucketParams& bucket, double tip_x, double tip_y, double tip_z,
                       double angle, double yaw) {
  const double cy = std::cos(yaw), sy = std::sin(yaw), ca = std::cos(angle), sa = std::sin(angle);
  const V3 xb = {ca * cy, ca * sy, -sa};
  const V3 yb = {-sy, cy, 0};
  const V3 zb = {sa * cy, sa * sy, ca};
  BucketPose p;
  p.rot = {xb[0], yb[0], zb[0], xb[1], yb[1], zb[1], xb[2], yb[2], zb[2]};
  const double tx = bucket.profile_x[0], tz = bucket.profile_z[0];
  for (int i = 0; i < 3; ++i)
    p.pos[i] = (i == 0 ? tip_x : i == 1 ? tip_y : tip_z) - (xb[i] * tx + zb[i] * tz);
  return p;
}

ScriptedPath::ScriptedPath(const BucketParams& bucket, std::vector<DigKeyframe> keys)
    : bucket_(bucket), keys_(std::move(keys)) {
  for (const auto& k : keys_) pivots_.push_back(PivotOf(bucket_, k));
  if (keys_.empty()) return;
  times_.push_back(0.0);
  for (std::size_t i = 1; i < keys_.size(); ++i) {
    const auto& a = keys_[i - 1];
    const auto& b = keys_[i];
    const double dp =
        std::hypot(pivots_[i][0] - pivots_[i - 1][0], pivots_[i][1] - pivots_[i - 1][1],
                   pivots_[i][2] - pivots_[i - 1][2]);
    const double dt_tip = std::hypot(b.x - a.x, b.y - a.y, b.z - a.z);
    double t = std::max(dp, dt_tip) / b.speed;
    t = std::max(t, std::abs(b.angle - a.angle) / b.angular_speed);
    t = std::max(t, std::abs(b.yaw - a.yaw) / kYawSpeed);
    times_.push_back(times_.back() + a.hold + std::max(t, 1e-6));
  }
  times_.back() += keys_.back().hold;
}

BucketPose ScriptedPath::At(double t) const {
  const std::size_t n = keys_.size();
  if (n == 0) return BucketPose{};
  auto still = [&](std::size_t i) {
    return PoseFromTip(bucket_, keys_[i].x, keys_[i].y, keys_[i].z, keys_[i].angle, keys_[i].yaw);
  };
  if (n == 1 || t <= 0) return still(0);
  for (std::size_t i = 1; i < n; ++i) {
    const double start = times_[i - 1] + keys_[i - 1].hold;
    if (t < start) return still(i - 1);
    const double end = i + 1 < n ? times_[i] : times_[i] - keys_[i].hold;
    if (t > end) continue;
    const double T = end - start, u = (t - start) / T;
    const auto& a = keys_[i - 1];
    const auto& b = keys_[i];
    const double ang = a.angle + u * (b.angle - a.angle), yaw = a.yaw + u * (b.yaw - a.yaw);
    BucketPose p = PoseFromTip(bucket_, 0, 0, 0, ang, yaw);
    for (int k = 0; k < 3; ++k) {
      p.pos[k] = pivots_[i - 1][k] + u * (pivots_[i][k] - pivots_[i - 1][k]);
      p.lin_vel[k] = (pivots_[i][k] - pivots_[i - 1][k]) / T;
    }
    const double w_ang = (b.angle - a.angle) / T, w_yaw = (b.yaw - a.yaw) / T;
    // omega = d(angle)/dt * y_b + d(yaw)/dt * z_world; y_b is the second column of rot.
    p.ang_vel = {w_ang * p.rot[1], w_ang * p.rot[4], w_ang * p.rot[7] + w_yaw};
    return p;
  }
  return still(n - 1);
}

std::vector<DigKeyframe> PenetrateDragCurl(const SoilModel& model, double x, double y, double depth,
                                           double drag) {
  const BucketParams& b = model.params().bucket;
  const double yaw = std::atan2(y, x), rx = std::cos(yaw), ry = std::sin(yaw);
  const double z0 = model.HeightAt(x, y);
  auto key = [&](double s, double z, double angle, double speed) {
    DigKeyframe k;
    k.x = x + s * rx, k.y = y + s * ry, k.z = z, k.angle = angle, k.yaw = yaw, k.speed = speed;
    return k;
  };
  // The attack is set by the floor: it enters pointing 131 deg (49 deg rake) and ends the drag
  // at 166 deg (14 deg rake) below the forward horizontal, whatever the profile (bucket angles
  // 80 and 115 deg for a floor 51 deg below bucket_link's x axis).
  const double off = FloorOffset(b), entry = 131 * kDeg - off, drag_end = 166 * kDeg - off;
  std::vector<DigKeyframe> keys;
  keys.push_back(key(0.5 * drag, z0 + 0.03, entry, 0.1));
  keys.push_back(key(0.5 * drag - 0.02, z0 - depth, entry, 0.03));
  keys.push_back(key(-0.5 * drag, z0 - depth, drag_end, 0.045));
  // Curl about the pivot (raised 5 cm) to the angle of largest retention.
  V3 pivot = PivotOf(b, keys.back());
  pivot[2] += 0.05;
  const double carry = CarryAngle(model);
  const V3 tip = TipFromPivot(b, pivot, carry, yaw);
  DigKeyframe curl = keys.back();
  curl.x = tip[0], curl.y = tip[1], curl.z = tip[2], curl.angle = carry, curl.speed = 0.045;
  keys.push_back(curl);
  DigKeyframe lift = curl;
  lift.z += 0.3;
  lift.speed = 0.1;
  lift.hold = 0.5;
  keys.push_back(lift);
  return keys;
}

std::vector<DigKeyframe> CarryAndDump(const SoilModel& model, const DigKeyframe& from) {
  const BucketParams& b = model.params().bucket;
  const auto& t = model.params().truck;
  const double yaw = std::atan2(t.center_y, t.center_x);
  const V3 pivot = {t.center_x, t.center_y, t.rim_z + 0.3};
  std::vector<DigKeyframe> keys;
  keys.push_back(from);
  DigKeyframe over = from;
  const V3 tip = TipFromPivot(b, pivot, from.angle, yaw);
  over.x = tip[0], over.y = tip[1], over.z = tip[2], over.yaw = yaw, over.speed = 0.3;
  over.hold = 0.3;
  keys.push_back(over);
  DigKeyframe dump = over;
  const double out_angle = 10 * kDeg;
  const V3 tip2 = TipFromPivot(b, pivot, out_angle, yaw);
  dump.x = tip2[0], dump.y = tip2[1], dump.z = tip2[2], dump.angle = out_angle;
  dump.angular_speed = 1.0;
  dump.hold = 2.0;
  keys.push_back(dump);
  return keys;
}

DigRun RunPath(SoilModel* model, const ScriptedPath& path, double dt) {
  DigRun r;
  const int n = int(std::ceil(path.duration() / dt)) + 1;
  std::vector<double> us;
  us.reserve(n);
  SoilStepResult out;
  for (int k = 0; k < n; ++k) {
    const BucketPose pose = path.At(k * dt);
    const auto t0 = std::chrono::steady_clock::now();
    model->Step(pose, dt, &out);
    const auto t1 = std::chrono::steady_clock::now();
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    r.max_fill_mass = std::max(r.max_fill_mass, out.fill_mass);
    r.spilled_mass += out.spilled_mass;
    double f = std::hypot(out.cut_force[0], out.cut_force[1], out.cut_force[2]);
    r.max_cut_force = std::max(r.max_cut_force, f);
  }
  r.steps = n;
  r.fill_mass = model->FillMass();
  r.truck_mass = model->TruckMass();
  r.scale_reading = model->ScaleReading();
  double s = 0;
  for (double u : us) s += u;
  r.mean_step_us = s / std::max(1, n);
  std::sort(us.begin(), us.end());
  r.p99_step_us = us.empty() ? 0 : us[std::min<std::size_t>(us.size() - 1, us.size() * 99 / 100)];
  return r;
}

double MeasureSoilStepMicros(const SoilParams& params, int repeats, std::uint64_t seed,
                             double* p99_us) {
  SoilModel model(params);
  std::vector<double> us;
  const double targets[5][2] = {{1.1, 0.55}, {1.1, 0.25}, {1.1, -0.05}, {1.1, -0.35}, {1.1, -0.60}};
  SoilStepResult out;
  for (int r = 0; r < repeats; ++r) {
    model.ResetLevel(seed + r);
    for (const auto& tg : targets) {
      ScriptedPath path(params.bucket, PenetrateDragCurl(model, tg[0], tg[1], 0.10));
      const double dt = 0.01;
      const int n = int(std::ceil(path.duration() / dt)) + 1;
      for (int k = 0; k < n; ++k) {
        const BucketPose pose = path.At(k * dt);
        const auto t0 = std::chrono::steady_clock::now();
        model.Step(pose, dt, &out);
        const auto t1 = std::chrono::steady_clock::now();
        if (out.footprint_cells > 0 || out.cut_depth > 0)
          us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      }
    }
  }
  if (us.empty()) return 0;
  double s = 0;
  for (double u : us) s += u;
  std::sort(us.begin(), us.end());
  if (p99_us) *p99_us = us[std::min<std::size_t>(us.size() - 1, us.size() * 99 / 100)];
  return s / us.size();
}

}  // namespace autodig::soil

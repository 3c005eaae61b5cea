#include "autodig/soil/soil_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace autodig::soil {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
using V3 = std::array<double, 3>;

inline V3 Add(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline V3 Sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline V3 Scale(const V3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double Dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline V3 Cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double Norm(const V3& a) { return std::sqrt(Dot(a, a)); }
// R (row-major, columns = body axes) times a body-frame vector.
inline V3 Rot(const std::array<double, 9>& r, double x, double y, double z) {
  return {r[0] * x + r[1] * y + r[2] * z, r[3] * x + r[4] * y + r[5] * z,
          r[6] * x + r[7] * y + r[8] * z};
}
inline V3 RotT(const std::array<double, 9>& r, const V3& v) {
  return {r[0] * v[0] + r[3] * v[1] + r[6] * v[2], r[1] * v[0] + r[4] * v[1] + r[7] * v[2],
          r[2] * v[0] + r[5] * v[1] + r[8] * v[2]};
}

// Splits n quanta over the 4 bilinear weights: floors, then the remainder to the largest weight
// (deterministic, exact).
inline void Split(std::int64_t n, const std::array<double, 4>& w, std::array<std::int64_t, 4>* s) {
  std::int64_t used = 0;
  int best = 0;
  for (int c = 0; c < 4; ++c) {
    (*s)[c] = std::int64_t(std::floor(double(n) * w[c]));
    used += (*s)[c];
    if (w[c] > w[best]) best = c;
  }
  (*s)[best] += n - used;
}

}  // namespace

BucketPose PoseFromPrevious(const BucketPose& previous, const std::array<double, 9>& rot,
                            const std::array<double, 3>& pos, double dt) {
  BucketPose p;
  p.rot = rot;
  p.pos = pos;
  const double inv = dt > 0 ? 1.0 / dt : 0.0;
  for (int i = 0; i < 3; ++i) p.lin_vel[i] = (pos[i] - previous.pos[i]) * inv;
  // Skew part of dR R^T / dt gives omega (first order).
  const auto& a = rot;
  const auto& b = previous.rot;
  // W = (R - R0) R^T; omega = vee(W - W^T)/2.
  double w[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += (a[i * 3 + k] - b[i * 3 + k]) * a[j * 3 + k];
      w[i * 3 + j] = s;
    }
  p.ang_vel = {0.5 * (w[7] - w[5]) * inv, 0.5 * (w[2] - w[6]) * inv, 0.5 * (w[3] - w[1]) * inv};
  return p;
}

SoilModel::SoilModel(const SoilParams& params) : params_(params) {
  ValidateSoilParams(params_);
  const auto& m = params_.material;
  const auto& b = params_.bucket;
  terrain_ = TerrainGrid(params_.pool, m.repose_angle_deg * kDeg);
  profile_.x = b.profile_x;
  profile_.z = b.profile_z;
  heap_angle_ = b.heap_angle_deg * kDeg;
  capacity_ = CapacityTable(profile_, b.width, heap_angle_);
  FeeSoil fs;
  fs.density = m.density;
  fs.gravity = m.gravity;
  fs.phi = m.friction_angle_deg * kDeg;
  fs.delta = m.tool_friction_angle_deg * kDeg;
  fs.cohesion = m.cohesion;
  fs.adhesion = m.adhesion;
  fee_ = FeeSolver(fs);
  quantum_volume_ = params_.pool.cell_size * params_.pool.cell_size * params_.pool.height_quantum;
  quantum_mass_ = quantum_volume_ * m.density;

  // Outward edge normals from the centroid (profile is convex).
  const int n = int(profile_.x.size());
  double cx = 0, cz = 0;
  for (int i = 0; i < n; ++i) cx += profile_.x[i] / n, cz += profile_.z[i] / n;
  edge_.resize(n);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    double ex = profile_.x[j] - profile_.x[i], ez = profile_.z[j] - profile_.z[i];
    const double len = std::hypot(ex, ez);
    double nx = ez / len, nz = -ex / len;
    if (nx * (cx - profile_.x[i]) + nz * (cz - profile_.z[i]) > 0) nx = -nx, nz = -nz;
    edge_[i] = {nx, nz, nx * profile_.x[i] + nz * profile_.z[i]};
  }
  mouth_normal_ = {edge_[n - 1][0], edge_[n - 1][1]};
  {
    const double fx = profile_.x[0] - profile_.x[1], fz = profile_.z[0] - profile_.z[1];
    const double len = std::hypot(fx, fz);
    floor_dir_ = {fx / len, fz / len};
  }
  mouth_length_ = std::hypot(profile_.x[0] - profile_.x[n - 1], profile_.z[0] - profile_.z[n - 1]);

  const int ne = b.lip_samples;
  flux_residual_.assign(ne, 0.0);
  lip_depth_.assign(ne, 0.0);
  lip_point_.assign(ne, V3{});
  lip_vel_.assign(ne, V3{});
  fp_idx_.assign(terrain_.size(), 0);
  fp_zlo_.assign(terrain_.size(), 0.0);
  fp_face_.assign(terrain_.size(), 0);
  fp_mask_.assign(terrain_.size(), 0);
  ResetLevel(0);
}

// ---------------------------------------------------------------------------------------------
// Resets

void SoilModel::FinishReset(std::vector<std::int32_t>* h, std::uint64_t seed) {
  const auto& r = params_.reset;
  const int nx = terrain_.nx(), ny = terrain_.ny(), n = nx * ny;
  if (r.roughness_rms > 0) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<double> a(n), tmp(n);
    for (double& v : a) v = u(rng);
    const int rad = r.roughness_smoothing_cells;
    for (int pass = 0; pass < 2 && rad > 0; ++pass) {  // separable box blur, clamped borders
      for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
          double s = 0;
          for (int k = -rad; k <= rad; ++k) s += a[iy * nx + std::clamp(ix + k, 0, nx - 1)];
          tmp[iy * nx + ix] = s / (2 * rad + 1);
        }
      for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
          double s = 0;
          for (int k = -rad; k <= rad; ++k) s += tmp[std::clamp(iy + k, 0, ny - 1) * nx + ix];
          a[iy * nx + ix] = s / (2 * rad + 1);
        }
    }
    double mean = 0, sq = 0;
    for (double v : a) mean += v / n;
    for (double v : a) sq += (v - mean) * (v - mean) / n;
    const double scale = sq > 0 ? r.roughness_rms / std::sqrt(sq) / params_.pool.height_quantum : 0;
    for (int i = 0; i < n; ++i)
      (*h)[i] =
          std::max<std::int32_t>(0, (*h)[i] + std::int32_t(std::lround((a[i] - mean) * scale)));
  }
  terrain_.Assign(*h);
  terrain_.ActivateAll();
  terrain_.RelaxToRest(5000);
  terrain_.TakeDirtyRect();
  fill_ = truck_ = out_of_grid_ = removed_ = 0;
  force_filt_ = {0, 0, 0};
  std::fill(flux_residual_.begin(), flux_residual_.end(), 0.0);
  std::fill(fp_mask_.begin(), fp_mask_.end(), 0);
  steps_ = 0;
  initial_total_ = Balance().total();
  // Full dirty rectangle so a mirror refreshes everything after a reset.
  for (int i : {0, terrain_.size() - 1}) terrain_.Add(i, 0);
  tare_ = 0;
  Tare();
}

void SoilModel::ResetLevel(std::uint64_t seed) {
  std::vector<std::int32_t> h(
      terrain_.size(),
      std::int32_t(std::lround(params_.reset.level_height / params_.pool.height_quantum)));
  FinishReset(&h, seed);
}

void SoilModel::ResetCentralDepression(std::uint64_t seed) {
  const auto& r = params_.reset;
  ResetDepression(r.central_depression_x, r.central_depression_y, r.central_depression_radius,
                  r.central_depression_depth, seed);
}

void SoilModel::ResetDepression(double x, double y, double radius, double depth,
                                std::uint64_t seed) {
  const double q = params_.pool.height_quantum;
  std::vector<std::int32_t> h(terrain_.size());
  for (int iy = 0; iy < terrain_.ny(); ++iy)
    for (int ix = 0; ix < terrain_.nx(); ++ix) {
      const double rr = std::hypot(terrain_.CellX(ix) - x, terrain_.CellY(iy) - y);
      double z = params_.reset.level_height;
      if (radius > 0 && rr < radius) z -= depth * 0.5 * (1.0 + std::cos(kPi * rr / radius));
      h[terrain_.Index(ix, iy)] = std::max<std::int32_t>(0, std::int32_t(std::lround(z / q)));
    }
  FinishReset(&h, seed);
}

// ---------------------------------------------------------------------------------------------
// Truck, scale, bookkeeping

double SoilModel::ScaleReading() const {
  const double shown = std::min(ScaleGross(), params_.scale.capacity) - tare_;
  const double div = params_.scale.division;
  return std::round(shown / div) * div;
}

void SoilModel::EmptyTruck() {
  removed_ += truck_;
  truck_ = 0;
}

MassBalance SoilModel::Balance() const {
  MassBalance b;
  b.terrain = terrain_.Sum();
  b.bucket = fill_;
  b.truck = truck_;
  b.out_of_grid = out_of_grid_;
  b.removed = removed_;
  return b;
}

double SoilModel::MassBalanceError() const {
  if (initial_total_ == 0) return 0;
  return std::abs(double(Balance().total() - initial_total_)) / double(initial_total_);
}

void SoilModel::HeightImage(std::vector<float>* out) const {
  out->resize(terrain_.size());
  const double q = terrain_.quantum(), z0 = terrain_.floor_z();
  for (int i = 0; i < terrain_.size(); ++i) (*out)[i] = float(z0 + terrain_.At(i) * q);
}

double SoilModel::Pitch(const BucketPose& pose) {
  // World up seen in the bucket frame is the third row of R.
  return std::atan2(pose.rot[8], pose.rot[6]);
}

// Drops `quanta` of soil vertically at (x, y): into the truck over its bed, onto the terrain
// (bilinear split), else into the out-of-grid bin.
void SoilModel::Deposit(double x, double y, std::int64_t quanta, SoilStepResult* out) {
  if (quanta <= 0) return;
  const auto& t = params_.truck;
  if (std::abs(x - t.center_x) <= 0.5 * t.length_x && std::abs(y - t.center_y) <= 0.5 * t.width_y) {
    truck_ += quanta;
    out->to_truck_mass += double(quanta) * quantum_mass_;
    return;
  }
  std::array<int, 4> idx;
  std::array<double, 4> w;
  if (!terrain_.Bilinear(x, y, &idx, &w)) {
    out_of_grid_ += quanta;
    return;
  }
  // Soil does not land under the bucket body (no room there): those cells' shares go to the
  // heaviest free cell of the four; if all four are covered it lands anyway and the next
  // envelope clamp takes it.
  int free_best = -1;
  for (int c = 0; c < 4; ++c)
    if (!terrain_.Blocked(idx[c]) && (free_best < 0 || w[c] > w[free_best])) free_best = c;
  std::array<std::int64_t, 4> s;
  Split(quanta, w, &s);
  for (int c = 0; c < 4; ++c) {
    if (!s[c]) continue;
    const int target = terrain_.Blocked(idx[c]) && free_best >= 0 ? idx[free_best] : idx[c];
    terrain_.Add(target, std::int32_t(s[c]));
  }
}

bool SoilModel::Column(const BucketPose& pose, double x, double y, double* z_lo, double* z_hi,
                       int* face_lo) const {
  const auto& R = pose.rot;
  const V3& p = pose.pos;
  const V3 up_b = {R[6], R[7], R[8]};
  const double half_w = 0.5 * params_.bucket.width;
  const int nv = int(edge_.size());
  // Vertical line (x, y, t) in the bucket frame: a + t * up_b; clip it by every face.
  const V3 a = RotT(R, V3{x - p[0], y - p[1], -p[2]});
  double lo = -1e30, hi = 1e30;
  int face = -1;
  for (int e = 0; e < nv; ++e) {
    const double ca = edge_[e][0] * a[0] + edge_[e][1] * a[2] - edge_[e][2];
    const double cb = edge_[e][0] * up_b[0] + edge_[e][1] * up_b[2];
    if (std::abs(cb) < 1e-12) {
      if (ca > 0) return false;
    } else if (cb > 0) {
      hi = std::min(hi, -ca / cb);
    } else if (-ca / cb > lo) {
      lo = -ca / cb, face = e;
    }
  }
  if (std::abs(up_b[1]) < 1e-12) {
    if (std::abs(a[1]) > half_w) return false;
  } else {
    double t0 = (-half_w - a[1]) / up_b[1], t1 = (half_w - a[1]) / up_b[1];
    if (t0 > t1) std::swap(t0, t1);
    hi = std::min(hi, t1);
    if (t0 > lo) lo = t0, face = kSideFace;
  }
  if (!(lo < hi) || face == -1) return false;
  *z_lo = lo;
  *z_hi = hi;
  if (face_lo) *face_lo = face;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Step

void SoilModel::Step(const BucketPose& pose, double dt, SoilStepResult* out) {
  *out = SoilStepResult{};
  ++steps_;
  const auto& R = pose.rot;
  const V3& p = pose.pos;
  const V3& v = pose.lin_vel;
  const V3& om = pose.ang_vel;
  const auto& bp = params_.bucket;
  const auto& fp = params_.fee;
  const double cell = terrain_.cell();
  const double half_w = 0.5 * bp.width;
  const int ne = bp.lip_samples;
  const double seg_w = bp.width / ne;
  auto to_world = [&](double x, double y, double z) { return Add(p, Rot(R, x, y, z)); };
  auto vel_at = [&](const V3& x) { return Add(v, Cross(om, Sub(x, p))); };

  const double tx = profile_.x[0], tz = profile_.z[0];
  const int nv = int(profile_.x.size());
  const V3 up_b = {R[6], R[7], R[8]};  // world up in the bucket frame
  const double theta = std::atan2(up_b[2], up_b[0]);
  out->pitch = theta;
  const V3 u_floor = Rot(R, floor_dir_[0], 0, floor_dir_[1]);  // heel -> teeth, world

  // Lip samples and the horizontal cutting direction.
  const V3 lip_mid = to_world(tx, 0, tz);
  const V3 v_mid = vel_at(lip_mid);
  out->cut_point = lip_mid;
  double chx = v_mid[0], chy = v_mid[1];
  double chn = std::hypot(chx, chy);
  if (chn < 1e-4) chx = u_floor[0], chy = u_floor[1], chn = std::hypot(chx, chy);
  if (chn > 1e-9)
    chx /= chn, chy /= chn;
  else
    chx = chy = 0;
  const double ahead = 0.5 * cell;
  double sum_d2 = 0, sum_d = 0;
  for (int k = 0; k < ne; ++k) {
    const double y = -half_w + (k + 0.5) * seg_w;
    lip_point_[k] = to_world(tx, y, tz);
    lip_vel_[k] = vel_at(lip_point_[k]);
    const double sx = lip_point_[k][0] + ahead * chx, sy = lip_point_[k][1] + ahead * chy;
    double d = 0;
    if (terrain_.Contains(sx, sy)) d = terrain_.HeightAt(sx, sy) - lip_point_[k][2];
    d = std::clamp(d, 0.0, fp.max_depth);
    lip_depth_[k] = d;
    sum_d2 += seg_w * d * d;
    sum_d += seg_w * d;
  }
  out->cut_depth = sum_d / bp.width;
  out->engaged = out->cut_depth > bp.engaged_depth;

  // FEE from the pre-carve surface (SOIL-MODEL.md §1, §3.2-3.5).
  V3 f_raw{0, 0, 0};
  if (fp.enabled && sum_d > 0) {
    // Surface normal from central differences over +-2 cells (the heap ahead of a full bucket
    // is bumpy at cell scale), tilted at most by the repose angle.
    const double sx = lip_mid[0] + ahead * chx, sy = lip_mid[1] + ahead * chy, hd = 2 * cell;
    double gx = (terrain_.HeightAt(sx + hd, sy) - terrain_.HeightAt(sx - hd, sy)) / (2 * hd);
    double gy = (terrain_.HeightAt(sx, sy + hd) - terrain_.HeightAt(sx, sy - hd)) / (2 * hd);
    const double gn = std::hypot(gx, gy), gmax = std::tan(params_.material.repose_angle_deg * kDeg);
    if (gn > gmax) gx *= gmax / gn, gy *= gmax / gn;
    V3 n_s = {-gx, -gy, 1.0};
    n_s = Scale(n_s, 1.0 / Norm(n_s));
    const V3 v_c = Sub(v_mid, Scale(n_s, Dot(v_mid, n_s)));
    const double vc = Norm(v_c);
    if (vc > 1e-9) {
      const V3 e_c = Scale(v_c, 1.0 / vc);
      const V3 face = Scale(u_floor, -1.0);  // teeth -> heel
      double alpha = std::atan2(Dot(face, n_s), -Dot(face, e_c));
      alpha = std::clamp(alpha, fp.min_rake_deg * kDeg, fp.max_rake_deg * kDeg);
      const double q =
          fp.surcharge_factor * params_.material.gravity * FillMass() / (bp.width * mouth_length_);
      const FeeResult r = fee_.Solve(alpha, sum_d2, sum_d, q);
      const FeeComponents c = FeeToolComponents(fee_.soil(), alpha, r.force, sum_d);
      const double smooth = std::tanh(vc / fp.velocity_epsilon);
      f_raw = Scale(Add(Scale(e_c, c.along_cut), Scale(n_s, c.normal)), smooth);
      out->rake_angle = alpha;
      out->fee_force = r.force;
    }
  }

  // Step A: flux through the mouth while the lip leads.
  std::int64_t v_in = 0;
  const double to_quanta = 1.0 / quantum_volume_;
  for (int k = 0; k < ne; ++k) {
    const double d = lip_depth_[k];
    const double s = std::max(0.0, Dot(lip_vel_[k], u_floor)) * dt;
    if (!(d > 0) || !(s > 0)) {
      flux_residual_[k] = 0;
      continue;
    }
    const double want = d * seg_w * s * to_quanta + flux_residual_[k];
    const std::int64_t n = std::int64_t(std::floor(want));
    flux_residual_[k] = want - double(n);
    if (n <= 0) continue;
    std::array<int, 4> idx;
    std::array<double, 4> w;
    if (!terrain_.Bilinear(lip_point_[k][0] + ahead * chx, lip_point_[k][1] + ahead * chy, &idx,
                           &w))
      continue;
    std::array<std::int64_t, 4> share;
    Split(n, w, &share);
    const std::int32_t h_tip = terrain_.QuantaBelow(lip_point_[k][2]);
    std::int64_t taken = 0;
    for (int c = 0; c < 4; ++c) {
      if (share[c] <= 0) continue;
      const std::int64_t avail = std::max<std::int64_t>(0, terrain_.At(idx[c]) - h_tip);
      const std::int64_t t = std::min(share[c], avail);
      if (t > 0) terrain_.Add(idx[c], -std::int32_t(t));
      taken += t;
    }
    if (taken < n) flux_residual_[k] = 0;
    v_in += taken;
  }

  // Step B: envelope clamp over the body's footprint.
  double bx0 = 1e30, bx1 = -1e30, by0 = 1e30, by1 = -1e30;
  for (int i = 0; i < nv; ++i)
    for (double y : {-half_w, half_w}) {
      const V3 c = to_world(profile_.x[i], y, profile_.z[i]);
      bx0 = std::min(bx0, c[0]), bx1 = std::max(bx1, c[0]);
      by0 = std::min(by0, c[1]), by1 = std::max(by1, c[1]);
    }
  const int ix0 = std::max(0, int(std::ceil((bx0 - terrain_.x_min()) / cell - 0.5)));
  const int ix1 =
      std::min(terrain_.nx() - 1, int(std::floor((bx1 - terrain_.x_min()) / cell - 0.5)));
  const int iy0 = std::max(0, int(std::ceil((by0 - terrain_.y_min()) / cell - 0.5)));
  const int iy1 =
      std::min(terrain_.ny() - 1, int(std::floor((by1 - terrain_.y_min()) / cell - 0.5)));
  int nfp = 0, nhigh = 0;  // covered cells from the front of fp_*, high ones from the back
  for (int iy = iy0; iy <= iy1; ++iy)
    for (int ix = ix0; ix <= ix1; ++ix) {
      double lo, hi;
      int face;
      if (!Column(pose, terrain_.CellX(ix), terrain_.CellY(iy), &lo, &hi, &face)) continue;
      const int idx = terrain_.Index(ix, iy);
      // Only where the body is down at the soil (within two repose steps) does it cover the
      // cell: soil may not land or avalanche there, and bulldozed soil walks past it.
      if (terrain_.QuantaBelow(lo) >= terrain_.At(idx) + 2 * terrain_.max_step()) {
        fp_idx_[terrain_.size() - 1 - nhigh] = idx;  // checked again after the deposits
        fp_zlo_[terrain_.size() - 1 - nhigh] = lo;
        ++nhigh;
        continue;
      }
      fp_idx_[nfp] = idx;
      fp_zlo_[nfp] = lo;
      fp_face_[nfp] = face;
      fp_mask_[idx] = 1;
      ++nfp;
    }
  out->footprint_cells = nfp;
  std::int64_t dozed = 0;
  V3 doze_dir{0, 0, 0};
  for (int f = 0; f < nfp; ++f) {
    const int idx = fp_idx_[f];
    terrain_.SetBlocked(idx, true);
    const std::int32_t h_lo = terrain_.QuantaBelow(fp_zlo_[f]);
    const std::int32_t h = terrain_.At(idx);
    if (h <= h_lo) continue;
    const std::int32_t e = h - h_lo;
    terrain_.Set(idx, h_lo);
    const int face = fp_face_[f];
    const int ix = idx % terrain_.nx(), iy = idx / terrain_.nx();
    const V3 x = {terrain_.CellX(ix), terrain_.CellY(iy), fp_zlo_[f]};
    bool press = false;
    V3 n_w{0, 0, 0};
    if (face != nv - 1) {  // a wall (or a side) is the lowest surface here
      n_w = face == kSideFace ? Rot(R, 0, (RotT(R, Sub(x, p))[1] > 0 ? 1.0 : -1.0), 0)
                              : Rot(R, edge_[face][0], 0, edge_[face][1]);
      press = Dot(vel_at(x), n_w) > 1e-4;
    }
    if (!press) {
      v_in += e;
      continue;
    }
    // Bulldoze: walk along the horizontal velocity (else the wall normal) to the first cell
    // outside the footprint.
    const V3 vx = vel_at(x);
    double dx = vx[0], dy = vx[1];
    if (std::hypot(dx, dy) < 1e-6) dx = n_w[0], dy = n_w[1];
    const double dn = std::hypot(dx, dy);
    if (dn > 1e-12)
      dx /= dn, dy /= dn;
    else
      dx = 1, dy = 0;
    doze_dir = Add(doze_dir, V3{dx, dy, 0});
    double cx = x[0], cy = x[1];
    int target = -1;
    for (int stepi = 0; stepi < 64; ++stepi) {
      cx += 0.5 * cell * dx, cy += 0.5 * cell * dy;
      int jx, jy;
      if (!terrain_.CellOf(cx, cy, &jx, &jy)) break;
      const int j = terrain_.Index(jx, jy);
      if (!fp_mask_[j]) {
        target = j;
        break;
      }
    }
    if (target >= 0)
      terrain_.Add(target, e);
    else
      out_of_grid_ += e;
    dozed += e;
  }
  out->bulldozed_mass = double(dozed) * quantum_mass_;
  if (dozed > 0 && fp.enabled && dt > 0) {
    const double dn = std::hypot(doze_dir[0], doze_dir[1]);
    if (dn > 1e-12) {
      const double speed = std::hypot(v_mid[0], v_mid[1]);
      const double mag = fp.bulldoze_coefficient * double(dozed) * quantum_volume_ / dt *
                         std::tanh(speed / fp.velocity_epsilon);
      f_raw = Add(f_raw, V3{-mag * doze_dir[0] / dn, -mag * doze_dir[1] / dn, 0});
    }
  }

  // Step C: retention.
  fill_ += v_in;
  out->inflow_mass = double(v_in) * quantum_mass_;
  const double cap_vol = out->engaged ? capacity_.MaxVolume() : capacity_.Volume(theta);
  const std::int64_t cap = std::int64_t(std::floor(cap_vol * to_quanta));
  out->capacity_mass = double(cap) * quantum_mass_;
  std::int64_t release = 0;
  if (fill_ > cap) {
    const std::int64_t excess = fill_ - cap;
    // While the mouth is buried the excess is cut soil that never fits: it goes ahead at once.
    // Otherwise (curling out, lifting at a steep pitch) it pours out with time constant tau.
    if (bp.spill_time_constant > 0 && !out->engaged) {
      const double frac = 1.0 - std::exp(-dt / bp.spill_time_constant);
      release = std::clamp<std::int64_t>(std::int64_t(std::ceil(double(excess) * frac)), 1, excess);
    } else {
      release = excess;
    }
  }

  // Step D: spill from the lower lip, ahead of it along the mouth's outward direction.
  if (release > 0) {
    fill_ -= release;
    out->spilled_mass = double(release) * quantum_mass_;
    const double jx = profile_.x[nv - 1], jz = profile_.z[nv - 1];
    const V3 t_w = to_world(tx, 0, tz), j_w = to_world(jx, 0, jz);
    const bool lip_t = t_w[2] <= j_w[2];
    const double lx = lip_t ? tx : jx, lz = lip_t ? tz : jz;
    const V3 n_m = Rot(R, mouth_normal_[0], 0, mouth_normal_[1]);
    const double ox = bp.spill_offset * n_m[0], oy = bp.spill_offset * n_m[1];
    const std::int64_t each = release / ne, rem = release % ne;
    for (int k = 0; k < ne; ++k) {
      const V3 pt = to_world(lx, -half_w + (k + 0.5) * seg_w, lz);
      Deposit(pt[0] + ox, pt[1] + oy, each + (k < rem ? 1 : 0), out);
    }
  }

  // Step E: relaxation (cells under the body give but do not receive).
  terrain_.Relax(params_.relax.passes_per_step, params_.relax.max_cells_per_pass);
  for (int f = 0; f < nfp; ++f) {
    terrain_.SetBlocked(fp_idx_[f], false);
    fp_mask_[fp_idx_[f]] = 0;
  }
  // Where the body was high above the soil, a large deposit this step (bulldozed or spilled
  // soil) can reach it: that soil rests on/in the bucket (it counts as fill; any excess over
  // the capacity leaves next step).
  for (int f = 0; f < nhigh; ++f) {
    const int k = terrain_.size() - 1 - f;
    const std::int32_t h_lo = terrain_.QuantaBelow(fp_zlo_[k]);
    const std::int32_t h = terrain_.At(fp_idx_[k]);
    if (h <= h_lo) continue;
    terrain_.Set(fp_idx_[k], h_lo);
    fill_ += h - h_lo;
    out->inflow_mass += double(h - h_lo) * quantum_mass_;
  }

  // Force: clamp, low-pass, rate-limit.
  const double mag = Norm(f_raw);
  if (mag > fp.max_force) f_raw = Scale(f_raw, fp.max_force / mag);
  V3 f_new = f_raw;
  if (fp.filter_time_constant > 0 && dt > 0) {
    const double a = 1.0 - std::exp(-dt / fp.filter_time_constant);
    f_new = Add(force_filt_, Scale(Sub(f_raw, force_filt_), a));
  }
  const double m_old = Norm(force_filt_), m_new = Norm(f_new), lim = fp.max_force_rate * dt;
  if (m_new > m_old + lim && m_new > 0) f_new = Scale(f_new, (m_old + lim) / m_new);
  force_filt_ = f_new;
  out->cut_force = force_filt_;

  // Payload.
  out->fill_mass = FillMass();
  const double g = params_.material.gravity;
  out->payload_force = {0, 0, -out->fill_mass * g};
  const std::array<double, 2> c = capacity_.Centroid(theta);
  out->payload_point = to_world(c[0], 0, c[1]);

  if (params_.mass_check_interval > 0 && steps_ % params_.mass_check_interval == 0 &&
      Balance().total() != initial_total_)
    throw std::logic_error("soil: mass balance violated (a bug: every transfer is exact)");
}

}  // namespace autodig::soil

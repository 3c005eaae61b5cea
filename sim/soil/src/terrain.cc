#include "autodig/soil/terrain.h"

#include <algorithm>
#include <cmath>

namespace autodig::soil {
namespace {
// 4-neighbour offsets: +x, -x, +y, -y.
constexpr int kDx[4] = {1, -1, 0, 0};
constexpr int kDy[4] = {0, 0, 1, -1};
}  // namespace

TerrainGrid::TerrainGrid(const PoolParams& pool, double repose_angle)
    : nx_(int(std::lround((pool.x_max - pool.x_min) / pool.cell_size))),
      ny_(int(std::lround((pool.y_max - pool.y_min) / pool.cell_size))),
      cell_(pool.cell_size),
      quantum_(pool.height_quantum),
      floor_z_(pool.floor_z),
      x_min_(pool.x_min),
      y_min_(pool.y_min) {
  nx_ = std::max(nx_, 2);
  ny_ = std::max(ny_, 2);
  max_step_ = std::int32_t(std::floor(cell_ * std::tan(repose_angle) / quantum_ + 1e-9));
  h_.assign(size(), 0);
  queue_.assign(size(), 0);
  queued_.assign(size(), 0);
  blocked_.assign(size(), 0);
  batch_.assign(size(), 0);
  flow_.assign(size(), {0, 0, 0, 0});
}

bool TerrainGrid::CellOf(double x, double y, int* ix, int* iy) const {
  const double fx = (x - x_min_) / cell_, fy = (y - y_min_) / cell_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < nx_ && fy < ny_)) return false;
  *ix = int(fx);
  *iy = int(fy);
  return true;
}

bool TerrainGrid::Contains(double x, double y) const {
  int ix, iy;
  return CellOf(x, y, &ix, &iy);
}

bool TerrainGrid::Bilinear(double x, double y, std::array<int, 4>* idx,
                           std::array<double, 4>* w) const {
  if (!Contains(x, y)) return false;
  double fx = (x - x_min_) / cell_ - 0.5, fy = (y - y_min_) / cell_ - 0.5;
  fx = std::clamp(fx, 0.0, double(nx_ - 1));
  fy = std::clamp(fy, 0.0, double(ny_ - 1));
  int ix = std::min(int(fx), nx_ - 2), iy = std::min(int(fy), ny_ - 2);
  const double tx = fx - ix, ty = fy - iy;
  const int i00 = Index(ix, iy);
  (*idx) = {i00, i00 + 1, i00 + nx_, i00 + nx_ + 1};
  (*w) = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
  return true;
}

double TerrainGrid::HeightAt(double x, double y, std::array<double, 2>* gradient) const {
  double fx = std::clamp((x - x_min_) / cell_ - 0.5, 0.0, double(nx_ - 1));
  double fy = std::clamp((y - y_min_) / cell_ - 0.5, 0.0, double(ny_ - 1));
  const int ix = std::min(int(fx), nx_ - 2), iy = std::min(int(fy), ny_ - 2);
  const double tx = fx - ix, ty = fy - iy;
  const int i00 = Index(ix, iy);
  const double h00 = h_[i00], h10 = h_[i00 + 1], h01 = h_[i00 + nx_], h11 = h_[i00 + nx_ + 1];
  const double h = (1 - ty) * ((1 - tx) * h00 + tx * h10) + ty * ((1 - tx) * h01 + tx * h11);
  if (gradient) {
    const double s = quantum_ / cell_;
    (*gradient)[0] = s * ((1 - ty) * (h10 - h00) + ty * (h11 - h01));
    (*gradient)[1] = s * ((1 - tx) * (h01 - h00) + tx * (h11 - h10));
  }
  return floor_z_ + h * quantum_;
}

std::int32_t TerrainGrid::QuantaBelow(double z) const {
  const double q = std::floor((z - floor_z_) / quantum_);
  if (!(q > 0.0)) return 0;
  return q > 2e9 ? std::int32_t(2000000000) : std::int32_t(q);
}

void TerrainGrid::Assign(const std::vector<std::int32_t>& h) {
  h_ = h;
  dirty_ = CellRect{0, 0, nx_, ny_};
  std::fill(queued_.begin(), queued_.end(), 0);
  std::fill(blocked_.begin(), blocked_.end(), 0);
  queue_head_ = queue_count_ = 0;
}

void TerrainGrid::WriteNormalized(float* hfield_data, const CellRect& rect,
                                  double max_height) const {
  const double s = quantum_ / max_height;
  for (int iy = std::max(0, rect.iy0); iy < std::min(ny_, rect.iy1); ++iy)
    for (int ix = std::max(0, rect.ix0); ix < std::min(nx_, rect.ix1); ++ix) {
      const int i = Index(ix, iy);
      hfield_data[i] = float(std::clamp(h_[i] * s, 0.0, 1.0));
    }
}

std::int64_t TerrainGrid::Sum() const {
  std::int64_t s = 0;
  for (std::int32_t v : h_) s += v;
  return s;
}

CellRect TerrainGrid::TakeDirtyRect() {
  CellRect r = dirty_;
  dirty_ = CellRect{};
  return r;
}

void TerrainGrid::Activate(int idx) {
  if (queued_[idx]) return;
  queued_[idx] = 1;
  int slot = queue_head_ + queue_count_;
  if (slot >= size()) slot -= size();
  queue_[slot] = idx;
  ++queue_count_;
}

void TerrainGrid::SetBlocked(int idx, bool b) {
  if (b) {
    blocked_[idx] |= 1;
    return;
  }
  const bool wake = (blocked_[idx] & 2) != 0;
  blocked_[idx] = 0;
  if (!wake) return;
  const int iy = idx / nx_, ix = idx - iy * nx_;
  if (ix + 1 < nx_) Activate(idx + 1);
  if (ix > 0) Activate(idx - 1);
  if (iy + 1 < ny_) Activate(idx + nx_);
  if (iy > 0) Activate(idx - nx_);
}

void TerrainGrid::ActivateAll() {
  for (int i = 0; i < size(); ++i) Activate(i);
}

int TerrainGrid::Pop() {
  const int idx = queue_[queue_head_];
  if (++queue_head_ == size()) queue_head_ = 0;
  --queue_count_;
  queued_[idx] = 0;
  return idx;
}

std::int64_t TerrainGrid::Relax(int passes, int max_cells) {
  std::int64_t moved = 0;
  const int off[4] = {1, -1, nx_, -nx_};
  for (int pass = 0; pass < passes && queue_count_ > 0; ++pass) {
    const int n = std::min(queue_count_, max_cells);
    for (int b = 0; b < n; ++b) batch_[b] = Pop();
    // Outflows from the heights before the pass (Jacobi). Dividing the excess by 5 (a cell and
    // its 4 neighbours) lets a spike or a pit settle in one pass without overshoot: the worst
    // simultaneous case (4 givers into one pit, or one spike into 4) lands exactly on dh_max.
    for (int b = 0; b < n; ++b) {
      const int i = batch_[b];
      const int iy = i / nx_, ix = i - iy * nx_;
      const std::int32_t hi = h_[i];
      std::array<std::int32_t, 4>& f = flow_[b];
      const bool inside[4] = {ix + 1 < nx_, ix > 0, iy + 1 < ny_, iy > 0};  // pool walls
      for (int k = 0; k < 4; ++k) {
        f[k] = 0;
        if (!inside[k]) continue;
        const int j = i + off[k];
        const std::int32_t excess = hi - h_[j] - max_step_;
        if (blocked_[j]) {
          if (excess > 0) blocked_[j] |= 2;
          continue;
        }
        if (excess > 0) f[k] = (excess + 4) / 5;  // ceil(excess / 5) >= 1: always converges
      }
    }
    for (int b = 0; b < n; ++b) {
      const std::array<std::int32_t, 4>& f = flow_[b];
      const std::int32_t out = f[0] + f[1] + f[2] + f[3];
      if (out == 0) continue;
      const int i = batch_[b];
      const int iy = i / nx_, ix = i - iy * nx_;
      h_[i] -= out;
      moved += out;
      // A receiver only got higher: it is queued itself (it may now exceed its other
      // neighbours); the giver got lower, so its higher neighbours may now be unstable: queue
      // all of its neighbours (and itself).
      TouchXY(i, ix, iy);
      const bool inside[4] = {ix + 1 < nx_, ix > 0, iy + 1 < ny_, iy > 0};
      for (int k = 0; k < 4; ++k) {
        if (!inside[k]) continue;
        const int j = i + off[k];
        if (f[k]) {
          h_[j] += f[k];
          TouchXY(j, ix + kDx[k], iy + kDy[k]);
        } else {
          Activate(j);
        }
      }
    }
  }
  return moved;
}

int TerrainGrid::RelaxToRest(int max_passes) {
  int passes = 0;
  while (queue_count_ > 0 && passes < max_passes) {
    Relax(1, size());
    ++passes;
  }
  return passes;
}

std::int32_t TerrainGrid::MaxExcess() const {
  std::int32_t worst = -max_step_;
  for (int iy = 0; iy < ny_; ++iy)
    for (int ix = 0; ix < nx_; ++ix) {
      const std::int32_t h = h_[Index(ix, iy)];
      if (ix + 1 < nx_) worst = std::max(worst, std::abs(h - h_[Index(ix + 1, iy)]) - max_step_);
      if (iy + 1 < ny_) worst = std::max(worst, std::abs(h - h_[Index(ix, iy + 1)]) - max_step_);
    }
  return worst;
}

}  // namespace autodig::soil

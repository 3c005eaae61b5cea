// The soil heightfield over the pool: per-cell heights above the pool floor in integer quanta,
// so every transfer is exact (SOIL-MODEL.md §2, §4). Also the angle-of-repose relaxation
// (Step E): local, bounded per call, deterministic, and symmetric (a Jacobi update of the
// active cells, so the result does not depend on the order cells were activated in, as long as
// a pass covers all of them).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "autodig/soil/params.h"

namespace autodig::soil {

// Inclusive-exclusive index rectangle [ix0, ix1) x [iy0, iy1); empty when ix0 >= ix1.
struct CellRect {
  int ix0 = 0, iy0 = 0, ix1 = 0, iy1 = 0;
  bool Empty() const { return ix0 >= ix1 || iy0 >= iy1; }
};

class TerrainGrid {
 public:
  TerrainGrid() = default;
  // Grid over the pool; all heights 0 (the bare floor). `repose_angle` in rad.
  TerrainGrid(const PoolParams& pool, double repose_angle);

  int nx() const { return nx_; }  // cells along machine X (columns)
  int ny() const { return ny_; }  // cells along machine Y (rows)
  int size() const { return nx_ * ny_; }
  double cell() const { return cell_; }        // m
  double quantum() const { return quantum_; }  // m per height unit
  double floor_z() const { return floor_z_; }  // m
  double x_min() const { return x_min_; }
  double y_min() const { return y_min_; }
  // Centre of cell (ix, iy), machine frame, m.
  double CellX(int ix) const { return x_min_ + (ix + 0.5) * cell_; }
  double CellY(int iy) const { return y_min_ + (iy + 0.5) * cell_; }
  int Index(int ix, int iy) const { return iy * nx_ + ix; }
  // Cell containing (x, y); false when outside the grid.
  bool CellOf(double x, double y, int* ix, int* iy) const;
  bool Contains(double x, double y) const;

  // Raw heights in quanta, row-major with rows along Y: h[iy * nx + ix] (MuJoCo hfield layout:
  // nrow = ny, ncol = nx, one vertex per cell centre; hfield_data = h * quantum / max_height).
  const std::vector<std::int32_t>& raw() const { return h_; }
  std::int32_t At(int ix, int iy) const { return h_[Index(ix, iy)]; }
  // Writes the cells of `rect` into a MuJoCo hfield_data array of this grid's layout (nrow = ny,
  // ncol = nx), normalised by the hfield's height `max_height` (m) and clamped to [0, 1].
  void WriteNormalized(float* hfield_data, const CellRect& rect, double max_height) const;
  std::int32_t At(int idx) const { return h_[idx]; }
  // World height (m, machine Z) at (x, y): bilinear between cell centres, clamped at the
  // border. `gradient` (optional): dZ/dx, dZ/dy of the same interpolant.
  double HeightAt(double x, double y, std::array<double, 2>* gradient = nullptr) const;
  // The four cells around (x, y) and their bilinear weights (sum 1); false outside the grid.
  bool Bilinear(double x, double y, std::array<int, 4>* idx, std::array<double, 4>* w) const;
  // Height in quanta of a world Z, rounded down, clamped to >= 0.
  std::int32_t QuantaBelow(double z) const;

  // Signed change of one cell (quanta); marks it dirty and active for relaxation. The caller
  // keeps the mass balance (every call is one side of a transfer).
  void Add(int idx, std::int32_t dq) {
    h_[idx] += dq;
    Touch(idx);
  }
  void Set(int idx, std::int32_t v) {
    h_[idx] = v;
    Touch(idx);
  }
  // Replaces the whole field (resets). Marks everything dirty; clears the relaxation queue.
  void Assign(const std::vector<std::int32_t>& h);
  std::int64_t Sum() const;

  // Dirty rectangle since the last call (for the heightfield mirror); resets it.
  CellRect TakeDirtyRect();
  const CellRect& dirty_rect() const { return dirty_; }

  // Relaxation. Stability limit between 4-neighbours: dh_max = floor(cell tan(psi) / quantum).
  std::int32_t max_step() const { return max_step_; }
  void Activate(int idx);  // queue one cell (no-op if queued)
  void ActivateAll();
  int active_count() const { return queue_count_; }
  // Cells flagged here can give soil but not receive it (under the bucket: no room).
  // Unblocking queues the neighbours that wanted to avalanche onto the cell meanwhile.
  void SetBlocked(int idx, bool b);
  bool Blocked(int idx) const { return (blocked_[idx] & 1) != 0; }
  // Runs up to `passes` Jacobi passes over at most `max_cells` queued cells each; cells left
  // over stay queued. Returns the number of quanta moved. Does not allocate.
  std::int64_t Relax(int passes, int max_cells);
  // Relaxes until no cell is queued or `max_passes` is reached (tests, resets). Returns passes.
  int RelaxToRest(int max_passes = 1000000);
  // Largest 4-neighbour height difference minus max_step (<= 0 when stable everywhere).
  std::int32_t MaxExcess() const;

 private:
  void Touch(int idx) {
    const int iy = idx / nx_;
    TouchXY(idx, idx - iy * nx_, iy);
  }
  void TouchXY(int idx, int ix, int iy) {
    if (dirty_.Empty()) {
      dirty_ = CellRect{ix, iy, ix + 1, iy + 1};
    } else {
      if (ix < dirty_.ix0) dirty_.ix0 = ix;
      if (iy < dirty_.iy0) dirty_.iy0 = iy;
      if (ix >= dirty_.ix1) dirty_.ix1 = ix + 1;
      if (iy >= dirty_.iy1) dirty_.iy1 = iy + 1;
    }
    Activate(idx);
  }
  int Pop();

  int nx_ = 0, ny_ = 0;
  double cell_ = 0.025, quantum_ = 1e-4, floor_z_ = 0, x_min_ = 0, y_min_ = 0;
  std::int32_t max_step_ = 0;
  std::vector<std::int32_t> h_;
  CellRect dirty_;
  // FIFO ring of queued cells; each cell at most once (queued_ flag).
  std::vector<int> queue_;
  int queue_head_ = 0, queue_count_ = 0;
  std::vector<std::uint8_t> queued_;
  std::vector<std::uint8_t> blocked_;  // bit 0: blocked; bit 1: a neighbour waits to give to it
  // Per-pass scratch: batch cells and their outflows to the 4 neighbours.
  std::vector<int> batch_;
  std::vector<std::array<std::int32_t, 4>> flow_;
};

}  // namespace autodig::soil

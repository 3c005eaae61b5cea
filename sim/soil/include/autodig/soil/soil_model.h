// The MuJoCo-free soil model: a heightfield pile that the bucket cuts (path-dependent fill),
// retention by pitch, spill and dump (into a truck on a scale), angle-of-repose relaxation, and
// the cutting resistance to apply to the bucket. Follows /work/shared/SOIL-MODEL.md, Steps A-E.
//
// Coupling (done by sim/): each physics step, pass the bucket_link pose and velocity in the
// machine frame to Step(); apply `cut_force` at `cut_point` and `payload_force` at
// `payload_point` to the bucket body (mj_applyFT into a cleared qfrc_applied); mirror the dirty
// rectangle of terrain().raw() into hfield_data (h * quantum / max_height). The bucket geoms
// must not collide with the soil hfield (the model carves the soil instead).
//
// Mass: every change is an integer transfer of "quanta" (cell area x height quantum of soil)
// between the terrain cells, the bucket fill, the truck, the out-of-grid bin and the removed
// bin (EmptyTruck), so Balance().total() stays exactly constant between resets. Spill lands in
// the step it is released (no soil in flight).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "autodig/soil/capacity.h"
#include "autodig/soil/fee.h"
#include "autodig/soil/params.h"
#include "autodig/soil/terrain.h"

namespace autodig::soil {

// The bucket_link frame in the machine frame, and its velocity.
struct BucketPose {
  // Row-major 3x3; its columns are the bucket_link x, y, z axes in the machine frame (the
  // layout of MuJoCo's xmat).
  std::array<double, 9> rot{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> pos{};      // bucket pivot (bucket_link origin), machine frame, m
  std::array<double, 3> lin_vel{};  // velocity of the pivot point, machine frame, m/s
  std::array<double, 3> ang_vel{};  // angular velocity, machine frame, rad/s
};

// Velocities by finite difference from the pose `dt` seconds earlier (dt > 0).
BucketPose PoseFromPrevious(const BucketPose& previous, const std::array<double, 9>& rot,
                            const std::array<double, 3>& pos, double dt);

// What one Step() did and the wrench to apply. Vectors in the machine frame.
struct SoilStepResult {
  std::array<double, 3> cut_force{};      // N: FEE resistance + exterior pushing, on the bucket
  std::array<double, 3> cut_point{};      // m: lip (teeth) midpoint
  std::array<double, 3> payload_force{};  // N: weight of the fill, (0, 0, -m g)
  std::array<double, 3> payload_point{};  // m: centroid of the retained section
  double fill_mass = 0;                   // kg in the bucket after the step
  double capacity_mass = 0;   // kg the bucket retains now (heaped while the mouth is buried)
  double inflow_mass = 0;     // kg that entered the bucket this step (flux + envelope)
  double spilled_mass = 0;    // kg released from the bucket this step (all destinations)
  double to_truck_mass = 0;   // kg of that spill that landed in the truck
  double bulldozed_mass = 0;  // kg pushed aside by the bucket's exterior this step
  double cut_depth = 0;       // m, mean depth of the lip below the uncut surface
  double rake_angle = 0;      // rad, clamped alpha used by the FEE (0 when not cutting)
  double fee_force = 0;       // N, |P| before smoothing and filtering
  double pitch = 0;           // rad, theta of CapacityTable (world up in the profile plane)
  bool engaged = false;       // the mouth is buried (cut depth > engaged_depth)
  int footprint_cells = 0;    // cells the bucket body covers at the soil this step
};

// Integer mass bookkeeping (quanta; kg = quanta * QuantumMass()).
struct MassBalance {
  std::int64_t terrain = 0, bucket = 0, truck = 0, out_of_grid = 0, removed = 0;
  std::int64_t total() const { return terrain + bucket + truck + out_of_grid + removed; }
};

class SoilModel {
 public:
  // Validates `params` (throws core::ConfigError) and starts from ResetLevel(0).
  explicit SoilModel(const SoilParams& params);

  const SoilParams& params() const { return params_; }

  // Resets (every one also empties the bucket and the truck and re-tares the scale, as the
  // paper empties and re-tares before each measurement). Roughness: a seeded, smoothed random
  // field with RMS reset.roughness_rms. Depressions have a cosine profile and remove soil.
  void ResetLevel(std::uint64_t seed);
  void ResetCentralDepression(std::uint64_t seed);
  void ResetDepression(double x, double y, double radius, double depth, std::uint64_t seed);

  // One physics step of length dt (s) with the bucket at `pose` (its state at the start of
  // the step; its velocity is taken as constant over the step). Does not allocate.
  void Step(const BucketPose& pose, double dt, SoilStepResult* out);

  // Terrain.
  const TerrainGrid& terrain() const { return terrain_; }
  TerrainGrid& mutable_terrain() { return terrain_; }
  double HeightAt(double x, double y) const { return terrain_.HeightAt(x, y); }
  CellRect TakeDirtyRect() { return terrain_.TakeDirtyRect(); }
  // Surface Z (m, machine frame) per cell, row-major rows along Y (size ny * nx).
  void HeightImage(std::vector<float>* out) const;

  // Bucket.
  double FillMass() const { return double(fill_) * quantum_mass_; }
  double FillVolume() const { return double(fill_) * quantum_volume_; }
  const CapacityTable& capacity() const { return capacity_; }
  double HeapedCapacityMass() const { return capacity_.MaxVolume() * params_.material.density; }
  const FeeSolver& fee() const { return fee_; }
  const BucketProfile& profile() const { return profile_; }
  // Vertical extent [z_lo, z_hi] (m) of the bucket body (the extruded profile) over (x, y) at
  // `pose`; false where the vertical line misses it. `face_lo`: profile edge index of the lower
  // surface (n-1 = the open mouth), kSideFace for a side plate.
  static constexpr int kSideFace = -2;
  bool Column(const BucketPose& pose, double x, double y, double* z_lo, double* z_hi,
              int* face_lo = nullptr) const;
  // Pitch theta (rad) of a pose, as CapacityTable uses it.
  static double Pitch(const BucketPose& pose);

  // Truck and scale.
  double TruckMass() const { return double(truck_) * quantum_mass_; }  // soil in the truck, kg
  // Gross load on the scale: truck tare mass + soil, kg (unrounded).
  double ScaleGross() const { return params_.truck.tare_mass + TruckMass(); }
  void Tare() { tare_ = std::min(ScaleGross(), params_.scale.capacity); }
  // Displayed value: (min(gross, capacity) - tare) rounded to the division, kg.
  double ScaleReading() const;
  bool ScaleOverloaded() const { return ScaleGross() > params_.scale.capacity; }
  // Takes the soil out of the truck (it leaves the pool system: MassBalance::removed).
  void EmptyTruck();

  // Mass bookkeeping.
  double QuantumMass() const { return quantum_mass_; }      // kg
  double QuantumVolume() const { return quantum_volume_; }  // m^3
  MassBalance Balance() const;                              // sums the grid (~5 us)
  std::int64_t InitialQuanta() const { return initial_total_; }
  double TotalMass() const { return double(Balance().total()) * quantum_mass_; }
  // |total - initial| / initial (0 when exact).
  double MassBalanceError() const;
  std::int64_t steps() const { return steps_; }

 private:
  void FinishReset(std::vector<std::int32_t>* h, std::uint64_t seed);
  void Deposit(double x, double y, std::int64_t quanta, SoilStepResult* out);

  SoilParams params_;
  TerrainGrid terrain_;
  BucketProfile profile_;
  CapacityTable capacity_;
  FeeSolver fee_;
  // Derived constants.
  double quantum_volume_ = 0, quantum_mass_ = 0, heap_angle_ = 0, mouth_length_ = 0;
  std::vector<std::array<double, 3>> edge_;  // per profile edge: outward normal (nx, nz), offset
  std::array<double, 2> floor_dir_{}, mouth_normal_{};  // bucket-frame (x, z), unit

  // State.
  std::int64_t fill_ = 0, truck_ = 0, out_of_grid_ = 0, removed_ = 0, initial_total_ = 0;
  double tare_ = 0;
  std::int64_t steps_ = 0;
  std::array<double, 3> force_filt_{};
  std::vector<double> flux_residual_;  // per lip sample, fractional quanta carried over
  // Scratch (preallocated so Step() does not allocate).
  std::vector<double> lip_depth_;
  std::vector<std::array<double, 3>> lip_point_, lip_vel_;
  std::vector<int> fp_idx_;
  std::vector<double> fp_zlo_;
  std::vector<int> fp_face_;
  std::vector<std::uint8_t> fp_mask_;
};

}  // namespace autodig::soil

// sim::SoilSim: the simulated machine digging a soil pile. Owns a private copy of the compiled
// scene (the heightfield lives in mjModel), a SimMachine on it and a soil::SoilModel, coupled
// through the machine's physics hook, every physics step:
//   1. the bucket_link pose and velocity from MuJoCo (xpos/xmat and the frame-origin velocity
//      from cvel, i.e. the kinematics of the start of the previous step: MuJoCo's mj_step
//      leaves positions computed before its integration, a lag of one step, <= 0.5 mm at
//      digging speeds);
//   2. soil::SoilModel::Step (cut, fill, spill, dump into the truck, relaxation);
//   3. the cutting resistance (FEE + exterior pushing) at the lip and the weight of the fill at
//      its centroid, as one wrench at bucket_link's centre of mass in d->xfrc_applied (force,
//      (point - xipos) x force). SimMachine maps xfrc_applied to cylinder loads (load slowdown)
//      and MuJoCo applies it to the arm; qfrc_applied is SimMachine's (gravity compensation);
//   4. the changed cells into hfield_data (collision and rays see them at once; renderers call
//      mjr_uploadHField when hfield_version() changed).
// The bucket geoms have no rigid contact with the terrain (the soil model carves it instead).
//
// Frames: MuJoCo's world is the machine root frame (X forward, Y left, Z up), the frame of the
// soil parameters. The soil's truck is the scene's truck: the private model's "scale" body is
// moved to the soil parameters' truck position (a no-op for assets/soil/default.yaml).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "autodig/sim/sim_machine.h"
#include "autodig/soil/soil_model.h"

namespace autodig::sim {

// Cost of the coupling, accumulated since the last ResetTiming().
struct SoilTiming {
  long steps = 0;               // physics steps with a soil update
  long contact_steps = 0;       // of which the bucket touched soil (cut, fill or footprint)
  double total_us = 0;          // soil update + wrench + heightfield mirror [us]
  double contact_total_us = 0;  // the same over contact steps [us]
  double max_us = 0;
};

class SoilSim {
 public:
  // `sim.payload_kg` must be 0 (the soil model's fill is the payload). Throws
  // std::invalid_argument when the scene's heightfield does not match the soil grid (rows,
  // columns, spacing, placement, height scale) or the scene lacks the bucket or truck.
  SoilSim(std::shared_ptr<const SimWorld> world, hydraulics::MachineParams machine,
          soil::SoilParams soil, SimConfig sim = {});
  ~SoilSim();
  SoilSim(const SoilSim&) = delete;
  SoilSim& operator=(const SoilSim&) = delete;

  SimMachine& machine() { return *machine_; }
  soil::SoilModel& soil() { return soil_; }
  const soil::SoilModel& soil() const { return soil_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return machine_->data(); }

  // Pile resets (soil::SoilModel; empty bucket and truck, scale re-tared), mirrored into the
  // whole heightfield. The machine is not moved.
  void ResetLevel(std::uint64_t seed);
  void ResetCentralDepression(std::uint64_t seed);
  void ResetDepression(double x, double y, double radius, double depth, std::uint64_t seed);

  // What the last physics step's soil update did (forces in the machine frame).
  const soil::SoilStepResult& last_step() const { return last_; }
  // bucket_link pose and velocity now, as the hook passes it to the soil model.
  soil::BucketPose BucketPoseNow() const;
  // Heightfield writes so far (renderers upload when it changes).
  std::uint64_t hfield_version() const { return hfield_version_; }
  // Copies the whole soil grid into hfield_data (the hook mirrors only changed cells).
  void MirrorAll();
  // Surface height of the MuJoCo heightfield at cell (ix, iy), machine Z [m].
  double HfieldHeight(int ix, int iy) const;

  const SoilTiming& timing() const { return timing_; }
  void ResetTiming() { timing_ = SoilTiming{}; }
  // Records each step's update cost [us] into `samples` (nullptr: stop). The vector should be
  // reserved by the caller so that the hook does not allocate.
  void RecordTimings(std::vector<float>* samples) { samples_ = samples; }

 private:
  void Hook(const mjModel* m, mjData* d, double dt);
  void CheckScene() const;

  soil::SoilModel soil_;
  ModelPtr model_;
  std::unique_ptr<SimMachine> machine_;
  int bucket_body_ = -1, hfield_ = -1;
  soil::SoilStepResult last_{};
  std::uint64_t hfield_version_ = 0;
  SoilTiming timing_{};
  std::vector<float>* samples_ = nullptr;
};

}  // namespace autodig::sim

// The compiled MuJoCo site: excavator URDF + assets/scene.xml, shared read-only by every
// SimMachine (one mjModel, many mjData). Environments that reshape the soil take a private copy
// of the model (the heightfield lives in mjModel).
#pragma once

#include <array>
#include <memory>
#include <string>

#include "autodig/core/axes.h"
#include "autodig/sim/mujoco_util.h"

namespace autodig::sim {

// Ids into the compiled model, axis order [boom, stick, bucket, swing] where it applies.
struct SceneIndex {
  std::array<int, core::kNumAxes> qpos{};      // qpos address of each joint
  std::array<int, core::kNumAxes> dof{};       // dof address of each joint
  std::array<int, core::kNumAxes> actuator{};  // servo of each joint
  int body_root = -1, body_swing = -1, body_boom = -1, body_arm = -1, body_bucket = -1,
      body_tip = -1, body_truck = -1;
  int site_tip = -1, site_lidar = -1;
  int cam_front = -1, cam_overview = -1;
  int hfield_soil = -1, geom_soil = -1;
  // First and last+1 body id of the machine (the subtree of fk_root).
  int machine_body_begin = -1, machine_body_end = -1;
};

class SimWorld {
 public:
  // Compiles the URDF with MuJoCo, writes it as MJCF beside a copy of the scene in a temporary
  // folder, loads the scene and copies the URDF-compiled body frames back at full precision
  // (mj_saveLastXML prints 6 digits). Throws MujocoError naming the file on failure.
  static std::shared_ptr<const SimWorld> Load(const std::string& scene_path = "",
                                              const std::string& urdf_path = "");
  // The shipped scene, compiled once per process.
  static std::shared_ptr<const SimWorld> Default();

  const mjModel* model() const { return model_.get(); }
  const SceneIndex& index() const { return index_; }
  ModelPtr CopyModel() const { return ModelPtr(mj_copyModel(nullptr, model_.get())); }

 private:
  ModelPtr model_;
  SceneIndex index_;
};

// Looks ids up in any model compiled from the scene (also a private copy).
SceneIndex IndexScene(const mjModel* m);

}  // namespace autodig::sim

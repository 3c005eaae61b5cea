#include "autodig/sim/world.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string_view>

#include "autodig/core/files.h"

namespace autodig::sim {
namespace {

namespace fs = std::filesystem;

int Need(const mjModel* m, mjtObj type, const char* name) {
  int id = mj_name2id(m, type, name);
  if (id < 0)
    throw MujocoError(std::string("scene: missing ") + mju_type2Str(type) + " '" + name + "'");
  return id;
}

// Inserts `text` right after the opening tag of body `name` in MuJoCo's saved MJCF.
void InsertIntoBody(std::string* xml, const std::string& name, const std::string& text) {
  const std::string key = "<body name=\"" + name + "\"";
  std::size_t at = xml->find(key);
  if (at == std::string::npos) throw MujocoError("excavator MJCF has no body '" + name + "'");
  at = xml->find('>', at);
  xml->insert(at + 1, "\n" + text);
}

// Reflected inertia of the cylinders and the swing drive, per dof [kg m^2]: keeps the stiff
// servos well inside the stability limit of the 10-ms step.
constexpr std::array<double, core::kNumAxes> kArmature = {2.0, 0.5, 0.05, 2.0};

}  // namespace

SceneIndex IndexScene(const mjModel* m) {
  SceneIndex ix;
  const char* joints[core::kNumAxes] = {"boom_joint", "arm_joint", "bucket_joint", "swing_joint"};
  const char* acts[core::kNumAxes] = {"boom", "stick", "bucket", "swing"};
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    int j = Need(m, mjOBJ_JOINT, joints[a]);
    ix.qpos[a] = m->jnt_qposadr[j];
    ix.dof[a] = m->jnt_dofadr[j];
    ix.actuator[a] = Need(m, mjOBJ_ACTUATOR, acts[a]);
  }
  ix.body_root = Need(m, mjOBJ_BODY, "fk_root");
  ix.body_swing = Need(m, mjOBJ_BODY, "swing_link");
  ix.body_boom = Need(m, mjOBJ_BODY, "boom_link");
  ix.body_arm = Need(m, mjOBJ_BODY, "arm_link");
  ix.body_bucket = Need(m, mjOBJ_BODY, "bucket_link");
  ix.body_tip = Need(m, mjOBJ_BODY, "bucket_tip");
  ix.body_truck = Need(m, mjOBJ_BODY, "truck");
  ix.site_tip = Need(m, mjOBJ_SITE, "tooth_tip");
  ix.site_lidar = Need(m, mjOBJ_SITE, "lidar");
  ix.cam_front = Need(m, mjOBJ_CAMERA, "front");
  ix.cam_overview = Need(m, mjOBJ_CAMERA, "overview");
  ix.hfield_soil = Need(m, mjOBJ_HFIELD, "soil");
  ix.geom_soil = Need(m, mjOBJ_GEOM, "soil");
  ix.machine_body_begin = ix.body_root;
  ix.machine_body_end = ix.body_root + 1;
  while (ix.machine_body_end < m->nbody) {
    int b = ix.machine_body_end, p = m->body_parentid[b];
    if (p < ix.body_root || p >= ix.machine_body_end) break;
    ++ix.machine_body_end;
  }
  return ix;
}

std::shared_ptr<const SimWorld> SimWorld::Load(const std::string& scene_path_in,
                                               const std::string& urdf_path_in) {
  InstallMujocoHandlers();
  const std::string scene_path =
      scene_path_in.empty() ? core::AssetPath("scene.xml") : scene_path_in;
  const std::string urdf_path =
      urdf_path_in.empty() ? core::AssetPath("excavator.urdf") : urdf_path_in;
  char err[1024] = "";
  ModelPtr robot(mj_loadXML(urdf_path.c_str(), nullptr, err, sizeof err));
  if (!robot) throw MujocoError(urdf_path + ": " + err);

  // Scratch folder: the saved machine MJCF and a copy of the scene that includes it.
  std::string tmpl = (fs::temp_directory_path() / "autodig-scene-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw MujocoError("cannot create a temporary folder for the scene");
  const fs::path dir(tmpl);
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } cleanup{dir};
  const fs::path machine_xml = dir / "excavator.mjcf.xml";
  if (!mj_saveLastXML(machine_xml.c_str(), robot.get(), err, sizeof err))
    throw MujocoError(urdf_path + ": cannot save compiled MJCF: " + err);
  std::string xml = core::ReadFile(machine_xml.string());
  // Mounts that live on moving links: the front RGB camera on the upper structure (it turns
  // with the swing) and the tooth-tip site.
  InsertIntoBody(&xml, "swing_link",
                 "<camera name=\"front\" pos=\"0.05 0.2 0.25\" "
                 "xyaxes=\"-0.0897 -0.9960 0 0.5902 -0.0532 0.8055\" fovy=\"70\"/>");
  InsertIntoBody(&xml, "bucket_tip", "<site name=\"tooth_tip\" size=\"0.01\" rgba=\"1 0 0 1\"/>");
  core::WriteFileAtomic(machine_xml.string(), xml);
  const fs::path scene_copy = dir / "scene.xml";
  core::WriteFileAtomic(scene_copy.string(), core::ReadFile(scene_path));

  ModelPtr model(mj_loadXML(scene_copy.c_str(), nullptr, err, sizeof err));
  if (!model) throw MujocoError(scene_path + ": " + err);

  // Full-precision frames from the URDF compile, matched by body name.
  for (int b = 1; b < robot->nbody; ++b) {
    const char* name = mj_id2name(robot.get(), mjOBJ_BODY, b);
    int t = name ? mj_name2id(model.get(), mjOBJ_BODY, name) : -1;
    if (t < 0)
      throw MujocoError(scene_path + ": machine body '" + (name ? name : "?") + "' missing");
    mju_copy(model->body_pos + 3 * t, robot->body_pos + 3 * b, 3);
    mju_copy(model->body_quat + 4 * t, robot->body_quat + 4 * b, 4);
    mju_copy(model->body_ipos + 3 * t, robot->body_ipos + 3 * b, 3);
    mju_copy(model->body_iquat + 4 * t, robot->body_iquat + 4 * b, 4);
  }
  auto world = std::shared_ptr<SimWorld>(new SimWorld());
  world->index_ = IndexScene(model.get());
  const SceneIndex& ix = world->index_;
  // The machine's shapes are for rendering and LiDAR rays only: the soil model carries the
  // bucket-soil interaction, so no rigid contact fights it (SOIL-MODEL.md, section 3).
  for (int g = 0; g < model->ngeom; ++g) {
    int b = model->geom_bodyid[g];
    if (b >= ix.machine_body_begin && b < ix.machine_body_end) {
      model->geom_contype[g] = 0;
      model->geom_conaffinity[g] = 0;
    }
  }
  for (std::size_t a = 0; a < core::kNumAxes; ++a) model->dof_armature[ix.dof[a]] = kArmature[a];
  {
    DataPtr d(mj_makeData(model.get()));
    mj_setConst(model.get(), d.get());
  }
  world->model_ = std::move(model);
  return world;
}

std::shared_ptr<const SimWorld> SimWorld::Default() {
  static std::once_flag once;
  static std::shared_ptr<const SimWorld> world;
  std::call_once(once, [] { world = Load(); });
  return world;
}

}  // namespace autodig::sim

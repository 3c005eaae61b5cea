#include "autodig/planning/task_file.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <set>

#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::planning {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void Fail(const std::string& file, const std::string& key, const std::string& what) {
  throw core::ConfigError(file + ": key '" + key + "': " + what);
}

// The scalar and fixed-size fields of one task, read with core::YamlReader (ranges, unknown
// keys). waypoints_m (a list of lists) is read separately.
struct TaskFields {
  std::string name;
  std::string mode = "approach";
  std::array<double, 3> initial_tip_m{kNaN, kNaN, kNaN};
  double initial_pitch_deg = kNaN;
  std::array<double, 4> initial_joints_rad{kNaN, kNaN, kNaN, kNaN};
  double target_pitch_deg = kNaN;
  double intermediate_tolerance_m = 0.40;
  double endpoint_tolerance_m = 0.25;

  template <class A>
  void Serialize(A* a) {
    a->Visit("name", &name);
    a->Visit("mode", &mode, std::vector<std::string>{"approach", "transport"});
    a->Visit("initial_tip_m", &initial_tip_m, -10.0, 10.0);
    a->Visit("initial_pitch_deg", &initial_pitch_deg, -180.0, 180.0);
    a->Visit("initial_joints_rad", &initial_joints_rad, -2 * core::kPi, 2 * core::kPi);
    a->Visit("target_pitch_deg", &target_pitch_deg, -180.0, 180.0);
    a->Visit("intermediate_tolerance_m", &intermediate_tolerance_m, 1e-4, 5.0);
    a->Visit("endpoint_tolerance_m", &endpoint_tolerance_m, 1e-4, 5.0);
  }
};

struct TopFields {
  std::string description;
  template <class A>
  void Serialize(A* a) {
    a->Visit("description", &description);
  }
};

double Number(const YAML::Node& n, const std::string& file, const std::string& key) {
  if (!n.IsScalar()) Fail(file, key, "expected a number");
  double x;
  try {
    x = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(file, key, "expected a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(x) || std::abs(x) > 10.0)
    Fail(file, key, "value is outside the allowed range [-10, 10]");
  return x;
}

WaypointTask ParseTask(const YAML::Node& node, const std::string& file, const std::string& key) {
  if (!node.IsMap()) Fail(file, key, "expected a mapping (one task)");
  YAML::Node fields = YAML::Clone(node);
  fields.remove("waypoints_m");
  TaskFields f;
  core::YamlReader r(fields, file, key);
  f.Serialize(&r);
  r.Finish();

  WaypointTask t;
  if (f.name.empty()) Fail(file, key + ".name", "a nonempty name is required");
  t.name = f.name;
  if (std::isnan(f.initial_tip_m[0])) Fail(file, key + ".initial_tip_m", "is required");
  if (std::isnan(f.initial_pitch_deg)) Fail(file, key + ".initial_pitch_deg", "is required");
  t.initial_tip = Eigen::Vector3d(f.initial_tip_m[0], f.initial_tip_m[1], f.initial_tip_m[2]);
  t.initial_pitch = core::DegToRad(f.initial_pitch_deg);
  if (!std::isnan(f.initial_joints_rad[0])) {
    core::JointArray q;
    for (int i = 0; i < 4; ++i) q[i] = f.initial_joints_rad[i];
    t.initial_joints = q;
  }
  WaypointSet& w = t.waypoints;
  w.mode = ParseTaskMode(f.mode);
  const WaypointConfig defaults;
  w.target_pitch =
      core::DegToRad(std::isnan(f.target_pitch_deg)
                         ? (w.mode == TaskMode::kApproach ? defaults.approach_pitch_deg
                                                          : defaults.transport_pitch_deg)
                         : f.target_pitch_deg);
  w.intermediate_tolerance_m = f.intermediate_tolerance_m;
  w.endpoint_tolerance_m = f.endpoint_tolerance_m;

  const std::string wkey = key + ".waypoints_m";
  const YAML::Node wp = node["waypoints_m"];
  if (!wp) Fail(file, wkey, "is required (a list of [x, y, z] points)");
  if (!wp.IsSequence() || wp.size() < 2)
    Fail(file, wkey, "expected a list of at least 2 [x, y, z] points (origin first)");
  for (std::size_t i = 0; i < wp.size(); ++i) {
    const std::string pk = wkey + "[" + std::to_string(i) + "]";
    if (!wp[i].IsSequence() || wp[i].size() != 3) Fail(file, pk, "expected a list of 3 numbers");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = Number(wp[i][k], file, pk + "[" + std::to_string(k) + "]");
    w.points.push_back(p);
  }
  return t;
}

}  // namespace

const WaypointTask* TaskFile::Find(const std::string& name) const {
  for (const auto& t : tasks)
    if (t.name == name) return &t;
  return nullptr;
}

TaskFile ParseTaskFile(const std::string& yaml, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw core::ConfigError(name + ": malformed YAML at line " + std::to_string(e.mark.line + 1) +
                            ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) Fail(name, "<root>", "expected a mapping with 'tasks'");
  YAML::Node top = YAML::Clone(root);
  top.remove("tasks");
  TopFields tf;
  core::YamlReader r(top, name);
  tf.Serialize(&r);
  try {
    r.Finish();
  } catch (const core::ConfigError& e) {
    // Name 'tasks' among the known keys as well.
    throw core::ConfigError(std::string(e.what()) + " (and tasks)");
  }

  TaskFile out;
  out.description = tf.description;
  const YAML::Node tasks = root["tasks"];
  if (!tasks) Fail(name, "tasks", "is required (a list of tasks)");
  if (!tasks.IsSequence() || tasks.size() == 0) Fail(name, "tasks", "expected a nonempty list");
  std::set<std::string> names;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::string key = "tasks[" + std::to_string(i) + "]";
    WaypointTask t = ParseTask(tasks[i], name, key);
    if (!names.insert(t.name).second)
      Fail(name, key + ".name", "duplicate task name '" + t.name + "'");
    out.tasks.push_back(std::move(t));
  }
  return out;
}

TaskFile LoadTaskFile(const std::string& path) {
  std::string text;
  try {
    text = core::ReadFile(path);
  } catch (const std::exception&) {
    throw core::ConfigError(path + ": cannot open file");
  }
  return ParseTaskFile(text, path);
}

namespace {
void EmitVec(YAML::Emitter& out, const double* v, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << v[i];
  out << YAML::EndSeq;
}
}  // namespace

std::string TaskFileToYaml(const TaskFile& file) {
  YAML::Emitter out;
  out.SetDoublePrecision(10);
  out << YAML::BeginMap;
  if (!file.description.empty())
    out << YAML::Key << "description" << YAML::Value << file.description;
  out << YAML::Key << "tasks" << YAML::Value << YAML::BeginSeq;
  for (const WaypointTask& t : file.tasks) {
    const WaypointSet& w = t.waypoints;
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << t.name;
    out << YAML::Key << "mode" << YAML::Value << std::string(TaskModeName(w.mode));
    out << YAML::Key << "initial_tip_m" << YAML::Value;
    EmitVec(out, t.initial_tip.data(), 3);
    out << YAML::Key << "initial_pitch_deg" << YAML::Value << core::RadToDeg(t.initial_pitch);
    if (t.initial_joints) {
      out << YAML::Key << "initial_joints_rad" << YAML::Value;
      EmitVec(out, t.initial_joints->data(), 4);
    }
    out << YAML::Key << "waypoints_m" << YAML::Value << YAML::BeginSeq;
    for (const auto& p : w.points) EmitVec(out, p.data(), 3);
    out << YAML::EndSeq;
    out << YAML::Key << "target_pitch_deg" << YAML::Value << core::RadToDeg(w.target_pitch);
    out << YAML::Key << "intermediate_tolerance_m" << YAML::Value << w.intermediate_tolerance_m;
    out << YAML::Key << "endpoint_tolerance_m" << YAML::Value << w.endpoint_tolerance_m;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void SaveTaskFile(const TaskFile& file, const std::string& path) {
  core::WriteFileAtomic(path, TaskFileToYaml(file));
}

}  // namespace autodig::planning

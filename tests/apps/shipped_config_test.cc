// Every YAML file shipped under assets/ that loads into a config struct either equals the
// struct's defaults field by field, or each field where it differs is listed below with the
// reason. Both sides go through the same writer (core::ConfigToYaml) and are compared as flat
// key/value lists, so the check holds whatever the values are as long as the file and the struct
// agree; a change on one side only (e.g. tracker.yaml's path tube 0.04 -> 0.4) fails with the key
// and both values.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/eval/target_study.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/perception/elevation_map.h"
#include "autodig/perception/target_selector.h"
#include "autodig/planning/config.h"
#include "autodig/soil/params.h"
#include "autodig/training/ppo_config.h"
#include "tracker_setup.h"
#ifdef AUTODIG_HAS_ACT
#include "act_train_file.h"
#endif

namespace autodig::apps {
namespace {

using KeyValues = std::map<std::string, std::string>;

// "a.b[2]" -> scalar text, for every leaf of a YAML tree.
void Flatten(const YAML::Node& n, const std::string& prefix, KeyValues* out) {
  if (n.IsMap()) {
    for (const auto& kv : n)
      Flatten(kv.second, (prefix.empty() ? "" : prefix + ".") + kv.first.as<std::string>(), out);
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i)
      Flatten(n[i], prefix + "[" + std::to_string(i) + "]", out);
  } else {
    (*out)[prefix] = n.IsNull() ? "~" : n.Scalar();
  }
}

KeyValues Flat(const std::string& yaml) {
  KeyValues kv;
  Flatten(YAML::Load(yaml), "", &kv);
  return kv;
}

struct Shipped {
  std::function<std::string()> loaded;    // the file through core::LoadConfig, written back
  std::function<std::string()> defaults;  // T{} written the same way
};

template <class T>
Shipped Entry(const std::string& relative) {
  const std::string path = core::AssetPath(relative);
  return {[path] { return core::ConfigToYaml(core::LoadConfig<T>(path)); },
          [] { return core::ConfigToYaml(T{}); }};
}

// Shipped YAML (relative to assets/) -> the struct it loads into.
std::map<std::string, Shipped> ShippedConfigs() {
  std::map<std::string, Shipped> m;
  m["machines/training.yaml"] = Entry<hydraulics::MachineParams>("machines/training.yaml");
  m["machines/real.yaml"] = Entry<hydraulics::MachineParams>("machines/real.yaml");
  m["perception/elevation_map.yaml"] =
      Entry<perception::ElevationMapConfig>("perception/elevation_map.yaml");
  m["perception/selector.yaml"] = Entry<perception::SelectorConfig>("perception/selector.yaml");
  m["perception/target_study.yaml"] = Entry<eval::StudyOptions>("perception/target_study.yaml");
  m["planning/planner.yaml"] = Entry<planning::PlannerConfig>("planning/planner.yaml");
  m["soil/default.yaml"] = Entry<soil::SoilParams>("soil/default.yaml");
  m["training/tracker.yaml"] = Entry<TrackerTrainConfig>("training/tracker.yaml");
  m["training/tracker_ppo.yaml"] = Entry<training::PpoConfig>("training/tracker_ppo.yaml");
#ifdef AUTODIG_HAS_ACT
  m["training/act.yaml"] = Entry<ActTrainFile>("training/act.yaml");
#endif
  return m;
}

// Shipped YAML that is data, not a config struct with defaults.
const std::map<std::string, std::string> kNotConfigs = {
    {"tasks/p01_p10.yaml", "task file (planning::LoadTaskFile): data, no struct defaults"},
#ifndef AUTODIG_HAS_ACT
    {"training/act.yaml", "ACT config; this build has no libtorch (AUTODIG_ACT off)"},
#endif
};

// file -> key -> why the shipped file differs from the struct's default there. Every difference
// must be listed, and every listed key must differ (no stale entries).
std::map<std::string, std::map<std::string, std::string>> DocumentedDifferences() {
  std::map<std::string, std::map<std::string, std::string>> d;
  // The emulator's "real" machine: the training machine (the struct defaults) with its
  // identified per-direction hydraulics; 4 axes x 2 directions x these 4 fields, nothing else.
  // The swing's speed_limit is the firmware's reference cap, the same on both; its plant speed
  // is full_valve_speed.
  for (const char* axis : {"boom", "stick", "bucket", "swing"})
    for (const char* dir : {"positive", "negative"})
      for (const char* field : {"dead_zone", "lag_s", "speed_limit", "stall_load"}) {
        const bool swing = std::string(axis) == "swing";
        if (swing && std::string(field) == "speed_limit") field = "full_valve_speed";
        d["machines/real.yaml"][std::string("hydraulics.") + axis + "." + dir + "." + field] =
            "the real unit's hydraulics differ from the training machine's (real.yaml header)";
      }
#ifdef AUTODIG_HAS_ACT  // without libtorch act.yaml is listed as not checked
  auto& act = d["training/act.yaml"];
  act["train.total_steps"] =
      "paper: 400k steps (GPU hours); the file: what fits ~10 min on 2 cores";
  act["train.checkpoint_every"] = "scaled with the file's shorter run";
  act["train.log_every"] = "scaled with the file's shorter run";
  act["train.augment"] = "shipped training augments images; the trainer's default is off";
#endif
  d["training/tracker.yaml"]["ppo.num_envs"] =
      "80 envs x horizon 128 = the paper's 10240-sample buffer; PpoConfig's generic default is 16";
  return d;
}
const std::map<std::string, std::map<std::string, std::string>> kDocumentedDifferences =
    DocumentedDifferences();

TEST(ShippedConfig, EveryYamlUnderAssetsIsCovered) {
  const auto configs = ShippedConfigs();
  const std::filesystem::path root = core::AssetsDir();
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (ext != ".yaml" && ext != ".yml") continue;
    const std::string rel = std::filesystem::relative(e.path(), root).generic_string();
    ++n;
    EXPECT_TRUE(configs.count(rel) || kNotConfigs.count(rel))
        << "assets/" << rel << " is neither checked against its config struct nor listed as data";
  }
  EXPECT_GE(n, 10);
  for (const auto& [rel, why] : kNotConfigs)
    EXPECT_TRUE(std::filesystem::exists(root / rel)) << rel << " is listed but not shipped";
  for (const auto& [rel, diffs] : kDocumentedDifferences)
    EXPECT_TRUE(configs.count(rel)) << rel << " has documented differences but is not checked";
}

TEST(ShippedConfig, EachFileEqualsItsStructDefaultsOrDocumentsWhy) {
  for (const auto& [rel, entry] : ShippedConfigs()) {
    SCOPED_TRACE("assets/" + rel);
    KeyValues file, defaults;
    ASSERT_NO_THROW(file = Flat(entry.loaded()));
    defaults = Flat(entry.defaults());
    // Same struct on both sides: the same keys (lists could differ in length).
    std::set<std::string> keys;
    for (const auto& [k, v] : file) keys.insert(k);
    for (const auto& [k, v] : defaults) keys.insert(k);
    const auto doc_it = kDocumentedDifferences.find(rel);
    const std::map<std::string, std::string> none;
    const auto& documented = doc_it == kDocumentedDifferences.end() ? none : doc_it->second;
    for (const std::string& k : keys) {
      const auto f = file.find(k), d = defaults.find(k);
      const std::string fv = f == file.end() ? "<absent>" : f->second;
      const std::string dv = d == defaults.end() ? "<absent>" : d->second;
      if (fv == dv) {
        EXPECT_FALSE(documented.count(k))
            << k << " is listed as a difference but file and struct agree (" << fv
            << "): drop it from kDocumentedDifferences";
      } else {
        EXPECT_TRUE(documented.count(k))
            << k << ": file " << fv << ", struct default " << dv
            << ". Make them equal, or list the key in kDocumentedDifferences with the reason";
      }
    }
    for (const auto& [k, why] : documented)
      EXPECT_TRUE(keys.count(k)) << k << " is listed as a difference but is no key of the struct";
  }
}

}  // namespace
}  // namespace autodig::apps

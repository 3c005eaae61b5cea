// assets/tasks/*.yaml: planning::ParseTaskFile (LoadTaskFile on the file's text). Documented
// error: core::ConfigError naming the file. Invariant: a task file that parses is written by
// TaskFileToYaml into one that parses to the same tasks (names, modes, point counts).
#include "autodig/core/config.h"
#include "autodig/planning/task_file.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using autodig::planning::ParseTaskFile;
  const std::string text(autodig::fuzz::AsText(data, size));
  autodig::planning::TaskFile f;
  try {
    f = ParseTaskFile(text, autodig::fuzz::kInputName);
  } catch (const autodig::core::ConfigError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
    return 0;
  }
  const std::string yaml = autodig::planning::TaskFileToYaml(f);
  autodig::planning::TaskFile back;
  try {
    back = ParseTaskFile(yaml, "written");
  } catch (const autodig::core::ConfigError& e) {
    FUZZ_CHECK(false,
               std::string("the written task file does not parse: ") + e.what() + "\n" + yaml);
  }
  FUZZ_CHECK(back.description == f.description && back.tasks.size() == f.tasks.size(), yaml);
  for (std::size_t i = 0; i < f.tasks.size(); ++i) {
    const auto &a = f.tasks[i], &b = back.tasks[i];
    FUZZ_CHECK(a.name == b.name && a.waypoints.mode == b.waypoints.mode &&
                   a.waypoints.points.size() == b.waypoints.points.size() &&
                   a.initial_joints.has_value() == b.initial_joints.has_value(),
               "task " + std::to_string(i) + " changed in the round trip\n" + yaml);
  }
  return 0;
}

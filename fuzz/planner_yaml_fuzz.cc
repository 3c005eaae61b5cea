// assets/planning/planner.yaml: planning::LoadPlannerConfigFromString (LoadPlannerConfig on the
// file's text). Documented error: core::ConfigError naming the file.
#include "autodig/core/config.h"
#include "autodig/planning/config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(autodig::fuzz::AsText(data, size));
  try {
    const auto c = autodig::planning::LoadPlannerConfigFromString(text, autodig::fuzz::kInputName);
    (void)autodig::core::ConfigToYaml(c);
  } catch (const autodig::core::ConfigError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
  }
  return 0;
}

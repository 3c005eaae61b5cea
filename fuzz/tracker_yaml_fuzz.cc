// assets/training/tracker.yaml: apps::TrackerTrainConfig (PPO + tracker environment) through
// core::LoadConfigFromString, the parser of LoadTrackerTrainConfig's core::LoadConfig.
// Documented error: core::ConfigError naming the file.
#include "autodig/core/config.h"
#include "fuzz_util.h"
#include "tracker_setup.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(autodig::fuzz::AsText(data, size));
  try {
    const auto c = autodig::core::LoadConfigFromString<autodig::apps::TrackerTrainConfig>(
        text, autodig::fuzz::kInputName);
    (void)autodig::core::ConfigToYaml(c);
  } catch (const autodig::core::ConfigError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
  }
  return 0;
}

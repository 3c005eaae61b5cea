// assets/training/act.yaml: apps::ActTrainFile (ACT model + trainer) through
// core::LoadConfigFromString, the parser of `autodig train act`'s core::LoadConfig.
// Documented error: core::ConfigError naming the file.
#include "act_train_file.h"
#include "autodig/core/config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(autodig::fuzz::AsText(data, size));
  try {
    const auto c = autodig::core::LoadConfigFromString<autodig::apps::ActTrainFile>(
        text, autodig::fuzz::kInputName);
    (void)autodig::core::ConfigToYaml(c);
  } catch (const autodig::core::ConfigError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
  }
  return 0;
}

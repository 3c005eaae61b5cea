// assets/machines/*.yaml: hydraulics::LoadMachineParamsFromString (what LoadMachineParams runs on
// the file's text: core::LoadConfig's parser and the cross-field checks). Documented error:
// core::ConfigError naming the file. The effective config is written back (the run's copy).
#include "autodig/core/config.h"
#include "autodig/hydraulics/machine_params.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(autodig::fuzz::AsText(data, size));
  try {
    const auto p =
        autodig::hydraulics::LoadMachineParamsFromString(text, autodig::fuzz::kInputName);
    (void)autodig::hydraulics::MachineParamsToYaml(p);
  } catch (const autodig::core::ConfigError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
  }
  return 0;
}

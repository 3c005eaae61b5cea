// assets/soil/*.yaml: soil::LoadSoilParamsFromString (LoadSoilParams on the file's text: the
// config parser and ValidateSoilParams). Documented error: core::ConfigError naming the file.
#include "autodig/core/config.h"
#include "autodig/soil/params.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(autodig::fuzz::AsText(data, size));
  try {
    const auto p = autodig::soil::LoadSoilParamsFromString(text, autodig::fuzz::kInputName);
    (void)autodig::core::ConfigToYaml(p);
  } catch (const autodig::core::ConfigError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
  }
  return 0;
}

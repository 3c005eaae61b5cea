// The machine's own logs (hydraulics/machine_log.h: the real sweeps, STM32 telemetry):
// hydraulics::ParseMachineLog (ReadMachineLog on the file's text), DetectMachineLogFormat, and
// MachineLogSamples (what `autodig identify` makes of them). Documented error:
// std::runtime_error "<file>:<line>: ...".
#include <stdexcept>

#include "autodig/hydraulics/identify.h"
#include "autodig/hydraulics/machine_log.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace autodig::hydraulics;
  const std::string text(autodig::fuzz::AsText(data, size));
  const std::string format = DetectMachineLogFormat(text);
  try {
    const MachineLog log = ParseMachineLog(text, autodig::fuzz::kInputName);
    FUZZ_CHECK(log.format == format, "the detected format differs from the parsed one");
    (void)MachineLogSamples({log});
  } catch (const std::runtime_error& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
  }
  return 0;
}

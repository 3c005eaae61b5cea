// Identification logs (hydraulics/identify.h): hydraulics::ParseIdentificationLog
// (ReadIdentificationLog on the file's text) and FormatIdentificationLog. Documented error:
// std::runtime_error "<file>:<line>: ...". Invariant: a log that parses is written into one that
// parses to the same samples (axes exactly, numbers to the printed precision).
#include <cmath>
#include <stdexcept>

#include "autodig/hydraulics/identify.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace autodig::hydraulics;
  const std::string text(autodig::fuzz::AsText(data, size));
  std::vector<LogSample> samples;
  try {
    samples = ParseIdentificationLog(text, autodig::fuzz::kInputName);
  } catch (const std::runtime_error& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
    return 0;
  }
  const std::string written = FormatIdentificationLog(samples);
  std::vector<LogSample> back;
  try {
    back = ParseIdentificationLog(written, "written");
  } catch (const std::runtime_error& e) {
    FUZZ_CHECK(false, std::string("the written log does not parse: ") + e.what());
  }
  FUZZ_CHECK(back.size() == samples.size(), "sample count changed in a round trip");
  auto close = [](double a, double b, double abs) {
    return std::fabs(a - b) <= abs + 1e-5 * std::fabs(a);
  };
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const LogSample &a = samples[i], &b = back[i];
    FUZZ_CHECK(a.axis == b.axis && close(a.time_s, b.time_s, 5e-5) &&
                   close(a.action, b.action, 0.0) && close(a.position, b.position, 0.0),
               "sample " + std::to_string(i) + " changed in a round trip");
  }
  return 0;
}

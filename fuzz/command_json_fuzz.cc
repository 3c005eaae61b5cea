// The command JSON line (Jetson -> STM32), both directions, and the STM32 side that reads it:
// deploy::ParseCommand (strict, the tools and tests), deploy::EncodeCommand (every command sent),
// deploy::ParseCommandLikeFirmware and Stm32Firmware::Receive (the emulator's receiver).
//
// Invariants: a command that parses encodes, and parsing that line gives exactly WireRound of
// its values (link_protocol.h); the same for a command made from raw bytes (finite values); the
// firmware's parser accepts every encoded command whose values fit a float; a telemetry row the
// firmware makes after any byte stream encodes into a row that parses.
#include <cmath>
#include <cstring>
#include <limits>

#include "autodig/deploy/link_protocol.h"
#include "autodig/deploy/stm32_firmware.h"
#include "fuzz_util.h"

namespace {

using autodig::deploy::EncodeCommand;
using autodig::deploy::ParseCommand;
using autodig::deploy::WireCommand;
using autodig::deploy::WireRound;

// Encode -> parse gives WireRound of every value, and the same seq, stamp and schema.
void CheckRoundTrip(const WireCommand& c) {
  const std::string line = EncodeCommand(c);
  std::string error;
  const auto back = ParseCommand(line, &error);
  FUZZ_CHECK(back.has_value(), "encoded command does not parse: " + error + "\n  " + line);
  FUZZ_CHECK(
      back->mode == c.mode && back->seq == c.seq && back->source_stamp_ms == c.source_stamp_ms,
      line);
  for (std::size_t a = 0; a < 4; ++a)
    FUZZ_CHECK(back->value[a] == WireRound(c.value[a]), "axis " + std::to_string(a) + ": " + line);
  if (c.mode == autodig::core::CommandMode::kNormalized)
    for (std::size_t k = 0; k < 2; ++k)
      FUZZ_CHECK(back->aux[k] == WireRound(c.aux[k]), "aux " + std::to_string(k) + ": " + line);
  FUZZ_CHECK(EncodeCommand(*back) == line, "encoding is not canonical: " + line);

  // The firmware reads what we send (strtof: only values within float range).
  bool fits = true;
  for (double v : back->value) fits = fits && std::fabs(v) <= std::numeric_limits<float>::max();
  for (double v : back->aux) fits = fits && std::fabs(v) <= std::numeric_limits<float>::max();
  if (fits) {
    const auto fw = autodig::deploy::ParseCommandLikeFirmware(line);
    FUZZ_CHECK(fw.has_value(), "the firmware's parser refuses an encoded command: " + line);
    FUZZ_CHECK(fw->seq == c.seq && fw->source_stamp_ms == c.source_stamp_ms && fw->mode == c.mode,
               line);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = autodig::fuzz::AsText(data, size);

  // The line as the strict decoder and the firmware read it.
  std::string error;
  if (const auto cmd = ParseCommand(text, &error)) CheckRoundTrip(*cmd);
  (void)autodig::deploy::ParseCommandLikeFirmware(text);

  // The bytes as a stream on the emulator's UART, then one control step and its telemetry.
  {
    autodig::deploy::Stm32Firmware fw;
    const std::size_t half = size / 2;
    fw.Receive(text.substr(0, half), 10);
    fw.Receive(text.substr(half), 20);
    autodig::deploy::FirmwareSensors s;
    fw.Control(50, s);
    const std::string row = autodig::deploy::EncodeTelemetry(fw.Telemetry(50, s));
    FUZZ_CHECK(autodig::deploy::ParseTelemetry(row, &error).has_value(),
               "the firmware's row does not parse: " + error);
  }

  // The bytes as a command: mode, 6 doubles, seq, stamp.
  constexpr std::size_t kRaw = 1 + 6 * sizeof(double) + 2 * sizeof(std::uint32_t);
  if (size >= kRaw) {
    WireCommand c;
    c.mode = (data[0] & 1) ? autodig::core::CommandMode::kNormalized
                           : autodig::core::CommandMode::kVelocity;
    double v[6];
    std::memcpy(v, data + 1, sizeof v);
    for (double& x : v)
      if (!std::isfinite(x)) x = 0.0;  // EncodeCommand refuses non-finite values (documented)
    for (std::size_t a = 0; a < 4; ++a) c.value[a] = v[a];
    if (c.mode == autodig::core::CommandMode::kNormalized) c.aux = {v[4], v[5]};
    std::memcpy(&c.seq, data + 1 + sizeof v, 4);
    std::memcpy(&c.source_stamp_ms, data + 5 + sizeof v, 4);
    CheckRoundTrip(c);
  }
  return 0;
}

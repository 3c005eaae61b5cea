// autodig identify: fits dead zones and speed limits per axis and direction from
// displacement-time records; --generate writes such a record from a known machine.
#include <cstdio>

#include "autodig/core/files.h"
#include "autodig/hydraulics/identify.h"
#include "autodig/hydraulics/machine_params.h"
#include "cli.h"

namespace autodig::apps {
namespace {

int Identify(const std::vector<std::string>& argv) {
  Args args("identify",
            "Fits each axis's dead zone and speed limit, per direction, from a displacement-time\n"
            "log (commanded manual action, cylinder position, time) with NLopt, and writes a\n"
            "machine YAML (the rest copied from --base). With --generate, records such a log from\n"
            "the machine in --machine instead (an action staircase with encoder noise).");
  args.Opt("log", "", "identification log CSV to fit")
      .Opt("out", "machine.yaml", "fitted machine YAML")
      .Opt("base", core::AssetPath("machines/training.yaml"), "machine the log was recorded on")
      .Opt("generate", "", "write a log to this CSV instead of fitting")
      .Opt("machine", core::AssetPath("machines/real.yaml"), "machine that generates the log")
      .Opt("seed", "1", "noise seed for --generate");
  if (!args.Parse(argv)) return 0;
  if (!args.Get("generate").empty()) {
    const auto machine = hydraulics::LoadMachineParams(args.Get("machine"));
    std::mt19937_64 rng(std::uint64_t(args.GetInt("seed")));
    const auto samples = hydraulics::GenerateIdentificationLog(machine, {}, &rng);
    hydraulics::WriteIdentificationLog(args.Get("generate"), samples);
    std::printf("wrote %zu samples from %s to %s\n", samples.size(), args.Get("machine").c_str(),
                args.Get("generate").c_str());
    return 0;
  }
  if (args.Get("log").empty())
    throw std::invalid_argument("--log FILE.csv (or --generate) is required");
  const auto base = hydraulics::LoadMachineParams(args.Get("base"));
  const auto samples = hydraulics::ReadIdentificationLog(args.Get("log"));
  const auto result = hydraulics::Identify(samples, base);
  std::printf("%s", hydraulics::FormatIdentifyResult(result).c_str());
  hydraulics::SaveMachineParams(hydraulics::ApplyIdentification(base, result), args.Get("out"));
  std::printf("wrote %s\n", args.Get("out").c_str());
  return 0;
}

Register reg_identify("identify", "fit dead zones and speed limits from displacement-time logs",
                      Identify);

}  // namespace
}  // namespace autodig::apps

// autodig identify: fits dead zones and speed limits per axis and direction from
// displacement-time records; --generate writes such a record from a known machine.
#include <cstdio>
#include <filesystem>

#include "autodig/core/files.h"
#include "autodig/hydraulics/identify.h"
#include "autodig/hydraulics/machine_log.h"
#include "autodig/hydraulics/machine_params.h"
#include "cli.h"

namespace autodig::apps {
namespace {

// --log: an identification log (time_s,axis,action,position), one of the machine's own logs
// (a 19-column sweep or STM32 telemetry), or a folder of machine logs (every *.csv).
std::vector<hydraulics::LogSample> ReadSamples(const std::string& path) {
  std::vector<hydraulics::MachineLog> logs;
  if (std::filesystem::is_directory(path)) {
    logs = hydraulics::ReadMachineLogDir(path);
  } else {
    const std::string text = core::ReadFile(path);
    if (hydraulics::DetectMachineLogFormat(text).empty())
      return hydraulics::ParseIdentificationLog(text, path);
    logs.push_back(hydraulics::ParseMachineLog(text, path));
  }
  for (const auto& log : logs) {
    std::string axes;
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      bool moves = false;
      for (const auto& r : log.rows) moves = moves || r.action[a] != 0.0;
      if (!moves) continue;
      if (!axes.empty()) axes += ',';
      axes += core::kAxisNames[a];
    }
    std::printf("%s: %s, %zu rows, moving: %s\n", log.path.c_str(), log.format.c_str(),
                log.rows.size(), axes.empty() ? "none" : axes.c_str());
  }
  return hydraulics::MachineLogSamples(logs);
}

int Identify(const std::vector<std::string>& argv) {
  Args args("identify",
            "Fits each axis's dead zone and speed limit, per direction, from a displacement-time\n"
            "log (commanded manual action, cylinder position, time) with NLopt, and writes a\n"
            "machine YAML (the rest copied from --base). --log takes an identification log\n"
            "(time_s,axis,action,position), one of the machine's own logs (a 19-column sweep of\n"
            "data/real-machine or STM32 telemetry), or a folder of them. Directions +/- are\n"
            "command directions (the bucket's + shortens its cylinder). A direction with no hold\n"
            "near its dead zone keeps --base's dead zone (reported n/i). With --generate, records\n"
            "such a log from the machine in --machine instead (an action staircase with noise).");
  args.Opt("log", "", "identification log CSV, machine log CSV, or a folder of machine logs")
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
  const auto samples = ReadSamples(args.Get("log"));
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

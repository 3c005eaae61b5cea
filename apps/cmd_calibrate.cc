// autodig calibrate: fits the cylinder-to-joint maps (boom and bucket potentiometers against
// their encoders; the stick's law of cosines checked) from the machine's own sweep logs and
// writes the linkage section of a machine YAML with the residuals.
#include <cstdio>
#include <filesystem>

#include "autodig/core/files.h"
#include "autodig/hydraulics/calibration.h"
#include "autodig/hydraulics/machine_params.h"
#include "cli.h"
#include "json.h"

namespace autodig::apps {
namespace {

void AxisJson(Json* j, const char* name, const hydraulics::AxisCalibration& c) {
  j->BeginObject(name)
      .Bool("fitted", c.fitted)
      .Int("degree", c.degree)
      .Str("degree_why", c.degree_why)
      .Vec("coeffs_rad", {c.coeffs[0], c.coeffs[1], c.coeffs[2]})
      .Int("rows", c.rows)
      .Int("used", c.used)
      .Int("rejected", c.rejected())
      .Int("rejected_sensor", c.rejected_sensor)
      .Int("rejected_clamped", c.rejected_clamped)
      .Int("rejected_repeat", c.rejected_repeat)
      .Int("rejected_glitch", c.rejected_glitch)
      .Num("rms_deg", c.rms_deg)
      .Num("max_abs_deg", c.max_abs_deg)
      .Num("encoder_min_m", c.encoder_min_m)
      .Num("encoder_max_m", c.encoder_max_m);
  j->BeginArray("logs");
  for (const auto& l : c.logs) j->Str("", l);
  j->EndArray().End();
}

int Calibrate(const std::vector<std::string>& argv) {
  Args args("calibrate",
            "Fits the machine's cylinder-to-joint maps from its own single-axis sweep logs: boom\n"
            "and bucket potentiometer angle against encoder length (degree 1 or 2, least squares\n"
            "after dropping rows with sensors down, potentiometers at their clamps, repeated\n"
            "samples and glitches), the stick's law of cosines checked against its reported\n"
            "angle. --sweeps takes a folder of logs (the 19-column sweeps of data/real-machine or\n"
            "the STM32's 55-column telemetry) or one file. Writes --base with the fitted linkage\n"
            "section to --out.");
  args.Opt("sweeps", "", "folder of sweep logs (*.csv) or one log")
      .Opt("base", core::AssetPath("machines/training.yaml"), "machine YAML to start from")
      .Opt("out", "", "write the machine YAML with the fitted linkage here")
      .Opt("json", "", "write the fit (rms, samples used and rejected per axis) as JSON")
      .Bool("linear", "fit straight lines only (no quadratic)");
  if (!args.Parse(argv)) return 0;
  const std::string src = args.Get("sweeps");
  if (src.empty()) throw std::invalid_argument("--sweeps DIR (or FILE.csv) is required");
  std::vector<hydraulics::MachineLog> logs;
  if (std::filesystem::is_directory(src))
    logs = hydraulics::ReadMachineLogDir(src);
  else
    logs.push_back(hydraulics::ReadMachineLog(src));
  hydraulics::MachineParams base = hydraulics::LoadMachineParams(args.Get("base"));
  hydraulics::CalibrationOptions opt;
  if (args.GetBool("linear")) opt.max_degree = 1;
  const hydraulics::CalibrationResult r = hydraulics::CalibrateLinkage(logs, base.linkage, opt);
  std::printf("calibrate: %zu logs from %s\n%s", logs.size(), src.c_str(),
              hydraulics::FormatCalibration(r).c_str());
  if (!args.Get("out").empty()) {
    base.linkage = r.linkage;
    hydraulics::SaveMachineParams(base, args.Get("out"));
    std::printf("wrote %s\n", args.Get("out").c_str());
  }
  if (!args.Get("json").empty()) {
    Json j;
    j.Begin().Str("sweeps", src);
    j.Num("boom_rms_deg", r.axis[0].rms_deg)
        .Num("stick_rms_deg", r.axis[1].rms_deg)
        .Num("bucket_rms_deg", r.axis[2].rms_deg);
    AxisJson(&j, "boom", r.axis[0]);
    AxisJson(&j, "stick", r.axis[1]);
    AxisJson(&j, "bucket", r.axis[2]);
    j.End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return 0;
}

Register reg_calibrate("calibrate", "fit the cylinder-to-joint maps from the machine's sweep logs",
                       Calibrate);

}  // namespace
}  // namespace autodig::apps

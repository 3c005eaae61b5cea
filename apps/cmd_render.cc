// autodig render: a simulated dig (the soil pile changes under the bucket) recorded from the
// front or overview camera as an MP4 (OpenCV VideoWriter, mp4v) or a folder of PNG frames.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/sim/camera.h"
#include "autodig/sim/soil_world.h"
#include "autodig/soil/params.h"
#include "cli.h"

namespace autodig::apps {
namespace {

struct Row {
  double t = 0;
  core::CommandMode mode = core::CommandMode::kNormalized;
  core::AxisArray value{};
};

// The schedule format of `autodig sim`: header time_s,mode,boom,stick,bucket,swing; mode manual
// (normalized) or velocity (m/s, rad/s); a row holds until the next.
std::vector<Row> ReadRows(const std::string& path) {
  std::istringstream in(core::ReadFile(path));
  std::vector<Row> rows;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#' || line.rfind("time_s", 0) == 0) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) f.push_back(tok);
    if (f.size() != 6 || (f[1] != "manual" && f[1] != "velocity"))
      throw std::runtime_error(path + ":" + std::to_string(n) +
                               ": expected time_s,manual|velocity,boom,stick,bucket,swing");
    Row r;
    r.t = std::stod(f[0]);
    r.mode = f[1] == "manual" ? core::CommandMode::kNormalized : core::CommandMode::kVelocity;
    for (int a = 0; a < 4; ++a) r.value[a] = std::stod(f[2 + a]);
    rows.push_back(r);
  }
  if (rows.empty()) throw std::runtime_error(path + ": no schedule rows");
  return rows;
}

// A scripted dig from the default pose (normalized joystick actions; positive boom and stick
// lengthen their cylinders: boom down, stick out; positive bucket shortens its cylinder: curl):
// lower into the pile, drag the stick in while curling, lift, swing toward the truck.
std::vector<Row> DefaultDig() {
  using M = core::CommandMode;
  return {{0.0, M::kNormalized, {0, 0, 0, 0}},       {0.5, M::kNormalized, {0, 0.8, -0.6, 0}},
          {3.5, M::kNormalized, {0.8, 0, 0, 0}},     {7.0, M::kNormalized, {0.5, -0.8, 0.5, 0}},
          {11.0, M::kNormalized, {0, -0.5, 0.9, 0}}, {13.5, M::kNormalized, {-0.9, 0, 0, 0}},
          {17.0, M::kNormalized, {0, 0, 0, -0.6}},   {19.5, M::kNormalized, {0, 0, 0, 0}}};
}

int Render(const std::vector<std::string>& argv) {
  Args args("render",
            "Records a simulated run with the soil pile as video (FILE.mp4) or PNG frames (DIR)\n"
            "from the front or overview camera. Without --commands a scripted dig is played.");
  args.Opt("out", "", "FILE.mp4 or a folder for PNG frames (required)")
      .Opt("camera", "overview", "front | overview")
      .Opt("seconds", "", "duration [s] (default: the schedule's last row + 1 s)")
      .Opt("commands", "", "command schedule CSV (as for `autodig sim`)")
      .Opt("fps", "10", "frames per second of the output (at most the 20-Hz control rate)")
      .Opt("size", "640 480", "image width and height [px] (at most 640 x 480)", 2)
      .Opt("shadows", "1", "1: render shadows (slower), 0: none")
      .Opt("machine", core::AssetPath("machines/training.yaml"), "machine parameters")
      .Opt("soil", core::AssetPath("soil/default.yaml"), "soil parameters")
      .Opt("reset", "level", "soil reset: level | depression")
      .Opt("seed", "1", "soil reset seed");
  if (!args.Parse(argv)) return 0;
  const std::string out = args.Get("out");
  if (out.empty()) throw std::invalid_argument("--out FILE.mp4|DIR is required");
  const auto rows = args.Get("commands").empty() ? DefaultDig() : ReadRows(args.Get("commands"));
  const double seconds = args.Has("seconds") ? args.GetDouble("seconds") : rows.back().t + 1.0;

  sim::InstallMujocoHandlers();
  sim::SoilSim sim(sim::SimWorld::Default(), hydraulics::LoadMachineParams(args.Get("machine")),
                   soil::LoadSoilParams(args.Get("soil")));
  if (args.Get("reset") == "depression")
    sim.ResetCentralDepression(std::uint64_t(args.GetInt("seed")));
  else
    sim.ResetLevel(std::uint64_t(args.GetInt("seed")));
  sim::SimMachine& m = sim.machine();
  m.Reset({0.135, 0.14, 0.11}, 0.0);
  const sim::SceneIndex& ix = m.index();
  const int cam = args.Get("camera") == "front" ? ix.cam_front : ix.cam_overview;
  if (args.Get("camera") != "front" && args.Get("camera") != "overview")
    throw std::invalid_argument("--camera must be front or overview");
  sim::CameraConfig cc;
  const auto size = args.GetAll("size");
  cc.width = std::stoi(size[0]);
  cc.height = std::stoi(size[1]);
  cc.shadows = args.GetInt("shadows") != 0;
  sim::CameraRenderer renderer(sim.model(), cc);
  std::uint64_t uploaded = sim.hfield_version();

  const double fps = std::min(args.GetDouble("fps"), 1.0 / m.control_period_s());
  sim::FrameWriter writer(out, fps, cc.width, cc.height);
  const int cycles = int(std::ceil(seconds / m.control_period_s()));
  const int every = std::max(1, int(std::lround(1.0 / (fps * m.control_period_s()))));
  core::CommandMode active = rows[0].mode;
  m.Activate(active);
  std::size_t next = 0;
  sim::RgbImage img;
  Progress progress("render", cycles);
  const double soil0 = sim.soil().TruckMass();
  for (int c = 0; c < cycles; ++c) {
    const double t = c * m.control_period_s();
    while (next + 1 < rows.size() && rows[next + 1].t <= t) ++next;
    const Row& r = rows[next];
    if (r.t <= t) {
      if (r.mode != active) {
        m.Write(core::Command::Zero(active));
        m.Cycle();
        active = r.mode;
        m.Activate(active);
      }
      m.Write(core::Command{r.mode, r.value, 0});
    }
    m.Cycle();
    if (c % every != 0) continue;
    if (sim.hfield_version() != uploaded) {
      renderer.UploadHField(ix.hfield_soil);
      uploaded = sim.hfield_version();
    }
    renderer.Render(m.data(), cam, &img);
    writer.Write(img);
    progress.Update(c + 1);
  }
  progress.Finish();
  writer.Close();
  const int frames = writer.frames();
  std::printf(
      "%d frames (%.1f fps, %dx%d, %s camera) over %.1f s -> %s; bucket fill %.2f kg, "
      "truck %.2f kg\n",
      frames, fps, cc.width, cc.height, args.Get("camera").c_str(), cycles * m.control_period_s(),
      out.c_str(), sim.soil().FillMass(), sim.soil().TruckMass() - soil0);
  return 0;
}

Register reg_render("render", "record a simulated dig as MP4 video or PNG frames (OSMesa)", Render);

}  // namespace
}  // namespace autodig::apps

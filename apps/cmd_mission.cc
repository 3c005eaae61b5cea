// autodig mission run: the continuous excavation cycle of the paper in simulation. The mission
// scheduler (mission::Scheduler) drives the simulated machine digging the soil pile through the
// shared MotionInterface; the terrain comes from the simulated LiDAR (scans -> body filter ->
// elevation maps), the payload from the truck's scale (apps/sim_site.h). Prints each stage, then
// a per-scoop table and the run totals (the paper's five-scoop runs: payload, duration).
#include <algorithm>
#include <cstdio>

#include "autodig/core/files.h"
#include "autodig/sim/camera.h"
#include "autodig/soil/heightmap_image.h"
#include "cli.h"
#include "json.h"
#include "sim_site.h"

namespace autodig::apps {
namespace {

void WriteMissionJson(const std::string& path, const mission::MissionReport& rep,
                      const std::string& dig, const std::string& selector, bool rl,
                      double mass_balance_error) {
  const int done =
      int(std::count_if(rep.scoops.begin(), rep.scoops.end(), [](const auto& r) { return r.ok; }));
  Json j;
  j.Begin()
      .Bool("ok", rep.ok)
      .Str("error", rep.error)
      .Int("scoops_completed", done)
      .Num("total_kg", rep.total_kg)
      .Num("duration_s", rep.duration_s)
      .Num("mass_balance_error", mass_balance_error)
      .Str("dig", dig)
      .Str("selector", selector)
      .Bool("rl_tracker", rl);
  j.BeginArray("scoop");
  for (const auto& r : rep.scoops) {
    j.BeginObject()
        .Int("index", r.index)
        .Bool("ok", r.ok)
        .Str("error", r.error)
        .Vec("target", {r.target.x(), r.target.y(), r.target.z()})
        .Vec("pre_dig", {r.pre_dig.x(), r.pre_dig.y(), r.pre_dig.z()})
        .Vec("dig_xy", {r.dig_xy.x(), r.dig_xy.y()})
        .Num("dig_surface_z", r.dig_surface_z)
        .Int("maps", r.maps)
        .Num("selection_s", r.selection_s)
        .Num("approach_s", r.approach_s)
        .Num("dig_s", r.dig_s)
        .Num("transport_s", r.transport_s)
        .Num("dump_s", r.dump_s)
        .Num("duration_s", r.duration_s)
        .Num("approach_final_m", r.approach_final_m)
        .Num("transport_final_m", r.transport_final_m)
        .Bool("approach_timed_out", r.approach_timed_out)
        .Bool("transport_timed_out", r.transport_timed_out)
        .Num("fill_after_dig_kg", r.fill_after_dig_kg)
        .Num("fill_before_dump_kg", r.fill_before_dump_kg)
        .Num("scale_before_dump_kg", r.scale_before_dump_kg)
        .Num("transport_loss_kg", r.TransportLossKg())
        .Num("payload_kg", r.payload_kg);
    j.BeginArray("handoffs");
    for (const auto& h : r.handoffs)
      j.BeginObject()
          .Str("from", h.from)
          .Str("to", h.to)
          .Bool("ok", h.ok)
          .Num("handoff_s", h.handoff_s())
          .End();
    j.EndArray().End();
  }
  j.EndArray().End();
  core::WriteFileAtomic(path, j.str());
  std::printf("wrote %s\n", path.c_str());
}

int MissionRun(const std::vector<std::string>& argv) {
  Args args("mission run",
            "The repeated excavation cycle in simulation: observe (LiDAR elevation maps), select\n"
            "a target, plan, approach, dig, transport, Fixed Dump, weigh; for --scoops scoops on\n"
            "one reset pile without leveling. Approach and transport are the RL Tracker with\n"
            "--policy, else the scripted joint-space motions.");
  args.Opt("scoops", "5", "scoops in the run")
      .Opt("dig", "reference",
           "dig skill: reference (scripted operator dig) | fixed (Fixed Dig) | act (ACT, with "
           "--act-policy)")
      .Opt("selector", "temporal", "target selector: temporal | spatial | highest")
      .Opt("reset", "level", "pile reset: level | depression (the central depression)")
      .Opt("seed", "1", "roughness seed of the reset pile and the LiDAR noise")
      .Opt("json", "", "write the run report as JSON")
      .Opt("png", "", "write the pile's height before | after the run as this PNG")
      .Opt("video", "", "record the run as FILE.mp4 (or PNG frames into a folder), OSMesa")
      .Opt("camera", "overview", "video camera: overview | front")
      .Opt("video-fps", "5", "video frames per second of machine time (at most 20)")
      .Opt("video-size", "480 360", "video width and height [px] (at most 640 x 480)", 2);
  AddSimSiteOptions(&args);
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  mission::SchedulerConfig sc;
  sc.scoops = int(args.GetInt("scoops"));
  if (sc.scoops < 1) throw std::invalid_argument("--scoops: expected at least 1");
  const DigChoice dig = ParseDigChoice(args.Get("dig"), "--dig");
  sc.dig = dig.method;
  SimSite site(SimSiteOptionsFrom(args));
  std::unique_ptr<perception::TargetSelector> selector =
      MakeSelector(args.Get("selector"), site.selector_config());
  const std::uint64_t seed = std::uint64_t(args.GetInt("seed"));
  site.Reset(args.Get("reset"), seed);

  std::printf("mission: %d scoops, dig %s, selector %s, motion %s, pile %s (seed %llu)\n",
              sc.scoops, args.Get("dig").c_str(), std::string(selector->name()).c_str(),
              site.rl() ? "RL Tracker" : "scripted", args.Get("reset").c_str(),
              (unsigned long long)seed);
  // Video: a frame every few control periods, the soil heightfield re-uploaded when it changed.
  std::unique_ptr<sim::CameraRenderer> renderer;
  std::unique_ptr<sim::FrameWriter> writer;
  if (args.Has("video")) {
    const std::string cam_name = args.Get("camera");
    if (cam_name != "overview" && cam_name != "front")
      throw std::invalid_argument("--camera: expected overview or front, got '" + cam_name + "'");
    sim::CameraConfig cc;
    const auto size = args.GetAll("video-size");
    cc.width = std::stoi(size[0]);
    cc.height = std::stoi(size[1]);
    renderer = std::make_unique<sim::CameraRenderer>(site.sim().model(), cc);
    const double period = site.sim().machine().control_period_s();
    const double fps = std::clamp(args.GetDouble("video-fps"), 0.1, 1.0 / period);
    writer = std::make_unique<sim::FrameWriter>(args.Get("video"), fps, cc.width, cc.height);
    const int every = std::max(1, int(std::lround(1.0 / (fps * period))));
    const sim::SceneIndex& ix = site.sim().machine().index();
    const int cam = cam_name == "front" ? ix.cam_front : ix.cam_overview;
    site.set_after_cycle([&, every, cam, hfield = ix.hfield_soil, cycle = 0L,
                          uploaded = ~std::uint64_t(0), img = sim::RgbImage{}]() mutable {
      if (cycle++ % every != 0) return;
      if (site.sim().hfield_version() != uploaded) {
        renderer->UploadHField(hfield);
        uploaded = site.sim().hfield_version();
      }
      renderer->Render(site.sim().machine().data(), cam, &img);
      writer->Write(img);
    });
  }
  const double wall0 = NowSeconds();
  const mission::MissionReport rep = site.Run(sc, selector.get(), /*print_stages=*/true, dig.act);
  if (writer) {
    writer->Close();
    std::printf("wrote %s (%d frames)\n", args.Get("video").c_str(), writer->frames());
  }
  std::printf("\n");
  PrintMissionReport(rep, sc.scoops);
  const double mbe = site.sim().soil().MassBalanceError();
  std::printf("mass balance error %.2e; %.1f s wall\n", mbe, NowSeconds() - wall0);

  if (args.Has("png")) {
    std::vector<float> after;
    site.sim().soil().HeightImage(&after);
    const auto& t = site.sim().soil().terrain();
    const double z0 = t.floor_z() + site.soil_params().reset.level_height;
    soil::HeightFigure fig;
    fig.title = "mission run: " + std::to_string(sc.scoops) + " scoops, dig " + args.Get("dig") +
                ", selector " + std::string(selector->name()) + ", pile " + args.Get("reset") +
                " seed " + args.Get("seed") +
                (site.rl() ? ", RL Tracker " + args.Get("policy") : ", scripted motion");
    fig.panel_titles = {"pile at reset", "after the run"};
    fig.x_min = t.x_min();
    fig.y_min = t.y_min();
    fig.cell = t.cell();
    for (const auto& r : rep.scoops) {
      if (r.target_found) fig.markers.push_back({r.target.x(), r.target.y()});
      if (r.dig_s > 0) fig.crosses.push_back({r.dig_xy.x(), r.dig_xy.y()});
    }
    soil::WriteHeightFigurePng(args.Get("png"), {site.heights_at_reset(), after}, t.nx(), t.ny(),
                               z0 - 0.15, z0 + 0.08, fig);
    std::printf("wrote %s (before | after)\n", args.Get("png").c_str());
  }
  if (args.Has("json"))
    WriteMissionJson(args.Get("json"), rep, args.Get("dig"), std::string(selector->name()),
                     site.rl(), mbe);
  return rep.ok ? 0 : 1;
}

Register reg_mission("mission run",
                     "the continuous excavation cycle in simulation (select, approach, dig, "
                     "transport, dump, weigh)",
                     MissionRun);

}  // namespace
}  // namespace autodig::apps

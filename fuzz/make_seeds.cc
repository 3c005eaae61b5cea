// Writes the binary and generated seed inputs of fuzz/corpus/ with the project's own writers:
//   fuzz_make_seeds <corpus dir>
// (The YAML and log seeds are copies of shipped assets; scripts/fuzz.sh does not run this.)
#include <cstdio>
#include <filesystem>
#include <string>

#include "autodig/act/act_checkpoint.h"
#include "autodig/core/files.h"
#include "autodig/deploy/link_protocol.h"
#include "autodig/hydraulics/identify.h"
#include "autodig/perception/sequence.h"
#include "autodig/policy/checkpoint.h"
#include "autodig/training/demo_dataset.h"

namespace fs = std::filesystem;
using namespace autodig;

namespace {

void Put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  core::WriteFileAtomic((dir / name).string(), bytes);
  std::printf("%s (%zu bytes)\n", (dir / name).c_str(), bytes.size());
}

// The fuzz targets' mode byte (odd: whole file; even: payload to be framed).
std::string WholeFile(const std::string& file) { return "\x01" + file; }
std::string PayloadOnly(const std::string& file) {
  constexpr std::size_t kHeader = 8 + 4 + 8, kTrailer = 8;
  return std::string("\x00", 1) + file.substr(kHeader, file.size() - kHeader - kTrailer);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds <corpus dir>\n");
    return 2;
  }
  const fs::path root = argv[1];

  // Commands, both schemas.
  deploy::WireCommand v;
  v.mode = core::CommandMode::kVelocity;
  v.value = {0.01, -0.02, 0.0, 0.1};
  v.seq = 7;
  v.source_stamp_ms = 1234;
  deploy::WireCommand m;
  m.mode = core::CommandMode::kNormalized;
  m.value = {0.5, -0.25, 0.0, 1.0};
  m.seq = 8;
  Put(root / "command_json_fuzz", "velocity.json", deploy::EncodeCommand(v));
  Put(root / "command_json_fuzz", "manual.json", deploy::EncodeCommand(m));
  v.value = {0, 0, 0, 0};
  Put(root / "command_json_fuzz", "velocity_zero.json", deploy::EncodeCommand(v));

  // Telemetry: the header and a row.
  deploy::TelemetryRow row;
  row.control_seq = 41;
  row.control_stamp_ms = 2050;
  row.pos_mm = {120.5, 98.25, 80.0};
  row.swing_angle_deg = 350.125;
  row.pid_out = {0.0123, -0.5, 0, 0};
  row.control_mode = 2;
  row.fault_flags = deploy::kFaultCommandTimeout;
  Put(root / "telemetry_csv_fuzz", "row.csv", deploy::EncodeTelemetry(row));
  Put(root / "telemetry_csv_fuzz", "header.csv", deploy::TelemetryHeader());

  // A tracker checkpoint: 3 -> 4 -> 2 with normalization and one section.
  policy::Checkpoint c;
  c.contract = {"tracker_obs.v1", 3, 2};
  c.normalization.mean = {0.1f, 0.2f, 0.3f};
  c.normalization.var = {1.0f, 2.0f, 0.5f};
  c.layer_sizes = {3, 4, 2};
  c.params.assign(policy::Mlp::NumParams(c.layer_sizes), 0.25f);
  c.log_std = {-0.5f, -0.5f};
  c.sections["counters"] = "abc";
  const std::string ckpt = policy::EncodeCheckpoint(c);
  Put(root / "tracker_checkpoint_fuzz", "file.bin", WholeFile(ckpt));
  Put(root / "tracker_checkpoint_fuzz", "payload.bin", PayloadOnly(ckpt));

  // An ACT checkpoint: the default model config, two small tensors, one section.
  act::ActCheckpoint a;
  a.norm.qpos_mean.assign(std::size_t(a.model.qpos_dim), 0.0f);
  a.norm.qpos_std.assign(std::size_t(a.model.qpos_dim), 1.0f);
  a.norm.action_mean.assign(std::size_t(a.model.action_dim), 0.0f);
  a.norm.action_std.assign(std::size_t(a.model.action_dim), 1.0f);
  a.tensors.push_back({"w", {2, 3}, {1, 2, 3, 4, 5, 6}});
  a.tensors.push_back({"b", {3}, {0.5f, 0.25f, 0.125f}});
  a.sections["step"] = "10";
  const std::string act_ckpt = act::EncodeActCheckpoint(a);
  Put(root / "act_checkpoint_fuzz", "file.bin", WholeFile(act_ckpt));
  Put(root / "act_checkpoint_fuzz", "payload.bin", PayloadOnly(act_ckpt));

  // A sequence: a 3 x 2 grid, two frames.
  perception::Sequence s;
  s.name = "seed R1";
  s.grid.nx = 3;
  s.grid.ny = 2;
  s.ground.assign(6, -0.8);
  for (int k = 0; k < 2; ++k) {
    perception::SequenceFrame f;
    f.stamp_s = k;
    f.map = perception::ElevationMap::Empty(s.grid, 0.0);
    f.map.ground = s.ground;
    f.map.surface[1] = -0.7;
    f.map.count[1] = 5;
    f.map.confidence[1] = 0.9;
    f.map.valid[1] = 1;
    s.frames.push_back(f);
  }
  Put(root / "sequence_fuzz", "two_frames.seq", perception::EncodeSequence(s));

  // A demonstration episode: 2 steps of 4 x 3 frames.
  training::DemoEpisode e;
  e.width = 4;
  e.height = 3;
  e.images.assign(2 * 4 * 3 * 3, 128);
  e.qpos.assign(2 * training::kDemoProprioDim, 0.5f);
  e.actions = {0.1f, -0.2f, 0.0f, 1.0f, 0.0f, 0.0f, 0.5f, -1.0f};
  e.seed = 3;
  const std::string tmp = (fs::temp_directory_path() / "autodig_seed_episode.hdf5").string();
  training::WriteDemo(tmp, e);
  Put(root / "demo_hdf5_fuzz", "episode.hdf5", core::ReadFile(tmp));
  fs::remove(tmp);

  // An identification log.
  std::vector<hydraulics::LogSample> log = {{0.0, core::kBoom, 0.0, 0.135},
                                            {0.05, core::kBoom, 0.5, 0.136},
                                            {0.0, core::kSwing, -0.6, 0.01},
                                            {0.05, core::kSwing, -0.6, 0.02}};
  Put(root / "ident_log_fuzz", "log.csv", hydraulics::FormatIdentificationLog(log));

  // A telemetry_v2 machine log (header + rows).
  row.command_action = {0.5, 0, 0, 0};
  std::string tlog = deploy::TelemetryHeader() + "\n" + deploy::EncodeTelemetry(row) + "\n";
  row.control_stamp_ms += 50;
  row.swing_angle_deg = 2.5;
  tlog += deploy::EncodeTelemetry(row) + "\n";
  Put(root / "machine_log_fuzz", "telemetry_v2.csv", tlog);
  return 0;
}

// Recorded static sequences: N elevation maps of one terrain with the machine pose of each scan,
// one file per sequence (written by `autodig record terrain`, read by the target study).
//
// File layout (version 1, little-endian, no padding):
//   header : char[8] magic "ADIGSEQ\0", u32 version, u32 reserved (0),
//            f64 x_min, f64 y_min, f64 cell, i32 nx, i32 ny,
//            f64 z_min, f64 z_max, i32 min_points, f64 min_confidence,  (map settings used)
//            u32 name_len, char[name_len] name (free text, e.g. "R1 I reset=level seed=1"),
//            u32 num_frames,
//            f64[nx*ny] ground heights H_g [m]
//   frame  : char[4] "FRAM", f64 stamp_s, f64[4] joints [boom, stick, bucket, swing] (URDF
//            angles [rad], swing yaw [rad]), f64[3] tooth tip [m],
//            per cell (grid.Index order): f64 H_s (NaN = no point), u32 count, f64 confidence,
//            u8 valid
//   trailer: char[8] "ADIGEND\0"
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "autodig/core/axes.h"
#include "autodig/perception/elevation_map.h"

namespace autodig::perception {

inline constexpr std::uint32_t kSequenceVersion = 1;

// Thrown on a malformed file; the message names the file and what was expected where.
class SequenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SequenceFrame {
  double stamp_s = 0.0;                           // machine clock [s]
  core::AxisArray joints{0, 0, 0, 0};             // [boom, stick, bucket, swing] [rad]
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();  // tooth tip, machine frame [m]
  // Its `ground` equals the sequence's; its grid the sequence's.
  ElevationMap map;
};

struct Sequence {
  std::string name;
  GridGeometry grid;
  // Map settings the maps were built with (informational, and to re-derive validity).
  double z_min = -1.0, z_max = -0.5;
  int min_points = 3;
  double min_confidence = 0.70;
  std::vector<double> ground;  // H_g per cell [m]
  std::vector<SequenceFrame> frames;

  // A sequence set up for maps of `config` with the given ground model.
  static Sequence For(const ElevationMapConfig& config, const GroundModel& ground,
                      std::string name);
};

// Serializes to the bytes above. Throws SequenceError if a frame's grid or cell arrays disagree
// with the sequence's grid.
std::string EncodeSequence(const Sequence& seq);
// `what` names the source in errors (the file path).
Sequence DecodeSequence(const std::string& bytes, const std::string& what);

// Atomic write (core::WriteFileAtomic) / read with errors naming the file.
void WriteSequence(const Sequence& seq, const std::string& path);
Sequence ReadSequence(const std::string& path);

}  // namespace autodig::perception

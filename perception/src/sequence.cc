#include "autodig/perception/sequence.h"

#include <cmath>
#include <cstring>

#include "autodig/core/files.h"

namespace autodig::perception {

namespace {
constexpr char kMagic[8] = {'A', 'D', 'I', 'G', 'S', 'E', 'Q', '\0'};
constexpr char kFrameTag[4] = {'F', 'R', 'A', 'M'};
constexpr char kTrailer[8] = {'A', 'D', 'I', 'G', 'E', 'N', 'D', '\0'};
static_assert(sizeof(double) == 8 && sizeof(float) == 4);

// Host is little-endian on every target (x86-64, aarch64); memcpy keeps it alignment-safe.
class Writer {
 public:
  template <class T>
  void Put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    out.append(p, sizeof(T));
  }
  void Bytes(const char* p, std::size_t n) { out.append(p, n); }
  std::string out;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& what) : b_(bytes), what_(what) {}
  template <class T>
  T Get(const char* field) {
    T v;
    Need(sizeof(T), field);
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string Bytes(std::size_t n, const char* field) {
    Need(n, field);
    std::string s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  [[noreturn]] void Fail(const std::string& msg) const {
    throw SequenceError(what_ + ": " + msg + " (at byte " + std::to_string(pos_) + ")");
  }
  void SetContext(std::string c) { context_ = std::move(c); }
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return b_.size() - pos_; }

 private:
  void Need(std::size_t n, const char* field) {
    if (b_.size() - pos_ < n)
      Fail("truncated file: expected " + std::to_string(n) + " more bytes for " + context_ + field +
           ", " + std::to_string(b_.size() - pos_) + " left");
  }
  const std::string& b_;
  std::string what_;
  std::string context_;
  std::size_t pos_ = 0;
};

void CheckFrame(const Sequence& seq, const SequenceFrame& f, std::size_t k) {
  const std::size_t n = std::size_t(seq.grid.size());
  const ElevationMap& m = f.map;
  if (!(m.grid == seq.grid))
    throw SequenceError("sequence '" + seq.name + "': frame " + std::to_string(k) +
                        " has a different grid than the sequence");
  if (m.surface.size() != n || m.count.size() != n || m.confidence.size() != n ||
      m.valid.size() != n)
    throw SequenceError("sequence '" + seq.name + "': frame " + std::to_string(k) +
                        " has cell arrays of the wrong size (grid has " + std::to_string(n) +
                        " cells)");
}
}  // namespace

Sequence Sequence::For(const ElevationMapConfig& config, const GroundModel& ground,
                       std::string name) {
  Sequence s;
  s.name = std::move(name);
  s.grid = config.Grid();
  s.z_min = config.z_min;
  s.z_max = config.z_max;
  s.min_points = config.min_points;
  s.min_confidence = config.min_confidence;
  s.ground = ground.heights();
  return s;
}

std::string EncodeSequence(const Sequence& seq) {
  const std::size_t n = std::size_t(seq.grid.size());
  if (seq.ground.size() != n)
    throw SequenceError("sequence '" + seq.name + "': ground has " +
                        std::to_string(seq.ground.size()) + " cells, the grid " +
                        std::to_string(n));
  Writer w;
  w.out.reserve(128 + n * 8 + seq.frames.size() * (100 + n * 21));
  w.Bytes(kMagic, 8);
  w.Put<std::uint32_t>(kSequenceVersion);
  w.Put<std::uint32_t>(0);
  w.Put<double>(seq.grid.x_min);
  w.Put<double>(seq.grid.y_min);
  w.Put<double>(seq.grid.cell);
  w.Put<std::int32_t>(seq.grid.nx);
  w.Put<std::int32_t>(seq.grid.ny);
  w.Put<double>(seq.z_min);
  w.Put<double>(seq.z_max);
  w.Put<std::int32_t>(seq.min_points);
  w.Put<double>(seq.min_confidence);
  w.Put<std::uint32_t>(std::uint32_t(seq.name.size()));
  w.Bytes(seq.name.data(), seq.name.size());
  w.Put<std::uint32_t>(std::uint32_t(seq.frames.size()));
  for (double g : seq.ground) w.Put<double>(g);
  for (std::size_t k = 0; k < seq.frames.size(); ++k) {
    const SequenceFrame& f = seq.frames[k];
    CheckFrame(seq, f, k);
    w.Bytes(kFrameTag, 4);
    w.Put<double>(f.stamp_s);
    for (double q : f.joints) w.Put<double>(q);
    for (int i = 0; i < 3; ++i) w.Put<double>(f.tip[i]);
    for (std::size_t i = 0; i < n; ++i) {
      w.Put<double>(f.map.surface[i]);
      w.Put<std::uint32_t>(f.map.count[i]);
      w.Put<double>(f.map.confidence[i]);
      w.Put<std::uint8_t>(f.map.valid[i] ? 1 : 0);
    }
  }
  w.Bytes(kTrailer, 8);
  return std::move(w.out);
}

Sequence DecodeSequence(const std::string& bytes, const std::string& what) {
  Reader r(bytes, what);
  r.SetContext("the header's ");
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    r.Fail("bad magic: not an autodig sequence file (expected \"ADIGSEQ\")");
  r.Bytes(8, "magic");
  const auto version = r.Get<std::uint32_t>("version");
  if (version != kSequenceVersion)
    r.Fail("unsupported version " + std::to_string(version) + " (this build reads version " +
           std::to_string(kSequenceVersion) + ")");
  r.Get<std::uint32_t>("reserved word");
  Sequence s;
  s.grid.x_min = r.Get<double>("x_min");
  s.grid.y_min = r.Get<double>("y_min");
  s.grid.cell = r.Get<double>("cell size");
  s.grid.nx = r.Get<std::int32_t>("nx");
  s.grid.ny = r.Get<std::int32_t>("ny");
  // Finite origin and cell: a NaN would make every cell lookup (and the frames' grid check of
  // EncodeSequence) fail.
  if (!std::isfinite(s.grid.x_min) || !std::isfinite(s.grid.y_min) || !std::isfinite(s.grid.cell) ||
      !(s.grid.cell > 0.0) || s.grid.nx < 1 || s.grid.ny < 1 ||
      std::int64_t(s.grid.nx) * s.grid.ny > (1 << 22))
    r.Fail("bad grid geometry (origin " + std::to_string(s.grid.x_min) + ", " +
           std::to_string(s.grid.y_min) + " m, cell " + std::to_string(s.grid.cell) + " m, " +
           std::to_string(s.grid.nx) + " x " + std::to_string(s.grid.ny) +
           " cells; expected a finite origin, a finite cell > 0 and 1 to 2^22 cells)");
  s.z_min = r.Get<double>("z_min");
  s.z_max = r.Get<double>("z_max");
  s.min_points = r.Get<std::int32_t>("min_points");
  s.min_confidence = r.Get<double>("min_confidence");
  if (!std::isfinite(s.z_min) || !std::isfinite(s.z_max) || !std::isfinite(s.min_confidence))
    r.Fail("non-finite map settings (z_min " + std::to_string(s.z_min) + ", z_max " +
           std::to_string(s.z_max) + ", min_confidence " + std::to_string(s.min_confidence) +
           "; expected finite numbers)");
  const auto name_len = r.Get<std::uint32_t>("name length");
  if (name_len > r.left())
    r.Fail("truncated file: name length " + std::to_string(name_len) + " exceeds the " +
           std::to_string(r.left()) + " bytes left");
  s.name = r.Bytes(name_len, "name");
  const auto num_frames = r.Get<std::uint32_t>("frame count");
  const std::size_t n = std::size_t(s.grid.size());
  // Each frame needs 4 + 8*8 + n*21 bytes; refuse counts that cannot fit before allocating.
  const std::size_t frame_bytes = 4 + 8 * 8 + n * 21;
  if (r.left() < n * 8 + std::size_t(num_frames) * frame_bytes + 8)
    r.Fail("truncated file: header promises " + std::to_string(num_frames) + " frames of " +
           std::to_string(frame_bytes) + " bytes, only " + std::to_string(r.left()) +
           " bytes follow");
  s.ground.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.ground[i] = r.Get<double>("ground height");
  s.frames.resize(num_frames);
  for (std::uint32_t k = 0; k < num_frames; ++k) {
    r.SetContext("frame " + std::to_string(k) + "'s ");
    if (r.Bytes(4, "tag") != std::string(kFrameTag, 4))
      r.Fail("frame " + std::to_string(k) + ": bad frame tag (expected \"FRAM\")");
    SequenceFrame& f = s.frames[k];
    f.stamp_s = r.Get<double>("stamp");
    for (double& q : f.joints) q = r.Get<double>("joints");
    for (int i = 0; i < 3; ++i) f.tip[i] = r.Get<double>("tip");
    f.map = ElevationMap::Empty(s.grid, 0.0);
    f.map.stamp_s = f.stamp_s;
    f.map.ground = s.ground;
    for (std::size_t i = 0; i < n; ++i) {
      f.map.surface[i] = r.Get<double>("surface height");
      f.map.count[i] = r.Get<std::uint32_t>("count");
      f.map.confidence[i] = r.Get<double>("confidence");
      const auto v = r.Get<std::uint8_t>("valid flag");
      if (v > 1)
        r.Fail("frame " + std::to_string(k) + ": valid flag " + std::to_string(v) +
               " is not 0 or 1");
      if (v && !std::isfinite(f.map.surface[i]))
        r.Fail("frame " + std::to_string(k) + ": valid cell without a finite height");
      f.map.valid[i] = v;
    }
  }
  r.SetContext("the ");
  if (r.Bytes(8, "trailer") != std::string(kTrailer, 8))
    r.Fail("bad trailer (expected \"ADIGEND\"): file damaged or frame count wrong");
  if (r.left() != 0) r.Fail(std::to_string(r.left()) + " unexpected bytes after the trailer");
  return s;
}

void WriteSequence(const Sequence& seq, const std::string& path) {
  core::WriteFileAtomic(path, EncodeSequence(seq));
}

Sequence ReadSequence(const std::string& path) {
  std::string bytes;
  try {
    bytes = core::ReadFile(path);
  } catch (const std::runtime_error& e) {
    throw SequenceError(e.what());
  }
  return DecodeSequence(bytes, path);
}

}  // namespace autodig::perception

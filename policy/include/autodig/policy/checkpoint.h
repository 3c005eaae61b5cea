// Versioned binary checkpoint of a policy (and, for training resume, extra named sections).
//
// File layout (little-endian):
//   magic "AUTODIGP" (8 bytes) | u32 format version | u64 payload size | payload | u64 FNV-1a
//   checksum of the payload.
// Payload: observation contract (name, obs_dim, act_dim), normalization (eps, clip, mean, var),
// layer sizes, flat policy parameters (Mlp layout), log-std, then named sections (opaque bytes
// owned by the writer, e.g. the trainer's value net, Adam moments, counters and RNG state).
// Every load checks magic, version, size (truncation), checksum and that all weights are finite.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "autodig/policy/mlp.h"

namespace autodig::policy {

inline constexpr std::uint32_t kCheckpointVersion = 1;

// What the network expects as input and produces as output; checked when a policy is loaded so
// that a tracker policy cannot be fed a different observation layout.
struct ObservationContract {
  std::string name;  // e.g. "tracker_obs.v1"
  int obs_dim = 0;
  int act_dim = 0;
};

// Thrown when a checkpoint cannot be used; the message names the file and the problem.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Checkpoint {
  ObservationContract contract;
  ObsNormalization normalization;
  std::vector<int> layer_sizes;                 // [obs_dim, hidden..., act_dim]
  std::vector<float> params;                    // Mlp flat layout
  std::vector<float> log_std;                   // act_dim
  std::map<std::string, std::string> sections;  // training-resume extras (empty for exports)
};

// Serializes and writes atomically (core::WriteFileAtomic). Throws CheckpointError if the
// checkpoint is inconsistent (sizes) or std::runtime_error on I/O failure.
void SaveCheckpoint(const std::string& path, const Checkpoint& ckpt);
// Reads and validates (magic, version, truncation, checksum, sizes, finite weights).
Checkpoint ReadCheckpoint(const std::string& path);
// Same from bytes; `name` stands for the file in error messages.
std::string EncodeCheckpoint(const Checkpoint& ckpt);
Checkpoint DecodeCheckpoint(std::string_view bytes, const std::string& name);

// Builds the deployable network from a checkpoint.
Mlp MakeMlp(const Checkpoint& ckpt);
// Reads a checkpoint and checks its contract against `expected` (name, obs_dim, act_dim).
Mlp LoadPolicy(const std::string& path, const ObservationContract& expected);

// The frame every autodig checkpoint format shares: 8-byte magic | u32 format version | u64
// payload size | payload | u64 FNV-1a checksum of the payload.
std::string FramePayload(const char (&magic)[8], std::uint32_t version, const std::string& payload);
// Checks the frame of `bytes` (named `name` in errors) and returns its payload. `kind` names the
// format in the bad-magic error ("policy checkpoint"), `version_label` in the version error
// ("checkpoint"). Throws CheckpointError on a bad magic or version, truncation, trailing bytes
// or a checksum mismatch.
std::string_view UnframePayload(std::string_view bytes, const char (&magic)[8],
                                std::uint32_t version, const std::string& name,
                                const std::string& kind, const std::string& version_label);
// FNV-1a (64-bit) of `s`: the checksum of every autodig checkpoint format.
std::uint64_t Fnv1a(std::string_view s);
// The bytes of `path`; an I/O failure is a CheckpointError naming the file.
std::string ReadCheckpointBytes(const std::string& path);

// Little helpers for writing/reading the opaque sections with the same truncation checks.
class ByteWriter {
 public:
  void U32(std::uint32_t v) { Raw(&v, sizeof v); }
  void U64(std::uint64_t v) { Raw(&v, sizeof v); }
  void I32(std::int32_t v) { Raw(&v, sizeof v); }
  void F32(float v) { Raw(&v, sizeof v); }
  void F64(double v) { Raw(&v, sizeof v); }
  void Str(std::string_view s) {
    U64(s.size());
    Raw(s.data(), s.size());
  }
  template <class T>
  void Vec(const std::vector<T>& v) {
    U64(v.size());
    Raw(v.data(), v.size() * sizeof(T));
  }
  void Raw(const void* p, std::size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  const std::string& bytes() const { return bytes_; }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  // `what` names the data in errors (e.g. "policy.bin, section adam").
  ByteReader(std::string_view bytes, std::string what) : b_(bytes), what_(std::move(what)) {}
  std::uint32_t U32() { return Pod<std::uint32_t>(); }
  std::uint64_t U64() { return Pod<std::uint64_t>(); }
  std::int32_t I32() { return Pod<std::int32_t>(); }
  float F32() { return Pod<float>(); }
  double F64() { return Pod<double>(); }
  std::string Str() {
    std::uint64_t n = U64();
    Need(n);
    std::string s(b_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  template <class T>
  std::vector<T> Vec() {
    std::uint64_t n = U64();
    if (n > (b_.size() - pos_) / sizeof(T)) Fail("truncated (array of " + std::to_string(n) + ")");
    std::vector<T> v(n);
    Raw(v.data(), n * sizeof(T));
    return v;
  }
  void Raw(void* p, std::size_t n) {
    Need(n);
    // An empty array's data() may be null, and memcpy's arguments must not be (UBSan).
    if (n > 0) std::memcpy(p, b_.data() + pos_, n);
    pos_ += n;
  }
  std::size_t remaining() const { return b_.size() - pos_; }
  [[noreturn]] void Fail(const std::string& msg) const {
    throw CheckpointError(what_ + ": " + msg);
  }

 private:
  template <class T>
  T Pod() {
    T v;
    Raw(&v, sizeof v);
    return v;
  }
  void Need(std::uint64_t n) const {
    if (n > b_.size() - pos_)
      Fail("truncated: needed " + std::to_string(n) + " more bytes at offset " +
           std::to_string(pos_) + ", only " + std::to_string(b_.size() - pos_) + " left");
  }
  std::string_view b_;
  std::size_t pos_ = 0;
  std::string what_;
};

}  // namespace autodig::policy

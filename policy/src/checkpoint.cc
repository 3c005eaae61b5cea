#include "autodig/policy/checkpoint.h"

#include <cmath>

#include "autodig/core/files.h"

namespace autodig::policy {

namespace {

constexpr char kMagic[8] = {'A', 'U', 'T', 'O', 'D', 'I', 'G', 'P'};

void CheckFinite(const std::vector<float>& v, const std::string& name, const char* what) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw CheckpointError(name + ": non-finite value in " + what + " at index " +
                            std::to_string(i));
}

void Validate(const Checkpoint& c, const std::string& name) {
  const auto& s = c.layer_sizes;
  if (s.size() < 2) throw CheckpointError(name + ": fewer than two layer sizes");
  for (int x : s)
    if (x <= 0 || x > (1 << 20))
      throw CheckpointError(name + ": bad layer size " + std::to_string(x));
  if (c.contract.obs_dim != s.front() || c.contract.act_dim != s.back())
    throw CheckpointError(name + ": contract sizes (obs " + std::to_string(c.contract.obs_dim) +
                          ", act " + std::to_string(c.contract.act_dim) +
                          ") do not match the layer sizes (" + std::to_string(s.front()) + " → " +
                          std::to_string(s.back()) + ")");
  if (c.params.size() != Mlp::NumParams(s))
    throw CheckpointError(name + ": " + std::to_string(c.params.size()) +
                          " parameters, the layer sizes need " + std::to_string(Mlp::NumParams(s)));
  if (c.log_std.size() != std::size_t(s.back()))
    throw CheckpointError(name + ": log_std has " + std::to_string(c.log_std.size()) +
                          " entries, expected " + std::to_string(s.back()));
  const auto& n = c.normalization;
  if (n.mean.size() != n.var.size() || (!n.mean.empty() && n.mean.size() != std::size_t(s.front())))
    throw CheckpointError(name + ": normalization sizes do not match obs_dim " +
                          std::to_string(s.front()));
  CheckFinite(c.params, name, "weights");
  CheckFinite(c.log_std, name, "log_std");
  CheckFinite(n.mean, name, "normalization mean");
  CheckFinite(n.var, name, "normalization var");
  for (std::size_t i = 0; i < n.var.size(); ++i)
    if (n.var[i] < 0) throw CheckpointError(name + ": negative normalization variance");
  if (!(n.eps >= 0) || !(n.clip > 0) || !std::isfinite(n.eps))
    throw CheckpointError(name + ": bad normalization eps/clip");
}

}  // namespace

std::string FramePayload(const char (&magic)[8], std::uint32_t version,
                         const std::string& payload) {
  ByteWriter out;
  out.Raw(magic, sizeof magic);
  out.U32(version);
  out.U64(payload.size());
  out.Raw(payload.data(), payload.size());
  out.U64(Fnv1a(payload));
  return std::move(out.bytes());
}

std::string_view UnframePayload(std::string_view bytes, const char (&magic)[8],
                                std::uint32_t version, const std::string& name,
                                const std::string& kind, const std::string& version_label) {
  constexpr std::size_t kHeader = 8 + 4 + 8;
  // Shorter than the magic but the start of it: a file cut short (an empty one included).
  if (bytes.size() < 8 && std::memcmp(bytes.data(), magic, bytes.size()) == 0)
    throw CheckpointError(name + ": truncated (" + std::to_string(bytes.size()) +
                          " bytes, not even the 8-byte magic of an autodig " + kind +
                          "; bad magic)");
  if (bytes.size() < 8 || std::memcmp(bytes.data(), magic, 8) != 0)
    throw CheckpointError(name + ": not an autodig " + kind + " (bad magic)");
  ByteReader h(bytes.substr(8), name);
  const std::uint32_t found = h.U32();
  if (found != version)
    throw CheckpointError(name + ": " + version_label + " format version " + std::to_string(found) +
                          ", this build reads version " + std::to_string(version));
  const std::uint64_t size = h.U64();
  if (bytes.size() < kHeader + 8 || size > bytes.size() - kHeader - 8)
    throw CheckpointError(name + ": truncated (payload of " + std::to_string(size) +
                          " bytes declared, file has " + std::to_string(bytes.size()) + " bytes)");
  if (bytes.size() != kHeader + size + 8)
    throw CheckpointError(name + ": " + std::to_string(bytes.size() - kHeader - size - 8) +
                          " trailing bytes after the checkpoint");
  const std::string_view payload = bytes.substr(kHeader, size);
  std::uint64_t sum;
  std::memcpy(&sum, bytes.data() + kHeader + size, 8);
  if (sum != Fnv1a(payload)) throw CheckpointError(name + ": checksum mismatch (file corrupted)");
  return payload;
}

std::uint64_t Fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string ReadCheckpointBytes(const std::string& path) {
  try {
    return core::ReadFile(path);
  } catch (const std::runtime_error& e) {
    throw CheckpointError(e.what());
  }
}

std::string EncodeCheckpoint(const Checkpoint& c) {
  Validate(c, "checkpoint being written");
  ByteWriter p;
  p.Str(c.contract.name);
  p.I32(c.contract.obs_dim);
  p.I32(c.contract.act_dim);
  p.F32(c.normalization.eps);
  p.F32(c.normalization.clip);
  p.Vec(c.normalization.mean);
  p.Vec(c.normalization.var);
  p.Vec(c.layer_sizes);
  p.Vec(c.params);
  p.Vec(c.log_std);
  p.U32(std::uint32_t(c.sections.size()));
  for (const auto& [k, v] : c.sections) {
    p.Str(k);
    p.Str(v);
  }
  return FramePayload(kMagic, kCheckpointVersion, p.bytes());
}

Checkpoint DecodeCheckpoint(std::string_view bytes, const std::string& name) {
  const std::string_view payload =
      UnframePayload(bytes, kMagic, kCheckpointVersion, name, "policy checkpoint", "checkpoint");
  ByteReader r(payload, name);
  Checkpoint c;
  c.contract.name = r.Str();
  c.contract.obs_dim = r.I32();
  c.contract.act_dim = r.I32();
  c.normalization.eps = r.F32();
  c.normalization.clip = r.F32();
  c.normalization.mean = r.Vec<float>();
  c.normalization.var = r.Vec<float>();
  c.layer_sizes = r.Vec<int>();
  c.params = r.Vec<float>();
  c.log_std = r.Vec<float>();
  const std::uint32_t ns = r.U32();
  for (std::uint32_t i = 0; i < ns; ++i) {
    std::string k = r.Str();
    c.sections[k] = r.Str();
  }
  if (r.remaining() != 0) r.Fail("unexpected bytes after the last section");
  Validate(c, name);
  return c;
}

void SaveCheckpoint(const std::string& path, const Checkpoint& ckpt) {
  core::WriteFileAtomic(path, EncodeCheckpoint(ckpt));
}

Checkpoint ReadCheckpoint(const std::string& path) {
  return DecodeCheckpoint(ReadCheckpointBytes(path), path);
}

Mlp MakeMlp(const Checkpoint& c) {
  Mlp m(c.layer_sizes);
  m.SetParams(c.params);
  m.log_std() = c.log_std;
  m.SetNormalization(c.normalization);
  return m;
}

Mlp LoadPolicy(const std::string& path, const ObservationContract& expected) {
  Checkpoint c = ReadCheckpoint(path);
  if (c.contract.name != expected.name || c.contract.obs_dim != expected.obs_dim ||
      c.contract.act_dim != expected.act_dim)
    throw CheckpointError(path + ": observation contract mismatch: file has '" + c.contract.name +
                          "' (obs " + std::to_string(c.contract.obs_dim) + ", act " +
                          std::to_string(c.contract.act_dim) + "), expected '" + expected.name +
                          "' (obs " + std::to_string(expected.obs_dim) + ", act " +
                          std::to_string(expected.act_dim) + ")");
  return MakeMlp(c);
}

}  // namespace autodig::policy

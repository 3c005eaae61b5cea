#include "autodig/act/act_checkpoint.h"

#include <cmath>
#include <cstring>
#include <set>
#include <stdexcept>

#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::act {

namespace {

constexpr char kMagic[8] = {'A', 'U', 'T', 'O', 'D', 'I', 'G', 'A'};

void CheckFinite(const std::vector<float>& v, const std::string& name, const std::string& what) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw CheckpointError(name + ": non-finite value in " + what + " at index " +
                            std::to_string(i));
}

void Validate(const ActCheckpoint& c, const std::string& name) {
  try {
    ValidateModelConfig(c.model);
  } catch (const std::invalid_argument& e) {
    throw CheckpointError(name + ": " + e.what());
  }
  const auto& n = c.norm;
  auto sized = [&](const std::vector<float>& v, int dim, const char* what) {
    if (v.size() != std::size_t(dim))
      throw CheckpointError(name + ": normalization " + what + " has " + std::to_string(v.size()) +
                            " values, expected " + std::to_string(dim));
    CheckFinite(v, name, std::string("normalization ") + what);
  };
  sized(n.qpos_mean, c.model.qpos_dim, "qpos_mean");
  sized(n.qpos_std, c.model.qpos_dim, "qpos_std");
  sized(n.action_mean, c.model.action_dim, "action_mean");
  sized(n.action_std, c.model.action_dim, "action_std");
  for (float s : n.qpos_std)
    if (!(s > 0)) throw CheckpointError(name + ": non-positive qpos_std");
  for (float s : n.action_std)
    if (!(s > 0)) throw CheckpointError(name + ": non-positive action_std");
  std::set<std::string> seen;
  for (const auto& t : c.tensors) {
    if (!seen.insert(t.name).second)
      throw CheckpointError(name + ": tensor '" + t.name + "' appears twice");
    bool empty = false;
    for (std::int64_t d : t.shape) {
      if (d < 0 || d > (std::int64_t(1) << 32))
        throw CheckpointError(name + ": tensor '" + t.name + "' has a bad dimension " +
                              std::to_string(d));
      empty = empty || d == 0;
    }
    // The product of the dimensions, stopped once it exceeds the values present: a product of
    // several 2^32 dimensions would overflow (and could wrap to the count of an empty tensor).
    std::uint64_t count = empty ? 0 : 1;
    bool too_many = false;
    for (std::size_t i = 0; i < t.shape.size() && !empty && !too_many; ++i) {
      const auto d = std::uint64_t(t.shape[i]);
      too_many = count > t.data.size() / d;
      count *= too_many ? 1 : d;
    }
    if (too_many || count != t.data.size()) {
      std::string shape;
      for (std::int64_t d : t.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
      throw CheckpointError(name + ": tensor '" + t.name + "' has " +
                            std::to_string(t.data.size()) + " values, its shape [" + shape +
                            "] needs " + (too_many ? "more" : std::to_string(count)));
    }
    CheckFinite(t.data, name, "tensor '" + t.name + "'");
  }
}

}  // namespace

const NamedTensor* ActCheckpoint::Find(const std::string& name) const {
  for (const auto& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}
NamedTensor* ActCheckpoint::Find(const std::string& name) {
  for (auto& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

std::string EncodeActCheckpoint(const ActCheckpoint& c) {
  Validate(c, "ACT checkpoint being written");
  policy::ByteWriter p;
  p.Str(kActSchema);
  p.Str(core::ConfigToYaml(c.model));
  p.Vec(c.norm.qpos_mean);
  p.Vec(c.norm.qpos_std);
  p.Vec(c.norm.action_mean);
  p.Vec(c.norm.action_std);
  p.U64(c.tensors.size());
  for (const auto& t : c.tensors) {
    p.Str(t.name);
    p.Vec(t.shape);
    p.Vec(t.data);
  }
  p.U64(c.sections.size());
  for (const auto& [k, v] : c.sections) {
    p.Str(k);
    p.Str(v);
  }
  return policy::FramePayload(kMagic, kActCheckpointVersion, p.bytes());
}

ActCheckpoint DecodeActCheckpoint(std::string_view bytes, const std::string& name) {
  const std::string_view payload = policy::UnframePayload(bytes, kMagic, kActCheckpointVersion,
                                                          name, "ACT checkpoint", "ACT checkpoint");
  policy::ByteReader r(payload, name);
  const std::string schema = r.Str();
  if (schema != kActSchema)
    throw CheckpointError(name + ": schema '" + schema + "', expected '" + kActSchema + "'");
  ActCheckpoint c;
  try {
    c.model = core::LoadConfigFromString<ActModelConfig>(r.Str(), name + " (model config)");
  } catch (const core::ConfigError& e) {
    throw CheckpointError(e.what());
  }
  c.norm.qpos_mean = r.Vec<float>();
  c.norm.qpos_std = r.Vec<float>();
  c.norm.action_mean = r.Vec<float>();
  c.norm.action_std = r.Vec<float>();
  const std::uint64_t nt = r.U64();
  if (nt > payload.size()) r.Fail("bad tensor count " + std::to_string(nt));
  c.tensors.resize(nt);
  for (auto& t : c.tensors) {
    t.name = r.Str();
    t.shape = r.Vec<std::int64_t>();
    t.data = r.Vec<float>();
  }
  const std::uint64_t ns = r.U64();
  if (ns > payload.size()) r.Fail("bad section count " + std::to_string(ns));
  for (std::uint64_t i = 0; i < ns; ++i) {
    std::string k = r.Str();
    c.sections[k] = r.Str();
  }
  if (r.remaining() != 0) r.Fail("unexpected bytes after the last section");
  Validate(c, name);
  return c;
}

void SaveActCheckpoint(const std::string& path, const ActCheckpoint& c) {
  core::WriteFileAtomic(path, EncodeActCheckpoint(c));
}

ActCheckpoint ReadActCheckpoint(const std::string& path) {
  return DecodeActCheckpoint(policy::ReadCheckpointBytes(path), path);
}

}  // namespace autodig::act

// Tracker policy checkpoints (policy/checkpoint.h): policy::DecodeCheckpoint (ReadCheckpoint on
// the file's bytes) and MakeMlp, what LoadPolicy does. Documented error: policy::CheckpointError
// naming the file.
//
// Input: the first byte picks the mode. Odd: the rest is a whole file (magic, version, size,
// checksum). Even: the rest is a payload, framed with a valid header and checksum first, so that
// mutations reach the payload's reader instead of stopping at the checksum.
// Invariants: a checkpoint that decodes encodes, and that decodes to the same bytes again; its
// network is built and (when small) run once on a zero observation.
#include <vector>

#include "autodig/policy/checkpoint.h"
#include "fuzz_util.h"

namespace {
constexpr char kMagic[8] = {'A', 'U', 'T', 'O', 'D', 'I', 'G', 'P'};
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace autodig::policy;
  if (size == 0) return 0;
  const std::string_view rest = autodig::fuzz::AsText(data + 1, size - 1);
  const std::string bytes = (data[0] & 1)
                                ? std::string(rest)
                                : FramePayload(kMagic, kCheckpointVersion, std::string(rest));
  Checkpoint c;
  try {
    c = DecodeCheckpoint(bytes, autodig::fuzz::kInputName);
  } catch (const CheckpointError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
    return 0;
  }
  const std::string encoded = EncodeCheckpoint(c);
  const Checkpoint back = DecodeCheckpoint(encoded, "re-encoded");
  FUZZ_CHECK(EncodeCheckpoint(back) == encoded, "checkpoint changes in a round trip");
  // What LoadPolicy hands the deployment: the network, run once.
  const Mlp mlp = MakeMlp(c);
  std::vector<float> obs(std::size_t(mlp.obs_dim()), 0.0f), act(std::size_t(mlp.act_dim()));
  if (mlp.NumParams(mlp.layer_sizes()) < (1u << 16)) mlp.Forward(obs.data(), act.data());
  return 0;
}

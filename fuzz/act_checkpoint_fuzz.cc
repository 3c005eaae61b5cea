// ACT checkpoints (policy/act/act_checkpoint.h, torch-free): act::DecodeActCheckpoint
// (ReadActCheckpoint on the file's bytes; its model config is YAML inside the payload).
// Documented error: policy::CheckpointError naming the file. What ActPolicy then does with the
// tensors needs libtorch and is not fuzzed here.
//
// Input: first byte odd, the rest is a whole file; even, the rest is a payload, framed with a
// valid header and checksum first. Invariant: a checkpoint that decodes encodes, and decodes
// to the same bytes again.
#include "autodig/act/act_checkpoint.h"
#include "fuzz_util.h"

namespace {
constexpr char kMagic[8] = {'A', 'U', 'T', 'O', 'D', 'I', 'G', 'A'};
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace autodig::act;
  if (size == 0) return 0;
  const std::string_view rest = autodig::fuzz::AsText(data + 1, size - 1);
  const std::string bytes = (data[0] & 1) ? std::string(rest)
                                          : autodig::policy::FramePayload(
                                                kMagic, kActCheckpointVersion, std::string(rest));
  ActCheckpoint c;
  try {
    c = DecodeActCheckpoint(bytes, autodig::fuzz::kInputName);
  } catch (const CheckpointError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
    return 0;
  }
  const std::string encoded = EncodeActCheckpoint(c);
  const ActCheckpoint back = DecodeActCheckpoint(encoded, "re-encoded");
  FUZZ_CHECK(EncodeActCheckpoint(back) == encoded, "checkpoint changes in a round trip");
  return 0;
}

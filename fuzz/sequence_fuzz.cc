// Recorded terrain sequences (perception/sequence.h): perception::DecodeSequence (ReadSequence
// on the file's bytes). Documented error: perception::SequenceError naming the file.
// Invariant: a sequence that decodes encodes, and decodes to the same bytes again.
#include "autodig/perception/sequence.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace autodig::perception;
  const std::string bytes(autodig::fuzz::AsText(data, size));
  Sequence s;
  try {
    s = DecodeSequence(bytes, autodig::fuzz::kInputName);
  } catch (const SequenceError& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
    return 0;
  }
  const std::string encoded = EncodeSequence(s);
  const Sequence back = DecodeSequence(encoded, "re-encoded");
  FUZZ_CHECK(EncodeSequence(back) == encoded, "sequence changes in a round trip");
  return 0;
}

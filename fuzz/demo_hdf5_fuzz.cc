// HDF5 demonstration episodes (training/demo_dataset.h): training::ReadDemoFromMemory, ReadDemo's
// checks on the bytes of a file (libhdf5's core driver, no temp file). Documented error:
// std::runtime_error naming the file. libhdf5 itself is Debian's (not instrumented): a crash
// inside it still shows, a memory error it does not trap does not.
#include <stdexcept>

#include "autodig/training/demo_dataset.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto e = autodig::training::ReadDemoFromMemory(autodig::fuzz::AsText(data, size),
                                                         autodig::fuzz::kInputName);
    FUZZ_CHECK(e.steps() > 0 &&
                   e.images.size() == std::size_t(e.steps()) * e.width * e.height * 3 &&
                   e.qpos.size() == std::size_t(e.steps()) * autodig::training::kDemoProprioDim,
               "an episode that reads has inconsistent sizes");
  } catch (const std::runtime_error& e) {
    FUZZ_CHECK(autodig::fuzz::NamesInput(e.what()), e.what());
  }
  return 0;
}

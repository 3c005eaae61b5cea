// Tests that SoilModel::Step() (sim/soil/src/soil_model.cc) does not allocate: this executable
// replaces the global operator new and counts calls while a dig is stepped.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "autodig/soil/scripted_dig.h"

namespace {
std::atomic<long> g_allocs{0};
std::atomic<bool> g_counting{false};
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting.load()) ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace autodig::soil {
namespace {

TEST(SoilAlloc, StepDoesNotAllocate) {
  SoilModel m(DefaultSoilParams());
  m.ResetLevel(1);
  std::vector<DigKeyframe> keys = PenetrateDragCurl(m, 1.1, 0.25, 0.10);
  const std::vector<DigKeyframe> dump = CarryAndDump(m, keys.back());
  keys.insert(keys.end(), dump.begin() + 1, dump.end());
  const ScriptedPath path(m.params().bucket, keys);
  const int n = int(path.duration() / 0.01);
  std::vector<BucketPose> poses;
  for (int k = 0; k < n; ++k) poses.push_back(path.At(k * 0.01));
  SoilStepResult out;
  double spilled = 0;
  g_counting = true;
  for (const BucketPose& p : poses) {
    m.Step(p, 0.01, &out);
    spilled += out.to_truck_mass;
  }
  g_counting = false;
  EXPECT_EQ(g_allocs.load(), 0);
  EXPECT_GT(spilled, 5.7);  // the run did dig, carry and dump: measured 7.12 kg
}

}  // namespace
}  // namespace autodig::soil

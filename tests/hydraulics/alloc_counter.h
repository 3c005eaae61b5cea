// Counts global allocations so tests can hold control-path functions to "does not allocate".
// The replacement operator new/delete live in actuator_test.cc (one definition per binary).
#pragma once

#include <atomic>
#include <cstddef>

namespace autodig::hydraulics::testing {

extern std::atomic<std::size_t> g_allocations;

// Allocations made while this object was alive.
class AllocationScope {
 public:
  AllocationScope() : start_(g_allocations.load()) {}
  std::size_t count() const { return g_allocations.load() - start_; }

 private:
  std::size_t start_;
};

}  // namespace autodig::hydraulics::testing

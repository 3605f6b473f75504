// The largest single operator-new request made while a probe is alive (allocation_probe.cpp
// replaces the global operator new of the test executable that links it): what the limit tests
// use to show that a hostile size is refused *before* anything that large is allocated.
#pragma once

#include <cstddef>

namespace occ::test {

class AllocationProbe {
 public:
  AllocationProbe();
  ~AllocationProbe();
  AllocationProbe(const AllocationProbe&) = delete;
  AllocationProbe& operator=(const AllocationProbe&) = delete;
  size_t largest() const;  // bytes
};

}  // namespace occ::test

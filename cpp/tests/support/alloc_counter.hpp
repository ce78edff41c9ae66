// Counts heap allocations made while a NoHeap guard is alive. The counting
// malloc/operator new live in alloc_counter.cpp, linked only into the
// no-heap test binary (not into sanitizer builds, which own malloc).
#pragma once

#include <cstddef>

namespace flexctl_test {

/// Allocations seen since counting was last enabled.
std::size_t allocations() noexcept;
void set_counting(bool on) noexcept;

/// RAII: counts allocations in its scope; count() reads them.
class NoHeap {
 public:
  NoHeap() noexcept { set_counting(true); }
  ~NoHeap() { set_counting(false); }
  std::size_t count() const noexcept { return allocations(); }
  NoHeap(const NoHeap&) = delete;
  NoHeap& operator=(const NoHeap&) = delete;
};

}  // namespace flexctl_test

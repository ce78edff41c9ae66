// Counts heap allocations made while a NoHeap guard is alive. The counting
// malloc/operator new live in alloc_counter.cpp, linked only into the
// no-heap test binary (not into sanitizer builds, which own malloc:
// FLEXCTL_NO_ALLOC_COUNTER). allocations_of() is the no-heap cases' one check.
#pragma once

#include <cstddef>
#include <cstdio>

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

/// One controller's no-heap check: exercise(obj) configures, validates, resets and steps it; returns the
/// allocations made anywhere inside. Each test_<stem>.cpp defines its case, void no_heap_<stem>() (float and
/// double), with it; test_no_heap.cpp runs every case of the registry (FLEXCTL_CONTROLLERS). Prints
/// "no_heap NAME: N allocations": tests/test_contract.py checks one such line per core class of its registry,
/// so a case that names the wrong class fails there. Without the counter (a sanitizer build) the exercise still
/// runs, its checks under the sanitizers, and nothing is counted (0).
template <typename Controller, typename Exercise>
std::size_t allocations_of(const char* name, Controller& obj, Exercise exercise) {
#ifdef FLEXCTL_NO_ALLOC_COUNTER
  exercise(obj);
  std::printf("no_heap %s: not counted (FLEXCTL_NO_ALLOC_COUNTER)\n", name);
  return 0;
#else
  std::size_t n = 0;
  {
    NoHeap guard;
    exercise(obj);
    n = guard.count();
  }
  std::printf("no_heap %s: %zu allocations\n", name, n);
  return n;
#endif
}

}  // namespace flexctl_test

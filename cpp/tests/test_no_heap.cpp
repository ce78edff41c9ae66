// The one no-heap test: every controller's case, void no_heap_<stem>() in its test_<stem>.cpp (float and double:
// configure, validate, reset, step, run inside allocations_of(), alloc_counter.hpp), reached through the
// registry (FLEXCTL_CONTROLLERS): a row without its case does not link. Then the counter's own check.
#include <cstdlib>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/flexctl.hpp"

namespace flexctl_test {
#define FLEXCTL_NO_HEAP_DECLARE(stem, Class) void no_heap_##stem();
FLEXCTL_CONTROLLERS(FLEXCTL_NO_HEAP_DECLARE)
#undef FLEXCTL_NO_HEAP_DECLARE
}  // namespace flexctl_test

namespace {

FLEXCTL_TEST(no_heap) {
#define FLEXCTL_NO_HEAP_RUN(stem, Class) ::flexctl_test::no_heap_##stem();
  FLEXCTL_CONTROLLERS(FLEXCTL_NO_HEAP_RUN)
#undef FLEXCTL_NO_HEAP_RUN
#ifndef FLEXCTL_NO_ALLOC_COUNTER
  // The counter itself works: every kind of allocation inside the guard is seen.
  {
    struct alignas(64) Wide {
      double v[8];
    };
    flexctl_test::NoHeap guard;
    int* volatile p = new int(3);
    CHECK(guard.count() == 1u);
    Wide* volatile w = new Wide();
    CHECK(guard.count() == 2u);
    void* volatile q = nullptr;
    CHECK(posix_memalign(const_cast<void**>(&q), 64, 128) == 0);
    CHECK(guard.count() == 3u);
    void* volatile r = std::malloc(16);
    CHECK(guard.count() == 4u);
    delete p;
    delete w;
    std::free(q);
    std::free(r);
  }
#endif
}

}  // namespace

// Minimal test harness of the project's own: FLEXCTL_TEST registers a test,
// CHECK* record failures with file:line. No exceptions (tests build with
// -fno-exceptions -fno-rtti like the core).
#pragma once

#include <cmath>
#include <cstdio>

namespace flexctl_test {

using TestFn = void (*)();

struct Registry {
  static constexpr int kMax = 512;
  const char* names[kMax] = {};
  TestFn fns[kMax] = {};
  int count = 0;
  int failures = 0;
  static Registry& get() {
    static Registry r;
    return r;
  }
};

inline bool add(const char* name, TestFn fn) {
  Registry& r = Registry::get();
  if (r.count < Registry::kMax) {
    r.names[r.count] = name;
    r.fns[r.count] = fn;
    ++r.count;
  }
  return true;
}

inline void fail(const char* file, int line, const char* what) {
  ++Registry::get().failures;
  std::printf("%s:%d: CHECK failed: %s\n", file, line, what);
}

inline bool near(double a, double b, double rel, double abs_tol) {
  return std::fabs(a - b) <= abs_tol + rel * std::fmax(std::fabs(a), std::fabs(b));
}

}  // namespace flexctl_test

#define FLEXCTL_TEST(name)                                                     \
  static void name();                                                          \
  static const bool name##_registered = ::flexctl_test::add(#name, &name);     \
  static void name()

#define CHECK(cond)                                           \
  do {                                                        \
    if (!(cond)) ::flexctl_test::fail(__FILE__, __LINE__, #cond); \
  } while (0)

#define CHECK_NEAR(a, b, rel, abs_tol)                                                     \
  do {                                                                                     \
    const double check_a_ = static_cast<double>(a), check_b_ = static_cast<double>(b);     \
    if (!::flexctl_test::near(check_a_, check_b_, rel, abs_tol)) {                         \
      std::printf("  %s = %.17g, %s = %.17g\n", #a, check_a_, #b, check_b_);               \
      ::flexctl_test::fail(__FILE__, __LINE__, "CHECK_NEAR(" #a ", " #b ")");              \
    }                                                                                      \
  } while (0)

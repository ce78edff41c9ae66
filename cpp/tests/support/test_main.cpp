// Runs every registered FLEXCTL_TEST (or those whose name contains argv[1]).
#include <cstdio>
#include <cstring>

#include "check.hpp"

int main(int argc, char** argv) {
  flexctl_test::Registry& r = flexctl_test::Registry::get();
  int run = 0;
  for (int i = 0; i < r.count; ++i) {
    if (argc > 1 && std::strstr(r.names[i], argv[1]) == nullptr) continue;
    const int before = r.failures;
    r.fns[i]();
    ++run;
    std::printf("[%s] %s\n", r.failures == before ? " ok " : "FAIL", r.names[i]);
  }
  std::printf("%d tests, %d failed checks\n", run, r.failures);
  return (r.failures == 0 && run > 0) ? 0 : 1;
}

// size_probe.cpp - one controller per ELF, for the size table (sizes.py).
//
// FLEXCTL_PROBE_STEM and FLEXCTL_PROBE (set by CMakeLists.txt): a probe of that controller's case in
// cpp/tests/support/bench_cases.hpp (FLEXCTL_SIZE_PROBES_<stem>): g_probe is its <probe>_probe and main() its
// <probe>_main, which configures from volatile values (so nothing constant-folds away), resets and steps;
// without them, the baseline (startup + empty main). What the linker keeps (--gc-sections) beyond the
// baseline is the controller's code and data plus the libm/libgcc routines it calls.
// Never run: built only to be measured.
#include <cstdint>

namespace {
// The probes' volatile inputs and outputs (they cancel out of the differences with the baseline): plain
// internal globals, which share one section anchor (an inline variable would be a section of its own, and
// cost a literal-pool address of its own in every probe); the probes read them through Io.
volatile float g_in = 0.5f;
volatile float g_out = 0.0f;
volatile int g_steps = 3;
struct Io {
  static constexpr volatile float& in = g_in;
  static constexpr volatile float& out = g_out;
  static constexpr volatile int& steps = g_steps;
};
}  // namespace

#ifndef FLEXCTL_PROBE
int main() {
  Io::out = Io::in;
  return Io::steps == 3 ? 0 : 1;
}

#else
#include "bench_cases.hpp"

#define FLEXCTL_PROBE_CAT_(a, b) a##b
#define FLEXCTL_PROBE_CAT(a, b) FLEXCTL_PROBE_CAT_(a, b)
namespace {
struct ProbeLayout {  // the probes use no bench input: the smallest valid sizes
  static constexpr int kInputs = 8;
  static constexpr int kHistory = 1;
  static constexpr int kTableRows = 1;
  static constexpr double kTrajectoryDt = 1e-3;
  static constexpr int kTrajectoryRestart = 0;
};
using Case = flexctl_bench::FLEXCTL_PROBE_CAT(FLEXCTL_PROBE_STEM, _case)<float, ProbeLayout>;
}  // namespace

Case::FLEXCTL_PROBE_CAT(FLEXCTL_PROBE, _probe) g_probe;
int main() { return Case::FLEXCTL_PROBE_CAT(FLEXCTL_PROBE, _main)<Io>(g_probe); }
#endif

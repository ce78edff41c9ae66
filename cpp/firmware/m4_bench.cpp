// m4_bench.cpp - instructions per step() of every controller on a Cortex-M4F (Scalar float), run under
// QEMU mps2-an386 with `-icount shift=0` by bench/m4.py.
//
// Method. QEMU is not cycle-accurate (no pipeline, wait states or flash latency are modelled), so this
// counts instructions, not time. With -icount shift=0 the virtual clock advances exactly 1 ns per
// executed guest instruction, and SysTick (CLKSOURCE = processor clock) counts that virtual clock; a
// SysTick read is an I/O access, after which QEMU's instruction count is exact. The ratio of ticks to
// instructions is not assumed: calibrate() times a loop of a known instruction count (2 per iteration,
// SUBS + BNE) and prints it. Each case runs kSteps steps through a noinline wrapper (input fetch + step,
// the same wrappers as bench/bench.cpp), and an empty wrapper of the same shape is timed the same way;
// bench/m4.py reports (case - empty) / kSteps / (ticks per instruction). Configurations, inputs and step
// bodies are bench/bench.cpp's (the rows of the same names), in float: one definition of them both,
// cpp/tests/support/bench_cases.hpp, with the M4's sizes (M4Layout below).
//
// Output (semihosting console): "calib ticks=T instructions=I", then "case name=NAME steps=S ticks=T"
// per case ("empty" first), then "result=PASS".
//
// The cases are the rows of every controller of FLEXCTL_CONTROLLERS (bench_cases.hpp's FLEXCTL_BENCH_ROWS_OF):
// adding a controller touches that header only.
#include <cstdint>
#include <cstdio>

#include "bench_cases.hpp"

namespace {

using S = float;
struct M4Layout {
  static constexpr int kInputs = 1024;  // pre-generated inputs, cycled
  static constexpr int kHistory = 1024;
  static constexpr int kTableRows = 256;  // bench.cpp's has 4096 rows; the step does not depend on it
  // bench.cpp samples 16384 steps at 1 ms: 77 % of them on the 12.65 s move, the rest after its end. The
  // 64 + kSteps steps here (no restart) get the same mix at dt = 7.9 ms (1601 steps of move, 511 of rest).
  static constexpr double kTrajectoryDt = 7.9e-3;
  static constexpr int kTrajectoryRestart = 0;
};

constexpr int kSteps = 2048;  // steps per case (the SysTick's 24 bits hold 671 M instructions)
volatile S g_sink;

}  // namespace

// The wrappers: noinline, the case's body (the input fetch and step(), as in bench/bench.cpp's step_NAME);
// the empty one fetches the shapers' input only.
extern "C" __attribute__((noinline)) S m4_empty(int i) {
  using Shapers = flexctl_bench::impulse_shaper_case<S, M4Layout>;
  return Shapers::x[i & (Shapers::kInputs - 1)];
}
#define FLEXCTL_BENCH_ROW(stem, row, instance, batch) \
  extern "C" __attribute__((noinline)) S m4_##row(int i) { return flexctl_bench::stem##_case<S, M4Layout>::row(i); }
FLEXCTL_CONTROLLERS(FLEXCTL_BENCH_ROWS_OF)
#undef FLEXCTL_BENCH_ROW

namespace {

struct Case {
  const char* name;
  S (*step)(int);
};
#define FLEXCTL_BENCH_ROW(stem, row, instance, batch) {#row, m4_##row},
const Case kCases[] = {{"empty", m4_empty}, FLEXCTL_CONTROLLERS(FLEXCTL_BENCH_ROWS_OF)};
#undef FLEXCTL_BENCH_ROW

// SysTick (ARMv7-M B3.3): a 24-bit down-counter.
volatile std::uint32_t* const kSystCsr = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t* const kSystRvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t* const kSystCvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);
constexpr std::uint32_t kMask = 0xFFFFFFu;

void systick_start() {
  *kSystRvr = kMask;
  *kSystCvr = 0u;
  *kSystCsr = 0x5u;  // ENABLE | CLKSOURCE = processor clock, no interrupt
}
std::uint32_t ticks_between(std::uint32_t t0, std::uint32_t t1) { return (t0 - t1) & kMask; }

std::uint32_t calibrate(std::uint32_t iterations) {
  const std::uint32_t t0 = *kSystCvr;
  std::uint32_t n = iterations;
  __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
  return ticks_between(t0, *kSystCvr);
}

}  // namespace

int main() {
  if (!flexctl_bench::setup_all<S, M4Layout>()) {
    std::printf("result=FAIL setup\n");
    return 1;
  }
  systick_start();
  const std::uint32_t iterations = 1u << 20;
  std::printf("calib ticks=%lu instructions=%lu\n", static_cast<unsigned long>(calibrate(iterations)),
              static_cast<unsigned long>(2u * iterations));
  for (const Case& c : kCases) {
    S sink = 0.0f;
    for (int i = 0; i < 64; ++i) sink += c.step(i);  // warm state (first-call paths out of the count)
    const std::uint32_t t0 = *kSystCvr;
    for (int i = 0; i < kSteps; ++i) sink += c.step(i);
    const std::uint32_t t1 = *kSystCvr;
    g_sink = sink;
    std::printf("case name=%s steps=%d ticks=%lu\n", c.name, kSteps, static_cast<unsigned long>(ticks_between(t0, t1)));
  }
  std::printf("result=PASS\n");
  return 0;
}

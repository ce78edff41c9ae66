// Native step() latency of every controller: many rounds of steps timed with
// steady_clock; prints one JSON object per controller (ns per step: median and
// worst round, sizeof the instance). `bench_flexctl --callgrind NAME N` runs
// N steps of NAME only, through a noinline step_NAME() for callgrind's
// --toggle-collect (exact instructions per step); `bench_flexctl --callgrind-batch
// NAME N` runs N samples in blocks of kBatch inside a noinline batch_NAME()
// (instructions per sample of the batch path: run() for the shapers, an inlined
// loop of step() for the others). `bench_flexctl --callgrind-all N` runs every
// case both ways (one callgrind process, its per-function inclusive costs read
// by bench/run.py). The ops of every case are counted in bench/run.py.
//
// The cases (configurations, inputs, step bodies) are those of cpp/firmware/m4_bench.cpp too, defined once
// in cpp/tests/support/bench_cases.hpp. Adding a controller: its case there, then a BENCH_STEP_AND_BATCH
// line and a kEntries row here.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "bench_cases.hpp"

namespace {

struct HostLayout {
  static constexpr int kInputs = 1 << 16;  // too many for a branch predictor to learn
  static constexpr int kHistory = 1 << 14;
  static constexpr int kTableRows = 4096;
  static constexpr double kTrajectoryDt = 1e-3;
  static constexpr int kTrajectoryRestart = 1 << 14;  // 77 % of the steps on the 12.65 s move, the rest after it
};
using C = flexctl_bench::BenchCases<double, HostLayout>;
constexpr int kInputs = C::kInputs;
constexpr int kBatch = 1024;  // samples per run() call in the batch measurement
static_assert(kInputs % kBatch == 0, "batches start on a multiple of kBatch");

double g_y[kBatch];
volatile double g_sink;

}  // namespace

// One step each (C's body: the input fetch and step()), kept out of line so callgrind can toggle on exactly
// it; and its batch: kBatch samples through run() (the shapers), starting at input i...
#define BENCH_STEP(name) \
  extern "C" __attribute__((noinline)) double step_##name(int i) { return C::name(i); }
#define BENCH_RUN_BATCH(name, shaper)                                    \
  extern "C" __attribute__((noinline)) double batch_##name(int i) {      \
    C::shaper.run(C::x + (i & (kInputs - kBatch)), g_y, kBatch);         \
    return g_y[kBatch - 1];                                              \
  }
// ... or kBatch steps with the body inlined into one loop (what _core's run() does for these controllers).
#define BENCH_STEP_AND_BATCH(name)                                     \
  BENCH_STEP(name)                                                     \
  extern "C" __attribute__((noinline)) double batch_##name(int i) {    \
    double sum = 0.0;                                                  \
    for (int k = 0; k < kBatch; ++k) sum += C::name(i + k);            \
    return sum;                                                        \
  }
BENCH_STEP(impulse_shaper_zvd)
BENCH_RUN_BATCH(impulse_shaper_zvd, shaper_zvd)
BENCH_STEP(impulse_shaper_5split)
BENCH_RUN_BATCH(impulse_shaper_5split, shaper_5split)
BENCH_STEP_AND_BATCH(smcpe_1x4)
BENCH_STEP_AND_BATCH(smcpe_3x2)
BENCH_STEP_AND_BATCH(mirror_descent_ism_3)
BENCH_STEP_AND_BATCH(repetitive_learning_smc_3x100)
BENCH_STEP_AND_BATCH(time_optimal_trajectory)
BENCH_STEP_AND_BATCH(preisach_g32_m4)
BENCH_STEP_AND_BATCH(preisach_g32_m16)
BENCH_STEP_AND_BATCH(preisach_g128_m32)
BENCH_STEP_AND_BATCH(cnia_g32_m16)
BENCH_STEP_AND_BATCH(cnia_g128_m32)
BENCH_STEP_AND_BATCH(state_feedback_4)
BENCH_STEP_AND_BATCH(command_table_5)

namespace {

struct Entry {
  const char* name;
  double (*step)(int);
  std::size_t size;
  double (*batch)(int);  // kBatch samples through run(), or null
};

const Entry kEntries[] = {
    {"impulse_shaper_zvd", step_impulse_shaper_zvd, sizeof(C::Shaper), batch_impulse_shaper_zvd},
    {"impulse_shaper_5split", step_impulse_shaper_5split, sizeof(C::Shaper), batch_impulse_shaper_5split},
    {"smcpe_1x4", step_smcpe_1x4, sizeof(C::Smcpe14), batch_smcpe_1x4},
    {"smcpe_3x2", step_smcpe_3x2, sizeof(C::Smcpe32), batch_smcpe_3x2},
    {"mirror_descent_ism_3", step_mirror_descent_ism_3, sizeof(C::Md3), batch_mirror_descent_ism_3},
    {"time_optimal_trajectory", step_time_optimal_trajectory, sizeof(C::Trajectory), batch_time_optimal_trajectory},
    {"preisach_g32_m4", step_preisach_g32_m4, sizeof(C::Preisach32), batch_preisach_g32_m4},
    {"preisach_g32_m16", step_preisach_g32_m16, sizeof(C::Preisach32), batch_preisach_g32_m16},
    {"preisach_g128_m32", step_preisach_g128_m32, sizeof(C::Preisach128), batch_preisach_g128_m32},
    {"cnia_g32_m16", step_cnia_g32_m16, sizeof(C::Cnia), batch_cnia_g32_m16},
    {"cnia_g128_m32", step_cnia_g128_m32, sizeof(C::Cnia), batch_cnia_g128_m32},
    {"repetitive_learning_smc_3x100", step_repetitive_learning_smc_3x100, sizeof(C::Rlsmc3), batch_repetitive_learning_smc_3x100},
    {"state_feedback_4", step_state_feedback_4, sizeof(C::Sf4), batch_state_feedback_4},
    {"command_table_5", step_command_table_5, sizeof(C::Ct5), batch_command_table_5},
};

void time_entry(const Entry& e, int rounds, int per_round) {
  std::vector<double> ns(rounds);
  double sink = 0.0;
  for (int i = 0; i < per_round * 10; ++i) sink += e.step(i);  // warm up
  int k = 0;
  for (int r = 0; r < rounds; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < per_round; ++i) sink += e.step(k++);
    const auto t1 = std::chrono::steady_clock::now();
    ns[r] = std::chrono::duration<double, std::nano>(t1 - t0).count() / per_round;
  }
  g_sink = sink;
  std::sort(ns.begin(), ns.end());
  std::printf("{\"name\": \"%s\", \"native_ns\": %.3f, \"native_worst_ns\": %.3f, \"p99_ns\": %.3f, \"sizeof\": %zu}\n",
              e.name, ns[rounds / 2], ns[rounds - 1], ns[(rounds * 99) / 100], e.size);
}

}  // namespace

int main(int argc, char** argv) {
  if (!C::setup()) std::abort();
  if (argc >= 3 && std::strcmp(argv[1], "--callgrind-all") == 0) {  // every step_ and batch_ in one process
    const int n = std::atoi(argv[2]);
    double sink = 0.0;
    for (const Entry& e : kEntries) {
      for (int i = 0; i < n; ++i) sink += e.step(i);
      for (int i = 0; e.batch != nullptr && i < n; i += kBatch) sink += e.batch(i);
    }
    g_sink = sink;
    return 0;
  }
  const bool cg = argc >= 4 && std::strcmp(argv[1], "--callgrind") == 0;
  const bool cg_batch = argc >= 4 && std::strcmp(argv[1], "--callgrind-batch") == 0;
  if (cg || cg_batch) {
    const int n = std::atoi(argv[3]);
    for (const Entry& e : kEntries) {
      if (std::strcmp(e.name, argv[2]) != 0) continue;
      double sink = 0.0;
      if (cg) {
        for (int i = 0; i < n; ++i) sink += e.step(i);
      } else if (e.batch != nullptr) {
        for (int i = 0; i < n; i += kBatch) sink += e.batch(i);
      } else {
        return 2;
      }
      g_sink = sink;
      return 0;
    }
    return 2;
  }
  const int rounds = argc >= 2 ? std::atoi(argv[1]) : 2000;
  for (const Entry& e : kEntries) time_entry(e, rounds, 256);
  return 0;
}

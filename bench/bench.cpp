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
// in cpp/tests/support/bench_cases.hpp, one per controller of FLEXCTL_CONTROLLERS: the wrappers and the
// kEntries table below expand that registry's rows, so adding a controller touches that header only.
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
using S = double;
constexpr int kInputs = HostLayout::kInputs;
constexpr int kBatch = 1024;  // samples per run() call in the batch measurement
static_assert(kInputs % kBatch == 0, "batches start on a multiple of kBatch");

double g_y[kBatch];
volatile double g_sink;

}  // namespace

// One step each (the case's body: the input fetch and step()), kept out of line so callgrind can toggle on
// exactly it; and its batch (the row's batch kind): kBatch samples through run(), starting at input i...
#define BENCH_BATCH_run(K, row, instance)                   \
  K::instance.run(K::x + (i & (kInputs - kBatch)), g_y, kBatch); \
  return g_y[kBatch - 1];
// ... or kBatch steps with the body inlined into one loop (what _core's run() does for these controllers).
#define BENCH_BATCH_loop(K, row, instance)              \
  double sum = 0.0;                                     \
  for (int k = 0; k < kBatch; ++k) sum += K::row(i + k); \
  return sum;
#define FLEXCTL_BENCH_ROW(stem, row, instance, batch)                                         \
  extern "C" __attribute__((noinline)) double step_##row(int i) {                             \
    return flexctl_bench::stem##_case<S, HostLayout>::row(i);                                 \
  }                                                                                           \
  extern "C" __attribute__((noinline)) double batch_##row(int i) {                            \
    using K = flexctl_bench::stem##_case<S, HostLayout>;                                      \
    BENCH_BATCH_##batch(K, row, instance)                                                     \
  }
FLEXCTL_CONTROLLERS(FLEXCTL_BENCH_ROWS_OF)
#undef FLEXCTL_BENCH_ROW

namespace {

struct Entry {
  const char* name;
  double (*step)(int);
  std::size_t size;
  double (*batch)(int);  // kBatch samples of the batch path
};

#define FLEXCTL_BENCH_ROW(stem, row, instance, batch) \
  {#row, step_##row, sizeof(flexctl_bench::stem##_case<S, HostLayout>::instance), batch_##row},
const Entry kEntries[] = {FLEXCTL_CONTROLLERS(FLEXCTL_BENCH_ROWS_OF)};
#undef FLEXCTL_BENCH_ROW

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
  if (!flexctl_bench::setup_all<S, HostLayout>()) std::abort();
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

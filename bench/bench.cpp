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
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "flexctl/cnia_inverse.hpp"
#include "flexctl/command_table.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "flexctl/mirror_descent_ism.hpp"
#include "flexctl/preisach_model.hpp"
#include "flexctl/repetitive_learning_smc.hpp"
#include "flexctl/smcpe.hpp"
#include "flexctl/state_feedback.hpp"
#include "flexctl/time_optimal_trajectory.hpp"
#include "random.hpp"

namespace {

using Shaper = flexctl::ImpulseShaper<double, 16, 4096>;
constexpr int kBatch = 1024;  // samples per run() call in the batch measurement
using Smcpe14 = flexctl::Smcpe<double, 1, 4>;
using Smcpe32 = flexctl::Smcpe<double, 3, 2>;
using Md3 = flexctl::MirrorDescentIsm<double, 3>;

using Trajectory = flexctl::TimeOptimalTrajectory<double>;
// The binding's capacities (MaxShapes 512, MaxGrid 8192); the seed's shape: 3 axes, N = 100, m = 2
// (span 1 s), dt = 1 ms, alpha = 5, T = 10 s (199 grid points in the support).
using Rlsmc3 = flexctl::RepetitiveLearningSmc<double, 3, 512, 8192>;

Shaper g_shaper;        // ZVD, split delays: 5 taps
Shaper g_shaper5;       // five impulses at fractional delays: 10 taps
Trajectory g_traj;
Trajectory::Derivatives g_traj_out;  // every derivative is stored: none can be optimised away
Smcpe14 g_smcpe14;
Smcpe32 g_smcpe32;
Md3 g_md3;  // l1 loss, exact Sign; random inputs put w = eta - zeta on both sides of the ball
Rlsmc3 g_rlsmc;

constexpr int kInputs = 1 << 16;  // pre-generated inputs, cycled; too many for a branch predictor to learn
double g_x[kInputs];
double g_y[kBatch];
Smcpe14::Measured g_x14[kInputs / 8];
Smcpe14::Desired g_xd14[kInputs / 8];
Smcpe32::Measured g_x32[kInputs / 8];
Smcpe32::Desired g_xd32[kInputs / 8];
Md3::Vector g_md_in[kInputs / 8][5];  // x1, x2, x1_ref, x2_ref, x2_ref_dot
Rlsmc3::Vector g_e3[kInputs / 8];
Rlsmc3::Vector g_ed3[kInputs / 8];
volatile double g_sink;
// StateFeedback nx = 4, nu = ny = 1, observer form; CommandTable 4096 x 5, repeat (bench/run.py: the same).
using Sf4 = flexctl::StateFeedback<double, 4, 1, 1>;
using Ct5 = flexctl::CommandTable<double, 4096, 5>;
Sf4 g_sf4;
Ct5 g_ct5;
Sf4::Output g_sf_y[kInputs / 8];
Sf4::State g_sf_xr[kInputs / 8];
Sf4::Input g_sf_uff[kInputs / 8];

// Preisach/CNIA: the table and the input histories of bench/run.py (no randomness: the same on both
// sides). E[i][j] = d + d^2 with d = (i - j) / (G - 1) over [-1, 2] (mass on the diagonal and a uniform
// density). Inputs: nested reversals of decaying amplitude, `depth` of them, then a restart at full
// amplitude that wipes the memory out; 6 samples along every branch.
using Preisach32 = flexctl::PreisachModel<double, 32, 64>;
using Preisach128 = flexctl::PreisachModel<double, 128, 64>;
using Cnia = flexctl::CniaInverse<double>;
Preisach32 g_p32_m4, g_p32_m16, g_c32_m16;
Preisach128 g_p128_m32, g_c128_m32;
Cnia g_cnia32, g_cnia128;
constexpr int kHistory = 1 << 14;
double g_h4[kHistory], g_h16[kHistory], g_h32[kHistory];
double g_f32_m16[kHistory], g_f128_m32[kHistory];  // desired outputs: the model's outputs on that history

double nested_input(int k, int depth) {
  const int branch = k / 6, along = k % 6;
  auto extremum = [depth](int b) {
    const int r = b % depth;
    const double amp = 1.45 * (1.0 - double(r) / double(depth + 1));
    return 0.5 + ((b & 1) ? -amp : amp);
  };
  const double a = extremum(branch), b = extremum(branch + 1);
  return a + (b - a) * (along + 1) / 6.0;
}

template <int MaxGrid, int MaxMemory>
void setup_preisach(flexctl::PreisachModel<double, MaxGrid, MaxMemory>& p, int grid, int max_memory) {
  using P = flexctl::PreisachModel<double, MaxGrid, MaxMemory>;
  static typename P::Config c;
  c = typename P::Config{};
  c.grid = grid;
  c.u_min = -1.0;
  c.u_max = 2.0;
  c.max_memory = max_memory;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < i; ++j) {
      const double d = double(i - j) / double(grid - 1);
      c.everett[i * MaxGrid + j] = d + d * d;
    }
  if (!p.configure(c).ok()) std::abort();
}

template <class P>
void desired_outputs(P& p, const double* u, double* f) {
  for (int k = 0; k < kHistory; ++k) f[k] = p.apply(u[k]);
  p.reset();
}

// Same designs as bench/run.py: ZVD for a 2 Hz mode at 1 kHz (split delays).
void setup(flexctl_test::Rng& rng) {
  Shaper::Config sc;
  sc.count = 3;
  sc.amplitudes = {0.25, 0.5, 0.25};
  sc.times = {0.0, 0.25, 0.5};
  sc.times[1] = 0.2503;  // a delay between samples: split taps
  sc.times[2] = 0.5006;
  sc.dt = 1e-3;
  if (!g_shaper.configure(sc).ok()) std::abort();
  Shaper::Config s5;  // 5 impulses, every delay between samples (bench/run.py builds the same)
  s5.count = 5;
  s5.amplitudes = {0.1, 0.2, 0.4, 0.2, 0.1};
  s5.times = {0.0003, 0.1207, 0.2411, 0.3615, 0.4819};
  s5.dt = 1e-3;
  if (!g_shaper5.configure(s5).ok() || g_shaper5.tap_count() != 10) std::abort();
  Smcpe14::Config c14;
  c14.dt = 1e-3;
  c14.surface << 1.0, 3.0, 3.0;
  c14.P << 1.0;
  c14.k << 0.5;
  c14.eps << 0.1;
  c14.B << 1.0;
  if (!g_smcpe14.configure(c14).ok()) std::abort();
  Smcpe32::Config c32;
  c32.dt = 1e-3;
  c32.surface << 30.0, 30.0, 30.0;
  c32.P << 10.0, 10.0, 10.0;
  c32.k << 1.0, 2.0, 3.0;
  c32.eps << 0.05, 0.05, 0.05;
  c32.B << 2.0, 0.1, 0.0, 0.1, 1.5, 0.2, 0.0, 0.2, 1.0;
  if (!g_smcpe32.configure(c32).ok()) std::abort();
  Md3::Config cm;  // bench/run.py uses the same
  cm.dt = 1e-3;
  cm.radius = 0.6;
  cm.theta = 0.1;
  cm.c0 = 0.8;
  cm.c1 = 0.1;
  cm.c2 = 0.1;
  cm.rho = 0.2;
  cm.u_min = -10.0;
  cm.u_max = 10.0;
  if (!g_md3.configure(cm).ok()) std::abort();
  Rlsmc3::Config rc;  // bench/run.py builds the same
  rc.dt = 1e-3;
  rc.period = 10.0;
  rc.n_shapes = 100;
  rc.alpha = 5;
  rc.kernel_slope = 2.0;
  rc.Lambda.setConstant(30.0);
  rc.Gamma.setConstant(30.0);
  rc.Q.setConstant(1.0);
  rc.K << 100.0, 350.0, 380.0;
  rc.K_L << 150.0, 850.0, 950.0;
  rc.delta.setConstant(0.01);
  rc.u_min.setConstant(-50.0);
  rc.u_max.setConstant(50.0);
  if (!g_rlsmc.configure(rc).ok() || g_rlsmc.support_points() != 199) std::abort();
  Trajectory::Config tc;  // the two-mass TO-SMCPE profile: D = 1, I = 2, |u| <= 1, gamma = 20
  tc.distance = 1.0;
  tc.inertia = 2.0;
  tc.u_max = 1.0;
  tc.gamma = 20.0;
  tc.dt = 1e-3;
  if (!g_traj.configure(tc).ok()) std::abort();
  for (int k = 0; k < kHistory; ++k) {
    g_h4[k] = nested_input(k, 4);
    g_h16[k] = nested_input(k, 16);
    g_h32[k] = nested_input(k, 32);
  }
  setup_preisach(g_p32_m4, 32, 4);
  setup_preisach(g_p32_m16, 32, 16);
  setup_preisach(g_p128_m32, 128, 32);
  setup_preisach(g_c32_m16, 32, 64);
  setup_preisach(g_c128_m32, 128, 64);
  desired_outputs(g_c32_m16, g_h16, g_f32_m16);
  desired_outputs(g_c128_m32, g_h32, g_f128_m32);
  Cnia::Config cc;  // rel_eps = 0.2 % of the span
  if (!g_cnia32.configure(cc).ok() || !g_cnia128.configure(cc).ok()) std::abort();
  for (double& v : g_x) v = rng.normal();
  for (int i = 0; i < kInputs / 8; ++i) {
    for (int j = 0; j < 4; ++j) g_x14[i](0, j) = 0.1 * rng.normal();
    for (int j = 0; j < 5; ++j) g_xd14[i](0, j) = 0.1 * rng.normal();
    for (int r = 0; r < 3; ++r) {
      for (int j = 0; j < 2; ++j) g_x32[i](r, j) = 0.1 * rng.normal();
      for (int j = 0; j < 3; ++j) g_xd32[i](r, j) = 0.1 * rng.normal();
      g_e3[i](r) = 1e-3 * rng.normal();
      g_ed3[i](r) = 1e-2 * rng.normal();
    }
    for (Md3::Vector& v : g_md_in[i])
      for (int j = 0; j < 3; ++j) v(j) = 0.3 * rng.normal();
    g_sf_y[i](0) = 0.1 * rng.normal();
    for (int j = 0; j < 4; ++j) g_sf_xr[i](j) = 0.1 * rng.normal();
    g_sf_uff[i](0) = 0.1 * rng.normal();
  }
  Sf4::Config sfc;
  sfc.A << 0.9, 0.1, 0.0, 0.0, -0.1, 0.9, 0.0, 0.0, 0.0, 0.0, 0.8, 0.2, 0.0, 0.0, -0.2, 0.8;
  sfc.B << 0.0, 0.1, 0.0, 0.05;
  sfc.C << 1.0, 0.0, 1.0, 0.0;
  sfc.K << 0.5, 0.2, 0.3, 0.1;
  sfc.L << 0.3, 0.1, 0.2, 0.05;
  sfc.u_min = -1.0;
  sfc.u_max = 1.0;
  if (!g_sf4.configure(sfc).ok()) std::abort();
  static Ct5::Config ctc;  // 160 kB: static
  for (int i = 0; i < 4096; ++i)
    for (int j = 0; j < 5; ++j) ctc.table[i][j] = rng.normal();
  ctc.rows = 4096;
  ctc.end = flexctl::End::Repeat;
  ctc.dt = 2e-4;
  if (!g_ct5.configure(ctc).ok()) std::abort();
}

}  // namespace

// One step each, kept out of line so callgrind can toggle on exactly it.
// ops 11: 5 taps, 5 mul + 4 add, clamp 2 (bench/run.py shaper_ops)
extern "C" __attribute__((noinline)) double step_impulse_shaper_zvd(int i) { return g_shaper.step(g_x[i & (kInputs - 1)]); }
// ops 21: 10 taps, 10 mul + 9 add, clamp 2 (bench/run.py shaper_ops)
extern "C" __attribute__((noinline)) double step_impulse_shaper_5split(int i) {
  return g_shaper5.step(g_x[i & (kInputs - 1)]);
}
// kBatch samples through run(), starting at input i (kInputs is a multiple of kBatch).
extern "C" __attribute__((noinline)) double batch_impulse_shaper_zvd(int i) {
  g_shaper.run(g_x + (i & (kInputs - kBatch)), g_y, kBatch);
  return g_y[kBatch - 1];
}
extern "C" __attribute__((noinline)) double batch_impulse_shaper_5split(int i) {
  g_shaper5.run(g_x + (i & (kInputs - kBatch)), g_y, kBatch);
  return g_y[kBatch - 1];
}
// ops 30: e 4, s 3 mul + 3 add, xi 3 mul + 2 add, sat 3, w 5, xhat 2, d 1, u 1 + clamp 2, B^-1 d 1 (smcpe_ops)
inline double body_smcpe_1x4(int i) {
  const int j = i & (kInputs / 8 - 1);
  return g_smcpe14.step(g_x14[j], g_xd14[j])(0);
}
// ops 72: 3 x 19 per coordinate + B^-1 d 9 mul + 6 add (bench/run.py smcpe_ops)
inline double body_smcpe_3x2(int i) {
  const int j = i & (kInputs / 8 - 1);
  return g_smcpe32.step(g_x32[j], g_xd32[j])(0);
}

// ops 108 (bench/run.py MIRROR_DESCENT_OPS: errors, a, P(w), H(w) a, s, Sign, k_t, u, zeta)
inline double body_mirror_descent_ism_3(int i) {
  const Md3::Vector* in = g_md_in[i & (kInputs / 8 - 1)];
  return g_md3.step(in[0], in[1], in[2], in[3], in[4])(0);
}

// Steps through the whole period (every phase, learning steps included), learning all along.
// ops 1954.8: kernel 3S + trapezoid 3 x 2S (S = 199) + law and learning (repetitive_learning_ops)
inline double body_repetitive_learning_smc_3x100(int i) {
  const int j = i & (kInputs / 8 - 1);
  return g_rlsmc.step(g_e3[j], g_ed3[j])(0);
}

// Restarts every 2^14 steps so that both phases and the rest after the end are sampled.
// ops 12: t = k dt, phase test, tau, x 4, v 2, sign 3 (bench/run.py TRAJECTORY_OPS)
inline double body_time_optimal_trajectory(int i) {
  if ((i & 16383) == 0) g_traj.reset();
  g_traj_out = g_traj.step();
  return 0.0;
}

// ops 66: u = u_ff - K (x_hat - x_ref) 12 + clamp 2, x_hat' = A x_hat + B u + L (y - C x_hat) 52 (state_feedback_ops)
inline double body_state_feedback_4(int i) {
  const int j = i & (kInputs / 8 - 1);
  return g_sf4.step(g_sf_y[j], g_sf_xr[j], g_sf_uff[j])(0);
}
// ops 8: the row index 3 + the 5 values moved (bench/run.py COMMAND_TABLE_OPS)
inline double body_command_table_5(int) { return g_ct5.step()(0); }

// Preisach apply() along the nested histories; CNIA step() (trials, then the commit) on the outputs of
// such a history (memory up to 16 / 32 extrema, the capacity of 64 never full: no merge).
// ops 31 for every Preisach row: one bilinear Everett value (23) + 4, a reversal 1 step in 6 (PREISACH_OPS)
inline double body_preisach_g32_m4(int i) { return g_p32_m4.apply(g_h4[i & (kHistory - 1)]); }
inline double body_preisach_g32_m16(int i) {
  return g_p32_m16.apply(g_h16[i & (kHistory - 1)]);
}
inline double body_preisach_g128_m32(int i) {
  return g_p128_m32.apply(g_h32[i & (kHistory - 1)]);
}
// ops 2 + 37 per trial (the measured mean) + one apply() 31 (bench/run.py cnia_ops)
inline double body_cnia_g32_m16(int i) {
  return g_cnia32.step(g_c32_m16, g_f32_m16[i & (kHistory - 1)]);
}
inline double body_cnia_g128_m32(int i) {
  return g_cnia128.step(g_c128_m32, g_f128_m32[i & (kHistory - 1)]);
}

// The step wrappers of the cases above (one step, out of line, for --toggle-collect) and their batch:
// kBatch steps with the body inlined into one loop (what _core's run() does for these controllers), for
// callgrind's batch_instructions.
#define BENCH_STEP_AND_BATCH(name)                                                   \
  extern "C" __attribute__((noinline)) double step_##name(int i) { return body_##name(i); } \
  extern "C" __attribute__((noinline)) double batch_##name(int i) {                  \
    double sum = 0.0;                                                                \
    for (int k = 0; k < kBatch; ++k) sum += body_##name(i + k);                      \
    return sum;                                                                      \
  }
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
    {"impulse_shaper_zvd", step_impulse_shaper_zvd, sizeof(Shaper), batch_impulse_shaper_zvd},
    {"impulse_shaper_5split", step_impulse_shaper_5split, sizeof(Shaper), batch_impulse_shaper_5split},
    {"smcpe_1x4", step_smcpe_1x4, sizeof(Smcpe14), batch_smcpe_1x4},
    {"smcpe_3x2", step_smcpe_3x2, sizeof(Smcpe32), batch_smcpe_3x2},
    {"mirror_descent_ism_3", step_mirror_descent_ism_3, sizeof(Md3), batch_mirror_descent_ism_3},
    {"time_optimal_trajectory", step_time_optimal_trajectory, sizeof(Trajectory), batch_time_optimal_trajectory},
    {"preisach_g32_m4", step_preisach_g32_m4, sizeof(Preisach32), batch_preisach_g32_m4},
    {"preisach_g32_m16", step_preisach_g32_m16, sizeof(Preisach32), batch_preisach_g32_m16},
    {"preisach_g128_m32", step_preisach_g128_m32, sizeof(Preisach128), batch_preisach_g128_m32},
    {"cnia_g32_m16", step_cnia_g32_m16, sizeof(Cnia), batch_cnia_g32_m16},
    {"cnia_g128_m32", step_cnia_g128_m32, sizeof(Cnia), batch_cnia_g128_m32},
    {"repetitive_learning_smc_3x100", step_repetitive_learning_smc_3x100, sizeof(Rlsmc3), batch_repetitive_learning_smc_3x100},
    {"state_feedback_4", step_state_feedback_4, sizeof(Sf4), batch_state_feedback_4},
    {"command_table_5", step_command_table_5, sizeof(Ct5), batch_command_table_5},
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
  flexctl_test::Rng rng(20261212);
  setup(rng);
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

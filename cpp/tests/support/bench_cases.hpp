// bench_cases.hpp - the one definition of every controller's benchmark case, shared by the host bench
// (bench/bench.cpp: Scalar double, timed and counted by callgrind), the Cortex-M4F bench
// (cpp/firmware/m4_bench.cpp: Scalar float, counted under QEMU -icount) and the Cortex-M4F size probes
// (cpp/firmware/size_probe.cpp). One case per controller of FLEXCTL_CONTROLLERS (flexctl/flexctl.hpp): the
// struct <stem>_case<S, Layout>, which the benches reach through that registry (bench_rows below), so a
// controller without its case does not compile. A case holds:
//
//   static bool setup();       its configurations and pre-generated inputs (its own seeded generator,
//                              random.hpp, so that no case's inputs depend on another's)
//   static S <row>(int i);     one body per row: input i's fetch and one step (each bench wraps it in its
//                              own noinline function); the rows are the sizes of the controller measured
//   <probe>_probe, <probe>_main<Io>(g_probe): a size probe (the probed type, and the body of a main() that
//                              configures it from Io's volatile values and steps it; always_inline, so that
//                              the probe's main() is that body, as if written out in size_probe.cpp)
//
// and two one-line lists beside it: the rows FLEXCTL_BENCH_ROWS_<stem>(R), R(stem, row, instance, batch), where
// batch is the C++ batch path of the row, `run` (the instance's run() over the scalar inputs x) or `loop`
// (kBatch steps of the body inlined into one loop); and the size probes FLEXCTL_SIZE_PROBES_<stem>(P),
// P(probe) (cpp/firmware/CMakeLists.txt reads these lines: keep each on one line). What differs between the builds is the Layout argument:
//
//   struct Layout {
//     static constexpr int kInputs;             // random inputs, cycled (a power of 2, a multiple of 8)
//     static constexpr int kHistory;            // Preisach/CNIA input histories (a power of 2)
//     static constexpr int kTableRows;          // CommandTable rows (the step does not depend on it)
//     static constexpr double kTrajectoryDt;    // TimeOptimalTrajectory dt
//     static constexpr int kTrajectoryRestart;  // reset() every that many steps (a power of 2), 0: never
//   };
//
// The trajectory body returns traj_out(0): were traj_out never read, the compiler would drop the stores to
// it and, with them, the derivatives (the host row counted 26 instructions, the phase bookkeeping only,
// until this header replaced its own copy of the case).
//
// Declare the Layout in the bench's unnamed namespace: the cases then have internal linkage and their
// instances are plain internal globals, as if written out in the bench .cpp.
//
// Adding a controller (for the bench, this file only): its case struct, its FLEXCTL_BENCH_ROWS_ and
// FLEXCTL_SIZE_PROBES_ lines; then the host bench, the M4 bench and the size probes measure it, and
// tests/test_bench.py and tests/test_firmware.py fail until it has its rows (and its ops, bench/run.py).
//
// Firmware rules: no heap (the large Configs are function statics), no exceptions, RTTI or iostreams.
#pragma once

#include "flexctl/flexctl.hpp"
#include "random.hpp"

namespace flexctl_bench {

/// The smcpe_1x4 case: the surface (lambda + 1)^3 (C = 1, 3, 3), P = 1, k = 0.5, eps = 0.1, B = 1, dt = 1 ms, the
/// default limits (the no-heap test runs the same configuration).
template <class Config>
Config smcpe_1x4_config() {
  using S = decltype(Config{}.dt);
  Config c;
  c.dt = S(1e-3);
  c.surface << S(1.0), S(3.0), S(3.0);
  c.P << S(1.0);
  c.k << S(0.5);
  c.eps << S(0.1);
  c.B << S(1.0);
  return c;
}

/// The repetitive-learning case: three axes, N = 100 hat functions, kernel slope m = 2 (span 1 s),
/// alpha = 5, T = 10 s at dt = 1 ms (199 grid points in the support), the gains of the robot demo. For any
/// capacities (the no-heap test runs the same shape at <3, 128, 2048>).
template <class Config>
Config repetitive_learning_config() {
  using S = decltype(Config{}.dt);
  Config rc;
  rc.dt = S(1e-3);
  rc.period = S(10.0);
  rc.n_shapes = 100;
  rc.alpha = 5;
  rc.kernel_slope = S(2.0);
  rc.Lambda.setConstant(S(30.0));
  rc.Gamma.setConstant(S(30.0));
  rc.Q.setConstant(S(1.0));
  rc.K << S(100.0), S(350.0), S(380.0);
  rc.K_L << S(150.0), S(850.0), S(950.0);
  rc.delta.setConstant(S(0.01));
  rc.u_min.setConstant(S(-50.0));
  rc.u_max.setConstant(S(50.0));
  return rc;
}

/// The project's seed (random.hpp); each case draws from its own generator, seeded with it plus the case's
/// offset, so that no case's inputs depend on the draws of another.
constexpr std::uint64_t kSeed = 20261212;

/// The sizes every case shares (from the Layout).
template <class Layout>
struct Sizes {
  static constexpr int kInputs = Layout::kInputs;
  static constexpr int kSmall = kInputs / 8;  // inputs of the vector cases
  static constexpr int kHistory = Layout::kHistory;
  static constexpr int kTableRows = Layout::kTableRows;
  static_assert((kInputs & (kInputs - 1)) == 0 && kInputs >= 8 && (kHistory & (kHistory - 1)) == 0, "powers of 2");
};

// -- ImpulseShaper ---------------------------------------------------------------------------------------------------
#define FLEXCTL_BENCH_ROWS_impulse_shaper(R) R(impulse_shaper, impulse_shaper_zvd, zvd, run) R(impulse_shaper, impulse_shaper_5split, split5, run)
#define FLEXCTL_SIZE_PROBES_impulse_shaper(P) P(impulse_shaper)
template <class S, class Layout>
struct impulse_shaper_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  using Shaper = flexctl::ImpulseShaper<S, 16, 4096>;
  static inline Shaper zvd;     // ZVD, split delays: 5 taps
  static inline Shaper split5;  // five impulses at fractional delays: 10 taps
  static inline S x[B::kInputs];  // too many inputs for a branch predictor to learn (on the host)

  static bool setup() {
    // ZVD for a 2 Hz mode at 1 kHz, the delays between samples (split taps).
    typename Shaper::Config sc;
    sc.count = 3;
    const double a3[3] = {0.25, 0.5, 0.25}, t3[3] = {0.0, 0.2503, 0.5006};
    for (int i = 0; i < 3; ++i) sc.amplitudes[i] = S(a3[i]), sc.times[i] = S(t3[i]);
    sc.dt = S(1e-3);
    typename Shaper::Config s5;  // 5 impulses, every delay between samples
    s5.count = 5;
    const double a5[5] = {0.1, 0.2, 0.4, 0.2, 0.1}, t5[5] = {0.0003, 0.1207, 0.2411, 0.3615, 0.4819};
    for (int i = 0; i < 5; ++i) s5.amplitudes[i] = S(a5[i]), s5.times[i] = S(t5[i]);
    s5.dt = S(1e-3);
    flexctl_test::Rng rng(kSeed);
    for (S& v : x) v = S(rng.normal());
    return zvd.configure(sc).ok() && split5.configure(s5).ok() && split5.tap_count() == 10;
  }
  // ops 11: 5 taps, 5 mul + 4 add, clamp 2 (shaper_ops)
  static S impulse_shaper_zvd(int i) { return zvd.step(x[i & (B::kInputs - 1)]); }
  // ops 21: 10 taps, 10 mul + 9 add, clamp 2 (shaper_ops)
  static S impulse_shaper_5split(int i) { return split5.step(x[i & (B::kInputs - 1)]); }

  using impulse_shaper_probe = flexctl::ImpulseShaper<float, 8, 2048>;
  template <class Io>
  [[gnu::always_inline]] static int impulse_shaper_main(impulse_shaper_probe& g_probe) {
    typename impulse_shaper_probe::Config c;
    c.count = 2;
    c.amplitudes[0] = Io::in;
    c.amplitudes[1] = Io::in;
    c.times[1] = Io::in;
    c.dt = 1e-3f;
    if (!g_probe.configure(c).ok()) return 1;
    g_probe.reset(Io::in);
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.step(Io::in);
    return 0;
  }
};

// -- Smcpe -----------------------------------------------------------------------------------------------------------
#define FLEXCTL_BENCH_ROWS_smcpe(R) R(smcpe, smcpe_1x4, s14, loop) R(smcpe, smcpe_3x2, s32, loop)
#define FLEXCTL_SIZE_PROBES_smcpe(P) P(smcpe_1x4) P(smcpe_3x2)
template <class S, class Layout>
struct smcpe_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  using Smcpe14 = flexctl::Smcpe<S, 1, 4>;
  using Smcpe32 = flexctl::Smcpe<S, 3, 2>;
  static inline Smcpe14 s14;
  static inline Smcpe32 s32;
  static inline typename Smcpe14::Measured x14[B::kSmall];
  static inline typename Smcpe14::Desired xd14[B::kSmall];
  static inline typename Smcpe32::Measured x32[B::kSmall];
  static inline typename Smcpe32::Desired xd32[B::kSmall];

  static bool setup() {
    typename Smcpe32::Config c32;
    c32.dt = S(1e-3);
    c32.surface << S(30.0), S(30.0), S(30.0);
    c32.P << S(10.0), S(10.0), S(10.0);
    c32.k << S(1.0), S(2.0), S(3.0);
    c32.eps << S(0.05), S(0.05), S(0.05);
    c32.B << S(2.0), S(0.1), S(0.0), S(0.1), S(1.5), S(0.2), S(0.0), S(0.2), S(1.0);
    flexctl_test::Rng rng(kSeed + 1);
    for (int i = 0; i < B::kSmall; ++i) {
      for (int j = 0; j < 4; ++j) x14[i](0, j) = S(0.1 * rng.normal());
      for (int j = 0; j < 5; ++j) xd14[i](0, j) = S(0.1 * rng.normal());
      for (int r = 0; r < 3; ++r) {
        for (int j = 0; j < 2; ++j) x32[i](r, j) = S(0.1 * rng.normal());
        for (int j = 0; j < 3; ++j) xd32[i](r, j) = S(0.1 * rng.normal());
      }
    }
    return s14.configure(smcpe_1x4_config<typename Smcpe14::Config>()).ok() && s32.configure(c32).ok();
  }
  // ops 30: e 4, s 3 mul + 3 add, xi 3 mul + 2 add, sat 3, w 5, xhat 2, d 1, u 1 + clamp 2, B^-1 d 1 (smcpe_ops)
  static S smcpe_1x4(int i) {
    const int j = i & (B::kSmall - 1);
    return s14.step(x14[j], xd14[j])(0);
  }
  // ops 72: 3 x 19 per coordinate + B^-1 d 9 mul + 6 add (smcpe_ops)
  static S smcpe_3x2(int i) {
    const int j = i & (B::kSmall - 1);
    return s32.step(x32[j], xd32[j])(0);
  }

  template <class Probe, class Io>
  [[gnu::always_inline]] static int probe_main(Probe& g_probe) {
    const float v = Io::in;  // Eigen takes const Scalar&, not volatile
    typename Probe::Config c;
    c.dt = 1e-3f;
    c.surface.setConstant(6.0f * v);  // lambda^3 + 3 lambda^2 + 3 lambda + 3 (1x4) or lambda + 3 (3x2): Hurwitz
    c.P.setConstant(v);
    c.k.setConstant(v);
    c.eps.setConstant(v);
    c.B.diagonal().setConstant(v);
    if (!g_probe.configure(c).ok()) return 1;
    g_probe.reset();
    const typename Probe::Measured x = Probe::Measured::Constant(v);
    const typename Probe::Desired xd = Probe::Desired::Constant(v);
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.step(x, xd)(0);
    return 0;
  }
  using smcpe_1x4_probe = flexctl::Smcpe<float, 1, 4>;
  using smcpe_3x2_probe = flexctl::Smcpe<float, 3, 2>;
  template <class Io>
  [[gnu::always_inline]] static int smcpe_1x4_main(smcpe_1x4_probe& g_probe) { return probe_main<smcpe_1x4_probe, Io>(g_probe); }
  template <class Io>
  [[gnu::always_inline]] static int smcpe_3x2_main(smcpe_3x2_probe& g_probe) { return probe_main<smcpe_3x2_probe, Io>(g_probe); }
};

// -- TimeOptimalTrajectory -------------------------------------------------------------------------------------------
#define FLEXCTL_BENCH_ROWS_time_optimal_trajectory(R) R(time_optimal_trajectory, time_optimal_trajectory, traj, loop)
#define FLEXCTL_SIZE_PROBES_time_optimal_trajectory(P) P(time_optimal_trajectory)
template <class S, class Layout>
struct time_optimal_trajectory_case : Sizes<Layout> {
  using Trajectory = flexctl::TimeOptimalTrajectory<S>;
  static inline Trajectory traj;
  static inline typename Trajectory::Derivatives traj_out;  // every derivative stored, and read back

  static bool setup() {
    typename Trajectory::Config tc;  // the two-mass TO-SMCPE profile: D = 1, I = 2, |u| <= 1, gamma = 20
    tc.distance = S(1.0);
    tc.inertia = S(2.0);
    tc.u_max = S(1.0);
    tc.gamma = S(20.0);
    tc.dt = S(Layout::kTrajectoryDt);
    return traj.configure(tc).ok();
  }
  // Restarts every kTrajectoryRestart steps (if not 0) so that both phases and the rest after the end of
  // the move are sampled. ops 12: t = k dt, phase test, tau, x 4, v 2, sign 3 (TRAJECTORY_OPS)
  static S time_optimal_trajectory(int i) {
    if constexpr (Layout::kTrajectoryRestart != 0) {
      if ((i & (Layout::kTrajectoryRestart - 1)) == 0) traj.reset();
    } else {
      (void)i;
    }
    traj_out = traj.step();
    return traj_out(0);
  }

  using time_optimal_trajectory_probe = flexctl::TimeOptimalTrajectory<float>;
  template <class Io>
  [[gnu::always_inline]] static int time_optimal_trajectory_main(time_optimal_trajectory_probe& g_probe) {
    typename time_optimal_trajectory_probe::Config c;
    c.distance = Io::in;
    c.inertia = Io::in;
    c.u_max = Io::in;
    c.dt = 1e-3f;
    if (!g_probe.configure(c).ok()) return 1;
    g_probe.reset();
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.step()(0);
    return 0;
  }
};

// -- MirrorDescentIsm ------------------------------------------------------------------------------------------------
#define FLEXCTL_BENCH_ROWS_mirror_descent_ism(R) R(mirror_descent_ism, mirror_descent_ism_3, md3, loop)
#define FLEXCTL_SIZE_PROBES_mirror_descent_ism(P) P(mirror_descent_ism_3)
template <class S, class Layout>
struct mirror_descent_ism_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  using Md3 = flexctl::MirrorDescentIsm<S, 3>;
  static inline Md3 md3;  // l1 loss, exact Sign; random inputs put w = eta - zeta on both sides of the ball
  static inline typename Md3::Vector md_in[B::kSmall][5];  // x1, x2, x1_ref, x2_ref, x2_ref_dot

  static bool setup() {
    typename Md3::Config cm;
    cm.dt = S(1e-3);
    cm.radius = S(0.6);
    cm.theta = S(0.1);
    cm.c0 = S(0.8);
    cm.c1 = S(0.1);
    cm.c2 = S(0.1);
    cm.rho = S(0.2);
    cm.u_min = S(-10.0);
    cm.u_max = S(10.0);
    flexctl_test::Rng rng(kSeed + 3);
    for (int i = 0; i < B::kSmall; ++i)
      for (typename Md3::Vector& v : md_in[i])
        for (int j = 0; j < 3; ++j) v(j) = S(0.3 * rng.normal());
    return md3.configure(cm).ok();
  }
  // ops 108 (MIRROR_DESCENT_OPS: errors, a, P(w), H(w) a, s, Sign, k_t, u, zeta)
  static S mirror_descent_ism_3(int i) {
    const typename Md3::Vector* in = md_in[i & (B::kSmall - 1)];
    return md3.step(in[0], in[1], in[2], in[3], in[4])(0);
  }

  using mirror_descent_ism_3_probe = flexctl::MirrorDescentIsm<float, 3>;  // runtime loss: both losses and Signs kept
  template <class Io>
  [[gnu::always_inline]] static int mirror_descent_ism_3_main(mirror_descent_ism_3_probe& g_probe) {
    const float v = Io::in;
    typename mirror_descent_ism_3_probe::Config c;
    c.dt = 1e-3f;
    c.radius = v;
    c.theta = v;
    c.c0 = v;
    c.rho = v;
    c.loss = Io::steps > 2 ? flexctl::Loss::Eps : flexctl::Loss::L1;
    c.eps = v;
    c.boundary = v;
    if (!g_probe.configure(c).ok()) return 1;
    g_probe.reset();
    const typename mirror_descent_ism_3_probe::Vector x = mirror_descent_ism_3_probe::Vector::Constant(v);
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.step(x, x, x, x, x)(0);
    return 0;
  }
};

// -- RepetitiveLearningSmc -------------------------------------------------------------------------------------------
#define FLEXCTL_BENCH_ROWS_repetitive_learning_smc(R) R(repetitive_learning_smc, repetitive_learning_smc_3x100, rlsmc, loop)
#define FLEXCTL_SIZE_PROBES_repetitive_learning_smc(P) P(repetitive_learning_smc)
template <class S, class Layout>
struct repetitive_learning_smc_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  // The binding's capacities (MaxShapes 512, MaxGrid 8192); the paper's shape: 3 axes, N = 100, m = 2
  // (span 1 s), dt = 1 ms, alpha = 5, T = 10 s (199 grid points in the support).
  using Rlsmc3 = flexctl::RepetitiveLearningSmc<S, 3, 512, 8192>;
  static inline Rlsmc3 rlsmc;
  static inline typename Rlsmc3::Vector e3[B::kSmall], ed3[B::kSmall];

  static bool setup() {
    flexctl_test::Rng rng(kSeed + 4);
    for (int i = 0; i < B::kSmall; ++i)
      for (int r = 0; r < 3; ++r) {
        e3[i](r) = S(1e-3 * rng.normal());
        ed3[i](r) = S(1e-2 * rng.normal());
      }
    return rlsmc.configure(repetitive_learning_config<typename Rlsmc3::Config>()).ok() && rlsmc.support_points() == 199;
  }
  // Steps through the whole period (every phase, learning steps included), learning all along.
  // ops 1954.8: kernel 3S + trapezoid 3 x 2S (S = 199) + law and learning (repetitive_learning_ops)
  static S repetitive_learning_smc_3x100(int i) {
    const int j = i & (B::kSmall - 1);
    return rlsmc.step(e3[j], ed3[j])(0);
  }

  using repetitive_learning_smc_probe = flexctl::RepetitiveLearningSmc<float, 3, 32, 256>;
  template <class Io>
  [[gnu::always_inline]] static int repetitive_learning_smc_main(repetitive_learning_smc_probe& g_probe) {
    const float v = Io::in;
    typename repetitive_learning_smc_probe::Config c;
    c.dt = 1e-3f;
    c.period = 2.0f * v;  // 1 s: 1000 steps, 200 grid points at alpha = 5
    c.n_shapes = 20;
    c.alpha = 5;
    c.kernel_slope = 8.0f * v;
    c.Lambda.setConstant(v);
    c.Gamma.setConstant(v);
    c.Q.setConstant(v);
    c.K.setConstant(v);
    c.K_L.setConstant(v);
    c.delta.setConstant(v);
    if (!g_probe.configure(c).ok()) return 1;
    g_probe.reset(Io::steps == 3);
    const typename repetitive_learning_smc_probe::Vector e = repetitive_learning_smc_probe::Vector::Constant(v);
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.step(e, e)(0);
    return 0;
  }
};

// -- Preisach and Cnia: the input histories, the tables and the size probes' model ----------------------------------
/// The input histories of bench/run.py (no randomness: the same on both sides): nested reversals of
/// decaying amplitude, `depth` of them, then a restart at full amplitude that wipes the memory out;
/// 6 samples along every branch. Computed in double, then rounded to S.
template <class S>
S nested_input(int k, int depth) {
  const int branch = k / 6, along = k % 6;
  auto extremum = [depth](int b) {
    const int r = b % depth;
    const double amp = 1.45 * (1.0 - double(r) / double(depth + 1));
    return 0.5 + ((b & 1) ? -amp : amp);
  };
  const double a = extremum(branch), b = extremum(branch + 1);
  return S(a + (b - a) * (along + 1) / 6.0);
}

/// E[i][j] = d + d^2 with d = (i - j) / (G - 1) over [-1, 2] (mass on the diagonal and a uniform density).
template <class S, int MaxGrid, int MaxMemory>
bool setup_preisach(flexctl::Preisach<S, MaxGrid, MaxMemory>& p, int grid, int max_memory) {
  using P = flexctl::Preisach<S, MaxGrid, MaxMemory>;
  static typename P::Config c;  // 64 kB at G = 128: static
  c = typename P::Config{};
  c.grid = grid;
  c.u_min = S(-1.0);
  c.u_max = S(2.0);
  c.max_memory = max_memory;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < i; ++j) {
      const S d = S(i - j) / S(grid - 1);
      c.everett[i * MaxGrid + j] = d + d * d;
    }
  return p.configure(c).ok();
}

/// The size probes' model: Preisach<float, 16, 16>, the 1 KiB table filled at run time (as from a calibration).
using PreisachProbe = flexctl::Preisach<float, 16, 16>;
template <class Io>
[[gnu::always_inline]] inline bool configure_probe_model(PreisachProbe& model) {
  PreisachProbe::Config c;
  c.grid = 16;
  c.u_max = 1.0f;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < i; ++j) c.everett[i * 16 + j] = Io::in * float((i - j) * (i - j));
  if (!model.configure(c).ok()) return false;
  model.reset(Io::in);
  return true;
}

#define FLEXCTL_BENCH_ROWS_preisach(R) R(preisach, preisach_g32_m4, p32_m4, loop) R(preisach, preisach_g32_m16, p32_m16, loop) R(preisach, preisach_g128_m32, p128_m32, loop)
#define FLEXCTL_SIZE_PROBES_preisach(P) P(preisach)
template <class S, class Layout>
struct preisach_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  using Preisach32 = flexctl::Preisach<S, 32, 64>;
  using Preisach128 = flexctl::Preisach<S, 128, 64>;
  static inline Preisach32 p32_m4, p32_m16;
  static inline Preisach128 p128_m32;
  static inline S h4[B::kHistory], h16[B::kHistory], h32[B::kHistory];  // input histories of depth 4, 16, 32

  static bool setup() {
    for (int k = 0; k < B::kHistory; ++k) {
      h4[k] = nested_input<S>(k, 4);
      h16[k] = nested_input<S>(k, 16);
      h32[k] = nested_input<S>(k, 32);
    }
    return setup_preisach(p32_m4, 32, 4) && setup_preisach(p32_m16, 32, 16) && setup_preisach(p128_m32, 128, 32);
  }
  // apply() along the nested histories.
  // ops 31 for every row: one bilinear Everett value (23) + 4, a reversal 1 step in 6 (PREISACH_OPS)
  static S preisach_g32_m4(int i) { return p32_m4.apply(h4[i & (B::kHistory - 1)]); }
  static S preisach_g32_m16(int i) { return p32_m16.apply(h16[i & (B::kHistory - 1)]); }
  static S preisach_g128_m32(int i) { return p128_m32.apply(h32[i & (B::kHistory - 1)]); }

  using preisach_probe = PreisachProbe;
  template <class Io>
  [[gnu::always_inline]] static int preisach_main(preisach_probe& g_probe) {
    if (!configure_probe_model<Io>(g_probe)) return 1;
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.apply(Io::in);
    return 0;
  }
};

#define FLEXCTL_BENCH_ROWS_cnia(R) R(cnia, cnia_g32_m16, cnia32, loop) R(cnia, cnia_g128_m32, cnia128, loop)
#define FLEXCTL_SIZE_PROBES_cnia(P) P(cnia)
template <class S, class Layout>
struct cnia_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  using Cnia = flexctl::Cnia<S>;
  // The models inverted (memory capacity 64, never full on these histories: no merge), and the desired
  // outputs: the models' outputs on the nested histories of depth 16 and 32.
  static inline flexctl::Preisach<S, 32, 64> c32_m16;
  static inline flexctl::Preisach<S, 128, 64> c128_m32;
  static inline Cnia cnia32, cnia128;
  static inline S f32_m16[B::kHistory], f128_m32[B::kHistory];

  static bool setup() {
    bool ok = setup_preisach(c32_m16, 32, 64) && setup_preisach(c128_m32, 128, 64);
    for (int k = 0; k < B::kHistory; ++k) {
      f32_m16[k] = nested_input<S>(k, 16);
      f128_m32[k] = nested_input<S>(k, 32);
    }
    for (int k = 0; k < B::kHistory; ++k) {
      f32_m16[k] = c32_m16.apply(f32_m16[k]);
      f128_m32[k] = c128_m32.apply(f128_m32[k]);
    }
    c32_m16.reset();
    c128_m32.reset();
    typename Cnia::Config cc;  // rel_eps = 0.2 % of the span
    return ok && cnia32.configure(cc).ok() && cnia128.configure(cc).ok();
  }
  // step() (trials, then the commit) on the outputs of a nested history (memory up to 16 / 32 extrema).
  // ops 2 + 37 per trial (the measured mean) + one apply() 31 (cnia_ops)
  static S cnia_g32_m16(int i) { return cnia32.step(c32_m16, f32_m16[i & (B::kHistory - 1)]); }
  static S cnia_g128_m32(int i) { return cnia128.step(c128_m32, f128_m32[i & (B::kHistory - 1)]); }

  // g_probe is the model; the inverse beside it.
  using cnia_probe = PreisachProbe;
  static inline flexctl::Cnia<float> probe_inverse;
  template <class Io>
  [[gnu::always_inline]] static int cnia_main(cnia_probe& g_probe) {
    if (!configure_probe_model<Io>(g_probe) || !probe_inverse.configure(flexctl::Cnia<float>::Config{}).ok()) return 1;
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.apply(Io::in) + probe_inverse.step(g_probe, Io::in);
    return 0;
  }
};

// -- StateFeedback ---------------------------------------------------------------------------------------------------
#define FLEXCTL_BENCH_ROWS_state_feedback(R) R(state_feedback, state_feedback_4, sf4, loop)
#define FLEXCTL_SIZE_PROBES_state_feedback(P) P(state_feedback_4)
template <class S, class Layout>
struct state_feedback_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  using Sf4 = flexctl::StateFeedback<S, 4, 1, 1>;  // nx = 4, nu = ny = 1, observer form
  using Vec1 = Eigen::Matrix<S, 1, 1>;
  using Vec4 = Eigen::Matrix<S, 4, 1>;
  static inline Sf4 sf4;
  static inline Vec1 sf_y[B::kSmall], sf_uff[B::kSmall];
  static inline Vec4 sf_xr[B::kSmall];

  static bool setup() {
    flexctl_test::Rng rng(kSeed + 7);
    for (int i = 0; i < B::kSmall; ++i) {
      sf_y[i](0) = S(0.1 * rng.normal());
      for (int j = 0; j < 4; ++j) sf_xr[i](j) = S(0.1 * rng.normal());
      sf_uff[i](0) = S(0.1 * rng.normal());
    }
    typename Sf4::Config sfc;
    sfc.A << S(0.9), S(0.1), S(0.0), S(0.0), S(-0.1), S(0.9), S(0.0), S(0.0), S(0.0), S(0.0), S(0.8), S(0.2), S(0.0),
        S(0.0), S(-0.2), S(0.8);
    sfc.B << S(0.0), S(0.1), S(0.0), S(0.05);
    sfc.C << S(1.0), S(0.0), S(1.0), S(0.0);
    sfc.K << S(0.5), S(0.2), S(0.3), S(0.1);
    sfc.L << S(0.3), S(0.1), S(0.2), S(0.05);
    sfc.u_min = S(-1.0);
    sfc.u_max = S(1.0);
    return sf4.configure(sfc).ok();
  }
  // ops 66: u = u_ff - K (x_hat - x_ref) 12 + clamp 2, x_hat' = A x_hat + B u + L (y - C x_hat) 52
  // (state_feedback_ops)
  static S state_feedback_4(int i) {
    const int j = i & (B::kSmall - 1);
    return sf4.step(sf_y[j], sf_xr[j], sf_uff[j])(0);
  }

  using state_feedback_4_probe = flexctl::StateFeedback<float, 4, 1, 1>;  // observer form (the bench shape)
  template <class Io>
  [[gnu::always_inline]] static int state_feedback_4_main(state_feedback_4_probe& g_probe) {
    const float v = Io::in;
    typename state_feedback_4_probe::Config c;
    c.A = Eigen::Matrix<float, 4, 4>::Identity() * v;
    c.B.setConstant(v);
    c.C.setConstant(v);
    c.K.setConstant(v);
    c.L.setConstant(v);
    c.u_min = -v;
    c.u_max = v;
    if (!g_probe.configure(c).ok()) return 1;
    g_probe.reset();
    const Eigen::Matrix<float, 1, 1> y = Eigen::Matrix<float, 1, 1>::Constant(v);
    const Eigen::Matrix<float, 4, 1> xr = Eigen::Matrix<float, 4, 1>::Constant(v);
    const Eigen::Matrix<float, 1, 1> uff = Eigen::Matrix<float, 1, 1>::Constant(v);
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.step(y, xr, uff)(0);
    return 0;
  }
};

// -- CommandTable ----------------------------------------------------------------------------------------------------
#define FLEXCTL_BENCH_ROWS_command_table(R) R(command_table, command_table_5, ct5, loop)
#define FLEXCTL_SIZE_PROBES_command_table(P) P(command_table_5)
template <class S, class Layout>
struct command_table_case : Sizes<Layout> {
  using B = Sizes<Layout>;
  using Ct5 = flexctl::CommandTable<S, B::kTableRows, 5>;  // kTableRows x 5, repeat
  static inline Ct5 ct5;

  static bool setup() {
    static typename Ct5::Config ctc;  // 160 kB at 4096 rows: static
    flexctl_test::Rng rng(kSeed + 8);
    for (int i = 0; i < B::kTableRows; ++i)
      for (int j = 0; j < 5; ++j) ctc.table[i][j] = S(rng.normal());
    ctc.rows = B::kTableRows;
    ctc.end = flexctl::End::Repeat;
    ctc.dt = S(2e-4);
    return ct5.configure(ctc).ok();
  }
  // ops 8: the row index 3 + the 5 values moved (COMMAND_TABLE_OPS)
  static S command_table_5(int) { return ct5.step()(0); }

  using command_table_5_probe = flexctl::CommandTable<float, 256, 5>;  // 5 kB table in the instance (.bss)
  template <class Io>
  [[gnu::always_inline]] static int command_table_5_main(command_table_5_probe& g_probe) {
    static typename command_table_5_probe::Config c;  // the table, filled at run time (as from a design download)
    for (int i = 0; i < 256; ++i)
      for (int j = 0; j < 5; ++j) c.table[i][j] = Io::in * float(i + j);
    c.rows = 256;
    c.end = Io::steps > 2 ? flexctl::End::Repeat : flexctl::End::Hold;
    c.dt = 2e-4f;
    if (!g_probe.configure(c).ok()) return 1;
    g_probe.reset();
    for (int i = 0; i < Io::steps; ++i) Io::out = g_probe.step()(4);
    return 0;
  }
};

// -- The registry's cases --------------------------------------------------------------------------------------------
/// FLEXCTL_CONTROLLERS(FLEXCTL_BENCH_ROWS_OF) expands FLEXCTL_BENCH_ROW(stem, row, instance, batch), which the bench
/// defines, for every row of every controller of the registry, in its order (a controller without its
/// FLEXCTL_BENCH_ROWS_<stem> line does not compile).
#define FLEXCTL_BENCH_ROWS_OF(stem, Class) FLEXCTL_BENCH_ROWS_##stem(FLEXCTL_BENCH_ROW)

/// Configures every controller's case and fills its inputs; false if any configuration is rejected.
template <class S, class Layout>
bool setup_all() {
  bool ok = true;
#define FLEXCTL_BENCH_SETUP_(stem, Class) ok = stem##_case<S, Layout>::setup() && ok;
  FLEXCTL_CONTROLLERS(FLEXCTL_BENCH_SETUP_)
#undef FLEXCTL_BENCH_SETUP_
  return ok;
}

}  // namespace flexctl_bench

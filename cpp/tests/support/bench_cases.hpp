// bench_cases.hpp - the one definition of every controller's benchmark case, shared by the host bench
// (bench/bench.cpp: Scalar double, timed and counted by callgrind) and the Cortex-M4F bench
// (cpp/firmware/m4_bench.cpp: Scalar float, counted under QEMU -icount): the configurations, the
// pre-generated inputs (the project's seeded generator, random.hpp) and the body of one step of each case
// (the input fetch and the step), which each bench wraps in its own noinline function. bench/run.py builds
// the same designs for the Python rows. What differs between the two builds is the Layout argument:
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
// Declare the Layout in the bench's unnamed namespace: BenchCases<S, Layout> then has internal linkage and
// its instances are plain internal globals, as if written out in the bench .cpp.
//
// Adding a controller (one place for both benches): its instance and input arrays here, its configuration
// in setup() (new random inputs drawn after the existing ones, so that every other case keeps its inputs),
// and a body named after the case; then a wrapper line and a case-list row in bench.cpp and in m4_bench.cpp
// (and its ops in bench/run.py).
//
// Firmware rules: no heap (the large Configs are function statics), no exceptions, RTTI or iostreams.
#pragma once

#include "flexctl/cnia.hpp"
#include "flexctl/command_table.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "flexctl/mirror_descent_ism.hpp"
#include "flexctl/preisach.hpp"
#include "flexctl/repetitive_learning_smc.hpp"
#include "flexctl/smcpe.hpp"
#include "flexctl/state_feedback.hpp"
#include "flexctl/time_optimal_trajectory.hpp"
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

template <class S, class Layout>
struct BenchCases {
  static constexpr int kInputs = Layout::kInputs;
  static constexpr int kSmall = kInputs / 8;  // inputs of the vector cases
  static constexpr int kHistory = Layout::kHistory;
  static constexpr int kTableRows = Layout::kTableRows;
  static_assert((kInputs & (kInputs - 1)) == 0 && kInputs >= 8 && (kHistory & (kHistory - 1)) == 0, "powers of 2");

  using Shaper = flexctl::ImpulseShaper<S, 16, 4096>;
  using Smcpe14 = flexctl::Smcpe<S, 1, 4>;
  using Smcpe32 = flexctl::Smcpe<S, 3, 2>;
  using Md3 = flexctl::MirrorDescentIsm<S, 3>;
  using Trajectory = flexctl::TimeOptimalTrajectory<S>;
  // The binding's capacities (MaxShapes 512, MaxGrid 8192); the paper's shape: 3 axes, N = 100, m = 2
  // (span 1 s), dt = 1 ms, alpha = 5, T = 10 s (199 grid points in the support).
  using Rlsmc3 = flexctl::RepetitiveLearningSmc<S, 3, 512, 8192>;
  using Preisach32 = flexctl::Preisach<S, 32, 64>;
  using Preisach128 = flexctl::Preisach<S, 128, 64>;
  using Cnia = flexctl::Cnia<S>;
  // StateFeedback nx = 4, nu = ny = 1, observer form; CommandTable kTableRows x 5, repeat.
  using Sf4 = flexctl::StateFeedback<S, 4, 1, 1>;
  using Ct5 = flexctl::CommandTable<S, kTableRows, 5>;

  static inline Shaper shaper_zvd;     // ZVD, split delays: 5 taps
  static inline Shaper shaper_5split;  // five impulses at fractional delays: 10 taps
  static inline Smcpe14 smcpe14;
  static inline Smcpe32 smcpe32;
  static inline Md3 md3;  // l1 loss, exact Sign; random inputs put w = eta - zeta on both sides of the ball
  static inline Trajectory traj;
  static inline typename Trajectory::Derivatives traj_out;  // every derivative stored, and read back
  static inline Rlsmc3 rlsmc;
  static inline Preisach32 p32_m4, p32_m16, c32_m16;
  static inline Preisach128 p128_m32, c128_m32;
  static inline Cnia cnia32, cnia128;
  static inline Sf4 sf4;
  static inline Ct5 ct5;

  // Too many inputs for a branch predictor to learn (on the host).
  static inline S x[kInputs];
  static inline typename Smcpe14::Measured x14[kSmall];
  static inline typename Smcpe14::Desired xd14[kSmall];
  static inline typename Smcpe32::Measured x32[kSmall];
  static inline typename Smcpe32::Desired xd32[kSmall];
  static inline typename Md3::Vector md_in[kSmall][5];  // x1, x2, x1_ref, x2_ref, x2_ref_dot
  static inline typename Rlsmc3::Vector e3[kSmall], ed3[kSmall];
  static inline typename Sf4::Output sf_y[kSmall];
  static inline typename Sf4::StateVector sf_xr[kSmall];
  static inline typename Sf4::Input sf_uff[kSmall];
  // Preisach/CNIA input histories of depth 4, 16, 32, and the desired outputs of the CNIA cases (the
  // model's outputs on those histories).
  static inline S h4[kHistory], h16[kHistory], h32[kHistory];
  static inline S f32_m16[kHistory], f128_m32[kHistory];

  // The input histories of bench/run.py (no randomness: the same on both sides): nested reversals of
  // decaying amplitude, `depth` of them, then a restart at full amplitude that wipes the memory out;
  // 6 samples along every branch. Computed in double, then rounded to S.
  static S nested_input(int k, int depth) {
    const int branch = k / 6, along = k % 6;
    auto extremum = [depth](int b) {
      const int r = b % depth;
      const double amp = 1.45 * (1.0 - double(r) / double(depth + 1));
      return 0.5 + ((b & 1) ? -amp : amp);
    };
    const double a = extremum(branch), b = extremum(branch + 1);
    return S(a + (b - a) * (along + 1) / 6.0);
  }

  // E[i][j] = d + d^2 with d = (i - j) / (G - 1) over [-1, 2] (mass on the diagonal and a uniform density).
  template <int MaxGrid, int MaxMemory>
  static bool setup_preisach(flexctl::Preisach<S, MaxGrid, MaxMemory>& p, int grid, int max_memory) {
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

  // Configures every case and fills its inputs; false if any configuration is rejected.
  static bool setup() {
    flexctl_test::Rng rng(20261212);
    bool ok = true;
    // ZVD for a 2 Hz mode at 1 kHz, the delays between samples (split taps).
    typename Shaper::Config sc;
    sc.count = 3;
    const double a3[3] = {0.25, 0.5, 0.25}, t3[3] = {0.0, 0.2503, 0.5006};
    for (int i = 0; i < 3; ++i) sc.amplitudes[i] = S(a3[i]), sc.times[i] = S(t3[i]);
    sc.dt = S(1e-3);
    ok = ok && shaper_zvd.configure(sc).ok();
    typename Shaper::Config s5;  // 5 impulses, every delay between samples
    s5.count = 5;
    const double a5[5] = {0.1, 0.2, 0.4, 0.2, 0.1}, t5[5] = {0.0003, 0.1207, 0.2411, 0.3615, 0.4819};
    for (int i = 0; i < 5; ++i) s5.amplitudes[i] = S(a5[i]), s5.times[i] = S(t5[i]);
    s5.dt = S(1e-3);
    ok = ok && shaper_5split.configure(s5).ok() && shaper_5split.tap_count() == 10;
    ok = ok && smcpe14.configure(smcpe_1x4_config<typename Smcpe14::Config>()).ok();
    typename Smcpe32::Config c32;
    c32.dt = S(1e-3);
    c32.surface << S(30.0), S(30.0), S(30.0);
    c32.P << S(10.0), S(10.0), S(10.0);
    c32.k << S(1.0), S(2.0), S(3.0);
    c32.eps << S(0.05), S(0.05), S(0.05);
    c32.B << S(2.0), S(0.1), S(0.0), S(0.1), S(1.5), S(0.2), S(0.0), S(0.2), S(1.0);
    ok = ok && smcpe32.configure(c32).ok();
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
    ok = ok && md3.configure(cm).ok();
    ok = ok && rlsmc.configure(repetitive_learning_config<typename Rlsmc3::Config>()).ok() &&
         rlsmc.support_points() == 199;
    typename Trajectory::Config tc;  // the two-mass TO-SMCPE profile: D = 1, I = 2, |u| <= 1, gamma = 20
    tc.distance = S(1.0);
    tc.inertia = S(2.0);
    tc.u_max = S(1.0);
    tc.gamma = S(20.0);
    tc.dt = S(Layout::kTrajectoryDt);
    ok = ok && traj.configure(tc).ok();
    for (int k = 0; k < kHistory; ++k) {
      h4[k] = nested_input(k, 4);
      h16[k] = nested_input(k, 16);
      h32[k] = nested_input(k, 32);
    }
    ok = ok && setup_preisach(p32_m4, 32, 4) && setup_preisach(p32_m16, 32, 16) &&
         setup_preisach(p128_m32, 128, 32) && setup_preisach(c32_m16, 32, 64) && setup_preisach(c128_m32, 128, 64);
    for (int k = 0; k < kHistory; ++k) {
      f32_m16[k] = c32_m16.apply(h16[k]);
      f128_m32[k] = c128_m32.apply(h32[k]);
    }
    c32_m16.reset();
    c128_m32.reset();
    typename Cnia::Config cc;  // rel_eps = 0.2 % of the span
    ok = ok && cnia32.configure(cc).ok() && cnia128.configure(cc).ok();
    // The random inputs, in this order (rounded to S from the generator's doubles).
    for (S& v : x) v = S(rng.normal());
    for (int i = 0; i < kSmall; ++i) {
      for (int j = 0; j < 4; ++j) x14[i](0, j) = S(0.1 * rng.normal());
      for (int j = 0; j < 5; ++j) xd14[i](0, j) = S(0.1 * rng.normal());
      for (int r = 0; r < 3; ++r) {
        for (int j = 0; j < 2; ++j) x32[i](r, j) = S(0.1 * rng.normal());
        for (int j = 0; j < 3; ++j) xd32[i](r, j) = S(0.1 * rng.normal());
        e3[i](r) = S(1e-3 * rng.normal());
        ed3[i](r) = S(1e-2 * rng.normal());
      }
      for (typename Md3::Vector& v : md_in[i])
        for (int j = 0; j < 3; ++j) v(j) = S(0.3 * rng.normal());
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
    ok = ok && sf4.configure(sfc).ok();
    static typename Ct5::Config ctc;  // 160 kB at 4096 rows: static
    for (int i = 0; i < kTableRows; ++i)
      for (int j = 0; j < 5; ++j) ctc.table[i][j] = S(rng.normal());
    ctc.rows = kTableRows;
    ctc.end = flexctl::End::Repeat;
    ctc.dt = S(2e-4);
    ok = ok && ct5.configure(ctc).ok();
    return ok;
  }

  // The bodies: input i's fetch and one step (inlined into the benches' noinline wrappers).
  // Their ops are counted in bench/run.py (the function named after each).
  // ops 11: 5 taps, 5 mul + 4 add, clamp 2 (shaper_ops)
  static S impulse_shaper_zvd(int i) { return shaper_zvd.step(x[i & (kInputs - 1)]); }
  // ops 21: 10 taps, 10 mul + 9 add, clamp 2 (shaper_ops)
  static S impulse_shaper_5split(int i) { return shaper_5split.step(x[i & (kInputs - 1)]); }
  // ops 30: e 4, s 3 mul + 3 add, xi 3 mul + 2 add, sat 3, w 5, xhat 2, d 1, u 1 + clamp 2, B^-1 d 1 (smcpe_ops)
  static S smcpe_1x4(int i) {
    const int j = i & (kSmall - 1);
    return smcpe14.step(x14[j], xd14[j])(0);
  }
  // ops 72: 3 x 19 per coordinate + B^-1 d 9 mul + 6 add (smcpe_ops)
  static S smcpe_3x2(int i) {
    const int j = i & (kSmall - 1);
    return smcpe32.step(x32[j], xd32[j])(0);
  }
  // ops 108 (MIRROR_DESCENT_OPS: errors, a, P(w), H(w) a, s, Sign, k_t, u, zeta)
  static S mirror_descent_ism_3(int i) {
    const typename Md3::Vector* in = md_in[i & (kSmall - 1)];
    return md3.step(in[0], in[1], in[2], in[3], in[4])(0);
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
  // Steps through the whole period (every phase, learning steps included), learning all along.
  // ops 1954.8: kernel 3S + trapezoid 3 x 2S (S = 199) + law and learning (repetitive_learning_ops)
  static S repetitive_learning_smc_3x100(int i) {
    const int j = i & (kSmall - 1);
    return rlsmc.step(e3[j], ed3[j])(0);
  }
  // Preisach apply() along the nested histories; CNIA step() (trials, then the commit) on the outputs of
  // such a history (memory up to 16 / 32 extrema, the capacity of 64 never full: no merge).
  // ops 31 for every Preisach row: one bilinear Everett value (23) + 4, a reversal 1 step in 6 (PREISACH_OPS)
  static S preisach_g32_m4(int i) { return p32_m4.apply(h4[i & (kHistory - 1)]); }
  static S preisach_g32_m16(int i) { return p32_m16.apply(h16[i & (kHistory - 1)]); }
  static S preisach_g128_m32(int i) { return p128_m32.apply(h32[i & (kHistory - 1)]); }
  // ops 2 + 37 per trial (the measured mean) + one apply() 31 (cnia_ops)
  static S cnia_g32_m16(int i) { return cnia32.step(c32_m16, f32_m16[i & (kHistory - 1)]); }
  static S cnia_g128_m32(int i) { return cnia128.step(c128_m32, f128_m32[i & (kHistory - 1)]); }
  // ops 66: u = u_ff - K (x_hat - x_ref) 12 + clamp 2, x_hat' = A x_hat + B u + L (y - C x_hat) 52
  // (state_feedback_ops)
  static S state_feedback_4(int i) {
    const int j = i & (kSmall - 1);
    return sf4.step(sf_y[j], sf_xr[j], sf_uff[j])(0);
  }
  // ops 8: the row index 3 + the 5 values moved (COMMAND_TABLE_OPS)
  static S command_table_5(int) { return ct5.step()(0); }
};

}  // namespace flexctl_bench

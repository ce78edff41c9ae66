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
// bench/m4.py reports (case - empty) / kSteps / (ticks per instruction). Configurations and input
// kinds are those of bench/bench.cpp (the rows of the same names), in float; inputs from the project's
// seeded generator (cpp/tests/support/random.hpp).
//
// Output (semihosting console): "calib ticks=T instructions=I", then "case name=NAME steps=S ticks=T"
// per case ("empty" first), then "result=PASS".
//
// Adding a controller: a setup block in setup(), a noinline m4_NAME wrapper and a kCases row.
#include <cstdint>
#include <cstdio>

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

using S = float;
using Shaper = flexctl::ImpulseShaper<S, 16, 4096>;
using Smcpe14 = flexctl::Smcpe<S, 1, 4>;
using Smcpe32 = flexctl::Smcpe<S, 3, 2>;
using Md3 = flexctl::MirrorDescentIsm<S, 3>;
using Trajectory = flexctl::TimeOptimalTrajectory<S>;
using Rlsmc3 = flexctl::RepetitiveLearningSmc<S, 3, 512, 8192>;
using Preisach32 = flexctl::PreisachModel<S, 32, 64>;
using Preisach128 = flexctl::PreisachModel<S, 128, 64>;
using Cnia = flexctl::CniaInverse<S>;
using Sf4 = flexctl::StateFeedback<S, 4, 1, 1>;
using Ct5 = flexctl::CommandTable<S, 256, 5>;  // bench.cpp's has 4096 rows; the step does not depend on it

constexpr int kSteps = 2048;  // steps per case (the SysTick's 24 bits hold 671 M instructions)
constexpr int kInputs = 1024;  // pre-generated inputs, cycled
constexpr int kHistory = 1024;

Shaper g_shaper, g_shaper5;
Smcpe14 g_smcpe14;
Smcpe32 g_smcpe32;
Md3 g_md3;
Trajectory g_traj;
Trajectory::Derivatives g_traj_out;
Rlsmc3 g_rlsmc;
Preisach32 g_p32_m4, g_p32_m16, g_c32_m16;
Preisach128 g_p128_m32, g_c128_m32;
Cnia g_cnia32, g_cnia128;
Sf4 g_sf4;
Ct5 g_ct5;

S g_x[kInputs];
Smcpe14::Measured g_x14[kInputs / 8];
Smcpe14::Desired g_xd14[kInputs / 8];
Smcpe32::Measured g_x32[kInputs / 8];
Smcpe32::Desired g_xd32[kInputs / 8];
Md3::Vector g_md_in[kInputs / 8][5];
Rlsmc3::Vector g_e3[kInputs / 8], g_ed3[kInputs / 8];
Sf4::Output g_sf_y[kInputs / 8];
Sf4::State g_sf_xr[kInputs / 8];
Sf4::Input g_sf_uff[kInputs / 8];
S g_h4[kHistory], g_h16[kHistory], g_h32[kHistory], g_f32_m16[kHistory], g_f128_m32[kHistory];
volatile S g_sink;

S nested_input(int k, int depth) {  // bench/bench.cpp's nested reversals
  const int branch = k / 6, along = k % 6;
  auto extremum = [depth](int b) {
    const double amp = 1.45 * (1.0 - double(b % depth) / double(depth + 1));
    return 0.5 + ((b & 1) ? -amp : amp);
  };
  const double a = extremum(branch), b = extremum(branch + 1);
  return S(a + (b - a) * (along + 1) / 6.0);
}

template <int G, int M>
bool setup_preisach(flexctl::PreisachModel<S, G, M>& p, int grid, int max_memory) {
  using P = flexctl::PreisachModel<S, G, M>;
  static typename P::Config c;
  c = typename P::Config{};
  c.grid = grid;
  c.u_min = -1.0f;
  c.u_max = 2.0f;
  c.max_memory = max_memory;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < i; ++j) {
      const S d = S(i - j) / S(grid - 1);
      c.everett[i * G + j] = d + d * d;
    }
  return p.configure(c).ok();
}

bool setup() {
  flexctl_test::Rng rng(20261212);
  bool ok = true;
  Shaper::Config sc;
  sc.count = 3;
  sc.amplitudes[0] = 0.25f;
  sc.amplitudes[1] = 0.5f;
  sc.amplitudes[2] = 0.25f;
  sc.times[1] = 0.2503f;
  sc.times[2] = 0.5006f;
  sc.dt = 1e-3f;
  ok = ok && g_shaper.configure(sc).ok();
  Shaper::Config s5;
  s5.count = 5;
  const S a5[5] = {0.1f, 0.2f, 0.4f, 0.2f, 0.1f}, t5[5] = {0.0003f, 0.1207f, 0.2411f, 0.3615f, 0.4819f};
  for (int i = 0; i < 5; ++i) s5.amplitudes[i] = a5[i], s5.times[i] = t5[i];
  s5.dt = 1e-3f;
  ok = ok && g_shaper5.configure(s5).ok();
  Smcpe14::Config c14;
  c14.dt = 1e-3f;
  c14.surface << 1.0f, 3.0f, 3.0f;
  c14.P << 1.0f;
  c14.k << 0.5f;
  c14.eps << 0.1f;
  c14.B << 1.0f;
  ok = ok && g_smcpe14.configure(c14).ok();
  Smcpe32::Config c32;
  c32.dt = 1e-3f;
  c32.surface << 30.0f, 30.0f, 30.0f;
  c32.P << 10.0f, 10.0f, 10.0f;
  c32.k << 1.0f, 2.0f, 3.0f;
  c32.eps << 0.05f, 0.05f, 0.05f;
  c32.B << 2.0f, 0.1f, 0.0f, 0.1f, 1.5f, 0.2f, 0.0f, 0.2f, 1.0f;
  ok = ok && g_smcpe32.configure(c32).ok();
  Md3::Config cm;
  cm.dt = 1e-3f;
  cm.radius = 0.6f;
  cm.theta = 0.1f;
  cm.c0 = 0.8f;
  cm.c1 = 0.1f;
  cm.c2 = 0.1f;
  cm.rho = 0.2f;
  cm.u_min = -10.0f;
  cm.u_max = 10.0f;
  ok = ok && g_md3.configure(cm).ok();
  Rlsmc3::Config rc;
  rc.dt = 1e-3f;
  rc.period = 10.0f;
  rc.n_shapes = 100;
  rc.alpha = 5;
  rc.kernel_slope = 2.0f;
  rc.Lambda.setConstant(30.0f);
  rc.Gamma.setConstant(30.0f);
  rc.Q.setConstant(1.0f);
  rc.K << 100.0f, 350.0f, 380.0f;
  rc.K_L << 150.0f, 850.0f, 950.0f;
  rc.delta.setConstant(0.01f);
  rc.u_min.setConstant(-50.0f);
  rc.u_max.setConstant(50.0f);
  ok = ok && g_rlsmc.configure(rc).ok();
  Trajectory::Config tc;
  tc.distance = 1.0f;
  tc.inertia = 2.0f;
  tc.u_max = 1.0f;
  tc.gamma = 20.0f;
  // bench.cpp samples 16384 steps at 1 ms: 77 % of them on the 12.65 s move, the rest after its end. The
  // 64 + kSteps steps here get the same mix at dt = 7.9 ms (1601 steps of move, 511 of rest).
  tc.dt = 7.9e-3f;
  ok = ok && g_traj.configure(tc).ok();
  for (int k = 0; k < kHistory; ++k) {
    g_h4[k] = nested_input(k, 4);
    g_h16[k] = nested_input(k, 16);
    g_h32[k] = nested_input(k, 32);
  }
  ok = ok && setup_preisach(g_p32_m4, 32, 4) && setup_preisach(g_p32_m16, 32, 16) &&
       setup_preisach(g_p128_m32, 128, 32) && setup_preisach(g_c32_m16, 32, 64) && setup_preisach(g_c128_m32, 128, 64);
  for (int k = 0; k < kHistory; ++k) {
    g_f32_m16[k] = g_c32_m16.apply(g_h16[k]);
    g_f128_m32[k] = g_c128_m32.apply(g_h32[k]);
  }
  g_c32_m16.reset();
  g_c128_m32.reset();
  Cnia::Config cc;
  ok = ok && g_cnia32.configure(cc).ok() && g_cnia128.configure(cc).ok();
  for (S& v : g_x) v = S(rng.normal());
  for (int i = 0; i < kInputs / 8; ++i) {
    for (int j = 0; j < 4; ++j) g_x14[i](0, j) = S(0.1 * rng.normal());
    for (int j = 0; j < 5; ++j) g_xd14[i](0, j) = S(0.1 * rng.normal());
    for (int r = 0; r < 3; ++r) {
      for (int j = 0; j < 2; ++j) g_x32[i](r, j) = S(0.1 * rng.normal());
      for (int j = 0; j < 3; ++j) g_xd32[i](r, j) = S(0.1 * rng.normal());
      g_e3[i](r) = S(1e-3 * rng.normal());
      g_ed3[i](r) = S(1e-2 * rng.normal());
    }
    for (Md3::Vector& v : g_md_in[i])
      for (int j = 0; j < 3; ++j) v(j) = S(0.3 * rng.normal());
    g_sf_y[i](0) = S(0.1 * rng.normal());
    for (int j = 0; j < 4; ++j) g_sf_xr[i](j) = S(0.1 * rng.normal());
    g_sf_uff[i](0) = S(0.1 * rng.normal());
  }
  Sf4::Config sfc;
  sfc.A << 0.9f, 0.1f, 0.0f, 0.0f, -0.1f, 0.9f, 0.0f, 0.0f, 0.0f, 0.0f, 0.8f, 0.2f, 0.0f, 0.0f, -0.2f, 0.8f;
  sfc.B << 0.0f, 0.1f, 0.0f, 0.05f;
  sfc.C << 1.0f, 0.0f, 1.0f, 0.0f;
  sfc.K << 0.5f, 0.2f, 0.3f, 0.1f;
  sfc.L << 0.3f, 0.1f, 0.2f, 0.05f;
  sfc.u_min = -1.0f;
  sfc.u_max = 1.0f;
  ok = ok && g_sf4.configure(sfc).ok();
  static Ct5::Config ctc;
  for (int i = 0; i < 256; ++i)
    for (int j = 0; j < 5; ++j) ctc.table[i][j] = S(rng.normal());
  ctc.rows = 256;
  ctc.end = flexctl::End::Repeat;
  ctc.dt = 2e-4f;
  ok = ok && g_ct5.configure(ctc).ok();
  return ok;
}

constexpr int kSmall = kInputs / 8 - 1;

}  // namespace

// The wrappers: noinline, the same argument and input fetch as bench/bench.cpp's step_NAME.
#define M4_CASE(name, body) \
  extern "C" __attribute__((noinline)) S m4_##name(int i) { body }
M4_CASE(empty, return g_x[i & (kInputs - 1)];)
M4_CASE(impulse_shaper_zvd, return g_shaper.step(g_x[i & (kInputs - 1)]);)
M4_CASE(impulse_shaper_5split, return g_shaper5.step(g_x[i & (kInputs - 1)]);)
M4_CASE(smcpe_1x4, const int j = i & kSmall; return g_smcpe14.step(g_x14[j], g_xd14[j])(0);)
M4_CASE(smcpe_3x2, const int j = i & kSmall; return g_smcpe32.step(g_x32[j], g_xd32[j])(0);)
M4_CASE(mirror_descent_ism_3, const Md3::Vector* in = g_md_in[i & kSmall];
        return g_md3.step(in[0], in[1], in[2], in[3], in[4])(0);)
M4_CASE(time_optimal_trajectory, (void)i; g_traj_out = g_traj.step(); return g_traj_out(0);)
M4_CASE(repetitive_learning_smc_3x100, const int j = i & kSmall; return g_rlsmc.step(g_e3[j], g_ed3[j])(0);)
M4_CASE(preisach_g32_m4, return g_p32_m4.apply(g_h4[i & (kHistory - 1)]);)
M4_CASE(preisach_g32_m16, return g_p32_m16.apply(g_h16[i & (kHistory - 1)]);)
M4_CASE(preisach_g128_m32, return g_p128_m32.apply(g_h32[i & (kHistory - 1)]);)
M4_CASE(cnia_g32_m16, return g_cnia32.step(g_c32_m16, g_f32_m16[i & (kHistory - 1)]);)
M4_CASE(cnia_g128_m32, return g_cnia128.step(g_c128_m32, g_f128_m32[i & (kHistory - 1)]);)
M4_CASE(state_feedback_4, const int j = i & kSmall; return g_sf4.step(g_sf_y[j], g_sf_xr[j], g_sf_uff[j])(0);)
M4_CASE(command_table_5, (void)i; return g_ct5.step()(0);)

namespace {

struct Case {
  const char* name;
  S (*step)(int);
};
const Case kCases[] = {
    {"empty", m4_empty},
    {"impulse_shaper_zvd", m4_impulse_shaper_zvd},
    {"impulse_shaper_5split", m4_impulse_shaper_5split},
    {"smcpe_1x4", m4_smcpe_1x4},
    {"smcpe_3x2", m4_smcpe_3x2},
    {"mirror_descent_ism_3", m4_mirror_descent_ism_3},
    {"time_optimal_trajectory", m4_time_optimal_trajectory},
    {"repetitive_learning_smc_3x100", m4_repetitive_learning_smc_3x100},
    {"preisach_g32_m4", m4_preisach_g32_m4},
    {"preisach_g32_m16", m4_preisach_g32_m16},
    {"preisach_g128_m32", m4_preisach_g128_m32},
    {"cnia_g32_m16", m4_cnia_g32_m16},
    {"cnia_g128_m32", m4_cnia_g128_m32},
    {"state_feedback_4", m4_state_feedback_4},
    {"command_table_5", m4_command_table_5},
};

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
  if (!setup()) {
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

// firmware_loop.cpp - the flexctl blocks chained the way firmware runs them.
//
// One fixed-rate loop (1 kHz; time is the integer sample counter, never an
// accumulated float) feeds two command paths into the same robust tracker:
//   TO: TimeOptimalTrajectory -> Smcpe<Scalar,1,4> -> actuator clamp   (Jalili & Olgac 1998, sec. 4.2.2)
//   SI: unit step -> ImpulseShaper (ZV * ZVD) -> Smcpe -> clamp         (Jalili & Olgac 1998, sec. 4.2.3)
// and a third chain, MD: TimeOptimalTrajectory scaled onto three joints -> MirrorDescentIsm<Scalar,3>
// (Nazin, Alazki & Poznyak 2023, sec. 4, eq. 17: eps-insensitive loss, boundary-layer Sign) around three
// pendulum-like joints x'' = -k sin(x) - 0.1 x' + u (the same k values; |f| <= 3.5 + 0.1 |x'| is the
// gain bound c0, c2 of eq. 4). For MD, final_error is max_i |x_i(40 s) - x_ref,i| and overshoot is
// max(0, max_t x_0 - 1).
// and, separately, the hysteresis compensation of a piezoactuator (Xu & Meckl, Fig. 2): a triangle-and-
// decaying desired output through Cnia into a Preisach<Scalar,16,16> (one "hysteresis=" line:
// the inversion error must stay within its tolerance, the uncompensated error far above it).
// and the closed loop of Xu & Meckl's Fig. 8 on its own axis:
//   SF: CommandTable (u_ff and the nominal state x_ref, designed offline on the nominal model) ->
//       StateFeedback<Scalar,2,1,1> (prediction observer) -> clamp, around a mass x'' = k u whose gain k
//       (0.4, 1, 3.5; nominal 1) the design does not know.
// and one repetitive task on its own axis:
//   RL: periodic reference -> RepetitiveLearningSmc -> clamp, around a mass with viscous and Coulomb
//       friction (sliding-mode repetitive learning control, ASME J. Dyn. Syst. Meas. Control 122, 2000,
//       eq. 36, 40-46): the learned feedforward takes over the periodic friction/inertia force.
// around the two-mass-spring plant of Jalili & Olgac (1998), eq. 27, with the true
// spring k = 0.4, 1, 3.5 (nominal 1; the paper's H-infinity reference design is
// stable only for 0.44 < k < 3.27, so 0.4 and 3.5 lie outside it).
//
// The rules firmware needs hold here as in the library: every object is
// static, every size is fixed at compile time, nothing allocates (counted
// below: heap_calls) and nothing prints inside the loop. The same file builds
// for the host and for a Cortex-M4F under QEMU (cpp/firmware/, printf goes
// through semihosting there); only the host times the controller chain.
//
// Output: one "key=value ..." line per case (parsed by cpp/firmware/run_qemu.py
// and tests/test_firmware.py). Exit status 0 when every case is finite, never
// faulted and ends with |x2(40 s) - 1| <= kFinalErrorBound (MD: its tracking error <= kMdFinalErrorBound,
// and s(0) = 0, i.e. ||eta|| <= r) and the loop made no heap call; 1 when a case fails one of these (or the heap was touched); 2 on a
// rejected configuration.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "flexctl/cnia.hpp"
#include "flexctl/command_table.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "flexctl/mirror_descent_ism.hpp"
#include "flexctl/preisach.hpp"
#include "flexctl/repetitive_learning_smc.hpp"
#include "flexctl/smcpe.hpp"
#include "flexctl/state_feedback.hpp"
#include "flexctl/time_optimal_trajectory.hpp"

#ifndef FLEXCTL_SCALAR
#define FLEXCTL_SCALAR float
#endif
using Scalar = FLEXCTL_SCALAR;

// Host = an OS with a steady clock; arm-none-eabi defines none of these.
#if (defined(__unix__) || defined(__APPLE__) || defined(_WIN32)) && !defined(FLEXCTL_NO_TIMING)
#define FLEXCTL_HOST_TIMING 1
#include <algorithm>
#include <chrono>
#else
#define FLEXCTL_HOST_TIMING 0
#endif

namespace {

#define FLEXCTL_STR2(x) #x
#define FLEXCTL_STR(x) FLEXCTL_STR2(x)

constexpr double kDt = 1e-3;                 // 1 kHz
constexpr std::uint32_t kSteps = 40000;      // 40 s per case
constexpr double kM1 = 1.0, kM2 = 1.0;       // Jalili & Olgac 1998, sec. 4.2
constexpr double kKNom = 1.0;                // nominal spring: B_nom = k_nom / (m1 m2) = 1
constexpr Scalar kULim = Scalar(1);          // actuator |u| <= 1 (Jalili & Olgac 1998, sec. 4.2.2)
constexpr double kFinalErrorBound = 1e-3;    // |x2(40 s) - 1| above this counts as diverged
constexpr int kSubsteps = 4;                 // RK4 sub-steps per sample (h = 0.25 ms, wn h ~ 4e-4)

// ---------------------------------------------------------------------------
// Plant (Jalili & Olgac 1998, eq. 27): m1 x1'' + k (x1 - x2) = u, m2 x2'' - k (x1 - x2) = 0,
// state [x1, x2, v1, v2], force on body 1, output x2. Simulated in double on
// both builds: it stands for the physical machine, not for firmware code, and
// keeping it exact makes the host/target comparison one of the controllers.
// The input is held over the sample (zero-order hold, as a DAC does).
struct TwoMassPlant {
  double k = 1.0;
  double s[4] = {0.0, 0.0, 0.0, 0.0};

  void deriv(const double* q, double u, double* d) const {
    const double f = k * (q[0] - q[1]);
    d[0] = q[2];
    d[1] = q[3];
    d[2] = (u - f) / kM1;
    d[3] = f / kM2;
  }

  void advance(double u, double dt) {
    const double h = dt / kSubsteps;
    for (int n = 0; n < kSubsteps; ++n) {
      double k1[4], k2[4], k3[4], k4[4], q[4];
      deriv(s, u, k1);
      for (int i = 0; i < 4; ++i) q[i] = s[i] + 0.5 * h * k1[i];
      deriv(q, u, k2);
      for (int i = 0; i < 4; ++i) q[i] = s[i] + 0.5 * h * k2[i];
      deriv(q, u, k3);
      for (int i = 0; i < 4; ++i) q[i] = s[i] + h * k3[i];
      deriv(q, u, k4);
      for (int i = 0; i < 4; ++i) s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
  }
};

// Three independent pendulum-like joints x_i'' = -k sin(x_i) - 0.1 x_i' + u_i, state [x, v] per joint, input held
// over the sample; RK4 like the two-mass plant (double: it is the machine, not firmware).
struct JointPlant {
  double k = 1.0;
  double x[3] = {0.0, 0.0, 0.0}, v[3] = {0.0, 0.0, 0.0};

  void advance(const double* u, double dt) {
    const double h = dt / kSubsteps;
    for (int j = 0; j < 3; ++j) {
      auto acc = [&](double p, double q) { return -k * std::sin(p) - 0.1 * q + u[j]; };
      for (int n = 0; n < kSubsteps; ++n) {
        const double p = x[j], q = v[j];
        const double a1 = acc(p, q), p2 = p + 0.5 * h * q, q2 = q + 0.5 * h * a1;
        const double a2 = acc(p2, q2), p3 = p + 0.5 * h * q2, q3 = q + 0.5 * h * a2;
        const double a3 = acc(p3, q3), p4 = p + h * q3, q4 = q + h * a3;
        const double a4 = acc(p4, q4);
        x[j] = p + h / 6.0 * (q + 2.0 * q2 + 2.0 * q3 + q4);
        v[j] = q + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
      }
    }
  }
};

// ---------------------------------------------------------------------------
// Controllers: static instances, fixed sizes.
using Trajectory = flexctl::TimeOptimalTrajectory<Scalar>;
using Tracker = flexctl::Smcpe<Scalar, 1, 4>;  // one coordinate (x2), order 4 (u reaches x2'''')
// ZV * ZVD spans three half-periods: 3 pi / sqrt(2) = 6.66 s = 6665 samples at 1 ms.
using Shaper = flexctl::ImpulseShaper<Scalar, 8, 8192>;

using JointTracker = flexctl::MirrorDescentIsm<Scalar, 3>;

Trajectory g_traj;
Tracker g_smc;
JointTracker g_md;
JointPlant g_joints;
constexpr double kJointScale[3] = {1.0, 0.5, -0.8};  // each joint follows the profile times this
constexpr Scalar kMdULim = Scalar(5);                // joint actuator |u| <= 5
constexpr double kMdFinalErrorBound = 5e-3;          // a bit above the dead zone eps = 2e-3
// The learning axis: T = 2 s, 40 hats, learning grid every 5 ms (400 points), kernel span 0.25 s.
using Learner = flexctl::RepetitiveLearningSmc<Scalar, 1, 64, 512>;
constexpr std::uint32_t kLearnPeriod = 2000;  // steps per period
constexpr std::uint32_t kLearnPeriods = 10;

Learner g_learn;
Shaper g_shaper;
TwoMassPlant g_plant;

// Heap proof: the build links with -Wl,--wrap=malloc (FLEXCTL_COUNT_HEAP), so
// every malloc of this program, Eigen's included, passes through here. Any
// call while a case runs is reported and fails the run.
volatile bool g_in_loop = false;
volatile std::uint32_t g_heap_calls = 0;

enum class Path : std::uint8_t { TimeOptimal, Shaped };

// Sliding surface s = e''' + 3 e'' + 3 e' + e = (d/dt + 1)^3 e. The paper
// (sec. 4.2.1, eq. 29) leaves C1..C3 and k, eps without numbers
// (its Fig. 7 only states P = 0 for the constrained runs), so this is our own
// Hurwitz choice: a triple pole at -1 rad/s, P = 1, k = 0.5, eps = 0.1.
// With x2'' reconstructed from the nominal k, the sliding dynamics become
// lambda^3 + 3 lambda^2 + 3 r lambda + r (r = k_true / k_nom), Hurwitz for
// every r > 0 (Routh: 9 r > r).
Tracker::Config tracker_config() {
  Tracker::Config c;
  c.dt = Scalar(kDt);
  c.surface << Scalar(1), Scalar(3), Scalar(3);  // C_{0,0..2}: coefficients of e, e', e''
  c.P << Scalar(1);
  c.k << Scalar(0.5);
  c.eps << Scalar(0.1);
  c.B << Scalar(kKNom / (kM1 * kM2));
  c.u_min << -kULim;
  c.u_max << kULim;
  return c;
}

// Our choices (the seed's arm numbers are not self-consistent, and this plant is not the arm): r = 0.5 and
// theta = 1 (every start at rest on the reference has eta = 0, inside the ball); c0 = 3.6 >= max k,
// c2 = 0.1, rho = 0.2; the eps loss (eq. 8, eps = 2 mm-like 2e-3) and a boundary layer of 0.1, wide enough
// that the discrete loop gain dt (t + theta) k_t / boundary stays below 2 up to 40 s.
JointTracker::Config joint_config() {
  JointTracker::Config c;
  c.dt = Scalar(kDt);
  c.radius = Scalar(0.5);
  c.theta = Scalar(1);
  c.c0 = Scalar(3.6);
  c.c2 = Scalar(0.1);
  c.rho = Scalar(0.2);
  c.loss = flexctl::Loss::Eps;
  c.eps = Scalar(2e-3);
  c.boundary = Scalar(0.1);
  c.u_min = -kMdULim;
  c.u_max = kMdULim;
  return c;
}

Trajectory::Config trajectory_config() {
  Trajectory::Config c;
  c.distance = Scalar(1);
  c.inertia = Scalar(kM1 + kM2);  // rigidized model (m1 + m2) x'' = u (Jalili & Olgac 1998, eq. 31)
  c.u_max = Scalar(1);
  c.gamma = Scalar(20);           // inertia scaling (Jalili & Olgac 1998, eq. 24; gamma = 20 in Fig. 9)
  c.dt = Scalar(kDt);
  return c;
}

// ZV convolved with ZVD for one mode, from the closed forms (zeta < 1):
//   K = exp(-zeta pi / sqrt(1 - zeta^2)), dT = pi / wd, wd = wn sqrt(1 - zeta^2),
//   ZV = [1, K] / (1 + K),  ZVD = [1, 2K, K^2] / (1 + K)^2, impulse i at i dT.
// Both trains sit on the same half-period grid, so the product is the
// polynomial product of the amplitude lists (impulses meet exactly on the
// grid index; no floating-point time comparison). For zeta = 0, K = 1 and
// the result is ZVDD: [1, 3, 3, 1] / 8 at 0, dT, 2 dT, 3 dT.
Shaper::Config shaper_config(Scalar wn, Scalar zeta) {
  const Scalar pi = Scalar(3.14159265358979323846);
  const Scalar root = std::sqrt(Scalar(1) - zeta * zeta);
  const Scalar K = std::exp(-zeta * pi / root);
  const Scalar dT = pi / (wn * root);
  const Scalar zv[2] = {Scalar(1) / (Scalar(1) + K), K / (Scalar(1) + K)};
  const Scalar q = (Scalar(1) + K) * (Scalar(1) + K);
  const Scalar zvd[3] = {Scalar(1) / q, Scalar(2) * K / q, K * K / q};
  Shaper::Config c;
  c.count = 4;
  for (int n = 0; n < c.count; ++n) {
    c.amplitudes[n] = Scalar(0);
    c.times[n] = Scalar(n) * dT;
  }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) c.amplitudes[i + j] += zv[i] * zvd[j];
  c.dt = Scalar(kDt);
  return c;
}

// Our gains for a 1 kg axis: the surface s = e' + 20 e, K = 20, K_L = 1600, kernel span 0.25 s (the
// one-period map's DC factor K_L (T/N) / (m K) = 0.5 per period), |u| <= 20 N (the reference needs up to ~8 N).
Learner::Config learner_config() {
  Learner::Config c;
  c.dt = Scalar(kDt);
  c.period = Scalar(2);
  c.n_shapes = 40;
  c.alpha = 5;
  c.kernel_slope = Scalar(8);
  c.Lambda << Scalar(20);
  c.Gamma << Scalar(0);
  c.Q << Scalar(0.2);
  c.K << Scalar(20);
  c.K_L << Scalar(1600);
  c.delta << Scalar(0.05);
  c.u_min << Scalar(-20);
  c.u_max << Scalar(20);
  return c;
}

// Configure everything (once, before the loop; the only place libm's
// sqrt/exp run) and start from rest. A rejection is logged as block, field and status:
// the two bytes of flexctl::Result, named by the block's own kFields.
bool configure_all() {
  flexctl::Result r = g_traj.configure(trajectory_config());
  if (!r.ok()) {
    std::printf("configure failed: block=trajectory field=%s status=%s\n", flexctl::field_name<Trajectory>(r),
                flexctl::to_string(r.status));
    return false;
  }
  r = g_smc.configure(tracker_config());
  if (!r.ok()) {
    std::printf("configure failed: block=smcpe field=%s status=%s\n", flexctl::field_name<Tracker>(r),
                flexctl::to_string(r.status));
    return false;
  }
  r = g_md.configure(joint_config());
  if (!r.ok()) {
    std::printf("configure failed: block=mirror_descent_ism field=%s status=%s\n", flexctl::field_name<JointTracker>(r),
                flexctl::to_string(r.status));
    return false;
  }
  r = g_shaper.configure(shaper_config(Scalar(std::sqrt(2.0)), Scalar(0)));
  if (!r.ok()) {
    std::printf("configure failed: block=shaper field=%s status=%s\n", flexctl::field_name<Shaper>(r),
                flexctl::to_string(r.status));
    return false;
  }
  r = g_learn.configure(learner_config());
  if (!r.ok()) {
    std::printf("configure failed: block=learner field=%s status=%s\n", flexctl::field_name<Learner>(r),
                flexctl::to_string(r.status));
    return false;
  }
  return true;
}

void reset_all(double k_true) {
  g_traj.reset();
  g_shaper.reset(Scalar(0));
  g_smc.reset();
  g_md.reset();
  g_plant = TwoMassPlant{};
  g_plant.k = k_true;
  g_joints = JointPlant{};
  g_joints.k = k_true;
}

// Sensors: x2 and x2' are measured; x2'' and x2''' are reconstructed from the
// spring deflection with the NOMINAL stiffness (Jalili & Olgac 1998, eq. 30), so the
// input gain the tracker sees is exactly B_nom = k_nom / (m1 m2) and the
// stiffness error lands in the perturbation the estimator cancels.
Tracker::Measured sense(const TwoMassPlant& p) {
  Tracker::Measured x;
  x(0, 0) = Scalar(p.s[1]);
  x(0, 1) = Scalar(p.s[3]);
  x(0, 2) = Scalar(kKNom * (p.s[0] - p.s[1]) / kM2);
  x(0, 3) = Scalar(kKNom * (p.s[2] - p.s[3]) / kM2);
  return x;
}

// One sample of the firmware chain: reference, robust tracker, actuator clamp.
// The tracker already clamps to the same limits (its estimator must know the
// u actually applied); the actuator clamp stands for the hardware, which
// saturates whatever the software asks.
inline Scalar chain_step(Path path, const Tracker::Measured& x) noexcept {
  Tracker::Desired xd;
  if (path == Path::TimeOptimal) {
    xd = g_traj.step().transpose();  // derivatives 0..4 at t = k dt
  } else {
    xd.setZero();  // a shaped step is a staircase: its derivatives vanish between impulses
    xd(0, 0) = g_shaper.step(Scalar(1));
  }
  return flexctl::clamp(g_smc.step(x, xd)(0), -kULim, kULim);
}

struct Metrics {
  double final_error = 0.0;  // |x2(40 s) - 1|
  double overshoot = 0.0;    // max(0, max_t x2 - 1)
  double peak_u = 0.0;       // max |u|
  double max_du = 0.0;       // max |u_k - u_{k-1}| (u_{-1} = 0)
  std::uint32_t faults = 0;  // fault_count of the blocks in the chain
  bool finite = true;
};

// One sample of the MD chain: the profile on three joints, the tracker (it clamps to |u| <= 5 itself).
inline const JointTracker::Vector& md_step(const JointPlant& p) noexcept {
  const Trajectory::Derivatives& r = g_traj.step();
  JointTracker::Vector x1, x2, x1r, x2r, x2rd;
  for (int j = 0; j < 3; ++j) {
    x1(j) = Scalar(p.x[j]);
    x2(j) = Scalar(p.v[j]);
    x1r(j) = Scalar(kJointScale[j]) * r(0);
    x2r(j) = Scalar(kJointScale[j]) * r(1);
    x2rd(j) = Scalar(kJointScale[j]) * r(2);
  }
  return g_md.step(x1, x2, x1r, x2r, x2rd);
}

Metrics run_md_case(double k_true) {
  reset_all(k_true);
  Metrics m;
  double u_prev[3] = {0.0, 0.0, 0.0}, y_max = 0.0;
  bool on_surface = true;
  g_in_loop = true;
  for (std::uint32_t n = 0; n < kSteps; ++n) {
    const JointTracker::Vector& uv = md_step(g_joints);
    if (n == 0) on_surface = g_md.initial_result().ok() && g_md.s().cwiseAbs().maxCoeff() == Scalar(0);  // eq. 19
    double u[3];
    for (int j = 0; j < 3; ++j) {
      u[j] = static_cast<double>(uv(j));
      m.peak_u = std::fmax(m.peak_u, std::fabs(u[j]));
      m.max_du = std::fmax(m.max_du, std::fabs(u[j] - u_prev[j]));
      u_prev[j] = u[j];
    }
    g_joints.advance(u, kDt);
    y_max = std::fmax(y_max, g_joints.x[0]);
  }
  g_in_loop = false;
  for (int j = 0; j < 3; ++j) {
    m.final_error = std::fmax(m.final_error, std::fabs(g_joints.x[j] - kJointScale[j]));
    m.finite = m.finite && std::isfinite(g_joints.x[j]) && std::isfinite(g_joints.v[j]);
  }
  m.overshoot = std::fmax(0.0, y_max - 1.0);
  m.finite = m.finite && on_surface && std::isfinite(m.peak_u);
  m.faults = g_md.fault_count();
  return m;
}

Metrics run_case(Path path, double k_true) {
  reset_all(k_true);
  Metrics m;
  double u_prev = 0.0, y_max = 0.0;
  g_in_loop = true;
  for (std::uint32_t n = 0; n < kSteps; ++n) {  // t = n dt
    const double u = static_cast<double>(chain_step(path, sense(g_plant)));
    m.peak_u = std::fmax(m.peak_u, std::fabs(u));
    m.max_du = std::fmax(m.max_du, std::fabs(u - u_prev));
    u_prev = u;
    g_plant.advance(u, kDt);
    y_max = std::fmax(y_max, g_plant.s[1]);
  }
  g_in_loop = false;
  m.final_error = std::fabs(g_plant.s[1] - 1.0);
  m.overshoot = std::fmax(0.0, y_max - 1.0);
  for (double v : g_plant.s) m.finite = m.finite && std::isfinite(v);
  m.finite = m.finite && std::isfinite(y_max) && std::isfinite(m.peak_u);
  m.faults = g_smc.fault_count() + (path == Path::Shaped ? g_shaper.fault_count() : 0u);
  return m;
}

// ---------------------------------------------------------------------------
// Hysteresis compensation (Xu & Meckl, Fig. 2): E(u_i, u_j) = 0.3 d + 0.7 d^2, d = (i - j) / 15, on a 16 x 16
// grid over [0, 1] (mass on the diagonal plus a uniform density: output span [-1, 1]). The desired output
// is a triangle of period 0.4 s whose amplitude decays (nested minor loops), 4 s at 1 kHz. Uncompensated,
// the input is the desired output mapped linearly onto [u_min, u_max].
using Hysteresis = flexctl::Preisach<Scalar, 16, 16>;
using Inverse = flexctl::Cnia<Scalar>;
Hysteresis g_hyst;
Inverse g_cnia;
constexpr std::uint32_t kHystSteps = 4000;

bool configure_hysteresis() {
  static Hysteresis::Config c;  // 1 KiB of table: static, not on the stack
  c.grid = 16;
  c.u_min = Scalar(0);
  c.u_max = Scalar(1);
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < i; ++j) {
      const double d = (i - j) / 15.0;
      c.everett[i * 16 + j] = Scalar(0.3 * d + 0.7 * d * d);
    }
  flexctl::Result r = g_hyst.configure(c);
  if (!r.ok()) {
    std::printf("configure failed: block=preisach field=%s status=%s\n", flexctl::field_name<Hysteresis>(r),
                flexctl::to_string(r.status));
    return false;
  }
  r = g_cnia.configure(Inverse::Config{});  // rel_eps = 0.2 % of the output span (Xu & Meckl, Fig. 2)
  if (!r.ok()) {
    std::printf("configure failed: block=cnia field=%s status=%s\n", flexctl::field_name<Inverse>(r),
                flexctl::to_string(r.status));
    return false;
  }
  return true;
}

Scalar desired_output(std::uint32_t n) {  // t = n dt
  const std::uint32_t period = 400, phase = n % period;
  const double tri = phase < period / 2 ? phase / 200.0 : (period - phase) / 200.0;  // 0 -> 1 -> 0
  const double amp = 0.9 * (1.0 - 0.8 * (n / double(kHystSteps)));
  return Scalar(amp * (2.0 * tri - 1.0));
}

// ---------------------------------------------------------------------------
// SF: the command table and state feedback of Xu & Meckl's Fig. 8 around a mass x'' = k u (nominal k = 1,
// exact ZOH: A = [1 h; 0 1], B = [h^2/2; h], y = x) at its own period h = 2^-10 s. The table (the offline
// design) is the bang-bang move of D = 1 in 1024 samples on the nominal model, u_ff = +-4, with x_ref the
// nominal model driven by it, then rest at (1, 0). K and L by pole placement in closed form for this model:
// det(zI - (A - B K)) = (z - p)^2 gives K = ((1 - p)^2 / h^2, (1 - p)(3 + p) / (2 h)), det(zI - (A - L C)) =
// (z - q)^2 gives L = (2 (1 - q), (1 - q)^2 / h). With h, p = 1 - 2^-6 and q = 1 - 2^-3 dyadic, every gain
// (K = (256, 31.875), L = (0.25, 16)) and every table entry is exact in float, so on the nominal plant the loop
// is exact on host and target alike (final_error = 0); the mismatched gains k = 0.4, 3.5 leave an error
// final_error = |x - 1| half a second after the move that is far above float resolution.
using Feedback = flexctl::StateFeedback<Scalar, 2, 1, 1>;
constexpr int kSfMoveSteps = 1024;
using Table = flexctl::CommandTable<Scalar, kSfMoveSteps + 1, 3>;  // u_ff, x_ref (position, velocity)
constexpr double kSfDt = 1.0 / 1024.0;
constexpr std::uint32_t kSfSteps = kSfMoveSteps + 512;
constexpr Scalar kSfULim = Scalar(12);
constexpr double kSfFinalErrorBound = 2e-2;
Feedback g_sf;
Table g_table;

bool configure_sf() {
  static Table::Config t;  // 12 kB: static, as firmware keeps it
  double x = 0.0, v = 0.0;
  for (int n = 0; n <= kSfMoveSteps; ++n) {
    const double u = n == kSfMoveSteps ? 0.0 : (n < kSfMoveSteps / 2 ? 4.0 : -4.0);
    t.table[n] = {Scalar(u), Scalar(x), Scalar(v)};
    x += kSfDt * v + 0.5 * kSfDt * kSfDt * u;
    v += kSfDt * u;
  }
  t.rows = kSfMoveSteps + 1;
  t.end = flexctl::End::Hold;
  t.dt = Scalar(kSfDt);
  flexctl::Result r = g_table.configure(t);
  if (!r.ok()) {
    std::printf("configure failed: block=command_table field=%s status=%s\n", flexctl::field_name<Table>(r),
                flexctl::to_string(r.status));
    return false;
  }
  const double h = kSfDt, p = 1.0 - 1.0 / 64, q = 1.0 - 1.0 / 8;
  Feedback::Config c;
  c.A << Scalar(1), Scalar(h), Scalar(0), Scalar(1);
  c.B << Scalar(0.5 * h * h), Scalar(h);
  c.C << Scalar(1), Scalar(0);
  c.K << Scalar((1 - p) * (1 - p) / (h * h)), Scalar((1 - p) * (3 + p) / (2 * h));
  c.L << Scalar(2 * (1 - q)), Scalar((1 - q) * (1 - q) / h);
  c.u_min = -kSfULim;
  c.u_max = kSfULim;
  r = g_sf.configure(c);
  if (!r.ok()) {
    std::printf("configure failed: block=state_feedback field=%s status=%s\n", flexctl::field_name<Feedback>(r),
                flexctl::to_string(r.status));
    return false;
  }
  return true;
}

// final_error = |x - 1| after kSfSteps, overshoot = max(0, max_t x - 1); the plant (exact for a held input) in double.
Metrics run_sf_case(double k_true) {
  g_table.reset();
  g_sf.reset();
  Metrics m;
  double x = 0.0, v = 0.0, u_prev = 0.0, y_max = 0.0;
  g_in_loop = true;
  for (std::uint32_t n = 0; n < kSfSteps; ++n) {
    const auto row = g_table.step();
    const Feedback::Output y = Feedback::Output::Constant(Scalar(x));
    const Feedback::StateVector x_ref(row(1), row(2));
    const Feedback::Input u_ff = Feedback::Input::Constant(row(0));
    const double u = static_cast<double>(g_sf.step(y, x_ref, u_ff)(0));
    m.peak_u = std::fmax(m.peak_u, std::fabs(u));
    m.max_du = std::fmax(m.max_du, std::fabs(u - u_prev));
    u_prev = u;
    x += kSfDt * v + 0.5 * kSfDt * kSfDt * k_true * u;
    v += kSfDt * k_true * u;
    y_max = std::fmax(y_max, x);
  }
  g_in_loop = false;
  m.final_error = std::fabs(x - 1.0);
  m.overshoot = std::fmax(0.0, y_max - 1.0);
  m.finite = std::isfinite(x) && std::isfinite(v);
  m.faults = g_sf.fault_count();
  return m;
}

struct HystMetrics {
  double max_error = 0.0;        // max |Gamma(u) - f_d| with CNIA
  double uncompensated = 0.0;    // the same without (u linear in f_d)
  double tolerance = 0.0;
  double iterations_mean = 0.0;
  int iterations_max = 0;
  std::uint32_t faults = 0;
};

HystMetrics run_hysteresis() {
  HystMetrics m;
  m.tolerance = static_cast<double>(g_cnia.tolerance(g_hyst));
  std::uint64_t iterations = 0;
  g_in_loop = true;
  g_hyst.reset();  // uncompensated first
  for (std::uint32_t n = 0; n < kHystSteps; ++n) {
    const Scalar fd = desired_output(n);
    const Scalar y = g_hyst.apply((fd + Scalar(1)) / Scalar(2));
    m.uncompensated = std::fmax(m.uncompensated, std::fabs(static_cast<double>(y - fd)));
  }
  g_hyst.reset();
  g_cnia.reset();
  for (std::uint32_t n = 0; n < kHystSteps; ++n) {
    const Scalar fd = desired_output(n);
    (void)g_cnia.step(g_hyst, fd);
    m.max_error = std::fmax(m.max_error, std::fabs(static_cast<double>(g_hyst.output() - fd)));
    iterations += static_cast<std::uint64_t>(g_cnia.iterations());
    m.iterations_max = g_cnia.iterations() > m.iterations_max ? g_cnia.iterations() : m.iterations_max;
  }
  g_in_loop = false;
  m.iterations_mean = static_cast<double>(iterations) / kHystSteps;
  m.faults = g_hyst.fault_count() + g_cnia.fault_count();
  return m;
}

// The learning axis: m q'' = u - b q' - Fc tanh(q' / v_s) (viscous + smoothed Coulomb friction, the
// plant in double, semi-implicit Euler at dt), reference q_d = 0.1 sin(2 pi t / T) + 0.05 sin(6 pi t / T)
// from the integer phase. The error of the first and the last period is reported: final_error and
// overshoot are the RMS and max |e| of the last period, first_error the RMS of the first.
struct LearnMetrics {
  double first_error = 0.0, final_error = 0.0, overshoot = 0.0, peak_u = 0.0, max_du = 0.0;
  std::uint32_t faults = 0;
  bool finite = true;
};

LearnMetrics run_learning(double friction) {
  constexpr double kMass = 1.0, kViscous = 2.0, kVs = 0.01, kTwoPi = 6.283185307179586;
  const double coulomb = 0.5 * friction;
  g_learn.reset();
  LearnMetrics m;
  double q = 0.0, v = 0.0, u_prev = 0.0, first = 0.0, last = 0.0, emax = 0.0;
  g_in_loop = true;
  for (std::uint32_t n = 0; n < kLearnPeriod * kLearnPeriods; ++n) {
    const double ph = static_cast<double>(n % kLearnPeriod) / kLearnPeriod;  // phase, from integers
    const double qd = 0.1 * std::sin(kTwoPi * ph) + 0.05 * std::sin(3.0 * kTwoPi * ph);
    const double vd = (0.1 * kTwoPi * std::cos(kTwoPi * ph) + 0.15 * kTwoPi * std::cos(3.0 * kTwoPi * ph)) / 2.0;
    const Learner::Vector e = Learner::Vector::Constant(Scalar(q - qd));
    const Learner::Vector ed = Learner::Vector::Constant(Scalar(v - vd));
    const double u = static_cast<double>(flexctl::clamp(g_learn.step(e, ed)(0), Scalar(-20), Scalar(20)));
    m.peak_u = std::fmax(m.peak_u, std::fabs(u));
    m.max_du = std::fmax(m.max_du, std::fabs(u - u_prev));
    u_prev = u;
    v += (u - kViscous * v - coulomb * std::tanh(v / kVs)) / kMass * kDt;
    q += v * kDt;
    const double err = q - qd;
    if (n < kLearnPeriod) first += err * err / kLearnPeriod;
    if (n >= kLearnPeriod * (kLearnPeriods - 1)) {
      last += err * err / kLearnPeriod;
      emax = std::fmax(emax, std::fabs(err));
    }
  }
  g_in_loop = false;
  m.first_error = std::sqrt(first);
  m.final_error = std::sqrt(last);
  m.overshoot = emax;
  m.faults = g_learn.fault_count();
  m.finite = std::isfinite(q) && std::isfinite(v) && std::isfinite(m.peak_u);
  return m;
}

#if FLEXCTL_HOST_TIMING
// Latency of chain_step alone (plant and bookkeeping excluded): 25 back-to-back
// 40 s runs at nominal k, one steady_clock pair per sample.
constexpr std::uint32_t kTimingSteps = 1000000;
std::uint32_t g_lat[kTimingSteps];

std::uint32_t pct(std::uint32_t n, double p) {  // nearest-rank percentile of sorted g_lat
  const double r = std::ceil(p * n);
  const std::uint32_t i = r < 1.0 ? 0u : static_cast<std::uint32_t>(r) - 1u;
  return g_lat[i < n ? i : n - 1];
}

void report_latency(const char* name) {
  std::sort(g_lat, g_lat + kTimingSteps);
  std::printf("latency=%s steps=%lu p50_ns=%lu p99_ns=%lu p99.9_ns=%lu max_ns=%lu\n", name,
              static_cast<unsigned long>(kTimingSteps), static_cast<unsigned long>(pct(kTimingSteps, 0.5)),
              static_cast<unsigned long>(pct(kTimingSteps, 0.99)), static_cast<unsigned long>(pct(kTimingSteps, 0.999)),
              static_cast<unsigned long>(g_lat[kTimingSteps - 1]));
}

void time_chain(Path path, const char* name) {
  using Clock = std::chrono::steady_clock;
  for (std::uint32_t n = 0; n < kTimingSteps; ++n) {
    if (n % kSteps == 0) reset_all(kKNom);
    const Tracker::Measured x = sense(g_plant);
    const Clock::time_point t0 = Clock::now();
    const Scalar u = chain_step(path, x);
    const Clock::time_point t1 = Clock::now();
    g_lat[n] = static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
    g_plant.advance(static_cast<double>(u), kDt);
  }
  report_latency(name);
}

void time_clock() {  // the floor under every number above: two back-to-back now() calls
  using Clock = std::chrono::steady_clock;
  for (std::uint32_t n = 0; n < kTimingSteps; ++n) {
    const Clock::time_point t0 = Clock::now();
    const Clock::time_point t1 = Clock::now();
    g_lat[n] = static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
  }
  report_latency("clock_overhead");
}
#endif

}  // namespace

#if defined(FLEXCTL_COUNT_HEAP)
// Every C allocation entry point is wrapped (operator new ends in malloc in both libstdc++s).
extern "C" {
void* __real_malloc(std::size_t n);
void* __real_calloc(std::size_t a, std::size_t b);
void* __real_realloc(void* p, std::size_t n);
void* __wrap_malloc(std::size_t n) {
  if (g_in_loop) g_heap_calls = g_heap_calls + 1;
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t a, std::size_t b) {
  if (g_in_loop) g_heap_calls = g_heap_calls + 1;
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, std::size_t n) {
  if (g_in_loop) g_heap_calls = g_heap_calls + 1;
  return __real_realloc(p, n);
}
}
#endif

int main() {
  std::printf("flexctl firmware_loop scalar=%s dt=%.6e steps=%lu final_error_bound=%.6e\n", FLEXCTL_STR(FLEXCTL_SCALAR),
              kDt, static_cast<unsigned long>(kSteps), kFinalErrorBound);
  if (!configure_all()) {
    std::fflush(stdout);
    return 2;
  }
  std::printf("to_duration=%.6e shaper_taps=%d shaper_delay_samples=%d\n", static_cast<double>(g_traj.duration()),
              g_shaper.tap_count(), g_shaper.delay_samples());

  const double ks[3] = {0.4, 1.0, 3.5};
  const Path paths[2] = {Path::TimeOptimal, Path::Shaped};
  bool pass = true;
  for (Path path : paths) {
    for (double k : ks) {
      const Metrics m = run_case(path, k);
      const bool ok = m.finite && m.faults == 0 && m.final_error <= kFinalErrorBound;
      pass = pass && ok;
      std::printf("case=%s k=%.6e final_error=%.6e overshoot=%.6e peak_u=%.6e max_du=%.6e faults=%lu ok=%d\n",
                  path == Path::TimeOptimal ? "to" : "si", k, m.final_error, m.overshoot, m.peak_u, m.max_du,
                  static_cast<unsigned long>(m.faults), ok ? 1 : 0);
    }
  }
  for (double k : ks) {
    const Metrics m = run_md_case(k);
    const bool ok = m.finite && m.faults == 0 && m.final_error <= kMdFinalErrorBound;
    pass = pass && ok;
    std::printf("case=md k=%.6e final_error=%.6e overshoot=%.6e peak_u=%.6e max_du=%.6e faults=%lu ok=%d\n", k,
                m.final_error, m.overshoot, m.peak_u, m.max_du, static_cast<unsigned long>(m.faults), ok ? 1 : 0);
  }
  if (!configure_sf()) {
    std::fflush(stdout);
    return 2;
  }
  for (double k : ks) {
    const Metrics m = run_sf_case(k);
    const bool ok = m.finite && m.faults == 0 && m.final_error <= kSfFinalErrorBound;
    pass = pass && ok;
    std::printf("case=sf k=%.6e final_error=%.6e overshoot=%.6e peak_u=%.6e max_du=%.6e faults=%lu ok=%d\n", k,
                m.final_error, m.overshoot, m.peak_u, m.max_du, static_cast<unsigned long>(m.faults), ok ? 1 : 0);
  }
  if (!configure_hysteresis()) {
    std::fflush(stdout);
    return 2;
  }
  const HystMetrics h = run_hysteresis();
  const bool hyst_ok = h.faults == 0 && h.max_error <= h.tolerance && h.uncompensated > 10.0 * h.tolerance &&
                       h.iterations_max <= g_cnia.config().max_iterations;
  pass = pass && hyst_ok;
  std::printf("hysteresis=cnia steps=%lu max_error=%.6e uncompensated=%.6e tolerance=%.6e iterations_mean=%.6e "
              "iterations_max=%d faults=%lu ok=%d\n",
              static_cast<unsigned long>(kHystSteps), h.max_error, h.uncompensated, h.tolerance, h.iterations_mean,
              h.iterations_max, static_cast<unsigned long>(h.faults), hyst_ok ? 1 : 0);
  {  // the learning axis: the last period's error a small fraction of the first's
    const LearnMetrics m = run_learning(1.0);
    const bool ok = m.finite && m.faults == 0 && m.final_error <= 0.1 * m.first_error;
    pass = pass && ok;
    std::printf("case=rl k=%.6e final_error=%.6e overshoot=%.6e peak_u=%.6e max_du=%.6e faults=%lu ok=%d "
                "first_error=%.6e\n", 1.0, m.final_error, m.overshoot, m.peak_u, m.max_du,
                static_cast<unsigned long>(m.faults), ok ? 1 : 0, m.first_error);
  }
#if defined(FLEXCTL_COUNT_HEAP)
  std::printf("heap_calls=%lu\n", static_cast<unsigned long>(g_heap_calls));
  pass = pass && g_heap_calls == 0;
#endif
#if FLEXCTL_HOST_TIMING
  time_chain(Path::TimeOptimal, "to");
  time_chain(Path::Shaped, "si");
  time_clock();
#endif
  std::printf("result=%s\n", pass ? "PASS" : "FAIL");
  std::fflush(stdout);
  return pass ? 0 : 1;
}

// RepetitiveLearningSmc: kernel, hats and one learning step in closed form, a periodic disturbance
// learned away, the fault path (phase kept), statuses of bad configs, and a 1e8-step soak of the
// period index.

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_repetitive_learning_smc(S)                 \
  template class flexctl::RepetitiveLearningSmc<S, 1, 16, 128>;   \
  template class flexctl::RepetitiveLearningSmc<S, 3, 100, 400>;  \
  template class flexctl::RepetitiveLearningSmc<S, 3, 512, 8192>;

#ifndef FLEXCTL_STRICT_ONLY
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "alloc_counter.hpp"
#include "bench_cases.hpp"
#include "check.hpp"
#include "flexctl/repetitive_learning_smc.hpp"

namespace {

template <typename Scalar>
using R1 = flexctl::RepetitiveLearningSmc<Scalar, 1, 64, 512>;

// P = 100 steps, L = 50 grid points (h = 0.02 s), N = 5 hats (width 0.2 s), span 2/m = 0.5 s.
template <typename Scalar>
typename R1<Scalar>::Config small() {
  typename R1<Scalar>::Config c;
  c.dt = Scalar(0.01);
  c.period = Scalar(1);
  c.n_shapes = 5;
  c.alpha = 2;
  c.kernel_slope = Scalar(4);
  c.Lambda << Scalar(2);
  c.Gamma << Scalar(3);
  c.Q << Scalar(0.5);
  c.K << Scalar(4);
  c.K_L << Scalar(10);
  c.delta << Scalar(0.1);
  c.u_min << Scalar(-100);
  c.u_max << Scalar(100);
  return c;
}

template <typename Scalar>
double tol() {
  return sizeof(Scalar) == 4 ? 2e-5 : 1e-13;
}

template <typename Scalar>
void kernel_closed_form() {
  static R1<Scalar> r;
  CHECK(r.configure(small<Scalar>()).ok());
  CHECK(r.period_steps() == 100u && r.grid_points() == 50);
  // K_j > 0 for d < 25 steps: d = 0, 2, ..., 24 on each side of a grid point -> 25 points.
  CHECK(r.support_points() == 25u);
  for (int n = 0; n < 5; ++n) r.set_coefficient(0, n, Scalar(1));  // I_hat = 1 everywhere
  for (int j = 0; j < 50; ++j) CHECK_NEAR(r.influence(0, j), 1.0, tol<Scalar>(), 0.0);
  // On a grid point: h (1 + 2 sum_{q=1}^{12} (1 - 0.08 q)) = 0.02 * 12.52; between two: 0.02 * 12.48.
  for (std::uint64_t i = 0; i < 300; ++i)  // phases mod P
    CHECK_NEAR(r.feedforward_at(i)(0), i % 2 == 0 ? 0.2504 : 0.2496, tol<Scalar>(), 0.0);
}

template <typename Scalar>
void hats_closed_form() {
  static R1<Scalar> r;
  CHECK(r.configure(small<Scalar>()).ok());
  r.set_coefficient(0, 2, Scalar(1));  // hat at 0.4 s, half-width 0.2 s
  r.set_coefficient(0, 0, Scalar(-2));  // hat at 0 s, periodic: also under tau near 1 s
  for (int j = 0; j < 50; ++j) {
    const double tau = 0.02 * j;
    const double h2 = std::fmax(0.0, 1.0 - std::fabs(tau - 0.4) / 0.2);
    const double h0 = std::fmax(0.0, 1.0 - std::fmin(tau, 1.0 - tau) / 0.2);
    CHECK_NEAR(r.influence(0, j), h2 - 2.0 * h0, tol<Scalar>(), tol<Scalar>());
  }
  // and the trapezoid over the support reproduces the plain sum over the whole period
  for (std::uint64_t i = 0; i < 100; i += 7) {
    double want = 0.0;
    for (int j = 0; j < 50; ++j) {
      long d = std::labs(static_cast<long>(i) - 2L * j) % 100;
      d = d < 100 - d ? d : 100 - d;
      want += 0.02 * std::fmax(0.0, 1.0 - 4.0 * (d * 0.01)) * r.influence(0, j);
    }
    CHECK_NEAR(r.feedforward_at(i)(0), want, tol<Scalar>(), tol<Scalar>());
  }
}

template <typename Scalar>
void one_learning_step() {
  using V = typename R1<Scalar>::Vector;
  static R1<Scalar> r;
  CHECK(r.configure(small<Scalar>()).ok());
  const V e = V::Constant(Scalar(0.1)), ed = V::Constant(Scalar(0.2));
  // phase 0: z = 0.001, s = 0.2 + 2 * 0.1 + 3 * 0.001 = 0.403; w_hat = 0 (C = 0)
  const double s = 0.403, u0 = -0.5 * s / (s + 0.1) - 4.0 * s;
  CHECK_NEAR(r.step(e, ed)(0), u0, tol<Scalar>(), 0.0);
  CHECK_NEAR(r.s()(0), s, tol<Scalar>(), 0.0);
  // x = 0: the node itself, C_0 -= K_L s alpha dt, C_1 unchanged
  CHECK_NEAR(r.coefficient(0, 0), -10.0 * s * 0.02, tol<Scalar>(), 0.0);
  CHECK(r.coefficient(0, 1) == Scalar(0));
  // phase 1 is no learning step: C unchanged, but w_hat uses the new C_0 (hat at 0, grid points
  // at d = 1, 3, ... < 25 steps of t = 0.01 s)
  const double c0 = -10.0 * s * 0.02;
  double w = 0.0;
  for (int j = 0; j < 50; ++j) {
    const double tau = 0.02 * j;
    long d = std::labs(1L - 2L * j) % 100;
    d = d < 100 - d ? d : 100 - d;
    w += 0.02 * std::fmax(0.0, 1.0 - 4.0 * (d * 0.01)) * c0 * std::fmax(0.0, 1.0 - std::fmin(tau, 1.0 - tau) / 0.2);
  }
  r.step(V::Zero(), V::Zero());
  CHECK_NEAR(r.feedforward()(0), w, tol<Scalar>(), tol<Scalar>());
  CHECK_NEAR(r.coefficient(0, 0), c0, tol<Scalar>(), 0.0);
  // A learning point between nodes: phase 6, x = 6 * 5 / 100 = 0.3 -> (1 - f, f) = (0.7, 0.3).
  r.reset();
  r.seek(6);
  r.step(V::Zero(), ed);  // z = 0, s = 0.2
  CHECK_NEAR(r.coefficient(0, 0), -0.7 * 10.0 * 0.2 * 0.02, tol<Scalar>(), 0.0);
  CHECK_NEAR(r.coefficient(0, 1), -0.3 * 10.0 * 0.2 * 0.02, tol<Scalar>(), 0.0);
  CHECK(r.phase() == 7u && r.k() == 7u);
  // reset(keep_learning) keeps C, reset() drops it
  r.reset(true);
  CHECK(r.coefficient(0, 1) != Scalar(0) && r.k() == 0u && r.s()(0) == Scalar(0));
  r.reset();
  CHECK(r.coefficient(0, 1) == Scalar(0) && r.influence(0, 3) == Scalar(0));
}

template <typename Scalar>
void learns_a_periodic_disturbance() {
  // Double integrator q'' = u + d(t), d periodic (T = 2 s); q_d = 0, so e = q.
  using R = flexctl::RepetitiveLearningSmc<Scalar, 2, 64, 512>;
  using V = typename R::Vector;
  static R r;
  typename R::Config c;
  c.dt = Scalar(1e-3);
  c.period = Scalar(2);
  c.n_shapes = 40;
  c.alpha = 5;
  c.kernel_slope = Scalar(4);
  c.Lambda.setConstant(Scalar(10));
  c.Gamma.setConstant(Scalar(0));
  c.Q.setConstant(Scalar(0.5));
  c.K.setConstant(Scalar(20));
  c.K_L << Scalar(400), Scalar(0);  // axis 1: the same loop without learning
  c.delta.setConstant(Scalar(0.05));
  c.u_min.setConstant(Scalar(-50));
  c.u_max.setConstant(Scalar(50));
  CHECK(r.configure(c).ok());
  double q[2] = {0, 0}, v[2] = {0, 0}, rms[12][2] = {};
  const int P = 2000;
  for (int k = 0; k < 12 * P; ++k) {
    const double t = (k % P) * 1e-3;
    const double d = 3.0 * std::sin(3.141592653589793 * t) + 1.5 * std::cos(6.283185307179586 * t) - 1.0;
    V e, ed;
    for (int a = 0; a < 2; ++a) e(a) = Scalar(q[a]), ed(a) = Scalar(v[a]);
    const V u = r.step(e, ed);
    for (int a = 0; a < 2; ++a) {
      v[a] += (static_cast<double>(u(a)) + d) * 1e-3;
      q[a] += v[a] * 1e-3;
      rms[k / P][a] += q[a] * q[a] / P;
    }
  }
  std::printf("  learning rms per period (axis 0 learns, axis 1 plain SMC):");
  for (int p = 0; p < 12; ++p) std::printf(" %.2e/%.2e", std::sqrt(rms[p][0]), std::sqrt(rms[p][1]));
  std::printf("\n");
  CHECK(std::sqrt(rms[11][0]) < 0.1 * std::sqrt(rms[0][0]));      // learned away
  CHECK(std::sqrt(rms[11][0]) < 0.1 * std::sqrt(rms[11][1]));     // well below plain SMC
  CHECK(std::sqrt(rms[11][1]) > 0.8 * std::sqrt(rms[1][1]));      // which does not improve
  for (int p = 1; p < 6; ++p) CHECK(rms[p + 1][0] < rms[p][0]);   // falls period by period
}

template <typename Scalar>
void faults_keep_the_phase() {
  using V = typename R1<Scalar>::Vector;
  static R1<Scalar> r;
  CHECK(r.configure(small<Scalar>()).ok());
  const V e = V::Constant(Scalar(0.1)), ed = V::Constant(Scalar(0.2));
  const V u1 = r.step(e, ed);
  const Scalar c0 = r.coefficient(0, 0), z = r.integral()(0);
  const Scalar bad[] = {std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::infinity(),
                        -std::numeric_limits<Scalar>::infinity(), Scalar(4) * r.input_bound()(0)};
  for (int b = 0; b < 4; ++b) {
    r.seek(r.k() + 1);  // phase 2, 4, ...: learning steps, which must not learn
    CHECK(r.step(V::Constant(bad[b]), ed)(0) == u1(0));
    CHECK(r.step(e, V::Constant(bad[b]))(0) == u1(0));
    CHECK(r.fault());
  }
  CHECK(r.fault_count() == 8u);
  CHECK(r.k() == 13u && r.phase() == 13u);  // 1 good + 4 seeks + 8 faulted steps: k advanced on every one
  CHECK(r.coefficient(0, 0) == c0 && r.integral()(0) == z);
  r.step(e, ed);
  CHECK(!r.fault() && r.fault_count() == 8u && r.phase() == 14u);
  // the largest accepted input keeps everything finite and inside the limits, and the next
  // moderate one is accepted
  const Scalar x = r.input_bound()(0);
  for (int k = 0; k < 300; ++k) {
    const V u = r.step(V::Constant(k % 2 ? x : -x), V::Constant(k % 3 ? -x : x));
    CHECK(!r.fault() && std::isfinite(static_cast<double>(u(0))) && u(0) >= Scalar(-100) && u(0) <= Scalar(100));
  }
  CHECK(std::isfinite(static_cast<double>(r.coefficient(0, 1))) && std::isfinite(static_cast<double>(r.s()(0))));
  r.step(e, ed);
  CHECK(!r.fault());
  // an unconfigured controller holds 0 and flags every step
  static R1<Scalar> fresh;
  CHECK(fresh.step(e, ed)(0) == Scalar(0) && fresh.fault() && !fresh.configured());
}

template <typename Scalar>
void bad_configs() {
  using Rc = R1<Scalar>;
  using C = typename Rc::Config;
  using flexctl::Status;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN(), inf = std::numeric_limits<Scalar>::infinity();
  struct Case {
    void (*edit)(C&);
    Status status;
    int field;
  };
  static Scalar sv;  // value the lambdas read (no captures: plain function pointers)
  (void)nan;
  const Case cases[] = {
      {[](C& c) { c.dt = Scalar(0); }, Status::OutOfRange, Rc::kDt},
      {[](C& c) { c.dt = std::numeric_limits<Scalar>::quiet_NaN(); }, Status::NotFinite, Rc::kDt},
      {[](C& c) { c.period = std::numeric_limits<Scalar>::infinity(); }, Status::NotFinite, Rc::kPeriod},
      {[](C& c) { c.period = Scalar(1.0055); }, Status::OutOfRange, Rc::kPeriod},  // 100.55 steps
      {[](C& c) { c.period = Scalar(-1); }, Status::OutOfRange, Rc::kPeriod},
      {[](C& c) { c.n_shapes = 1; }, Status::OutOfRange, Rc::kNShapes},
      {[](C& c) { c.n_shapes = 65; }, Status::TooLong, Rc::kNShapes},
      {[](C& c) { c.alpha = 3; }, Status::OutOfRange, Rc::kAlpha},  // 100 % 3 != 0
      {[](C& c) { c.alpha = 0; }, Status::OutOfRange, Rc::kAlpha},
      {[](C& c) { c.alpha = 1, c.period = Scalar(6), c.kernel_slope = Scalar(1); }, Status::TooLong, Rc::kAlpha},  // L = 600
      {[](C& c) { c.kernel_slope = Scalar(1.9); }, Status::OutOfRange, Rc::kKernelSlope},  // span > T
      {[](C& c) { c.kernel_slope = std::numeric_limits<Scalar>::quiet_NaN(); }, Status::NotFinite, Rc::kKernelSlope},
      {[](C& c) { c.Lambda << Scalar(-1); }, Status::OutOfRange, Rc::kLambda},
      {[](C& c) { c.Gamma << std::numeric_limits<Scalar>::infinity(); }, Status::NotFinite, Rc::kGamma},
      {[](C& c) { c.Q << Scalar(-1); }, Status::OutOfRange, Rc::kQ},
      {[](C& c) { c.K << std::numeric_limits<Scalar>::quiet_NaN(); }, Status::NotFinite, Rc::kK},
      {[](C& c) { c.K_L << Scalar(-1); }, Status::OutOfRange, Rc::kKL},
      {[](C& c) { c.delta << Scalar(0); }, Status::OutOfRange, Rc::kDelta},
      {[](C& c) { c.u_min << Scalar(100); }, Status::NotOrdered, Rc::kUMin},
      {[](C& c) { c.u_max << std::numeric_limits<Scalar>::infinity(); }, Status::NotFinite, Rc::kUMax},
      {[](C& c) { c.integral_limit << Scalar(0); }, Status::OutOfRange, Rc::kIntegralLimit},
      {[](C& c) { c.integral_limit << std::numeric_limits<Scalar>::quiet_NaN(); }, Status::NotFinite, Rc::kIntegralLimit},
  };
  (void)sv;
  (void)inf;
  static Rc r;
  CHECK(r.configure(small<Scalar>()).ok());
  for (const Case& cs : cases) {
    C c = small<Scalar>();
    cs.edit(c);
    const flexctl::Result v = Rc::validate(c);
    CHECK(v.status == cs.status && v.field == cs.field);
    if (!(v.status == cs.status && v.field == cs.field)) std::printf("  case field %d: got %s field %d\n", cs.field, flexctl::name(v.status), v.field);
    CHECK(r.configure(c).status == cs.status);
    CHECK(r.config().dt == Scalar(0.01) && r.config().n_shapes == 5 && r.period_steps() == 100u);  // old kept
  }
  C c = small<Scalar>();
  c.period = Scalar(0.5);
  c.kernel_slope = Scalar(4);  // span 0.5 s == T: allowed, the whole period is the support
  CHECK(r.configure(c).ok() && r.support_points() == 25u);
}

FLEXCTL_TEST(repetitive_learning_closed_forms) {
  kernel_closed_form<double>();
  kernel_closed_form<float>();
  hats_closed_form<double>();
  hats_closed_form<float>();
  one_learning_step<double>();
  one_learning_step<float>();
}

FLEXCTL_TEST(repetitive_learning_learns_a_periodic_disturbance) {
  learns_a_periodic_disturbance<double>();
  learns_a_periodic_disturbance<float>();
}

FLEXCTL_TEST(repetitive_learning_faults_keep_the_phase) {
  faults_keep_the_phase<double>();
  faults_keep_the_phase<float>();
}

FLEXCTL_TEST(repetitive_learning_bad_configs) {
  bad_configs<double>();
  bad_configs<float>();
}

// FLEXCTL_SOAK_STEPS as the other soaks read it (the sanitizer run sets 1e6), default 1e8.
std::uint64_t soak_steps() {
  const char* e = std::getenv("FLEXCTL_SOAK_STEPS");
  const double v = e != nullptr && *e != '\0' ? std::strtod(e, nullptr) : 0.0;
  return v >= 1.0 && v < 1e19 ? static_cast<std::uint64_t>(v) : 100000000ULL;
}

// 1e8 steps (1e5 periods, 1 axis, a 9-point support): an error fed only when the test's own
// k mod P is 370 (a learning point between hats 3 and 4, f = 0.7) must write only C_3 and C_4,
// in the ratio 0.3 : 0.7, 1e5 equal times; then across 2^32 and near 2^63 via seek().
FLEXCTL_TEST(repetitive_learning_soak_period_index) {
  using R = flexctl::RepetitiveLearningSmc<double, 1, 16, 128>;
  using V = R::Vector;
  static R r;
  R::Config c;
  c.dt = 1e-3;
  c.period = 1.0;
  c.n_shapes = 10;
  c.alpha = 10;
  c.kernel_slope = 400.0;  // span 5 ms: grid points at d = 0 only on learning steps
  c.Lambda << 1.0;
  c.K << 1.0;
  c.K_L << 1.0;
  c.u_min << -1.0;
  c.u_max << 1.0;
  CHECK(r.configure(c).ok());
  const V one = V::Constant(1e-3), zero = V::Zero();
  const std::uint64_t steps = soak_steps(), P = 1000;
  for (std::uint64_t k = 0; k < steps; ++k) r.step(k % P == 370 ? one : zero, zero);
  CHECK(r.k() == steps && r.phase() == steps % P);
  const double inc = 1e-3 * 10e-3;  // K_L s alpha dt
  const double hits = static_cast<double>(steps / P + (steps % P > 370 ? 1 : 0));
  CHECK_NEAR(r.coefficient(0, 3), -hits * 0.3 * inc, 1e-9, 0.0);
  CHECK_NEAR(r.coefficient(0, 4), -hits * 0.7 * inc, 1e-9, 0.0);
  for (int n = 0; n < 10; ++n)
    if (n != 3 && n != 4) CHECK(r.coefficient(0, n) == 0.0);
  // The counter is a flexctl::Step: it saturates at kStepMax = 2^63 - 1 (seek() clamps to it too), and the
  // phase keeps following the true step count across that boundary (and across 2^32).
  for (std::uint64_t start : {(1ULL << 32) - 500, (1ULL << 63) - 500, ~0ULL - 1001}) {
    r.reset();
    r.seek(start);
    CHECK(r.k() == (start < flexctl::kStepMax ? start : flexctl::kStepMax) && r.phase() == start % P);
    std::uint64_t kk = start;  // the true count
    for (int k = 0; k < 1000; ++k, ++kk) {  // P steps: phase 370 exactly once
      r.step(kk % P == 370 ? one : zero, zero);
      CHECK(r.phase() == (kk + 1) % P);
      CHECK(r.k() == (kk + 1 < flexctl::kStepMax ? kk + 1 : flexctl::kStepMax));
    }
    CHECK_NEAR(r.coefficient(0, 3), -0.3 * inc, 1e-12, 0.0);
    CHECK_NEAR(r.coefficient(0, 4), -0.7 * inc, 1e-12, 0.0);
  }
}

using flexctl_test::allocations_of;

template <typename Scalar>
void repetitive_learning_smc_no_heap() {  // RepetitiveLearningSmc 3 axes, N = 100, alpha = 5, T = 10 s (the bench shape)
  using R = flexctl::RepetitiveLearningSmc<Scalar, 3, 128, 2048>;
  static R r;
  CHECK(allocations_of("RepetitiveLearningSmc", r, [](R& o) {
          const auto c = flexctl_bench::repetitive_learning_config<typename R::Config>();
          CHECK(R::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset(true);
          Scalar acc = 0;
          typename R::Vector e, ed;
          for (int k = 0; k < 10000; ++k) {
            e.setConstant(Scalar(1e-3) * Scalar(k % 7));
            ed.setConstant(Scalar(1e-2) * Scalar(k % 5));
            acc += o.step(e, ed)(2);
          }
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_repetitive_learning_smc() {
  repetitive_learning_smc_no_heap<double>();
  repetitive_learning_smc_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

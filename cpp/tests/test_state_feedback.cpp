// StateFeedback: hand-computed steps of the observer and measured-state forms, the observer's error
// recursion e(k+1) = (A - L C) e(k) on a simulated plant (deadbeat: exact after nx steps), clamping and
// the observer seeing the clamped u, (status, field) of every invalid field, the storable bound, the
// fault rule (held output, state and k unchanged, resume), reset(x0), in float and double.
// (No-heap: the case at the end, run by test_no_heap.cpp.)

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_state_feedback(S)             \
  template class flexctl::StateFeedback<S, 4, 1, 1>; \
  template class flexctl::StateFeedback<S, 3, 2, 2>; \
  template class flexctl::StateFeedback<S, 8, 2, 2>;

#ifndef FLEXCTL_STRICT_ONLY
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <type_traits>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/state_feedback.hpp"
#include "random.hpp"

namespace {

template <typename Scalar>
double tol() {
  return std::is_same<Scalar, float>::value ? 1e-5 : 1e-13;
}

// Double integrator at dt = 0.1: x = (position, velocity), y = position.
template <typename Scalar>
using SF2 = flexctl::StateFeedback<Scalar, 2, 1, 1>;

template <typename Scalar>
typename SF2<Scalar>::Config di_config() {
  typename SF2<Scalar>::Config c;
  const Scalar dt = Scalar(0.1);
  c.A << Scalar(1), dt, Scalar(0), Scalar(1);
  c.B << dt * dt / Scalar(2), dt;
  c.C << Scalar(1), Scalar(0);
  c.K << Scalar(10), Scalar(5);
  c.L << Scalar(0.5), Scalar(1);
  return c;
}

// One step by hand: u = u_ff - K (x_hat - x_ref), x_next = A x_hat + B u + L (y - C x_hat).
template <typename Scalar>
void hand_step() {
  SF2<Scalar> s;
  auto c = di_config<Scalar>();
  CHECK(s.configure(c).ok());
  typename SF2<Scalar>::StateVector x0;
  x0 << Scalar(0.2), Scalar(-0.1);
  CHECK(s.reset(x0));
  typename SF2<Scalar>::Output y;
  y << Scalar(0.25);
  typename SF2<Scalar>::StateVector xr;
  xr << Scalar(0.3), Scalar(0.05);
  typename SF2<Scalar>::Input uff;
  uff << Scalar(0.7);
  // u = 0.7 - (10 (0.2 - 0.3) + 5 (-0.1 - 0.05)) = 0.7 + 1 + 0.75 = 2.45
  const double u = 2.45;
  const double r = 0.25 - 0.2;
  const double x1 = 0.2 + 0.1 * -0.1 + 0.005 * u + 0.5 * r, x2 = -0.1 + 0.1 * u + 1.0 * r;
  const auto& out = s.step(y, xr, uff);
  CHECK_NEAR(out(0), u, tol<Scalar>(), 0.0);
  CHECK_NEAR(s.x_hat()(0), x1, tol<Scalar>(), 0.0);
  CHECK_NEAR(s.x_hat()(1), x2, tol<Scalar>(), 0.0);
  CHECK(s.k() == 1u && !s.fault() && s.fault_count() == 0u);

  // Clamped: the observer predicts with the applied u = u_max, not the unclamped 2.45.
  c.u_min = Scalar(-1);
  c.u_max = Scalar(1);
  CHECK(s.configure(c).ok());
  CHECK(s.u()(0) == Scalar(0));
  CHECK(s.reset(x0));
  CHECK(s.step(y, xr, uff)(0) == Scalar(1));
  CHECK_NEAR(s.x_hat()(0), 0.2 + 0.1 * -0.1 + 0.005 * 1.0 + 0.5 * r, tol<Scalar>(), 0.0);
  CHECK_NEAR(s.x_hat()(1), -0.1 + 0.1 * 1.0 + 1.0 * r, tol<Scalar>(), 0.0);

  // Measured-state form: u = clamp(u_ff - K (x - x_ref)), x_hat = x.
  typename SF2<Scalar>::StateVector x;
  x << Scalar(0.31), Scalar(0.04);
  CHECK_NEAR(s.step_state(x, xr, uff)(0), 0.7 - (10 * 0.01 + 5 * -0.01), tol<Scalar>(), 1e-6);
  CHECK(s.x_hat() == x && s.k() == 2u);
}

FLEXCTL_TEST(state_feedback_hand_step) {
  hand_step<double>();
  hand_step<float>();
}

// Deadbeat observer (both poles of A - L C at 0: L = (2, 1/dt)) on the true plant with an unknown
// initial state: the estimate is exact after 2 steps, and stays so.
template <typename Scalar>
void deadbeat_observer() {
  SF2<Scalar> s;
  auto c = di_config<Scalar>();
  c.L << Scalar(2), Scalar(1) / Scalar(0.1);
  CHECK(s.configure(c).ok());
  double x[2] = {0.7, -0.4};
  const double dt = 0.1;
  const typename SF2<Scalar>::StateVector xr = SF2<Scalar>::StateVector::Zero();
  typename SF2<Scalar>::Input uff;
  flexctl_test::Rng rng(7);
  for (int k = 0; k < 40; ++k) {
    typename SF2<Scalar>::Output y;
    y << Scalar(x[0]);
    uff << Scalar(rng.uniform(-1, 1));
    const double u = static_cast<double>(s.step(y, xr, uff)(0));
    const double p = x[0] + dt * x[1] + dt * dt / 2 * u, v = x[1] + dt * u;
    x[0] = p, x[1] = v;
    if (k >= 1) {  // after 2 observations the prediction is the state
      CHECK_NEAR(s.x_hat()(0), x[0], 0.0, 50 * tol<Scalar>());
      CHECK_NEAR(s.x_hat()(1), x[1], 0.0, 500 * tol<Scalar>());
    }
  }
  // Regulation: with u_ff = 0 and x_hat = x the loop is A - B K (poles inside the unit circle).
  uff.setZero();
  for (int k = 0; k < 400; ++k) {
    typename SF2<Scalar>::Output y;
    y << Scalar(x[0]);
    const double u = static_cast<double>(s.step(y, xr, uff)(0));
    const double p = x[0] + dt * x[1] + dt * dt / 2 * u, v = x[1] + dt * u;
    x[0] = p, x[1] = v;
  }
  CHECK(std::fabs(x[0]) < 1e-4 && std::fabs(x[1]) < 1e-4);
}

FLEXCTL_TEST(state_feedback_deadbeat_observer_and_regulation) {
  deadbeat_observer<double>();
  deadbeat_observer<float>();
}

template <typename Scalar>
void invalid_fields() {
  using S = SF2<Scalar>;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN(), inf = std::numeric_limits<Scalar>::infinity();
  const Scalar big = S::bound() * Scalar(2);
  auto expect = [](const typename S::Config& c, flexctl::Status st, const char* field) {
    const flexctl::Result r = S::validate(c);
    CHECK(r.status == st);
    CHECK(std::string_view(flexctl::field_name<S>(r)) == field);
  };
  auto c = di_config<Scalar>();
  CHECK(S::validate(c).ok());
  c.A(1, 0) = nan;
  expect(c, flexctl::Status::NotFinite, "A");
  c = di_config<Scalar>();
  c.A(0, 1) = big;
  expect(c, flexctl::Status::OutOfRange, "A");
  c = di_config<Scalar>();
  c.B(1) = inf;
  expect(c, flexctl::Status::NotFinite, "B");
  c = di_config<Scalar>();
  c.B(0) = -inf;
  expect(c, flexctl::Status::NotFinite, "B");
  c = di_config<Scalar>();
  c.C(0) = -big;
  expect(c, flexctl::Status::OutOfRange, "C");
  c = di_config<Scalar>();
  c.K(1) = big;
  expect(c, flexctl::Status::OutOfRange, "K");
  c = di_config<Scalar>();
  c.L(0) = nan;
  expect(c, flexctl::Status::NotFinite, "L");
  c = di_config<Scalar>();
  c.C(1) = nan;  // a NaN after a finite entry beyond the bound: NotFinite first, for every matrix
  c.C(0) = big;
  expect(c, flexctl::Status::NotFinite, "C");
  c = di_config<Scalar>();
  c.K(1) = S::bound();  // the bound itself is accepted
  CHECK(S::validate(c).ok());
  c = di_config<Scalar>();
  c.u_min = Scalar(1), c.u_max = Scalar(1);
  expect(c, flexctl::Status::NotOrdered, "u_min");
  c.u_min = Scalar(2), c.u_max = Scalar(1);
  expect(c, flexctl::Status::NotOrdered, "u_min");
  c.u_min = nan, c.u_max = Scalar(1);
  expect(c, flexctl::Status::NotFinite, "u_min");
  c.u_min = -inf, c.u_max = Scalar(1);
  expect(c, flexctl::Status::NotFinite, "u_min");
  c.u_min = Scalar(0), c.u_max = nan;
  expect(c, flexctl::Status::NotFinite, "u_max");
  c.u_min = Scalar(0), c.u_max = inf;
  expect(c, flexctl::Status::NotFinite, "u_max");
  c.u_min = std::numeric_limits<Scalar>::lowest(), c.u_max = std::numeric_limits<Scalar>::max();  // no limit
  CHECK(S::validate(c).ok());
  CHECK(typename S::Config{}.u_min == c.u_min && typename S::Config{}.u_max == c.u_max);  // the default
  // configure() keeps the old configuration on failure
  S s;
  CHECK(s.configure(di_config<Scalar>()).ok());
  c = di_config<Scalar>();
  c.A(0, 0) = nan;
  CHECK(!s.configure(c).ok());
  CHECK(s.config().A(0, 0) == Scalar(1) && s.configured());
  // the bound: sqrt(max) / 64
  CHECK(S::bound() == std::sqrt(std::numeric_limits<Scalar>::max()) / Scalar(64));
}

FLEXCTL_TEST(state_feedback_invalid_fields) {
  invalid_fields<double>();
  invalid_fields<float>();
}

// Fault rule: a non-finite or non-storable input, or an estimate leaving the bound, holds u, keeps
// x_hat and k, sets the flag and counts; the next good step resumes exactly where it was.
template <typename Scalar>
void faults() {
  using S = SF2<Scalar>;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN(), inf = std::numeric_limits<Scalar>::infinity();
  auto c = di_config<Scalar>();
  c.u_min = Scalar(0.5), c.u_max = Scalar(3);
  S s, twin;
  CHECK(s.configure(c).ok() && twin.configure(c).ok());
  typename S::Output y;
  typename S::StateVector xr = S::StateVector::Zero();
  typename S::Input uff = S::Input::Zero();
  y << nan;
  CHECK(s.step(y, xr, uff)(0) == Scalar(0.5));  // before the first good step: clamp(0, u_min, u_max)
  CHECK(s.fault() && s.fault_count() == 1u && s.k() == 0u);
  flexctl_test::Rng rng(11);
  for (int k = 0; k < 200; ++k) {
    y << Scalar(rng.uniform(-1, 1));
    xr(0) = Scalar(rng.uniform(-1, 1));
    uff(0) = Scalar(rng.uniform(-1, 3));
    const Scalar u = twin.step(y, xr, uff)(0);
    CHECK(s.step(y, xr, uff)(0) == u && !s.fault());
    CHECK(s.x_hat() == twin.x_hat());
    if (k % 17 == 3) {  // poison one input, the state and counter stay
      const typename S::StateVector before = s.x_hat();
      const std::uint64_t kb = s.k();
      typename S::Output yb = y;
      typename S::StateVector xb = xr;
      typename S::Input ub = uff;
      const int which = k % 3;
      const Scalar bad = (k % 2) ? inf : S::bound() * Scalar(1.5);
      if (which == 0) yb(0) = bad;
      if (which == 1) xb(1) = -bad;
      if (which == 2) ub(0) = nan;
      CHECK(s.step(yb, xb, ub)(0) == u);
      CHECK(s.fault() && s.x_hat() == before && s.k() == kb);
    }
  }
  CHECK(s.fault_count() == 1u + 12u);
  // The estimate leaving the bound (a storable y times a large L) faults too.
  c.L << S::bound() / Scalar(4), Scalar(0);
  CHECK(s.configure(c).ok());
  y << Scalar(1e3);
  s.step(y, S::StateVector::Zero(), S::Input::Zero());
  CHECK(s.fault() && s.x_hat() == S::StateVector::Zero());
  y << Scalar(1);
  s.step(y, S::StateVector::Zero(), S::Input::Zero());
  CHECK(!s.fault());
  // step_state faults on its inputs only
  typename S::StateVector xm;
  xm << Scalar(0), nan;
  s.step_state(xm, S::StateVector::Zero(), S::Input::Zero());
  CHECK(s.fault());
  // reset(x0) refuses a non-storable x0 and changes nothing
  xm << Scalar(1), S::bound() * Scalar(2);
  const typename S::StateVector keep = s.x_hat();
  CHECK(!s.reset(xm) && s.x_hat() == keep);
  xm << Scalar(1), Scalar(2);
  CHECK(s.reset(xm) && s.x_hat() == xm && s.k() == 0u && !s.fault() && s.fault_count() == 0u);
  // before configure(): every step faults and returns 0
  S fresh;
  CHECK(fresh.step(y, S::StateVector::Zero(), S::Input::Zero())(0) == Scalar(0) && fresh.fault());
}

FLEXCTL_TEST(state_feedback_faults) {
  faults<double>();
  faults<float>();
}

// A larger shape, two inputs and two outputs: step() equals the plain index-order sums of the header
// (written out here in double), so the evaluation order is pinned.
FLEXCTL_TEST(state_feedback_index_order_4x2x2) {
  using S = flexctl::StateFeedback<double, 4, 2, 2>;
  flexctl_test::Rng rng(5);
  S::Config c;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) c.A(i, j) = rng.uniform(-0.3, 0.3);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) c.B(i, j) = rng.normal(), c.C(j, i) = rng.normal(), c.K(j, i) = rng.normal(),
                                 c.L(i, j) = 0.1 * rng.normal();
  c.u_min = -1.5, c.u_max = 1.5;
  S s;
  CHECK(s.configure(c).ok());
  double xh[4] = {0, 0, 0, 0};
  for (int k = 0; k < 300; ++k) {
    S::Output y;
    S::StateVector xr;
    S::Input uff;
    for (int i = 0; i < 2; ++i) y(i) = rng.normal(), uff(i) = rng.normal();
    for (int i = 0; i < 4; ++i) xr(i) = rng.normal();
    double u[2], r[2], nx[4];
    for (int i = 0; i < 2; ++i) {
      double acc = 0;
      for (int j = 0; j < 4; ++j) acc += c.K(i, j) * (xh[j] - xr(j));
      u[i] = std::fmin(std::fmax(uff(i) - acc, -1.5), 1.5);
      double cx = 0;
      for (int j = 0; j < 4; ++j) cx += c.C(i, j) * xh[j];
      r[i] = y(i) - cx;
    }
    for (int i = 0; i < 4; ++i) {
      double ax = 0, bu = 0, lr = 0;
      for (int j = 0; j < 4; ++j) ax += c.A(i, j) * xh[j];
      for (int j = 0; j < 2; ++j) bu += c.B(i, j) * u[j];
      for (int j = 0; j < 2; ++j) lr += c.L(i, j) * r[j];
      nx[i] = (ax + bu) + lr;
    }
    const S::Input& out = s.step(y, xr, uff);
    for (int i = 0; i < 2; ++i) CHECK_NEAR(out(i), u[i], 1e-15, 1e-15);
    for (int i = 0; i < 4; ++i) {
      xh[i] = nx[i];
      CHECK_NEAR(s.x_hat()(i), xh[i], 1e-15, 1e-15);
    }
  }
}

using flexctl_test::allocations_of;

template <typename Scalar>
void state_feedback_no_heap() {  // StateFeedback 4 states, 1 input, 1 output (the bench shape): observer and measured-state forms, reset(x0)
  using F = flexctl::StateFeedback<Scalar, 4, 1, 1>;
  F f;
  CHECK(allocations_of("StateFeedback", f, [](F& o) {
          typename F::Config c;
          c.A = F::MatA::Identity() * Scalar(0.9);
          c.B.setConstant(Scalar(0.1));
          c.C.setConstant(Scalar(0.5));
          c.K.setConstant(Scalar(0.3));
          c.L.setConstant(Scalar(0.2));
          c.u_min = Scalar(-1);
          c.u_max = Scalar(1);
          CHECK(F::validate(c).ok());
          CHECK(o.configure(c).ok());
          CHECK(o.reset(F::StateVector::Constant(Scalar(0.1))));
          typename F::Output y;
          const typename F::StateVector xr = F::StateVector::Constant(Scalar(0.05));
          const typename F::Input uff = F::Input::Constant(Scalar(0.2));
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) {
            y(0) = Scalar(k % 5) * Scalar(0.1);
            acc += o.step(y, xr, uff)(0) + o.step_state(xr, xr, uff)(0);
          }
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_state_feedback() {
  state_feedback_no_heap<double>();
  state_feedback_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

// TimeOptimalTrajectory: eq. 23-25 in closed form, the jerk-limited profile,
// statuses for every invalid field, and no heap.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <type_traits>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/time_optimal_trajectory.hpp"
#include "random.hpp"

namespace {

template <typename Scalar>
using Traj = flexctl::TimeOptimalTrajectory<Scalar>;

template <typename Scalar>
typename Traj<Scalar>::Config base_config() {
  typename Traj<Scalar>::Config c;
  c.distance = Scalar(1.5707963267948966);  // pi / 2, the hub-beam target
  c.inertia = Scalar(4.075e-3);             // hub + table beam (ALGORITHMS.md section 8)
  c.u_max = Scalar(1);
  c.gamma = Scalar(1);
  c.dt = Scalar(1e-3);
  return c;
}

template <typename Scalar>
double tol() {
  return std::is_same<Scalar, float>::value ? 2e-5 : 1e-12;
}

// Bang-bang: t_s = 2 sqrt(gamma I D / M) and eq. 23 at every sample.
template <typename Scalar>
void bang_bang_closed_form(double gamma, double distance) {
  Traj<Scalar> t;
  auto c = base_config<Scalar>();
  c.gamma = Scalar(gamma);
  c.distance = Scalar(distance);
  CHECK(t.configure(c) == flexctl::Status::Ok);
  const double I = static_cast<double>(c.inertia), D = static_cast<double>(c.distance);
  const double ts = 2.0 * std::sqrt(gamma * I * std::fabs(D) / 1.0);
  const double a = 1.0 / (gamma * I), sg = D < 0 ? -1.0 : 1.0;
  const double eps = tol<Scalar>();
  CHECK_NEAR(t.duration(), ts, eps, 0.0);
  CHECK_NEAR(t.peak_acceleration(), a, eps, 0.0);
  CHECK(t.jerk_time() == Scalar(0));
  const double dt = static_cast<double>(c.dt);
  const auto n = static_cast<std::uint64_t>(ts / dt) + 20;
  for (std::uint64_t k = 0; k < n; ++k) {
    const double tk = static_cast<double>(static_cast<Scalar>(k) * c.dt);
    const auto d = t.step();
    double x, v, acc;
    if (tk < ts / 2) {
      x = a * tk * tk / 2, v = a * tk, acc = a;
    } else if (tk < ts) {
      x = std::fabs(D) - a * (ts - tk) * (ts - tk) / 2, v = a * (ts - tk), acc = -a;
    } else {
      x = std::fabs(D), v = 0, acc = 0;
    }
    // Samples within rounding of the switch may fall on either side in float.
    const bool near_switch = std::fabs(tk - ts / 2) < 1e-5 * ts || std::fabs(tk - ts) < 1e-5 * ts;
    CHECK_NEAR(d(0), sg * x, eps, eps * std::fabs(D));
    CHECK_NEAR(d(1), sg * v, eps, eps * a * ts);
    if (!near_switch) CHECK_NEAR(d(2), sg * acc, eps, 0.0);
    CHECK(d(3) == Scalar(0) && d(4) == Scalar(0));
  }
  CHECK(t.index() == n);
}

FLEXCTL_TEST(trajectory_bang_bang_closed_form) {
  for (double g : {1.0, 10.0, 100.0}) {
    bang_bang_closed_form<double>(g, 1.5707963267948966);
    bang_bang_closed_form<float>(g, 1.5707963267948966);
  }
  bang_bang_closed_form<double>(3.0, -0.4);
  bang_bang_closed_form<float>(3.0, -0.4);
}

// The seed's numbers: I_t = 4.075e-3, D = pi/2, M = 1 -> t_s = 0.16 s (gamma 1) and 1.6 s (gamma 100).
FLEXCTL_TEST(trajectory_seed_settling_times) {
  Traj<double> t;
  auto c = base_config<double>();
  CHECK(t.configure(c) == flexctl::Status::Ok);
  CHECK_NEAR(t.duration(), 0.16, 0.01, 0.0);
  c.gamma = 100;
  CHECK(t.configure(c) == flexctl::Status::Ok);
  CHECK_NEAR(t.duration(), 1.6, 0.01, 0.0);
  CHECK_NEAR(t.duration(), 2.0 * std::sqrt(100.0 * 4.075e-3 * 1.5707963267948966), 1e-15, 0.0);
}

// Exact right-continuous values at the phase boundaries when they fall on samples:
// I = 1, M = 1, D = 1 -> a = 1, t_s = 2; dt = 0.25 puts samples at 0, 1 and 2.
FLEXCTL_TEST(trajectory_boundary_conventions) {
  Traj<double> t;
  Traj<double>::Config c;
  c.distance = 1, c.inertia = 1, c.u_max = 1, c.dt = 0.25;
  CHECK(t.configure(c) == flexctl::Status::Ok);
  CHECK(t.duration() == 2.0);
  CHECK(t.sample(0)(2) == 1.0 && t.sample(0)(0) == 0.0);
  CHECK(t.sample(4)(2) == -1.0 && t.sample(4)(0) == 0.5 && t.sample(4)(1) == 1.0);
  CHECK(t.sample(8)(0) == 1.0 && t.sample(8)(1) == 0.0 && t.sample(8)(2) == 0.0);
  CHECK(t.sample(1000)(0) == 1.0);
  CHECK(t.at(-1e-9)(0) == 0.0 && t.at(-1e-9)(2) == 0.0);
  CHECK(t.at(std::numeric_limits<double>::quiet_NaN())(0) == 0.0);
}

FLEXCTL_TEST(trajectory_raw_step_gamma_zero) {
  Traj<double> t;
  auto c = base_config<double>();
  c.gamma = 0;
  CHECK(t.configure(c) == flexctl::Status::Ok);
  CHECK(t.duration() == 0.0);
  CHECK(std::isinf(t.peak_acceleration()));
  const auto d = t.step();
  CHECK(d(0) == c.distance && d(1) == 0.0 && d(2) == 0.0 && d(3) == 0.0 && d(4) == 0.0);
  CHECK(t.at(-1e-3)(0) == 0.0);
}

FLEXCTL_TEST(trajectory_zero_distance) {
  Traj<double> t;
  auto c = base_config<double>();
  c.distance = 0;
  CHECK(t.configure(c) == flexctl::Status::Ok);
  CHECK(t.duration() == 0.0);
  CHECK(t.step().isZero(0.0));
  c.jerk_max = 10;
  CHECK(t.configure(c) == flexctl::Status::Ok);
  CHECK(t.duration() == 0.0);
  CHECK(t.step().isZero(0.0));
}

// Jerk-limited, both cases, against the closed forms of the phase times:
// a = 1, J = 2 -> Tj = 0.5, threshold 2 a^3 / J^2 = 0.5.
template <typename Scalar>
void jerk_limited_case(double D, double want_tj, double want_ta, double want_ap) {
  Traj<Scalar> t;
  typename Traj<Scalar>::Config c;
  c.distance = Scalar(D), c.inertia = 1, c.u_max = 1, c.jerk_max = 2, c.dt = Scalar(1e-3);
  CHECK(t.configure(c) == flexctl::Status::Ok);
  const double eps = tol<Scalar>();
  CHECK_NEAR(t.jerk_time(), want_tj, eps, eps);
  CHECK_NEAR(t.constant_acceleration_time(), want_ta, eps, eps);
  CHECK_NEAR(t.peak_acceleration(), want_ap, eps, 0.0);
  CHECK_NEAR(t.duration(), 4 * want_tj + 2 * want_ta, eps, 0.0);
  // |D| = a_p (Tj + Ta)(2 Tj + Ta)
  CHECK_NEAR(want_ap * (want_tj + want_ta) * (2 * want_tj + want_ta), std::fabs(D), 1e-12, 0.0);
  // Bounds, continuity of acceleration (jerk-limited) and velocity, rest at the end.
  auto prev = t.step();
  const double dt = 1e-3, J = 2, a = 1;
  double vmax = 0;
  const auto n = static_cast<std::uint64_t>(t.duration() / static_cast<Scalar>(dt)) + 10;
  for (std::uint64_t k = 1; k < n; ++k) {
    const auto d = t.step();
    CHECK(std::fabs(static_cast<double>(d(2))) <= a * (1 + eps));
    CHECK(std::fabs(static_cast<double>(d(3))) <= J * (1 + eps));
    CHECK(std::fabs(static_cast<double>(d(2) - prev(2))) <= J * dt * (1 + 1e-3));
    CHECK(std::fabs(static_cast<double>(d(1) - prev(1))) <= a * dt * (1 + 1e-3));
    vmax = std::fmax(vmax, std::fabs(static_cast<double>(d(1))));
    prev = d;
  }
  CHECK_NEAR(prev(0), D, 0.0, 0.0);
  CHECK(prev(1) == Scalar(0) && prev(2) == Scalar(0));
  CHECK_NEAR(vmax, want_ap * (want_tj + want_ta), 1e-3, 0.0);
  // Position at the midpoint is D / 2 (point symmetry).
  CHECK_NEAR(t.at(t.duration() / 2)(0), D / 2, eps, eps);
}

FLEXCTL_TEST(trajectory_jerk_limited_closed_form) {
  // D = 3 >= 0.5: Tj = 0.5, Ta = (-1.5 + sqrt(0.25 + 12)) / 2, a_p = 1.
  const double ta = (-1.5 + std::sqrt(0.25 + 12.0)) / 2.0;
  jerk_limited_case<double>(3.0, 0.5, ta, 1.0);
  jerk_limited_case<float>(3.0, 0.5, ta, 1.0);
  jerk_limited_case<double>(-3.0, 0.5, ta, 1.0);
  // D = 0.25 < 0.5: Ta = 0, Tj = cbrt(0.25 / 4), a_p = 2 Tj.
  const double tj = std::cbrt(0.0625);
  jerk_limited_case<double>(0.25, tj, 0.0, 2 * tj);
  jerk_limited_case<float>(0.25, tj, 0.0, 2 * tj);
  // Exactly at the threshold: both cases meet (Ta = 0, a_p = a).
  jerk_limited_case<double>(0.5, 0.5, 0.0, 1.0);
}

FLEXCTL_TEST(trajectory_jerk_limit_tends_to_bang_bang) {
  Traj<double> bb, jl;
  auto c = base_config<double>();
  CHECK(bb.configure(c) == flexctl::Status::Ok);
  double last = 1e300;
  const double a = bb.peak_acceleration();
  for (double J : {1e3, 1e4, 1e5, 1e6, 1e8, 1e10}) {
    c.jerk_max = J;
    CHECK(jl.configure(c) == flexctl::Status::Ok);
    CHECK(jl.duration() >= bb.duration());
    CHECK(jl.duration() <= last);
    last = jl.duration();
    // Expanding Ta for small Tj = a / J: duration = t_s + Tj + O(Tj^2 / t_s).
    if (J >= 1e5) CHECK_NEAR(jl.duration() - bb.duration(), a / J, 1e-2, 1e-12);
  }
  CHECK_NEAR(last, bb.duration(), 1e-6, 0.0);
  // gamma = 0 with a jerk limit: the pure-jerk profile (no acceleration limit).
  c.gamma = 0, c.jerk_max = 4;
  CHECK(jl.configure(c) == flexctl::Status::Ok);
  const double tj = std::cbrt(c.distance / 8.0);
  CHECK_NEAR(jl.duration(), 4 * tj, 1e-14, 0.0);
  CHECK_NEAR(jl.peak_acceleration(), 4 * tj, 1e-14, 0.0);
}

FLEXCTL_TEST(trajectory_counter_and_reset) {
  Traj<double> t;
  CHECK(t.step().isZero(0.0));  // not configured: rest, counter does not move
  CHECK(t.index() == 0u);
  CHECK(t.configure(base_config<double>()) == flexctl::Status::Ok);
  for (int k = 0; k < 37; ++k) (void)t.step();
  CHECK(t.index() == 37u);
  const auto d = t.sample(37);
  CHECK(t.step() == d);
  t.reset();
  CHECK(t.index() == 0u);
  CHECK(t.step() == t.sample(0));
  // Time is k * dt from the counter: a sample far out equals the direct evaluation.
  const std::uint64_t big = 123456789ULL;
  CHECK(t.sample(big) == t.at(static_cast<double>(big) * 1e-3));
}

FLEXCTL_TEST(trajectory_rejects_bad_configs) {
  using S = flexctl::Status;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto expect = [](Traj<double>::Config c, S want) {
    CHECK(Traj<double>::validate(c) == want);
    Traj<float>::Config f;
    f.distance = static_cast<float>(c.distance), f.inertia = static_cast<float>(c.inertia);
    f.u_max = static_cast<float>(c.u_max), f.gamma = static_cast<float>(c.gamma);
    f.jerk_max = static_cast<float>(c.jerk_max), f.dt = static_cast<float>(c.dt);
    CHECK(Traj<float>::validate(f) == want);
  };
  auto c = base_config<double>();
  expect(c, S::Ok);
  for (double bad : {nan, inf, -inf}) {
    auto d = c; d.distance = bad; expect(d, S::InvalidDistance);
  }
  for (double bad : {nan, inf, 0.0, -1.0}) {
    auto d = c; d.inertia = bad; expect(d, S::InvalidInertia);
  }
  for (double bad : {nan, inf, 0.0, -1.0}) {
    auto d = c; d.u_max = bad; expect(d, S::InvalidInputBound);
  }
  for (double bad : {nan, inf, -1e-9}) {
    auto d = c; d.gamma = bad; expect(d, S::InvalidGamma);
  }
  for (double bad : {nan, inf, -1.0}) {
    auto d = c; d.jerk_max = bad; expect(d, S::InvalidJerk);
  }
  for (double bad : {nan, inf, 0.0, -1e-3}) {
    auto d = c; d.dt = bad; expect(d, S::InvalidDt);
  }
  {  // u_max / (gamma I) overflows
    auto d = c; d.gamma = 1e-200; d.inertia = 1e-200;
    CHECK(Traj<double>::validate(d) == S::InvalidTrajectory);
  }
  {  // the duration overflows
    auto d = c; d.distance = 1e300; d.inertia = 1e300; d.gamma = 1e10;
    CHECK(Traj<double>::validate(d) == S::InvalidTrajectory);
  }
  CHECK(std::string_view(flexctl::parameter(S::InvalidJerk)) == "jerk_max");
  CHECK(std::string_view(flexctl::parameter(S::InvalidInputBound)) == "u_max");
  // A rejected configure() keeps the previous profile.
  Traj<double> t;
  CHECK(t.configure(c) == S::Ok);
  const double dur = t.duration();
  auto d = c; d.inertia = -1;
  CHECK(t.configure(d) == S::InvalidInertia);
  CHECK(t.duration() == dur && t.configured());
}

// Random configurations: continuity of position/velocity everywhere, the D/2 midpoint,
// and the exact end state (double).
FLEXCTL_TEST(trajectory_random_configs_consistent) {
  flexctl_test::Rng rng(7);
  Traj<double> t;
  for (int trial = 0; trial < 200; ++trial) {
    Traj<double>::Config c;
    c.distance = rng.uniform(-10, 10);
    c.inertia = std::exp(rng.uniform(-8, 3));
    c.u_max = std::exp(rng.uniform(-3, 3));
    c.gamma = rng.uniform(0, 50);
    c.jerk_max = rng.uniform() < 0.5 ? 0.0 : std::exp(rng.uniform(-2, 8));
    c.dt = 1e-3;
    CHECK(t.configure(c) == flexctl::Status::Ok);
    const double T = t.duration();
    if (!(T > 0)) continue;
    CHECK_NEAR(t.at(T / 2)(0), c.distance / 2, 1e-12, 1e-12 * std::fabs(c.distance));
    CHECK(t.at(T)(0) == c.distance);
    // Position and velocity continuous across every boundary (left/right limits).
    const double h = 1e-9 * T;
    for (double b : {t.jerk_time(), t.jerk_time() + t.constant_acceleration_time(), T / 2,
                     T - t.jerk_time() - t.constant_acceleration_time(), T - t.jerk_time(), T}) {
      const auto l = t.at(b - h), r = t.at(b);
      const double vpk = std::fabs(t.at(T / 2)(1)) + 1e-300;
      CHECK_NEAR(l(0), r(0), 0.0, 1e-7 * std::fabs(c.distance) + 1e-300);
      CHECK_NEAR(l(1), r(1), 0.0, 1e-7 * vpk);
    }
  }
}

template <typename Scalar>
std::size_t trajectory_allocations() {
  Traj<Scalar> t;
  auto c = base_config<Scalar>();
  c.jerk_max = Scalar(500);
  flexctl_test::NoHeap guard;
  (void)t.configure(c);
  t.reset();
  Scalar acc = 0;
  for (int k = 0; k < 10000; ++k) acc += t.step()(0);
  (void)Traj<Scalar>::validate(c);
  CHECK(std::isfinite(static_cast<double>(acc)));
  return guard.count();
}

FLEXCTL_TEST(trajectory_no_heap) {
#ifndef FLEXCTL_NO_ALLOC_COUNTER
  CHECK(trajectory_allocations<double>() == 0u);
  CHECK(trajectory_allocations<float>() == 0u);
#endif
}

}  // namespace

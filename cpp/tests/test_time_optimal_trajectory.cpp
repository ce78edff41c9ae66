// TimeOptimalTrajectory: eq. 23-25 in closed form, the jerk-limited profile,
// (status, field) for every invalid field, plans that cannot reproduce the move, and the
// cached-phase step() against random access. (No-heap: the case at the end, run by test_no_heap.cpp.)

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_time_optimal_trajectory(S) template class flexctl::TimeOptimalTrajectory<S>;

#ifndef FLEXCTL_STRICT_ONLY
#include <cmath>
#include <cstring>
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
  c.inertia = Scalar(4.075e-3);             // hub + table beam (Jalili & Olgac 1998, sec. 4)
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
  CHECK(t.configure(c) .ok());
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

// The paper's numbers (Jalili & Olgac 1998, sec. 4): I_t = 4.075e-3, D = pi/2, M = 1 -> t_s = 0.16 s (gamma 1) and 1.6 s (gamma 100).
FLEXCTL_TEST(trajectory_paper_settling_times) {
  Traj<double> t;
  auto c = base_config<double>();
  CHECK(t.configure(c) .ok());
  CHECK_NEAR(t.duration(), 0.16, 0.01, 0.0);
  c.gamma = 100;
  CHECK(t.configure(c) .ok());
  CHECK_NEAR(t.duration(), 1.6, 0.01, 0.0);
  CHECK_NEAR(t.duration(), 2.0 * std::sqrt(100.0 * 4.075e-3 * 1.5707963267948966), 1e-15, 0.0);
}

// Exact right-continuous values at the phase boundaries when they fall on samples:
// I = 1, M = 1, D = 1 -> a = 1, t_s = 2; dt = 0.25 puts samples at 0, 1 and 2.
FLEXCTL_TEST(trajectory_boundary_conventions) {
  Traj<double> t;
  Traj<double>::Config c;
  c.distance = 1, c.inertia = 1, c.u_max = 1, c.dt = 0.25;
  CHECK(t.configure(c) .ok());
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
  CHECK(t.configure(c) .ok());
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
  CHECK(t.configure(c) .ok());
  CHECK(t.duration() == 0.0);
  CHECK(t.step().isZero(0.0));
  c.jerk_max = 10;
  CHECK(t.configure(c) .ok());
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
  CHECK(t.configure(c) .ok());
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
  CHECK(bb.configure(c) .ok());
  double last = 1e300;
  const double a = bb.peak_acceleration();
  for (double J : {1e3, 1e4, 1e5, 1e6, 1e8, 1e10}) {
    c.jerk_max = J;
    CHECK(jl.configure(c) .ok());
    CHECK(jl.duration() >= bb.duration());
    CHECK(jl.duration() <= last);
    last = jl.duration();
    // Expanding Ta for small Tj = a / J: duration = t_s + Tj + O(Tj^2 / t_s).
    if (J >= 1e5) CHECK_NEAR(jl.duration() - bb.duration(), a / J, 1e-2, 1e-12);
  }
  CHECK_NEAR(last, bb.duration(), 1e-6, 0.0);
  // gamma = 0 with a jerk limit: the pure-jerk profile (no acceleration limit).
  c.gamma = 0, c.jerk_max = 4;
  CHECK(jl.configure(c) .ok());
  const double tj = std::cbrt(c.distance / 8.0);
  CHECK_NEAR(jl.duration(), 4 * tj, 1e-14, 0.0);
  CHECK_NEAR(jl.peak_acceleration(), 4 * tj, 1e-14, 0.0);
}

FLEXCTL_TEST(trajectory_counter_and_reset) {
  Traj<double> t;
  CHECK(t.step().isZero(0.0));  // not configured: rest, counter does not move
  CHECK(t.index() == 0u);
  CHECK(t.configure(base_config<double>()) .ok());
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

// step() takes its own route to t_k (the cached phase, the signed conversion of the
// counter on 64-bit cores, no branch for the unconfigured case): it must stay bitwise the
// sample(k) of the same k, across every phase of both signs, in float and double; and
// before configure() every output is +0 (sign bit clear), for at() too.
template <typename Scalar>
void step_is_bitwise_sample() {
  Traj<Scalar> t;
  for (int i = 0; i < 3; ++i) {
    const auto d = t.step();
    for (int n = 0; n < 5; ++n) CHECK(d(n) == Scalar(0) && !std::signbit(d(n)));
  }
  CHECK(t.index() == 0u);
  for (Scalar tt : {Scalar(0), Scalar(1), Scalar(1e30)}) {
    const auto d = t.at(tt);
    for (int n = 0; n < 5; ++n) CHECK(d(n) == Scalar(0) && !std::signbit(d(n)));
  }
  for (double jerk : {0.0, 40.0, 2000.0}) {
    for (double sign : {1.0, -1.0}) {
      auto c = base_config<Scalar>();
      c.distance = Scalar(sign * 0.3);
      c.jerk_max = Scalar(jerk);
      c.dt = Scalar(2e-4);
      CHECK(t.configure(c) .ok());
      const auto n = static_cast<std::uint64_t>(static_cast<double>(t.duration() / c.dt)) + 50;
      std::uint64_t mismatches = 0;
      for (std::uint64_t k = 0; k < n; ++k) {
        const auto s = t.step(), r = t.sample(k);
        if (std::memcmp(s.data(), r.data(), sizeof(Scalar) * 5) != 0) ++mismatches;
      }
      CHECK(mismatches == 0u);
      CHECK(t.index() == n);
    }
  }
}

FLEXCTL_TEST(trajectory_step_is_bitwise_sample) {
  step_is_bitwise_sample<double>();
  step_is_bitwise_sample<float>();
}

FLEXCTL_TEST(trajectory_rejects_bad_configs) {
  using S = flexctl::Status;
  using T = Traj<double>;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto expect = [](T::Config c, S want, const char* field) {
    const flexctl::Result r = T::validate(c);
    CHECK(r.status == want);
    CHECK(std::string_view(flexctl::field_name<T>(r)) == field);
    Traj<float>::Config f;
    f.distance = static_cast<float>(c.distance), f.inertia = static_cast<float>(c.inertia);
    f.u_max = static_cast<float>(c.u_max), f.gamma = static_cast<float>(c.gamma);
    f.jerk_max = static_cast<float>(c.jerk_max), f.dt = static_cast<float>(c.dt);
    const flexctl::Result rf = Traj<float>::validate(f);
    CHECK(rf.status == want);
    CHECK(std::string_view(flexctl::field_name<Traj<float>>(rf)) == field);
  };
  auto c = base_config<double>();
  expect(c, S::Ok, "");
  for (double bad : {nan, inf, -inf}) {
    auto d = c; d.distance = bad; expect(d, S::NotFinite, "distance");
  }
  for (double bad : {nan, inf}) {
    auto d = c; d.inertia = bad; expect(d, S::NotFinite, "inertia");
    d = c; d.u_max = bad; expect(d, S::NotFinite, "u_max");
    d = c; d.gamma = bad; expect(d, S::NotFinite, "gamma");
    d = c; d.jerk_max = bad; expect(d, S::NotFinite, "jerk_max");
    d = c; d.dt = bad; expect(d, S::NotFinite, "dt");
  }
  for (double bad : {0.0, -1.0}) {
    auto d = c; d.inertia = bad; expect(d, S::OutOfRange, "inertia");
    d = c; d.u_max = bad; expect(d, S::OutOfRange, "u_max");
    d = c; d.dt = bad; expect(d, S::OutOfRange, "dt");
  }
  { auto d = c; d.gamma = -1e-9; expect(d, S::OutOfRange, "gamma"); }
  { auto d = c; d.jerk_max = -1.0; expect(d, S::OutOfRange, "jerk_max"); }
  {  // a = u_max / (gamma I): gamma I underflows to 0, a infinite
    auto d = c; d.gamma = 1e-200; d.inertia = 1e-200;
    const flexctl::Result r = T::validate(d);
    CHECK(r.status == S::NotFinite && r.field == T::kUMax);
  }
  {  // a subnormal
    auto d = c; d.u_max = 1e-300; d.inertia = 1e10;
    const flexctl::Result r = T::validate(d);
    CHECK(r.status == S::OutOfRange && r.field == T::kUMax);
  }
  {  // the duration overflows
    auto d = c; d.distance = 1e300; d.inertia = 1; d.u_max = 1e-300;
    const flexctl::Result r = T::validate(d);
    CHECK(r.status == S::NotFinite && r.field == T::kDistance);
  }
  CHECK(T::kFields.size() == 6u);
  const char* names[] = {"distance", "inertia", "u_max", "gamma", "jerk_max", "dt"};
  for (int i = 0; i < 6; ++i) CHECK(std::string_view(T::kFields[static_cast<std::size_t>(i)].name) == names[i]);
  CHECK(T::kJerkMax == 4 && T::kUMax == 2);
  // A rejected configure() keeps the previous profile and config().
  Traj<double> t;
  CHECK(t.configure(c).ok());
  const double dur = t.duration();
  auto d = c; d.inertia = -1;
  const flexctl::Result r = t.configure(d);
  CHECK(r.status == S::OutOfRange && r.field == T::kInertia);
  CHECK(t.duration() == dur && t.configured());
  CHECK(t.config().inertia == c.inertia && t.config().distance == c.distance);
}

// Regression: underflowed intermediate quantities used to give a "plan" whose positions are
// 1e68 |D| (the spec's example); it must be rejected, naming distance.
FLEXCTL_TEST(trajectory_rejects_plans_that_do_not_reproduce_the_move) {
  using T = Traj<double>;
  T::Config c;
  c.distance = 1e-300;
  c.inertia = 3.79e145;
  c.u_max = 2.77e152;
  c.gamma = 2.9e-122;
  c.dt = 2.18e-180;
  c.jerk_max = 1.797e308;
  const flexctl::Result r = T::validate(c);
  CHECK(r.status == flexctl::Status::OutOfRange);
  CHECK(std::string_view(flexctl::field_name<T>(r)) == "distance");
  T t;
  CHECK(!t.configure(c).ok() && !t.configured());
}

// Hypothesis-style: log-uniform configurations over the whole double range. Every accepted
// plan has its midpoint at |D|/2 (1e-9 relative) and every sampled position in [0, |D|]
// (times sign(D)), with finite derivatives; step() (cached phase) equals sample(k) bitwise.
template <typename Scalar>
void random_extreme_plans(int trials, double lo_exp, double hi_exp) {
  flexctl_test::Rng rng(31337);
  Traj<Scalar> t;
  int accepted = 0;
  auto logu = [&](double lo, double hi) { return static_cast<Scalar>(std::pow(10.0, rng.uniform(lo, hi))); };
  for (int trial = 0; trial < trials; ++trial) {
    typename Traj<Scalar>::Config c;
    c.distance = (rng.uniform() < 0.5 ? Scalar(-1) : Scalar(1)) * logu(lo_exp, hi_exp);
    c.inertia = logu(lo_exp, hi_exp);
    c.u_max = logu(lo_exp, hi_exp);
    const double g = rng.uniform();
    c.gamma = g < 0.1 ? Scalar(0) : logu(lo_exp, hi_exp);
    c.jerk_max = rng.uniform() < 0.3 ? Scalar(0) : logu(lo_exp, hi_exp);
    c.dt = logu(lo_exp, hi_exp);
    if (!t.configure(c).ok()) continue;
    ++accepted;
    const double D = static_cast<double>(c.distance), aD = std::fabs(D);
    const Scalar T = t.duration();
    CHECK(std::isfinite(static_cast<double>(T)) && T >= Scalar(0));
    int bad = 0;
    auto check_pos = [&](const typename Traj<Scalar>::Derivatives& d) {
      const double x = static_cast<double>(d(0)) * (D < 0 ? -1.0 : 1.0);
      bad += !(x >= 0.0 && x <= aD);
      for (int i = 0; i < 5; ++i) bad += !std::isfinite(static_cast<double>(d(i))) && t.peak_acceleration() < std::numeric_limits<Scalar>::infinity();
    };
    if (T > Scalar(0)) {
      const double mid = static_cast<double>(t.at(T / Scalar(2))(0));
      const double rel = std::is_same<Scalar, float>::value ? 1e-4 : 1e-9;
      CHECK_NEAR(mid, D / 2, rel, 0.0);
      // Boundaries, their neighbours and random times.
      const Scalar tj = t.jerk_time(), ta = t.constant_acceleration_time();
      const Scalar bs[] = {Scalar(0), tj, tj + ta, T / Scalar(2), T - tj - ta, T - tj, T};
      for (Scalar b : bs) {
        check_pos(t.at(b));
        check_pos(t.at(std::nextafter(b, Scalar(0))));
        check_pos(t.at(std::nextafter(b, T + T)));
      }
      for (int k = 0; k < 200; ++k) check_pos(t.at(static_cast<Scalar>(rng.uniform()) * T));
    }
    // step() against sample(k) over the move (at most ~4000 samples, spread by a coarser dt).
    const double steps = static_cast<double>(T) / static_cast<double>(c.dt);
    if (steps < 4000.0) {
      int mism = 0;
      t.reset();
      for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(steps) + 3; ++k) {
        const auto a = t.step();
        const auto s = t.sample(k);
        check_pos(a);
        mism += std::memcmp(a.data(), s.data(), sizeof(Scalar) * 5) != 0;
      }
      CHECK(mism == 0);
    }
    CHECK(bad == 0);
  }
  CHECK(accepted > trials / 10);
}

FLEXCTL_TEST(trajectory_random_extreme_plans_stay_in_range) {
  random_extreme_plans<double>(3000, -300.0, 300.0);
  random_extreme_plans<double>(3000, -12.0, 12.0);
  random_extreme_plans<float>(3000, -30.0, 30.0);
  random_extreme_plans<float>(3000, -6.0, 6.0);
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
    CHECK(t.configure(c) .ok());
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

// The one step counter of the library (numeric.hpp): flexctl::Step saturates at kStepMax = 2^63 - 1 (never wraps),
// and step_time(k, dt) is the nearest Scalar to k times dt on both sides of 2^32 (where a 32-bit core switches from
// its 32-bit conversion to the 64-bit one) and up to kStepMax.
template <typename Scalar>
void step_counter_boundaries() {
  using flexctl::kStepMax;
  using flexctl::Step;
  CHECK(kStepMax == static_cast<Step>(std::numeric_limits<std::int64_t>::max()));
  Step k = kStepMax - 2;
  flexctl::advance(k);
  CHECK(k == kStepMax - 1);
  flexctl::advance(k);
  CHECK(k == kStepMax);
  flexctl::advance(k);
  CHECK(k == kStepMax);  // saturated, not wrapped
  k = 0;
  flexctl::advance(k);
  CHECK(k == 1u);
  const Scalar dt = Scalar(1e-3);
  for (Step q : {Step(0), Step(1), Step(0xFFFFFFFFu) - 1, Step(0xFFFFFFFFu), Step(0x100000000u), Step(0x100000001u),
                 (Step(1) << 53) + 1, kStepMax - 1, kStepMax}) {
    const Scalar want = static_cast<Scalar>(q) * dt;  // the unsigned conversion, rounded to nearest
    CHECK(flexctl::step_time(q, dt) == want);
  }
  // sample(k) beyond kStepMax reads kStepMax, where step() stops.
  static Traj<Scalar> t;
  CHECK(t.configure(base_config<Scalar>()).ok());
  const auto at_max = t.sample(kStepMax);
  CHECK(t.sample(~Step(0)) == at_max && t.sample(kStepMax + 1) == at_max);
  CHECK(at_max(0) == base_config<Scalar>().distance);
}

FLEXCTL_TEST(step_counter_saturates_and_converts_at_its_boundaries) {
  step_counter_boundaries<double>();
  step_counter_boundaries<float>();
}

using flexctl_test::allocations_of;

template <typename Scalar>
void time_optimal_trajectory_no_heap() {  // TimeOptimalTrajectory: jerk-limited, step(), sample(), at()
  using T = flexctl::TimeOptimalTrajectory<Scalar>;
  T t;
  CHECK(allocations_of("TimeOptimalTrajectory", t, [](T& o) {
          typename T::Config c;
          c.distance = Scalar(1.5707963267948966);
          c.inertia = Scalar(4.075e-3);
          c.u_max = Scalar(1);
          c.jerk_max = Scalar(500);
          c.dt = Scalar(1e-3);
          CHECK(T::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset();
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) acc += o.step()(0) + o.sample(static_cast<std::uint64_t>(k))(1);
          acc += o.at(Scalar(0.01))(2);
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_time_optimal_trajectory() {
  time_optimal_trajectory_no_heap<double>();
  time_optimal_trajectory_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

// Determinism (two instances, same inputs -> bitwise-identical outputs) and long-run
// soak tests of every controller's time-dependent state (the no-heap test is test_no_heap.cpp).
//
// Soak length: FLEXCTL_SOAK_STEPS (read with std::getenv; "1000000" or "1e6"), default
// 1e8. The sanitizer build (tests/test_sanitizers.py) sets it to 1e6.
//
// Largest representable run length of each controller:
//  * TimeOptimalTrajectory: the step counter is a uint64 that saturates at UINT64_MAX
//    (step() stops advancing there): 1.8e19 steps, 5.8e8 years at 1 kHz. The time is
//    t = Scalar(k) * dt, recomputed from the counter (never accumulated): exact in k for
//    k < 2^53 (double, 2.9e5 years at 1 kHz) and k < 2^24 (float: 16 777 216 steps,
//    4.66 h at 1 kHz). Past those limits t is rounded to a neighbouring sample time, but
//    it stays monotone and finite, and every sample after the end of the move is exactly
//    (D, 0, 0, 0, 0), so a parked trajectory is correct for the whole uint64 range.
//  * ImpulseShaper: the ring head is an int in [0, span) that wraps to 0 by
//    design at every span-th step, so no run length overflows it (unbounded); the output
//    is a pure function of the last span inputs, so there is no drift either.
//  * Smcpe: no time-dependent state except fault_count (uint32 faulted steps since reset),
//    which saturates at UINT32_MAX = 4 294 967 295 faulted steps (49.7 days of
//    continuous faults at 1 kHz) instead of wrapping; the control law itself is
//    unbounded in run length.
//  * ImpulseShaper::fault_count: same uint32 saturation as Smcpe.
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "check.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "flexctl/smcpe.hpp"
#include "flexctl/time_optimal_trajectory.hpp"
#include "random.hpp"

namespace {

std::uint64_t soak_steps() {
  const char* e = std::getenv("FLEXCTL_SOAK_STEPS");
  if (e != nullptr && *e != '\0') {
    char* end = nullptr;
    const double v = std::strtod(e, &end);
    if (end != e && v >= 1.0 && v < 1e19) return static_cast<std::uint64_t>(v);
  }
  return 100000000ULL;
}

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// A random input value: mostly O(1), sometimes huge (up to 1e30 for float, 1e200 for
// double) and sometimes NaN/+-Inf.
template <typename Scalar>
Scalar fuzz_value(flexctl_test::Rng& r) {
  const double u = r.uniform();
  if (u < 0.01) return std::numeric_limits<Scalar>::quiet_NaN();
  if (u < 0.015) return std::numeric_limits<Scalar>::infinity();
  if (u < 0.02) return -std::numeric_limits<Scalar>::infinity();
  if (u < 0.03) {
    const double top = sizeof(Scalar) == 4 ? 30.0 : 200.0;
    return static_cast<Scalar>((r.uniform() < 0.5 ? -1.0 : 1.0) * std::pow(10.0, r.uniform(0.0, top)));
  }
  return static_cast<Scalar>(r.normal());
}

// ---------------------------------------------------------------- (a) determinism
template <typename Scalar>
void shaper_determinism(std::uint64_t seed) {
  using S = flexctl::ImpulseShaper<Scalar, 8, 1024>;
  flexctl_test::Rng r(seed);
  typename S::Config c;
  c.count = r.integer(1, 8);
  double t = 0.0;
  for (int i = 0; i < c.count; ++i) {
    c.amplitudes[i] = static_cast<Scalar>(r.uniform(0.05, 1.0));
    if (i > 0) t += r.uniform(0.0, 0.12);
    c.times[i] = static_cast<Scalar>(t);
  }
  c.dt = Scalar(0.001);
  c.rounding = r.uniform() < 0.5 ? flexctl::DelayRounding::Split : flexctl::DelayRounding::Nearest;
  c.y_min = Scalar(-2);
  c.y_max = Scalar(3);
  static S a, b;  // static: the delay line is not a stack object
  CHECK(a.configure(c) .ok());
  CHECK(b.configure(c) .ok());
  int mismatches = 0;
  for (int k = 0; k < 20000; ++k) {
    const Scalar x = fuzz_value<Scalar>(r);
    const Scalar ya = a.step(x), yb = b.step(x);
    mismatches += !same_bits(ya, yb) || a.fault() != b.fault() || a.fault_count() != b.fault_count();
  }
  CHECK(mismatches == 0);
  CHECK(a.fault_count() > 0);
}

template <typename Scalar>
void smcpe_determinism(std::uint64_t seed) {
  using S = flexctl::Smcpe<Scalar, 2, 3>;
  flexctl_test::Rng r(seed);
  typename S::Config c;
  c.dt = Scalar(0.001);
  for (int j = 0; j < 2; ++j) {
    const double p = r.uniform(0.5, 5.0), q = r.uniform(0.5, 5.0);  // (l + p)(l + q)
    c.surface(j, 0) = static_cast<Scalar>(p * q);
    c.surface(j, 1) = static_cast<Scalar>(p + q);
    c.P(j) = static_cast<Scalar>(r.uniform(0.0, 5.0));
    c.k(j) = static_cast<Scalar>(r.uniform(0.0, 2.0));
    c.eps(j) = static_cast<Scalar>(r.uniform(0.01, 0.5));
    c.u_min(j) = static_cast<Scalar>(-r.uniform(0.5, 3.0));
    c.u_max(j) = static_cast<Scalar>(r.uniform(0.5, 3.0));
    for (int i = 0; i < 2; ++i) c.B(j, i) = static_cast<Scalar>((i == j ? 1.0 : 0.0) + 0.3 * r.normal());
  }
  S a, b;
  CHECK(a.configure(c) .ok());
  CHECK(b.configure(c) .ok());
  typename S::Measured x = S::Measured::Zero();
  typename S::Desired xd = S::Desired::Zero();
  int mismatches = 0;
  for (int k = 0; k < 20000; ++k) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 3; ++i) x(j, i) = r.uniform() < 0.97 ? x(j, i) + Scalar(0.01) * static_cast<Scalar>(r.normal()) : fuzz_value<Scalar>(r);
      for (int i = 0; i < 4; ++i) xd(j, i) = r.uniform() < 0.97 ? static_cast<Scalar>(0.1 * r.normal()) : fuzz_value<Scalar>(r);
      for (int i = 0; i < 3; ++i)
        if (!std::isfinite(x(j, i)) && r.uniform() < 0.5) x(j, i) = Scalar(0);  // let random walks recover
    }
    const typename S::Vector ua = a.step(x, xd);
    const typename S::Vector ub = b.step(x, xd);
    mismatches += std::memcmp(ua.data(), ub.data(), sizeof(Scalar) * 2) != 0 || a.fault() != b.fault() ||
                  a.fault_count() != b.fault_count();
    const typename S::Vector pa = a.perturbation(), pb = b.perturbation();
    mismatches += std::memcmp(pa.data(), pb.data(), sizeof(Scalar) * 2) != 0;
  }
  CHECK(mismatches == 0);
  CHECK(a.fault_count() > 0);
}

template <typename Scalar>
void trajectory_determinism(std::uint64_t seed) {
  using T = flexctl::TimeOptimalTrajectory<Scalar>;
  flexctl_test::Rng r(seed);
  for (int rep = 0; rep < 8; ++rep) {
    typename T::Config c;
    c.distance = static_cast<Scalar>(r.uniform(-5.0, 5.0));
    c.inertia = static_cast<Scalar>(r.uniform(0.1, 3.0));
    c.u_max = static_cast<Scalar>(r.uniform(0.5, 5.0));
    c.gamma = static_cast<Scalar>(rep == 0 ? 0.0 : r.uniform(0.1, 3.0));
    c.jerk_max = static_cast<Scalar>(rep % 2 ? 0.0 : r.uniform(0.5, 50.0));
    c.dt = Scalar(0.001);
    T a, b;
    CHECK(a.configure(c) .ok());
    CHECK(b.configure(c) .ok());
    const int n = static_cast<int>(a.duration() / c.dt) + 50;
    int mismatches = 0;
    for (int k = 0; k < n; ++k) {
      const typename T::Derivatives da = a.step(), db = b.step();
      const typename T::Derivatives ds = b.sample(static_cast<std::uint64_t>(k));
      mismatches += std::memcmp(da.data(), db.data(), sizeof(Scalar) * 5) != 0;
      mismatches += std::memcmp(da.data(), ds.data(), sizeof(Scalar) * 5) != 0;
    }
    CHECK(mismatches == 0);
  }
}

FLEXCTL_TEST(determinism_two_instances_bitwise) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    shaper_determinism<double>(seed);
    shaper_determinism<float>(seed);
    smcpe_determinism<double>(seed);
    smcpe_determinism<float>(seed);
    trajectory_determinism<double>(seed);
    trajectory_determinism<float>(seed);
  }
}

// ---------------------------------------------------------------- (b) soak
template <typename Scalar>
void trajectory_soak(std::uint64_t n) {
  using T = flexctl::TimeOptimalTrajectory<Scalar>;
  typename T::Config c;
  c.distance = Scalar(-2.5);
  c.inertia = Scalar(1.5);
  c.u_max = Scalar(2);
  c.gamma = Scalar(1);
  c.jerk_max = Scalar(8);
  c.dt = Scalar(0.001);  // 1 kHz
  T tr;
  CHECK(tr.configure(c) .ok());
  const Scalar D = c.distance, T_end = tr.duration();
  std::uint64_t bad = 0, step_vs_sample = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const typename T::Derivatives d = tr.step();
    if (static_cast<Scalar>(k) * c.dt >= T_end) {
      // parked: exactly the final position at rest, every step
      bad += !(d(0) == D && d(1) == Scalar(0) && d(2) == Scalar(0) && d(3) == Scalar(0) && d(4) == Scalar(0));
    } else {
      bad += !(std::isfinite(d(0)) && std::fabs(d(0)) <= std::fabs(D) * Scalar(1.000001));
    }
    if ((k & 4095u) == 0) {
      const typename T::Derivatives s = tr.sample(k);
      step_vs_sample += std::memcmp(d.data(), s.data(), sizeof(Scalar) * 5) != 0;
    }
  }
  CHECK(bad == 0);
  CHECK(step_vs_sample == 0);
  CHECK(tr.index() == n);
  const typename T::Derivatives at_n = tr.sample(n);
  CHECK(at_n(0) == D);
  for (int i = 1; i < 5; ++i) CHECK(at_n(i) == Scalar(0));
  const typename T::Derivatives next = tr.step();
  CHECK(std::memcmp(next.data(), at_n.data(), sizeof(Scalar) * 5) == 0);
  CHECK(tr.index() == n + 1);
  // The far end of the counter range (UINT64_MAX itself is where step() saturates;
  // reaching it by stepping would take 5.8e8 years at 1 kHz): still exactly parked.
  const std::uint64_t far[] = {std::uint64_t(1) << 24, (std::uint64_t(1) << 24) + 1, std::uint64_t(1) << 53,
                               (std::uint64_t(1) << 53) + 1, std::numeric_limits<std::uint64_t>::max()};
  for (std::uint64_t k : far) {
    const typename T::Derivatives d = tr.sample(k);
    CHECK(d(0) == D && d(1) == Scalar(0) && d(2) == Scalar(0));
  }
}

FLEXCTL_TEST(soak_trajectory_counter) {
  const std::uint64_t n = soak_steps();
  trajectory_soak<double>(n);
  // float: t = float(k) * dt is exact only below 2^24 steps; soak just past that limit
  // (or n, whichever is smaller) to show the parked output is unaffected by the rounding.
  const std::uint64_t nf = n < (std::uint64_t(1) << 24) + 4096 ? n : (std::uint64_t(1) << 24) + 4096;
  trajectory_soak<float>(nf);
}

FLEXCTL_TEST(soak_shaper_ring_buffer) {
  const std::uint64_t n = soak_steps();
  using S = flexctl::ImpulseShaper<double, 4, 1024>;
  // Dyadic weights on whole-sample delays 0, 500, 997 (span 998, not a divisor of 1e8):
  // y = 0.25 c + 0.5 c + 0.25 c is exact, so a constant input must come out unchanged.
  S::Config c;
  c.count = 3;
  c.amplitudes = {1.0, 2.0, 1.0, 0.0};
  c.times = {0.0, 0.5, 0.997, 0.0};
  c.dt = 1e-3;
  c.y_min = -10.0;
  c.y_max = 10.0;
  static S dy, fr;
  CHECK(dy.configure(c) .ok());
  CHECK(dy.delay_samples() == 997);
  // Fractional delays, split: weights are not dyadic; the steady output must still be
  // bitwise constant forever (a function of the history only, nothing accumulates).
  S::Config f = c;
  f.amplitudes = {0.3, 0.45, 0.25, 0.0};
  f.times = {0.0, 0.3337, 0.6231, 0.0};
  CHECK(fr.configure(f) .ok());
  const int span_d = dy.delay_samples() + 1, span_f = fr.delay_samples() + 1;
  const double x = 1.5;
  double y_dy = 0.0, y_fr = 0.0, steady_fr = 0.0;
  std::uint64_t drift = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    y_dy = dy.step(x);
    y_fr = fr.step(x);
    if (k == static_cast<std::uint64_t>(span_f)) steady_fr = y_fr;
    if (k > static_cast<std::uint64_t>(span_d)) drift += y_dy != x;
    if (k > static_cast<std::uint64_t>(span_f)) drift += !same_bits(y_fr, steady_fr);
  }
  CHECK(drift == 0);
  CHECK(y_dy == x);
  CHECK(dy.state().head == static_cast<int>(n % static_cast<std::uint64_t>(span_d)));
  CHECK(fr.state().head == static_cast<int>(n % static_cast<std::uint64_t>(span_f)));
  CHECK(!dy.fault() && dy.fault_count() == 0u);
  // Ring indexing intact after ~n / span wraps: the impulse response is the tap set.
  for (int k = 0; k < span_d; ++k) dy.step(0.0);
  int wrong = 0;
  for (int k = 0; k < 1200; ++k) {
    const double y = dy.step(k == 0 ? 1.0 : 0.0);
    const double want = k == 0 ? 0.25 : k == 500 ? 0.5 : k == 997 ? 0.25 : 0.0;
    wrong += y != want;
  }
  CHECK(wrong == 0);
}

// fault_count saturation. Reaching UINT32_MAX takes 4 294 967 295 faulted steps
// (~10-20 s even for the cheapest controller), too long for this suite, so by default the
// documented behaviour is checked at a smaller scale: exactly +1 per faulted step
// (n of them, no skips, no wrap below 2^32), held output, no increment on finite steps,
// 0 after reset(). The saturation branch itself (`if (count < UINT32_MAX) ++count`) is
// exercised end to end by setting FLEXCTL_SOAK_SATURATE=1 (2^32 + 16 faulted steps).
FLEXCTL_TEST(soak_fault_count_saturates) {
  const std::uint64_t n = soak_steps();
  const std::uint64_t u32max = std::numeric_limits<std::uint32_t>::max();
  using S = flexctl::Smcpe<double, 1, 2>;
  S::Config c;
  c.dt = 1e-3;
  c.surface << 2.0;
  c.P << 1.0;
  c.k << 0.5;
  c.eps << 0.1;
  c.B << 2.0;
  c.u_min << -3.0;
  c.u_max << 3.0;
  S s;
  CHECK(s.configure(c) .ok());
  S::Measured x;
  S::Desired xd;
  x << 0.1, 0.2;
  xd << 0.0, 0.0, 1.0;
  const double held = s.step(x, xd)(0);
  CHECK(!s.fault());
  S::Measured bad = x;
  bad(0, 1) = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t not_held = 0;
  for (std::uint64_t k = 0; k < n; ++k) not_held += s.step(bad, xd)(0) != held;
  CHECK(not_held == 0);
  CHECK(s.fault());
  CHECK(static_cast<std::uint64_t>(s.fault_count()) == (n < u32max ? n : u32max));
  const std::uint32_t before = s.fault_count();
  CHECK(std::isfinite(s.step(x, xd)(0)));
  CHECK(!s.fault() && s.fault_count() == before);  // a finite step resumes, count is "since reset"
  s.reset();
  CHECK(s.fault_count() == 0u);

  const char* sat = std::getenv("FLEXCTL_SOAK_SATURATE");
  if (sat != nullptr && sat[0] == '1') {
    using Sh = flexctl::ImpulseShaper<double, 1, 2>;
    Sh::Config sc;
    sc.count = 1;
    sc.amplitudes = {1.0};
    sc.times = {0.0};
    sc.dt = 1e-3;
    Sh sh;
    CHECK(sh.configure(sc) .ok());
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::uint64_t k = 0; k < u32max + 16; ++k) sh.step(nan);
    CHECK(sh.fault_count() == std::numeric_limits<std::uint32_t>::max());
    CHECK(sh.fault());
  }
}

}  // namespace

// ImpulseShaper: eq. 7 on known inputs, statuses, faults, and no heap.
#include <cmath>
#include <cstdlib>
#include <limits>
#include <type_traits>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "random.hpp"

namespace {

template <typename Scalar>
using Shaper = flexctl::ImpulseShaper<Scalar, 8, 4096>;

template <typename Scalar>
typename Shaper<Scalar>::Config zv_config(Scalar dt, flexctl::DelayRounding r) {
  typename Shaper<Scalar>::Config c;
  c.count = 2;
  c.amplitudes = {Scalar(0.5), Scalar(0.5)};
  c.times = {Scalar(0), Scalar(0.10025)};  // 100.25 samples at 1 ms
  c.dt = dt;
  c.rounding = r;
  return c;
}

// Step response of a two-impulse shaper: 0.5 from k = 0, +0.5 (split over
// samples 100 and 101 as 0.375 / 0.125, or all at 100 when rounded).
template <typename Scalar>
void step_response(flexctl::DelayRounding r) {
  static Shaper<Scalar> s;
  CHECK(s.configure(zv_config<Scalar>(Scalar(1e-3), r)) == flexctl::Status::Ok);
  const bool split = r == flexctl::DelayRounding::Split;
  CHECK(s.tap_count() == (split ? 3 : 2));
  CHECK(s.delay_samples() == (split ? 101 : 100));
  const double tol = std::is_same<Scalar, float>::value ? 2e-5 : 1e-12;
  for (int k = 0; k < 200; ++k) {
    const double y = static_cast<double>(s.step(Scalar(1)));
    const double want = k < 100 ? 0.5 : (k == 100 ? (split ? 0.875 : 1.0) : 1.0);
    CHECK_NEAR(y, want, tol, tol);
  }
}

FLEXCTL_TEST(shaper_step_response_split_and_nearest) {
  step_response<double>(flexctl::DelayRounding::Split);
  step_response<double>(flexctl::DelayRounding::Nearest);
  step_response<float>(flexctl::DelayRounding::Split);
  step_response<float>(flexctl::DelayRounding::Nearest);
}

// Random impulse trains against a direct evaluation of eq. 7 with linear
// interpolation of the input history.
FLEXCTL_TEST(shaper_matches_direct_sum_on_random_trains) {
  flexctl_test::Rng rng(42);
  static Shaper<double> s;
  static double hist[5000];
  for (int trial = 0; trial < 50; ++trial) {
    Shaper<double>::Config c;
    c.count = rng.integer(1, 8);
    c.dt = rng.uniform(1e-4, 1e-2);
    double t = 0.0, sum = 0.0;
    for (int i = 0; i < c.count; ++i) {
      c.amplitudes[i] = rng.uniform(0.1, 1.0);
      sum += c.amplitudes[i];
      c.times[i] = t;
      t += rng.uniform(0.0, 300.0) * c.dt;
    }
    CHECK(s.configure(c) == flexctl::Status::Ok);
    for (int k = 0; k < 2000; ++k) {
      hist[k] = rng.normal();
      const double y = s.step(hist[k]);
      double want = 0.0;
      for (int i = 0; i < c.count; ++i) {
        const double d = c.times[i] / c.dt;
        const double lo = std::floor(d), f = d - lo;
        const int a = k - static_cast<int>(lo), b = a - 1;
        const double xa = a >= 0 ? hist[a] : 0.0, xb = b >= 0 ? hist[b] : 0.0;
        want += c.amplitudes[i] / sum * ((1.0 - f) * xa + f * xb);
      }
      CHECK_NEAR(y, want, 1e-12, 1e-12);
    }
  }
}

FLEXCTL_TEST(shaper_rejects_bad_configs) {
  using S = Shaper<double>;
  using flexctl::Status;
  const S::Config good = zv_config<double>(1e-3, flexctl::DelayRounding::Split);
  CHECK(S::validate(good) == Status::Ok);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    void (*mutate)(S::Config&);
    Status want;
  };
  static const Case cases[] = {
      {[](S::Config& c) { c.dt = 0.0; }, Status::InvalidDt},
      {[](S::Config& c) { c.dt = -1.0; }, Status::InvalidDt},
      {[](S::Config& c) { c.dt = std::numeric_limits<double>::quiet_NaN(); }, Status::InvalidDt},
      {[](S::Config& c) { c.count = 0; }, Status::InvalidCount},
      {[](S::Config& c) { c.count = 9; }, Status::InvalidCount},
      {[](S::Config& c) { c.amplitudes[1] = -0.5; }, Status::InvalidAmplitudes},
      {[](S::Config& c) { c.amplitudes[0] = std::numeric_limits<double>::infinity(); }, Status::InvalidAmplitudes},
      {[](S::Config& c) { c.times[1] = -0.1; }, Status::InvalidTimes},
      {[](S::Config& c) { c.times[0] = 0.2; }, Status::InvalidTimes},
      {[](S::Config& c) { c.times[1] = std::numeric_limits<double>::quiet_NaN(); }, Status::InvalidTimes},
      {[](S::Config& c) { c.times[1] = 4.096; }, Status::TooLong},      // 4096 samples > Capacity - 1
      {[](S::Config& c) { c.times[1] = 4.0955; }, Status::TooLong},     // split: taps 4095 and 4096
      {[](S::Config& c) { c.times[1] = 4.095; }, Status::Ok},           // exactly Capacity - 1
      {[](S::Config& c) { c.y_min = 1.0; c.y_max = 1.0; }, Status::InvalidLimits},
  };
  for (const Case& k : cases) {
    S::Config c = good;
    k.mutate(c);
    CHECK(S::validate(c) == k.want);
  }
  (void)nan;
  (void)inf;
  // A rejected configure() keeps the previous configuration.
  static S s;
  CHECK(s.configure(good) == Status::Ok);
  S::Config bad = good;
  bad.dt = 0.0;
  CHECK(s.configure(bad) == Status::InvalidDt);
  CHECK(s.configured() && s.tap_count() == 3);
  CHECK(flexctl::parameter(Status::InvalidDt)[0] == 'd');
}

template <typename Scalar>
void fault_holds_and_recovers() {
  static Shaper<Scalar> s;
  CHECK(s.configure(zv_config<Scalar>(Scalar(1e-3), flexctl::DelayRounding::Split)) == flexctl::Status::Ok);
  for (int k = 0; k < 10; ++k) s.step(Scalar(1));
  const Scalar held = s.step(Scalar(1));
  const Scalar bad[] = {std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::infinity(),
                        -std::numeric_limits<Scalar>::infinity()};
  for (Scalar b : bad) {
    CHECK(s.step(b) == held);
    CHECK(s.fault());
  }
  CHECK(s.fault_count() == 3u);
  const Scalar y = s.step(Scalar(1));
  CHECK(!s.fault());
  CHECK(std::isfinite(static_cast<double>(y)));
  // Huge values must not overflow into Inf.
  const Scalar huge = std::numeric_limits<Scalar>::max();
  CHECK(std::isfinite(static_cast<double>(s.step(huge))));
  CHECK(std::isfinite(static_cast<double>(s.step(-huge))));
}

FLEXCTL_TEST(shaper_fault_holds_output_and_recovers) {
  fault_holds_and_recovers<double>();
  fault_holds_and_recovers<float>();
}

template <typename Scalar>
std::size_t shaper_allocations() {
  static Shaper<Scalar> s;
  const auto c = zv_config<Scalar>(Scalar(1e-3), flexctl::DelayRounding::Split);
  flexctl_test::NoHeap guard;
  (void)s.configure(c);
  s.reset(Scalar(0.5));
  Scalar acc = 0;
  for (int k = 0; k < 10000; ++k) acc += s.step(Scalar(k % 7));
  CHECK(std::isfinite(static_cast<double>(acc)));
  return guard.count();
}

FLEXCTL_TEST(shaper_no_heap) {
#ifndef FLEXCTL_NO_ALLOC_COUNTER
  CHECK(shaper_allocations<double>() == 0u);
  CHECK(shaper_allocations<float>() == 0u);
  // The counter itself works: every kind of allocation inside the guard is seen.
  {
    struct alignas(64) Wide {
      double v[8];
    };
    flexctl_test::NoHeap guard;
    int* volatile p = new int(3);
    CHECK(guard.count() == 1u);
    Wide* volatile w = new Wide();
    CHECK(guard.count() == 2u);
    void* volatile q = nullptr;
    CHECK(posix_memalign(const_cast<void**>(&q), 64, 128) == 0);
    CHECK(guard.count() == 3u);
    void* volatile r = std::malloc(16);
    CHECK(guard.count() == 4u);
    delete p;
    delete w;
    std::free(q);
    std::free(r);
  }
#endif
}

}  // namespace

namespace {

// A long fractional delay in float is split, not snapped to a whole sample: the snap
// tolerance is two ulps of the delay, below float's own resolution of t / dt.
FLEXCTL_TEST(shaper_float_long_fractional_delay_split) {
  static flexctl::ImpulseShaper<float, 4, 40000> s;
  flexctl::ImpulseShaper<float, 4, 40000>::Config c;
  c.count = 2;
  c.amplitudes = {1.0f, 1.0f};
  c.times = {0.0f, 30.0002f};
  c.dt = 1e-3f;
  CHECK(s.configure(c) == flexctl::Status::Ok);
  CHECK(s.tap_count() == 3);
  CHECK(s.tap_delay(1) == 30000 && s.tap_delay(2) == 30001);
  CHECK_NEAR(s.tap_weight(1), 0.4, 2e-3, 0.0);
  CHECK_NEAR(s.tap_weight(2), 0.1, 8e-3, 0.0);
}

}  // namespace

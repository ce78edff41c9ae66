// ImpulseShaper: eq. 7 on known inputs, (status, field) of rejected configs, the storable
// bound and its faults, run() against step(). (No-heap: the case at the end, run by test_no_heap.cpp.)

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_impulse_shaper(S) template class flexctl::ImpulseShaper<S, 8, 1024>;

#ifndef FLEXCTL_STRICT_ONLY
#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <limits>
#include <string_view>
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
  CHECK(s.configure(zv_config<Scalar>(Scalar(1e-3), r)) .ok());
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
    CHECK(s.configure(c) .ok());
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
  CHECK(S::validate(good).ok());
  struct Case {
    void (*mutate)(S::Config&);
    Status status;
    const char* field;
  };
  static const Case cases[] = {
      {[](S::Config& c) { c.dt = 0.0; }, Status::OutOfRange, "dt"},
      {[](S::Config& c) { c.dt = -1.0; }, Status::OutOfRange, "dt"},
      {[](S::Config& c) { c.dt = std::numeric_limits<double>::quiet_NaN(); }, Status::NotFinite, "dt"},
      {[](S::Config& c) { c.dt = std::numeric_limits<double>::infinity(); }, Status::NotFinite, "dt"},
      {[](S::Config& c) { c.count = 0; }, Status::OutOfRange, "count"},
      {[](S::Config& c) { c.count = 9; }, Status::OutOfRange, "count"},
      {[](S::Config& c) { c.rounding = static_cast<flexctl::DelayRounding>(7); }, Status::OutOfRange, "rounding"},
      {[](S::Config& c) { c.amplitudes[1] = -0.5; }, Status::OutOfRange, "amplitudes"},  // sum 0
      {[](S::Config& c) { c.amplitudes[0] = std::numeric_limits<double>::infinity(); }, Status::NotFinite, "amplitudes"},
      {[](S::Config& c) { c.amplitudes = {1e308, 1e308}; }, Status::NotFinite, "amplitudes"},  // sum overflows
      {[](S::Config& c) {  // finite sum 1e-10, normalised weights 1e310: not finite
         c.count = 3; c.amplitudes = {1e300, -1e300, 1e-10}; c.times = {0.0, 0.001, 0.002};
       }, Status::NotFinite, "amplitudes"},
      {[](S::Config& c) { c.times[1] = -0.1; }, Status::OutOfRange, "times"},
      {[](S::Config& c) { c.times[0] = 0.2; }, Status::NotOrdered, "times"},
      {[](S::Config& c) { c.times[1] = std::numeric_limits<double>::quiet_NaN(); }, Status::NotFinite, "times"},
      {[](S::Config& c) { c.dt = 1e-320; }, Status::NotFinite, "times"},  // t / dt overflows
      {[](S::Config& c) { c.times[1] = 4.096; }, Status::TooLong, "times"},   // 4096 samples > Capacity - 1
      {[](S::Config& c) { c.times[1] = 4.0955; }, Status::TooLong, "times"},  // split: taps 4095 and 4096
      {[](S::Config& c) { c.times[1] = 4.095; }, Status::Ok, ""},             // exactly Capacity - 1
      {[](S::Config& c) { c.y_min = 1.0; c.y_max = 1.0; }, Status::NotOrdered, "y_min"},
      {[](S::Config& c) { c.y_min = std::numeric_limits<double>::quiet_NaN(); }, Status::NotFinite, "y_min"},
      {[](S::Config& c) { c.y_max = std::numeric_limits<double>::quiet_NaN(); }, Status::NotFinite, "y_max"},
      {[](S::Config& c) { c.y_min = -std::numeric_limits<double>::infinity(); }, Status::NotFinite, "y_min"},
      {[](S::Config& c) { c.y_max = std::numeric_limits<double>::infinity(); }, Status::NotFinite, "y_max"},
      {[](S::Config& c) { c.y_min = 2.0; c.y_max = 1.0; }, Status::NotOrdered, "y_min"},
      {[](S::Config& c) {  // no limit: the widest finite pair (the default)
         c.y_min = std::numeric_limits<double>::lowest(); c.y_max = std::numeric_limits<double>::max();
       }, Status::Ok, ""},
  };
  for (const Case& k : cases) {
    S::Config c = good;
    k.mutate(c);
    const flexctl::Result r = S::validate(c);
    CHECK(r.status == k.status);
    CHECK(std::string_view(flexctl::field_name<S>(r)) == k.field);
    if (!r.ok()) CHECK(std::string_view(flexctl::field_rule<S>(r)).size() > 0);
  }
  // kFields: one entry per Field, named as the Config members.
  CHECK(S::kFields.size() == 7u);
  CHECK(std::string_view(S::kFields[S::kAmplitudes].name) == "amplitudes");
  CHECK(std::string_view(S::kFields[S::kTimes].name) == "times");
  CHECK(std::string_view(S::kFields[S::kCount].name) == "count");
  CHECK(std::string_view(S::kFields[S::kDt].name) == "dt");
  CHECK(std::string_view(S::kFields[S::kRounding].name) == "rounding");
  CHECK(std::string_view(S::kFields[S::kYMin].name) == "y_min");
  CHECK(std::string_view(S::kFields[S::kYMax].name) == "y_max");
  // A rejected configure() keeps the previous configuration; config() is the accepted one.
  static S s;
  CHECK(!s.configured() && s.config().y_max == std::numeric_limits<double>::max());  // Config{} before
  CHECK(s.configure(good).ok());
  S::Config bad = good;
  bad.dt = 0.0;
  const flexctl::Result r = s.configure(bad);
  CHECK(r.status == Status::OutOfRange && r.field == S::kDt);
  CHECK(s.configured() && s.tap_count() == 3);
  CHECK(s.config().dt == good.dt && s.config().times[1] == good.times[1] && s.config().count == 2);
}

template <typename Scalar>
void fault_holds_and_recovers() {
  static Shaper<Scalar> s;
  CHECK(s.configure(zv_config<Scalar>(Scalar(1e-3), flexctl::DelayRounding::Split)) .ok());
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
  CHECK(s.configure(c) .ok());
  CHECK(s.tap_count() == 3);
  CHECK(s.tap_delay(1) == 30000 && s.tap_delay(2) == 30001);
  CHECK_NEAR(s.tap_weight(1), 0.4, 2e-3, 0.0);
  CHECK_NEAR(s.tap_weight(2), 0.1, 8e-3, 0.0);
}

}  // namespace

namespace {

// Regression: one huge input used to poison the delay line (3 * 1e308 overflowed for
// `span` steps, so 500 moderate inputs faulted after it). Now only the huge step faults.
template <typename Scalar>
void one_huge_input_faults_once(Scalar huge) {
  using S = flexctl::ImpulseShaper<Scalar, 4, 1024>;
  static S s;
  typename S::Config c;
  c.count = 2;
  c.amplitudes = {Scalar(3), Scalar(-2)};
  c.times = {Scalar(0), Scalar(0.5)};
  c.dt = Scalar(1e-3);
  c.y_min = Scalar(-10);
  c.y_max = Scalar(10);
  CHECK(s.configure(c).ok());
  CHECK(s.tap_count() == 2 && s.delay_samples() == 500);
  // S = 3 + 2 = 5 = 0.625 * 2^3: X = 2^(max_exponent - 4), the largest power of two <= max / 10.
  const Scalar X = s.input_bound();
  CHECK(X == std::ldexp(Scalar(1), std::numeric_limits<Scalar>::max_exponent - 4));
  CHECK(X <= std::numeric_limits<Scalar>::max() / Scalar(10) && Scalar(2) * X > std::numeric_limits<Scalar>::max() / Scalar(10));
  int faults = 0, fault_at = -1;
  Scalar y = Scalar(0);
  for (int k = 0; k < 611; ++k) {
    const Scalar x = k == 10 ? huge : Scalar(1);
    y = s.step(x);
    if (s.fault()) {
      ++faults;
      fault_at = k;
    }
    CHECK(std::isfinite(static_cast<double>(y)) && y >= c.y_min && y <= c.y_max);
  }
  CHECK(faults == 1 && fault_at == 10);
  CHECK(s.fault_count() == 1u);
  CHECK(y == Scalar(1));  // 3 - 2: the huge value was never stored
}

FLEXCTL_TEST(shaper_one_huge_input_faults_only_itself) {
  one_huge_input_faults_once<double>(1e308);
  one_huge_input_faults_once<double>(-1e308);
  one_huge_input_faults_once<float>(3e38f);
}

// Randomized: at most one huge value (|x| in [1e300, 1.7e308]) among moderate inputs: the
// moderate ones never fault, the huge one faults exactly when it exceeds input_bound(),
// the output stays finite and inside the limits, and run() matches step() bit for bit.
FLEXCTL_TEST(shaper_random_single_huge_value_never_poisons) {
  flexctl_test::Rng rng(2024);
  using S = Shaper<double>;
  static S s, b;
  static double in[3000], out[3000];
  for (int trial = 0; trial < 200; ++trial) {
    S::Config c;
    c.count = rng.integer(1, 8);
    c.dt = 1e-3;
    double t = 0.0;
    for (int i = 0; i < c.count; ++i) {
      c.amplitudes[i] = rng.uniform(-3.0, 3.0);
      c.times[i] = t;
      t += rng.uniform(0.0, 0.4);
    }
    c.rounding = rng.uniform() < 0.5 ? flexctl::DelayRounding::Split : flexctl::DelayRounding::Nearest;
    c.y_min = -rng.uniform(1.0, 1e6);
    c.y_max = rng.uniform(1.0, 1e6);
    if (!S::validate(c).ok()) continue;  // e.g. amplitudes summing to ~0
    CHECK(s.configure(c).ok() && b.configure(c).ok());
    const double X = s.input_bound();
    double sum_abs = 0.0;
    for (int j = 0; j < s.tap_count(); ++j) sum_abs += std::fabs(s.tap_weight(j));
    CHECK(2.0 * sum_abs * X <= std::numeric_limits<double>::max());
    int e = 0;
    CHECK(std::frexp(X, &e) == 0.5);  // a power of two
    const int n = 3000, at = rng.integer(0, n - 1);
    const double huge = (rng.uniform() < 0.5 ? -1.0 : 1.0) * std::exp(rng.uniform(std::log(1e300), std::log(1.7e308)));
    int bad = 0;
    for (int k = 0; k < n; ++k) {
      in[k] = k == at ? huge : 1e3 * rng.normal();
      const double y = s.step(in[k]);
      bad += !(std::isfinite(y) && y >= c.y_min && y <= c.y_max);
      bad += s.fault() != (k == at && !(std::fabs(huge) <= X));
    }
    CHECK(bad == 0);
    CHECK(s.fault_count() == (std::fabs(huge) <= X ? 0u : 1u));
    // The same inputs through run() in uneven chunks: identical bits, same fault state.
    int done = 0, mism = 0;
    while (done < n) {
      const int len = std::min(n - done, rng.integer(1, 100));
      b.run(in + done, out + done, len);
      done += len;
    }
    CHECK(s.configure(c).ok());
    for (int k = 0; k < n; ++k) {
      const double y = s.step(in[k]);
      mism += std::memcmp(&y, &out[k], sizeof y) != 0;
    }
    CHECK(mism == 0);
    CHECK(b.fault_count() == s.fault_count() && b.fault() == s.fault());
    CHECK(b.state().head == s.state().head);
  }
}

// reset(x0): an unstorable x0 gives a zero history and a fault; a storable one fills it.
FLEXCTL_TEST(shaper_reset_storable_bound) {
  using S = flexctl::ImpulseShaper<double, 4, 1024>;
  static S s;
  CHECK(s.step(1.0) == 0.0 && s.fault());  // before configure(): 0 and a fault
  S::Config c;
  c.count = 2;
  c.amplitudes = {1.0, 1.0};
  c.times = {0.0, 0.01};
  c.dt = 1e-3;
  CHECK(s.configure(c).ok());
  const double X = s.input_bound();
  CHECK(X == std::ldexp(1.0, 1022));  // S = 1 = 0.5 * 2^1
  s.reset(X);
  CHECK(!s.fault() && s.fault_count() == 0u && s.state().last_output == X);
  CHECK(s.step(X) == X);
  for (double bad : {std::nextafter(X, 2 * X), std::numeric_limits<double>::max(),
                     std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    s.reset(bad);
    CHECK(s.fault() && s.fault_count() == 1u && s.state().last_output == 0.0);
    CHECK(s.step(2.0) == 1.0 && !s.fault());  // (2 + 0) / 2: the history was zeroed
  }
}

// run() on every kind of input, tap count and block alignment equals repeated step().
template <typename Scalar>
void run_matches_step() {
  flexctl_test::Rng rng(99);
  using S = flexctl::ImpulseShaper<Scalar, 8, 512>;
  static S a, b;
  static Scalar in[1500], out[1500];
  for (int trial = 0; trial < 60; ++trial) {
    typename S::Config c;
    c.count = rng.integer(1, 8);
    c.dt = Scalar(1e-3);
    double t = 0.0;
    for (int i = 0; i < c.count; ++i) {
      c.amplitudes[i] = static_cast<Scalar>(rng.uniform(0.05, 1.0));
      c.times[i] = static_cast<Scalar>(t);
      t += trial % 3 == 0 ? rng.uniform(0.0, 0.003) : rng.uniform(0.0, 0.07);  // tiny spans too
    }
    c.y_min = Scalar(-2);
    c.y_max = Scalar(2);
    CHECK(a.configure(c).ok() && b.configure(c).ok());
    const double u0 = rng.uniform(-1.0, 1.0);
    a.reset(static_cast<Scalar>(u0));
    b.reset(static_cast<Scalar>(u0));
    const int n = 1500;
    for (int k = 0; k < n; ++k) {
      const double u = rng.uniform();
      in[k] = u < 0.01 ? std::numeric_limits<Scalar>::quiet_NaN()
              : u < 0.02 ? std::numeric_limits<Scalar>::max()
                         : static_cast<Scalar>(rng.normal());
    }
    int done = 0, mism = 0;
    while (done < n) {
      const int len = std::min(n - done, rng.integer(0, 80));
      b.run(in + done, out + done, len);
      for (int i = 0; i < len; ++i) {
        const Scalar y = a.step(in[done + i]);
        mism += std::memcmp(&y, &out[done + i], sizeof y) != 0;
      }
      done += len;
      mism += a.fault() != b.fault() || a.fault_count() != b.fault_count() || a.state().head != b.state().head;
    }
    CHECK(mism == 0);
    // In place (out == in).
    for (int k = 0; k < 200; ++k) out[k] = in[k];
    b.run(out, out, 200);
    for (int k = 0; k < 200; ++k) {
      const Scalar y = a.step(in[k]);
      mism += std::memcmp(&y, &out[k], sizeof y) != 0;
    }
    CHECK(mism == 0);
  }
}

FLEXCTL_TEST(shaper_run_matches_step_bitwise) {
  run_matches_step<double>();
  run_matches_step<float>();
}

using flexctl_test::allocations_of;

template <typename Scalar>
void impulse_shaper_no_heap() {  // ImpulseShaper: ZVD with split delays, step() and run()
  using S = flexctl::ImpulseShaper<Scalar, 8, 4096>;
  static S s;
  CHECK(allocations_of("ImpulseShaper", s, [](S& o) {
          typename S::Config c;
          c.count = 3;
          c.amplitudes = {Scalar(0.25), Scalar(0.5), Scalar(0.25)};
          c.times = {Scalar(0), Scalar(0.2503), Scalar(0.5006)};
          c.dt = Scalar(1e-3);
          CHECK(S::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset(Scalar(0.5));
          static Scalar buf[1000];
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) acc += o.step(Scalar(k % 7));
          for (int k = 0; k < 1000; ++k) buf[k] = Scalar(k % 5);
          o.run(buf, buf, 1000);
          CHECK(std::isfinite(static_cast<double>(acc + buf[999])));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_impulse_shaper() {
  impulse_shaper_no_heap<double>();
  impulse_shaper_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

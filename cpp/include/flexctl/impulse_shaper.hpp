// flexctl/impulse_shaper.hpp - runtime impulse-train shaper (seed 000 eq. 7).
//
//   y(t_k) = sum_i A_i x(t_k - t_i),   sum_i A_i = 1
//
// realised as a sparse FIR over a ring buffer whose capacity is a compile-time
// constant. A delay t_i / dt that falls between samples is either split
// linearly between the two neighbouring samples (DelayRounding::Split, the
// default: x(t_k - t_i) is linearly interpolated) or rounded to the nearest
// sample (DelayRounding::Nearest, ties to the longer delay). Delays within
// 4 machine epsilons (relative, i.e. two ulps) of a whole sample count as
// whole, so that a time like 0.5 s at dt = 1 ms gives exactly 500 samples in
// either mode. The longest realised delay must be <= Capacity - 1 samples.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// How a delay that is not a whole number of samples is realised.
enum class DelayRounding : std::uint8_t {
  Split = 0,    ///< weight split linearly between floor(d) and floor(d) + 1
  Nearest = 1,  ///< whole weight on the nearest sample (floor(d + 1/2))
};

/// Impulse-train shaper: sparse FIR on a fixed-capacity delay line.
///
/// @tparam Scalar       float or double
/// @tparam MaxImpulses  largest number of impulses a Config may hold
/// @tparam Capacity     delay-line length in samples; the longest realised delay must be < Capacity
template <typename Scalar, int MaxImpulses, int Capacity>
class ImpulseShaper {
  static_assert(MaxImpulses >= 1, "MaxImpulses must be >= 1");
  static_assert(Capacity >= 2, "Capacity must be >= 2");

 public:
  /// Largest number of FIR taps (each impulse makes at most two).
  static constexpr int kMaxTaps = 2 * MaxImpulses;

  /// Design of the shaper. Amplitudes are normalised by their sum in configure().
  struct Config {
    std::array<Scalar, MaxImpulses> amplitudes{};  ///< A_i (any finite values with a non-zero sum)
    std::array<Scalar, MaxImpulses> times{};       ///< t_i in s, >= 0, ascending
    int count = 0;                                  ///< number of impulses used, 1..MaxImpulses
    Scalar dt = Scalar(0);                          ///< sample period in s
    DelayRounding rounding = DelayRounding::Split;  ///< realisation of fractional delays
    Scalar y_min = std::numeric_limits<Scalar>::lowest();  ///< lower output limit
    Scalar y_max = std::numeric_limits<Scalar>::max();     ///< upper output limit
  };

  /// Run-time state. Only the first `span` entries of the history are used.
  struct State {
    std::array<Scalar, Capacity> history{};  ///< past inputs, ring buffer
    int head = 0;                            ///< slot of the current input
    Scalar last_input = Scalar(0);           ///< last finite input (written while faulted)
    Scalar last_output = Scalar(0);          ///< last output (held while faulted)
    bool fault = false;                      ///< the last step had a non-finite input or result
    std::uint32_t fault_count = 0;           ///< faulted steps since reset (saturates)
  };

  /// Check a configuration without touching the instance.
  static Status validate(const Config& c) noexcept {
    Taps t;
    return build(c, t);
  }

  /// Accept a configuration; on failure the previous one stays in force.
  /// A successful configure() is followed by reset(0).
  Status configure(const Config& c) noexcept {
    Taps t;
    const Status s = build(c, t);
    if (s != Status::Ok) return s;
    taps_ = t;
    y_min_ = c.y_min;
    y_max_ = c.y_max;
    configured_ = true;
    reset(Scalar(0));
    return Status::Ok;
  }

  /// Fill the history with x0 (a non-finite x0 is replaced by 0 and flags a fault).
  void reset(Scalar x0 = Scalar(0)) noexcept {
    const bool ok = is_finite(x0);
    const Scalar v = ok ? x0 : Scalar(0);
    for (int i = 0; i < taps_.span; ++i) state_.history[i] = v;
    state_.head = 0;
    state_.last_input = v;
    state_.last_output = clamp(v, y_min_, y_max_);
    state_.fault = !ok;
    state_.fault_count = ok ? 0u : 1u;
  }

  /// One sample: push x, return the shaped value. Never throws, never returns NaN/Inf.
  Scalar step(Scalar x) noexcept {
    if (!configured_) {
      state_.fault = true;
      return state_.last_output;
    }
    bool ok = is_finite(x);
    const Scalar in = ok ? x : state_.last_input;
    int head = state_.head + 1;
    if (head >= taps_.span) head = 0;
    state_.head = head;
    state_.history[head] = in;
    state_.last_input = in;
    Scalar y = Scalar(0);
    for (int j = 0; j < taps_.count; ++j) {
      int idx = head - taps_.delay[j];
      if (idx < 0) idx += taps_.span;
      y += taps_.weight[j] * state_.history[idx];
    }
    ok = ok && is_finite(y);
    if (ok) state_.last_output = clamp(y, y_min_, y_max_);
    note_fault(!ok);
    return state_.last_output;
  }

  /// Number of FIR taps after splitting/rounding and merging.
  int tap_count() const noexcept { return taps_.count; }
  /// Delay of tap j in samples (ascending in j).
  int tap_delay(int j) const noexcept { return taps_.delay[j]; }
  /// Weight of tap j (weights sum to 1).
  Scalar tap_weight(int j) const noexcept { return taps_.weight[j]; }
  /// Longest delay in samples (0 for a pass-through).
  int delay_samples() const noexcept { return taps_.count ? taps_.delay[taps_.count - 1] : 0; }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }
  /// True when the last step() saw a non-finite input (its output was held).
  bool fault() const noexcept { return state_.fault; }
  /// Faulted steps since the last reset().
  std::uint32_t fault_count() const noexcept { return state_.fault_count; }
  /// Read-only view of the run-time state.
  const State& state() const noexcept { return state_; }

 private:
  struct Taps {
    std::array<int, kMaxTaps> delay{};
    std::array<Scalar, kMaxTaps> weight{};
    int count = 0;
    int span = 0;  // ring length used: longest delay + 1 (0 until configured)
  };

  void note_fault(bool f) noexcept {
    state_.fault = f;
    if (f && state_.fault_count < std::numeric_limits<std::uint32_t>::max()) ++state_.fault_count;
  }

  // Adds weight w at delay d, merging with an existing tap at the same delay
  // and keeping the taps sorted by delay (insertion into a short array).
  static void add_tap(Taps& t, int d, Scalar w) noexcept {
    int j = t.count;
    while (j > 0 && t.delay[j - 1] > d) --j;
    if (j > 0 && t.delay[j - 1] == d) {
      t.weight[j - 1] += w;
      return;
    }
    for (int m = t.count; m > j; --m) {
      t.delay[m] = t.delay[m - 1];
      t.weight[m] = t.weight[m - 1];
    }
    t.delay[j] = d;
    t.weight[j] = w;
    ++t.count;
  }

  static Status build(const Config& c, Taps& t) noexcept {
    if (!is_finite(c.dt) || !(c.dt > Scalar(0))) return Status::InvalidDt;
    if (c.count < 1 || c.count > MaxImpulses) return Status::InvalidCount;
    if (!(c.y_min < c.y_max) || !(c.y_min == c.y_min) || !(c.y_max == c.y_max)) return Status::InvalidLimits;
    Scalar sum = Scalar(0);
    for (int i = 0; i < c.count; ++i) {
      if (!is_finite(c.amplitudes[i])) return Status::InvalidAmplitudes;
      sum += c.amplitudes[i];
    }
    if (!is_finite(sum) || sum == Scalar(0)) return Status::InvalidAmplitudes;
    for (int i = 0; i < c.count; ++i) {
      const Scalar ti = c.times[i];
      if (!is_finite(ti) || ti < Scalar(0) || (i > 0 && ti < c.times[i - 1])) return Status::InvalidTimes;
    }
    // Coarse bound in floating point first, so that no int conversion can overflow;
    // the exact one (realised longest delay <= Capacity - 1) follows below.
    const Scalar dmax = c.times[c.count - 1] / c.dt;
    if (!is_finite(dmax) || dmax > Scalar(Capacity)) return Status::TooLong;

    // Two ulps of d: absorbs the rounding of t / dt, never more than float's own resolution.
    constexpr Scalar tol = Scalar(4) * std::numeric_limits<Scalar>::epsilon();
    t = Taps{};
    for (int i = 0; i < c.count; ++i) {
      const Scalar w = c.amplitudes[i] / sum;
      const Scalar d = c.times[i] / c.dt;
      const Scalar whole = std::floor(d + Scalar(0.5));
      const Scalar scale = d > Scalar(1) ? d : Scalar(1);
      if (std::fabs(d - whole) <= tol * scale) {
        add_tap(t, static_cast<int>(whole), w);
      } else if (c.rounding == DelayRounding::Nearest) {
        add_tap(t, static_cast<int>(whole), w);
      } else {
        const Scalar lo = std::floor(d);
        const Scalar frac = d - lo;
        add_tap(t, static_cast<int>(lo), w * (Scalar(1) - frac));
        add_tap(t, static_cast<int>(lo) + 1, w * frac);
      }
    }
    if (t.delay[t.count - 1] > Capacity - 1) return Status::TooLong;
    t.span = t.delay[t.count - 1] + 1;
    return Status::Ok;
  }

  // All-zero defaults: a static instance lands in .bss, not as a flash image in .data.
  Taps taps_{};
  State state_{};
  Scalar y_min_ = Scalar(0);  // set by configure()
  Scalar y_max_ = Scalar(0);
  bool configured_ = false;
};

}  // namespace flexctl

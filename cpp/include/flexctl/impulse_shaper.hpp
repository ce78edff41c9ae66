// flexctl/impulse_shaper.hpp - runtime impulse-train shaper.
//
// The command is convolved with a train of impulses (Jalili & Olgac 1998,
// "Time-optimal/sliding mode control implementation for robust tracking of
// uncertain flexible structures", Mechatronics 8, eq. 7; the robust ZV^n trains
// of Singh & Vadali 1993, "Robust time-delay control", ASME J. Dyn. Sys. Meas.
// Control, are such trains):
//
//   y(t_k) = sum_i A_i x(t_k - t_i),   sum_i A_i = 1  (the amplitudes are normalised)
//
// realised as a sparse FIR over a delay line whose capacity is a compile-time
// constant. A delay t_i / dt that falls between samples is either split
// linearly between the two neighbouring samples (DelayRounding::Split, the
// default: x(t_k - t_i) is linearly interpolated) or rounded to the nearest
// sample (DelayRounding::Nearest, ties to the longer delay). Delays within
// 4 machine epsilons (relative, i.e. two ulps) of a whole sample count as
// whole, so that a time like 0.5 s at dt = 1 ms gives exactly 500 samples in
// either mode. The longest realised delay must be <= Capacity - 1 samples.
//
// Storable bound. With the realised tap weights w_j and S = sum_j |w_j| (summed
// in tap order), configure() fixes X = the largest power of two <= max / (2 S),
// i.e. X = 2^(max_exponent - 1 - e) where S = m 2^e, m in [1/2, 1) (frexp): it
// depends on the exponent of S only. A step stores x only when |x| <= X (one
// comparison, false for NaN and +/-Inf as well); otherwise it faults: the last
// accepted input is stored instead and the last output is held. Then every
// stored value obeys |h| <= X, and since scaling by a power of two is exact and
// rounding is monotone, the computed sum obeys |y| <= S X <= max / 2 (with or
// without fused multiply-adds): the output can never overflow, whatever the
// history, so no test of y is needed and no input can make a later moderate
// one fault.
//
// Delay line: a mirrored ring. Each input is written at slot `head` and at
// `head + span` (span = longest delay + 1), so the input of delay d is always
// history[head + span - d], one contiguous array without a wrap test; storage
// is 2 * Capacity values. step() sums the taps in ascending delay order; run()
// processes blocks of samples tap by tap with the same per-sample order, so
// its outputs are bitwise those of step() called n times.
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
/// @tparam Capacity     the longest realised delay must be <= Capacity - 1 samples
template <typename Scalar, int MaxImpulses, int Capacity>
class ImpulseShaper {
  static_assert(MaxImpulses >= 1, "MaxImpulses must be >= 1");
  static_assert(Capacity >= 2, "Capacity must be >= 2");
  static_assert(Capacity <= (1 << 29), "Capacity must fit the int slot arithmetic (2 * Capacity)");

 public:
  /// Largest number of FIR taps (each impulse makes at most two).
  static constexpr int kMaxTaps = 2 * MaxImpulses;

  /// The Config fields, in the order of Field; names are the members' (and Python's keywords).
  static constexpr std::array<FieldInfo, 7> kFields{{
      {"amplitudes", "finite, with a finite non-zero sum; normalised weights finite"},
      {"times", "finite, >= 0, ascending; longest delay <= Capacity - 1 samples"},
      {"count", "1..MaxImpulses"},
      {"dt", "finite, > 0"},
      {"rounding", "Split or Nearest"},
      {"y_min", "finite, < y_max"},
      {"y_max", "finite, > y_min"},
  }};
  /// Indices into kFields.
  enum Field : std::uint8_t { kAmplitudes = 0, kTimes, kCount, kDt, kRounding, kYMin, kYMax };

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

  /// Run-time state. The ring uses slots [0, 2 span): slot i and i + span hold the same input.
  struct State {
    std::array<Scalar, 2 * Capacity> history{};  ///< past inputs, mirrored ring
    int head = 0;                                ///< slot (in [0, span)) of the current input
    Scalar last_input = Scalar(0);               ///< last stored input (stored again while faulted)
    Scalar last_output = Scalar(0);              ///< last output (held while faulted)
    bool fault = false;                          ///< the last step's input was not storable
    std::uint32_t fault_count = 0;               ///< faulted steps since reset (saturates)
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    Taps t;
    return build(c, t);
  }

  /// Accept a configuration; on failure the previous one stays in force.
  /// A successful configure() is followed by reset(0).
  Result configure(const Config& c) noexcept {
    Taps t;
    const Result r = build(c, t);
    if (!r.ok()) return r;
    taps_ = t;
    config_ = c;
    configured_ = true;
    reset(Scalar(0));
    return r;
  }

  /// The configuration in force (Config{} before the first successful configure()).
  const Config& config() const noexcept { return configured_ ? config_ : default_config(); }

  /// Fill the history with x0; an x0 that is not storable (|x0| > input_bound(), NaN, Inf)
  /// is replaced by 0 and flags a fault. The held output is clamp(x0).
  void reset(Scalar x0 = Scalar(0)) noexcept {
    const bool ok = within(x0, taps_.bound);
    const Scalar v = ok ? x0 : Scalar(0);
    for (int i = 0; i < 2 * taps_.span; ++i) state_.history[i] = v;
    state_.head = 0;
    state_.last_input = v;
    state_.last_output = clamp(v, config_.y_min, config_.y_max);
    state_.fault = !ok;
    state_.fault_count = ok ? 0u : 1u;
  }

  /// One sample: push x, return the shaped value, always finite and inside [y_min, y_max].
  /// Before configure(): returns 0 and sets fault().
  Scalar step(Scalar x) noexcept {
    if (!configured_) {
      state_.fault = true;
      return state_.last_output;
    }
    if (!within(x, taps_.bound)) return fault_step();  // also NaN/Inf
    const Scalar* const base = push(x);
    // |y| <= max / 2 (see the header comment): finite, no test needed.
    const Scalar y = tap_sum(base);
    state_.last_output = clamp(y, config_.y_min, config_.y_max);
    state_.fault = false;
    return state_.last_output;
  }

  /// n samples at once: out[i] is what the i-th of n step(in[i]) calls would return, bit for
  /// bit, with the same fault() / fault_count() afterwards. out may be the same array as in.
  void run(const Scalar* in, Scalar* out, int n) noexcept {
    if (n <= 0) return;
    if (!configured_) {
      for (int i = 0; i < n; ++i) out[i] = state_.last_output;
      state_.fault = true;
      return;
    }
    const int span = taps_.span;
    const Scalar bound = taps_.bound;
    const Scalar lo = config_.y_min, hi = config_.y_max;
    int done = 0;
    while (done < n) {
      int head = state_.head + 1;  // slot of the block's first sample
      if (head == span) head = 0;
      int len = span - head;  // the block ends at the wrap: its slots are contiguous
      if (len > kBlock) len = kBlock;
      if (len > n - done) len = n - done;
      const Scalar* const x = in + done;
      Scalar* const y = out + done;
      Scalar* const base = &state_.history[static_cast<std::size_t>(head)];
      Scalar* const upper = base + span;
      // Inputs into the upper copies first: sample i reads slots <= head + span + i only,
      // and the lower copies of this block (read by nobody in it) are written afterwards.
      int bad = 0;
      for (int i = 0; i < len; ++i) {
        upper[i] = x[i];
        bad += !within(x[i], bound);
      }
      if (bad != 0) {  // rare: redo the block sample by sample (stored value and held output)
        Scalar last = state_.last_input;
        for (int i = 0; i < len; ++i) {
          last = within(x[i], bound) ? x[i] : last;
          upper[i] = last;
        }
      }
      Scalar acc[kBlock];
      accumulate(base, acc, len);
      for (int i = 0; i < len; ++i) base[i] = upper[i];
      state_.last_input = upper[len - 1];
      if (bad == 0) {
        for (int i = 0; i < len; ++i) y[i] = clamp(acc[i], lo, hi);
        state_.last_output = y[len - 1];
        state_.fault = false;
      } else {
        Scalar last = state_.last_output;
        bool f = false;
        for (int i = 0; i < len; ++i) {
          // x[i] is still the input here: y may alias x, but y[i] is written after x[i] is read.
          f = !within(x[i], bound);
          last = f ? last : clamp(acc[i], lo, hi);
          y[i] = last;
        }
        state_.last_output = last;
        state_.fault = f;
        count_faults(state_.fault_count, static_cast<std::uint32_t>(bad));
      }
      state_.head = head + len - 1;
      done += len;
    }
  }

  /// Largest storable |input| X (a power of two; 0 before configure()).
  Scalar input_bound() const noexcept { return taps_.bound; }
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
  /// True when the last step() faulted (input not storable, or not configured): output held.
  bool fault() const noexcept { return state_.fault; }
  /// Faulted steps since the last reset().
  std::uint32_t fault_count() const noexcept { return state_.fault_count; }
  /// Read-only view of the run-time state.
  const State& state() const noexcept { return state_; }

 private:
  static constexpr int kBlock = 64;   // samples per block of run() (its accumulators are on the stack)
  static constexpr int kUnroll = 32;  // taps of step()'s unrolled sum (more taps: a loop first)

  struct Taps {
    std::array<int, kMaxTaps> delay{};
    std::array<int, kMaxTaps> offset{};  // span - delay: slot of the tap relative to head
    std::array<Scalar, kMaxTaps> weight{};
    int count = 0;
    int span = 0;            // ring length: longest delay + 1 (0 until configured)
    Scalar bound = Scalar(0);  // X, the storable bound
  };

  static const Config& default_config() noexcept {
    static const Config d{};
    return d;
  }

  // Advances the head and stores v in both copies of its slot; returns the slot's address.
  Scalar* push(Scalar v) noexcept {
    const int span = taps_.span;
    int head = state_.head + 1;
    if (head == span) head = 0;
    state_.head = head;
    Scalar* const base = &state_.history[static_cast<std::size_t>(head)];
    base[0] = v;
    base[span] = v;
    state_.last_input = v;
    return base;
  }

  // A step whose input is not storable: the last stored input is stored again (the delay
  // line moves on), the output is held.
  Scalar fault_step() noexcept {
    (void)push(state_.last_input);
    return hold(state_.last_output, state_.fault, state_.fault_count);
  }

  // sum_j w_j base[span - d_j] in ascending j, starting from +0: unrolled as a jump into a
  // run of up to kUnroll taps (case k is tap n - k); more taps than that loop first.
  Scalar tap_sum(const Scalar* base) const noexcept {
    const Scalar* const w = taps_.weight.data();
    const int* const o = taps_.offset.data();
    const int n = taps_.count;
    Scalar y = Scalar(0);
    int j = 0;
    for (; j < n - kUnroll; ++j) y += w[j] * base[o[j]];
    const Scalar* const we = w + n;
    const int* const oe = o + n;
#define FLEXCTL_SHAPER_TAP(k)                                    \
  case k:                                                        \
    if constexpr (k <= kMaxTaps) y += we[-(k)] * base[oe[-(k)]]; \
    [[fallthrough]];
    switch (n - j) {
      FLEXCTL_SHAPER_TAP(32) FLEXCTL_SHAPER_TAP(31) FLEXCTL_SHAPER_TAP(30) FLEXCTL_SHAPER_TAP(29)
      FLEXCTL_SHAPER_TAP(28) FLEXCTL_SHAPER_TAP(27) FLEXCTL_SHAPER_TAP(26) FLEXCTL_SHAPER_TAP(25)
      FLEXCTL_SHAPER_TAP(24) FLEXCTL_SHAPER_TAP(23) FLEXCTL_SHAPER_TAP(22) FLEXCTL_SHAPER_TAP(21)
      FLEXCTL_SHAPER_TAP(20) FLEXCTL_SHAPER_TAP(19) FLEXCTL_SHAPER_TAP(18) FLEXCTL_SHAPER_TAP(17)
      FLEXCTL_SHAPER_TAP(16) FLEXCTL_SHAPER_TAP(15) FLEXCTL_SHAPER_TAP(14) FLEXCTL_SHAPER_TAP(13)
      FLEXCTL_SHAPER_TAP(12) FLEXCTL_SHAPER_TAP(11) FLEXCTL_SHAPER_TAP(10) FLEXCTL_SHAPER_TAP(9)
      FLEXCTL_SHAPER_TAP(8) FLEXCTL_SHAPER_TAP(7) FLEXCTL_SHAPER_TAP(6) FLEXCTL_SHAPER_TAP(5)
      FLEXCTL_SHAPER_TAP(4) FLEXCTL_SHAPER_TAP(3) FLEXCTL_SHAPER_TAP(2) FLEXCTL_SHAPER_TAP(1)
      default:
        break;
    }
#undef FLEXCTL_SHAPER_TAP
    return y;
  }

  // W samples starting at slot offset i, all taps, the W accumulators in registers.
  template <int W>
  void chunk(const Scalar* base, Scalar* acc, int i) const noexcept {
    Scalar a[W];
    for (int m = 0; m < W; ++m) a[m] = Scalar(0);
    const int n = taps_.count;
    for (int j = 0; j < n; ++j) {
      const Scalar w = taps_.weight[j];
      const Scalar* const s = base + taps_.offset[j] + i;
      for (int m = 0; m < W; ++m) a[m] += w * s[m];
    }
    for (int m = 0; m < W; ++m) acc[i + m] = a[m];
  }

  // acc[i] = sum_j w_j x(k_i - d_j) for the len samples whose slots start at base, taps in
  // ascending j for every sample (the order of step()).
  void accumulate(const Scalar* base, Scalar* acc, int len) const noexcept {
    int i = 0;
    for (; i + 16 <= len; i += 16) chunk<16>(base, acc, i);
    for (; i + 4 <= len; i += 4) chunk<4>(base, acc, i);
    for (; i < len; ++i) chunk<1>(base, acc, i);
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

  static Result build(const Config& c, Taps& t) noexcept {
    const Result r = check_positive(c.dt, kDt);
    if (!r.ok()) return r;
    if (c.count < 1 || c.count > MaxImpulses) return reject(Status::OutOfRange, kCount);
    if (c.rounding != DelayRounding::Split && c.rounding != DelayRounding::Nearest)
      return reject(Status::OutOfRange, kRounding);
    const Result lim = check_limits(c.y_min, c.y_max, kYMin, kYMax);
    if (!lim.ok()) return lim;
    Scalar sum = Scalar(0);
    for (int i = 0; i < c.count; ++i) {
      if (!is_finite(c.amplitudes[i])) return reject(Status::NotFinite, kAmplitudes);
      sum += c.amplitudes[i];
    }
    if (!is_finite(sum)) return reject(Status::NotFinite, kAmplitudes);
    if (sum == Scalar(0)) return reject(Status::OutOfRange, kAmplitudes);
    for (int i = 0; i < c.count; ++i) {
      const Scalar ti = c.times[i];
      if (!is_finite(ti)) return reject(Status::NotFinite, kTimes);
      if (ti < Scalar(0)) return reject(Status::OutOfRange, kTimes);
      if (i > 0 && ti < c.times[i - 1]) return reject(Status::NotOrdered, kTimes);
    }
    // The longest delay in samples, t / dt (a derived quantity, named after times), coarse
    // bound in floating point first so that no int conversion can overflow; the exact one
    // (realised longest delay <= Capacity - 1) follows below.
    const Scalar dmax = c.times[c.count - 1] / c.dt;
    if (!is_finite(dmax)) return reject(Status::NotFinite, kTimes);
    if (dmax > Scalar(Capacity)) return reject(Status::TooLong, kTimes);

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
    if (t.delay[t.count - 1] > Capacity - 1) return reject(Status::TooLong, kTimes);
    // S = sum |w_j| over the realised taps, in tap order (the order of step()'s sum).
    Scalar s = Scalar(0);
    for (int j = 0; j < t.count; ++j) s += std::fabs(t.weight[j]);
    if (!is_finite(s)) return reject(Status::NotFinite, kAmplitudes);
    t.span = t.delay[t.count - 1] + 1;
    for (int j = 0; j < t.count; ++j) t.offset[j] = t.span - t.delay[j];
    t.bound = storable_bound(s);  // numeric.hpp: largest power of two <= max / (2 s)
    return Result{};
  }

  // All-zero defaults: a static instance lands in .bss, not as a flash image in .data
  // (config_ holds zero limits until configure(); config() returns Config{} until then).
  static constexpr Config zero_config() noexcept {
    Config c{};
    c.y_min = Scalar(0);
    c.y_max = Scalar(0);
    return c;
  }

  Taps taps_{};
  State state_{};
  Config config_ = zero_config();
  bool configured_ = false;
};

}  // namespace flexctl

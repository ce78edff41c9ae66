// flexctl/numeric.hpp - small helpers shared by every controller (no heap, no throw).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace flexctl {

/// True when v is neither NaN nor +/-Inf. Works for float and double.
template <typename Scalar>
constexpr bool is_finite(Scalar v) noexcept {
  return v == v && v <= std::numeric_limits<Scalar>::max() && v >= std::numeric_limits<Scalar>::lowest();
}

/// True when every coefficient of a fixed-size Eigen vector/matrix is finite:
/// x * 0 is 0 for finite x and NaN for NaN and +/-Inf, so one (SIMD) sum
/// decides; it cannot overflow.
template <typename Dense>
bool all_finite(const Dense& m) noexcept {
  const typename Dense::Scalar acc = (m.array() * typename Dense::Scalar(0)).sum();
  return acc == acc;
}

/// Largest power of two <= v, for finite v > 0 (0 otherwise). Bounds built from it are
/// insensitive to last-bit differences in v (the same bound in C++ and in a reference).
/// Exact by construction: doubling and halving a power of two never round (subnormals
/// included), so this is what frexp/ldexp would give (2^(e - 1) for v = m 2^e), without
/// libm (whose errno pulls a reentrancy struct into .data on newlib). Configure-time only:
/// at most ~1100 iterations at the extremes of the range, 0 to 2 for v near 1.
template <typename Scalar>
Scalar pow2_floor(Scalar v) noexcept {
  if (!(v > Scalar(0)) || !is_finite(v)) return Scalar(0);
  Scalar p = Scalar(1);
  if (v >= Scalar(1)) {
    while (p * Scalar(2) <= v) p *= Scalar(2);  // p * 2 overflows to inf at the top: stops
  } else {
    while (p > v) p *= Scalar(0.5);
  }
  return p;
}

/// Clamp v into [lo, hi] (lo <= hi assumed; validated at configure time).
/// Written as max-then-min so compilers emit branch-free min/max instructions:
/// the cost does not depend on the data (no mispredictions on noisy inputs).
/// A NaN v stays NaN (callers test for it).
template <typename Scalar>
constexpr Scalar clamp(Scalar v, Scalar lo, Scalar hi) noexcept {
  const Scalar a = v < lo ? lo : v;
  return a > hi ? hi : a;
}

/// Largest power of two X with 2 s X <= max (for finite s > 0): the storable input bound
/// of a weighted sum with sum_j |w_j| = s, so that |sum_j w_j h_j| <= s X <= max / 2 for any
/// |h_j| <= X, with or without fused multiply-adds. Exactly "the largest power of two <=
/// max / (2 s)", decided without a division: 2 s X is an exact scaling of s (or +Inf), so
/// the comparison with max is exact; the result only depends on the binary exponent of s
/// (X = 2^(max_exponent - 1 - e) for s = m 2^e, m in [1/2, 1), as frexp would say), so
/// last-bit differences in s only matter when s sits at a power of two. It equals
/// pow2_floor(max / (2 s)) for s >= 1/2 (that quotient never rounds across a power of two).
/// s < 1/2 gives 2^(max_exponent - 1), the largest power of two; s = 0, Inf or NaN give 0.
template <typename Scalar>
Scalar storable_bound(Scalar s) noexcept {
  if (!(s > Scalar(0)) || !is_finite(s)) return Scalar(0);
  constexpr Scalar kMax = std::numeric_limits<Scalar>::max();
  Scalar x = Scalar(1);
  for (int i = 1; i < std::numeric_limits<Scalar>::max_exponent; ++i) x *= Scalar(2);  // 2^(max_exponent - 1)
  while (s * x * Scalar(2) > kMax) x *= Scalar(0.5);  // (s x) 2: exact, or +Inf
  return x;
}

/// The storable-input guard of one value: |x| <= bound, one mask and one comparison, false for NaN
/// and +/-Inf (for a finite bound). Every controller's test of a run-time input is this, or the
/// branch-free StorableGuard below for several values at once.
template <typename Scalar>
inline bool within(Scalar x, Scalar bound) noexcept {
  return std::fabs(x) <= bound;
}

/// The storable-input guard of a set of values, without a data-dependent branch: the largest |v| seen
/// by magnitude() (a NaN is dropped by the max) and the sum of v * 0 seen by finite() (0 for finite v,
/// NaN for NaN and +/-Inf; it cannot overflow). add() does both; ok(bound) then decides with one branch.
/// A controller whose NaN inputs always reach a value it tests with finite() feeds them to magnitude()
/// only (MirrorDescentIsm: the inputs reach s and u).
template <typename Scalar>
struct StorableGuard {
  Scalar big = Scalar(0);  ///< largest |v| given to magnitude() (NaN dropped)
  Scalar bad = Scalar(0);  ///< sum of v * 0 of the values given to finite(): NaN unless all were finite

  /// Track |v| (max, no branch).
  void magnitude(Scalar v) noexcept {
    const Scalar a = std::fabs(v);
    big = big < a ? a : big;
  }
  /// Track whether v is finite.
  void finite(Scalar v) noexcept { bad += v * Scalar(0); }
  /// Track whether a and b are finite, with one addition (a * 0 + b * 0: no longer dependency chain).
  void finite(Scalar a, Scalar b) noexcept { bad += a * Scalar(0) + b * Scalar(0); }
  /// Both: |v| and whether v is finite.
  void add(Scalar v) noexcept {
    magnitude(v);
    finite(v);
  }
  /// True when every |v| was <= bound and every value given to finite() was finite.
  bool ok(Scalar bound) const noexcept { return big <= bound && bad == bad; }
};

/// A step that faulted: raise the fault flag, count it (saturating at the largest uint32) and return the
/// held (last) output. The one form of every controller's hold().
template <class Out>
inline const Out& hold(const Out& last, bool& fault, std::uint32_t& fault_count) noexcept {
  fault = true;
  if (fault_count != std::numeric_limits<std::uint32_t>::max()) ++fault_count;
  return last;
}

/// fault_count += n, saturating at the largest uint32 (a block of n faulted samples).
inline void count_faults(std::uint32_t& fault_count, std::uint32_t n) noexcept {
  const std::uint32_t room = std::numeric_limits<std::uint32_t>::max() - fault_count;
  fault_count += n < room ? n : room;
}

/// The step counter of every controller that counts its steps: k = 0 after reset(), advanced by
/// advance() once per counted step.
using Step = std::uint64_t;

/// Where a Step stops: 2^63 - 1 (292 years of steps at 1 GHz). advance() saturates here (it never wraps
/// to 0), and step_time() relies on it (the signed conversion below).
inline constexpr Step kStepMax = static_cast<Step>(std::numeric_limits<std::int64_t>::max());

/// k += 1, saturating at kStepMax, for every k <= kStepMax (every Step a controller holds: advance()
/// and the clamps of seek() / sample() keep it there): a counter never wraps to 0. Branch-free either way:
/// on a 64-bit core a compare and a subtract-with-borrow (cmp + sbb on x86-64); on a 32-bit core, where
/// that compare is two words wide, n = k + 1 minus bit 63 of n (set only when k was kStepMax: n = 2^63),
/// five instructions on the Cortex-M4F (adds, adc, lsr, subs, sbc) where the compare form takes seven.
inline void advance(Step& k) noexcept {
  if constexpr (sizeof(void*) >= sizeof(std::int64_t)) {
    k += k < kStepMax ? 1u : 0u;
  } else {
    const Step n = k + 1u;
    k = n - (static_cast<std::uint32_t>(n >> 32) >> 31);
  }
}

/// t = k dt for k <= kStepMax (advance() keeps a counter there; a k from outside, e.g. sample(k), is
/// clamped to kStepMax first): the one rule for turning a Step into time. The product of the counter
/// (rounded once to the nearest Scalar) and dt, never an accumulated sum. No per-step 64-bit integer
/// conversion in software: on a 64-bit core the signed conversion is one instruction (cvtsi2sd on x86-64;
/// the unsigned one adds a sign test and a halving branch); a 32-bit core (Cortex-M4F, where a 64-bit
/// integer to float conversion is the library call __aeabi_l2f / __aeabi_ul2f) converts through 32 bits
/// while k fits (2^32 steps: 49 days at 1 kHz) and pays the 64-bit conversion only beyond. Every path
/// rounds the same integer to the nearest Scalar: the same t on every core. With float, k is exact only
/// below 2^24 (double: 2^53).
// (dt by reference: inlined, dt is then read where it is multiplied, after the conversion; by value, GCC
// loads it first and keeps it in a callee-saved FPU register across the __aeabi_ul2f call of the rare
// branch, a push and a pop on every step of the Cortex-M4F.)
template <typename Scalar>
inline Scalar step_time(Step k, const Scalar& dt) noexcept {
  if constexpr (sizeof(void*) >= sizeof(std::int64_t)) {
    return static_cast<Scalar>(static_cast<std::int64_t>(k)) * dt;
  } else {
    const Scalar ks = k <= std::numeric_limits<std::uint32_t>::max()
                          ? static_cast<Scalar>(static_cast<std::uint32_t>(k))
                          : static_cast<Scalar>(k);
    return ks * dt;
  }
}

/// Table storage policy: the table is a member of the Config (copied in by configure(), owned by the
/// controller). The default of every controller with a large table.
struct Held {
  /// The table member's type: N entries of T.
  template <class T, std::size_t N>
  using Table = std::array<T, N>;
};

/// A view of n entries of T that the caller owns (const: it may sit in flash, e.g. a static const array).
/// The controller stores the pointer, never a copy; the storage must outlive every configure() that uses
/// it. Not owning, no heap.
template <class T>
struct TableRef {
  const T* data = nullptr;  ///< first entry (nullptr: no table; configure() refuses it)
  std::size_t size = 0;     ///< entries available from data on
};

/// A view of a whole std::array (e.g. a `static const std::array<...> kTable{...}` in flash).
template <class T, std::size_t N>
constexpr TableRef<T> borrow(const std::array<T, N>& a) noexcept {
  return TableRef<T>{a.data(), N};
}

/// Table storage policy: the Config holds a TableRef to storage the caller owns. The step code is the
/// same as with Held: both read through table_data().
struct Borrowed {
  /// The table member's type: a view of T entries (its size is checked by configure()).
  template <class T, std::size_t N>
  using Table = TableRef<T>;
};

/// First entry of a held table.
template <class T, std::size_t N>
constexpr const T* table_data(const std::array<T, N>& t) noexcept {
  return t.data();
}
/// First entry of a borrowed table (nullptr when none).
template <class T>
constexpr const T* table_data(const TableRef<T>& t) noexcept {
  return t.data;
}
/// Entries of a held table (its capacity).
template <class T, std::size_t N>
constexpr std::size_t table_size(const std::array<T, N>&) noexcept {
  return N;
}
/// Entries of a borrowed table (nullptr: 0).
template <class T>
constexpr std::size_t table_size(const TableRef<T>& t) noexcept {
  return t.data == nullptr ? 0 : t.size;
}

/// Boundary-layer saturation: z for |z| <= 1, sign(z) otherwise.
template <typename Scalar>
constexpr Scalar sat(Scalar z) noexcept {
  return clamp(z, Scalar(-1), Scalar(1));
}

}  // namespace flexctl

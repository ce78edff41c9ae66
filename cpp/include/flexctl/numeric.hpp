// flexctl/numeric.hpp - small helpers shared by every controller (no heap, no throw).
#pragma once

#include <cmath>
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

/// True when |x| <= bound: one comparison, false for NaN and +/-Inf (for a finite bound).
template <typename Scalar>
constexpr bool within(Scalar x, Scalar bound) noexcept {
  return (x < Scalar(0) ? -x : x) <= bound;
}

/// Boundary-layer saturation: z for |z| <= 1, sign(z) otherwise.
template <typename Scalar>
constexpr Scalar sat(Scalar z) noexcept {
  return clamp(z, Scalar(-1), Scalar(1));
}

}  // namespace flexctl

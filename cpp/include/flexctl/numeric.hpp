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

/// Clamp v into [lo, hi] (lo <= hi assumed; validated at configure time).
/// Written as max-then-min so compilers emit branch-free min/max instructions:
/// the cost does not depend on the data (no mispredictions on noisy inputs).
/// A NaN v stays NaN (callers test for it).
template <typename Scalar>
constexpr Scalar clamp(Scalar v, Scalar lo, Scalar hi) noexcept {
  const Scalar a = v < lo ? lo : v;
  return a > hi ? hi : a;
}

/// Boundary-layer saturation: z for |z| <= 1, sign(z) otherwise.
template <typename Scalar>
constexpr Scalar sat(Scalar z) noexcept {
  return clamp(z, Scalar(-1), Scalar(1));
}

}  // namespace flexctl

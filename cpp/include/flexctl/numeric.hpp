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

/// Clamp v into [lo, hi] (lo <= hi assumed; validated at configure time).
template <typename Scalar>
constexpr Scalar clamp(Scalar v, Scalar lo, Scalar hi) noexcept {
  return v < lo ? lo : (v > hi ? hi : v);
}

/// Boundary-layer saturation: z for |z| <= 1, sign(z) otherwise.
template <typename Scalar>
constexpr Scalar sat(Scalar z) noexcept {
  return z > Scalar(1) ? Scalar(1) : (z < Scalar(-1) ? Scalar(-1) : z);
}

}  // namespace flexctl

// Everett tables for the Preisach and Cnia tests: closed-form and random valid tables on a grid of [kLo, kHi].
#pragma once

#include "flexctl/preisach.hpp"
#include "random.hpp"

namespace flexctl_test {

constexpr int kG = 16;
template <typename Scalar, int MaxMemory = 32>
using Model = flexctl::Preisach<Scalar, kG, MaxMemory>;

constexpr double kLo = -1.0, kHi = 2.0;

// u_i on the grid of [kLo, kHi] with g nodes.
inline double node(int g, int i) { return kLo + i * ((kHi - kLo) / (g - 1)); }

// The Everett table of a function e(a, b) on the nodes.
template <typename M, typename F>
typename M::Config table_of(F e, int g = kG) {
  using S = decltype(M::Config::u_min);
  typename M::Config c;
  c.grid = g;
  c.u_min = S(kLo);
  c.u_max = S(kHi);
  for (int i = 0; i < g; ++i)
    for (int j = 0; j <= i; ++j) c.everett[i * kG + j] = i == j ? S(0) : S(e(node(g, i), node(g, j)));
  return c;
}

// A random valid table: non-negative random masses on every cell, summed into E.
template <typename M>
typename M::Config random_table(flexctl_test::Rng& r, int g = kG) {
  using S = decltype(M::Config::u_min);
  typename M::Config c;
  c.grid = g;
  c.u_min = S(kLo);
  c.u_max = S(kHi);
  double e[kG][kG] = {};
  for (int k = 0; k + 1 < g; ++k) e[k + 1][k] = r.uniform(0.0, 1.0);
  for (int d = 2; d < g; ++d)
    for (int j = 0; j + d < g; ++j) {
      const int i = j + d;
      e[i][j] = e[i - 1][j] + e[i][j + 1] - e[i - 1][j + 1] + r.uniform(0.0, 1.0);
    }
  for (int i = 0; i < g; ++i)
    for (int j = 0; j <= i; ++j) c.everett[i * kG + j] = S(e[i][j]);
  return c;
}

// The Preisach model of the no-heap cases (test_preisach.cpp, test_cnia.cpp), Model<Scalar, 8>: 16 nodes on
// [-1, 1], max_memory = 4, E_ij = (i - j)^2. Filled in place each call, a function static (no heap, no large frame).
template <typename Scalar>
const typename Model<Scalar, 8>::Config& no_heap_model_config() {
  static typename Model<Scalar, 8>::Config c;
  c.grid = kG;
  c.u_min = Scalar(-1);
  c.u_max = Scalar(1);
  c.max_memory = 4;
  for (int i = 0; i < kG; ++i)
    for (int j = 0; j < i; ++j) c.everett[i * kG + j] = Scalar((i - j) * (i - j));
  return c;
}

}  // namespace flexctl_test

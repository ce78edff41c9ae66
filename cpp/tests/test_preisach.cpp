// Preisach: closed forms on the nodes and between them, the Preisach properties
// (wiping-out, return-point memory, congruency of minor loops, monotone branches), the bounded memory
// and its merges, trial() == apply(), faults, rejected configs (Cnia's own tests: test_cnia.cpp); the Borrowed
// storage (a caller-owned Everett table read in place: a static const one, bitwise the Held form over a
// long run, CNIA included; its null / short views refused).

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_preisach(S)              \
  template class flexctl::Preisach<S, 16, 8>;   \
  template class flexctl::Preisach<S, 128, 64>;

#ifndef FLEXCTL_STRICT_ONLY
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/cnia.hpp"
#include "flexctl/preisach.hpp"
#include "preisach_tables.hpp"
#include "random.hpp"

namespace {

using flexctl_test::kG;
using flexctl_test::kHi;
using flexctl_test::kLo;
using flexctl_test::Model;
using flexctl_test::node;
using flexctl_test::random_table;
using flexctl_test::table_of;
using flexctl::Status;

// Uniform density 1 over the triangle: E(a, b) = (a - b)^2 / 2 (exact on the nodes).
double quadratic(double a, double b) { return 0.5 * (a - b) * (a - b); }
// All mass on the diagonal: E(a, b) = 3 (a - b), reproduced exactly by the interpolation.
double linear(double a, double b) { return 3.0 * (a - b); }

template <typename Scalar>
double tol_of(double span) {
  return (std::is_same<Scalar, float>::value ? 2e-5 : 1e-13) * span;
}

template <typename Scalar>
void closed_forms_on_nodes() {
  using M = Model<Scalar>;
  static M m;
  CHECK(m.configure(table_of<M>(quadratic)).ok());
  const double et = quadratic(kHi, kLo);
  const double tol = tol_of<Scalar>(et);
  CHECK_NEAR(m.span(), et, 0, tol);
  CHECK_NEAR(m.output(), -et, 0, 0);  // a new model is in negative saturation
  CHECK(m.memory_length() == 0 && m.ascending());
  // First-order reversal curves: up to alpha = u_i, down to beta = u_j:
  // y(alpha) = 2 E(alpha, u_min) - E_T, y(alpha) - y(alpha, beta) = 2 E(alpha, beta).
  for (int i = 1; i < kG; ++i)
    for (int j = 0; j < i; ++j) {
      m.reset();
      const double a = node(kG, i), b = node(kG, j);
      const double ya = static_cast<double>(m.apply(Scalar(a)));
      CHECK_NEAR(ya, 2 * quadratic(a, kLo) - et, 0, tol);
      const double yab = static_cast<double>(m.apply(Scalar(b)));
      CHECK_NEAR(ya - yab, 2 * quadratic(a, b), 0, tol);
      CHECK(m.memory_length() == (j == 0 ? 0 : 1));  // reaching u_min wipes the maximum out
    }
  m.reset();
  CHECK_NEAR(m.apply(Scalar(kHi)), et, 0, tol);  // positive saturation
  CHECK_NEAR(m.apply(Scalar(100)), et, 0, tol);  // clamped: not a fault
  CHECK(!m.fault());
  CHECK_NEAR(m.apply(Scalar(-100)), -et, 0, tol);
  m.reset(Scalar(node(kG, 8)));  // a given initial state: negative saturation, then apply(u0)
  CHECK_NEAR(m.output(), 2 * quadratic(node(kG, 8), kLo) - et, 0, tol);
}

FLEXCTL_TEST(preisach_closed_forms_on_nodes) {
  closed_forms_on_nodes<double>();
  closed_forms_on_nodes<float>();
}

// Between nodes: a table the interpolation reproduces exactly (bilinear cells, linear half-cells).
// All the mass on the diagonal: no hysteresis, y = 6 (u - u_min) - E_T on every path.
FLEXCTL_TEST(preisach_interpolation_between_nodes) {
  using M = Model<double>;
  static M m;
  CHECK(m.configure(table_of<M>(linear)).ok());
  const double et = linear(kHi, kLo);
  flexctl_test::Rng r(11);
  for (int k = 0; k < 2000; ++k) {
    const double u = r.uniform(kLo, kHi);
    CHECK_NEAR(m.apply(u), 6.0 * (u - kLo) - et, 0, 1e-13 * et);
    const double a = r.uniform(kLo, kHi), b = r.uniform(kLo, a);
    CHECK_NEAR(m.everett(a, b), linear(a, b), 0, 1e-13 * et);
  }
  // The quadratic table between the nodes: bilinear on the cell, so within h^2 / 4 of the closed form.
  CHECK(m.configure(table_of<M>(quadratic)).ok());
  const double h = (kHi - kLo) / (kG - 1);
  for (int k = 0; k < 2000; ++k) {
    const double a = r.uniform(kLo, kHi), b = r.uniform(kLo, a);
    CHECK_NEAR(m.everett(a, b), quadratic(a, b), 0, 0.25 * h * h + 1e-14);
  }
}

// The memory after a history, and its output, as plain numbers to compare bitwise.
template <typename M>
bool same_state(const M& a, const M& b) {
  if (a.memory_length() != b.memory_length() || a.output() != b.output() || a.input() != b.input()) return false;
  for (int k = 0; k < a.memory_length(); ++k)
    if (a.memory(k) != b.memory(k)) return false;
  return true;
}

FLEXCTL_TEST(preisach_wiping_out_and_return_point_memory) {
  using M = Model<double>;
  static M a, b;
  flexctl_test::Rng r(3);
  const auto c = random_table<M>(r);
  CHECK(a.configure(c).ok() && b.configure(c).ok());
  // a: 1.8, -0.6, 1.2, 0.1, 0.9, 0.3 -> memory [1.8, -0.6, 1.2, 0.1, 0.9] (direction: descending at 0.3)
  for (double u : {1.8, -0.6, 1.2, 0.1, 0.9, 0.3}) a.apply(u);
  CHECK(a.memory_length() == 5 && !a.ascending());
  const double want[] = {1.8, -0.6, 1.2, 0.1, 0.9};
  for (int k = 0; k < 5; ++k) CHECK(a.memory(k) == want[k]);
  // Wiping-out: rising to 1.5 >= 1.2 forgets (1.2, 0.1) and (0.9, 0.3): as if they never happened.
  a.apply(1.5);
  for (double u : {1.8, -0.6, 1.5}) b.apply(u);
  CHECK(same_state(a, b));
  CHECK(a.memory_length() == 2);
  // Return-point memory: an inner excursion that comes back to its reversal point restores the state.
  a.apply(0.4);
  const double y04 = a.output();
  for (double u : {1.1, 0.7, 1.0, 0.5, 0.9}) a.apply(u);
  a.apply(1.1);  // back at the excursion's first maximum: the loops inside are wiped out
  for (double u : {1.8, -0.6, 1.5, 0.4, 1.1}) b.apply(u);
  b.reset();
  for (double u : {1.8, -0.6, 1.5, 0.4, 1.1}) b.apply(u);
  CHECK(same_state(a, b));
  a.apply(0.4);  // and back at the minimum
  CHECK(a.output() == y04);
  // Dropping to u_min wipes everything: negative saturation again.
  a.apply(-1.0);
  CHECK(a.memory_length() == 0 && a.output() == -a.span());
}

FLEXCTL_TEST(preisach_congruent_minor_loops) {
  using M = Model<double>;
  static M a, b;
  flexctl_test::Rng r(5);
  const auto c = random_table<M>(r);
  CHECK(a.configure(c).ok() && b.configure(c).ok());
  // Two different histories that both end at u1 = 0.2 with all earlier extrema outside [0.2, 0.8].
  for (double u : {1.8, 0.2}) a.apply(u);
  for (double u : {1.2, -0.5, 0.9, 0.2}) b.apply(u);
  CHECK(a.output() != b.output());
  const double ya = a.output(), yb = b.output();
  const double tol = 1e-13 * a.span();
  for (int cycle = 0; cycle < 3; ++cycle) {
    for (int k = 1; k <= 20; ++k) {  // ascending 0.2 -> 0.8
      const double u = 0.2 + 0.03 * k;
      CHECK_NEAR(a.apply(u) - ya, b.apply(u) - yb, 0, tol);
    }
    for (int k = 1; k <= 20; ++k) {  // descending 0.8 -> 0.2
      const double u = 0.8 - 0.03 * k;
      CHECK_NEAR(a.apply(u) - ya, b.apply(u) - yb, 0, tol);
    }
    CHECK_NEAR(a.output(), ya, 0, tol);  // the loop closes
  }
}

FLEXCTL_TEST(preisach_monotone_branches_and_trial) {
  using M = Model<double>;
  static M m;
  flexctl_test::Rng r(7);
  CHECK(m.configure(random_table<M>(r)).ok());
  for (int k = 0; k < 300; ++k) {
    m.apply(r.uniform(kLo - 0.2, kHi + 0.2));
    // from this state, trial(v) is non-decreasing in v over the whole range (both branches)
    double prev = -std::numeric_limits<double>::infinity();
    for (int s = 0; s <= 64; ++s) {
      const double v = kLo + (kHi - kLo) * s / 64.0;
      const double y = m.trial(v);
      CHECK(y >= prev - 1e-12 * m.span());
      CHECK(y >= -m.span() && y <= m.span());
      prev = y;
    }
    // trial() is apply() without the commit, bit for bit
    const double v = r.uniform(kLo, kHi);
    const double t = m.trial(v);
    CHECK(m.trial(v) == t);
    CHECK(m.apply(v) == t);
  }
}

FLEXCTL_TEST(preisach_bounded_memory_and_merges) {
  using M = Model<double, 8>;
  static M a, b;
  flexctl_test::Rng r(9);
  auto c = random_table<M>(r);
  c.max_memory = 4;
  CHECK(a.configure(c).ok() && b.configure(c).ok());
  // Nested extrema 1.9, -0.9, 1.8, -0.8, 1.7, -0.7, ...: every reversal stores one more extremum.
  double u[16];
  for (int k = 0; k < 16; ++k) u[k] = (k % 2 == 0) ? 1.9 - 0.1 * (k / 2) : -0.9 + 0.1 * (k / 2);
  for (int k = 0; k < 16; ++k) {
    a.apply(u[k]);
    CHECK(a.memory_length() <= 4);
  }
  // Reversals 1..15 push; the 5th push finds 4 stored and merges, then every second one: 1 + 5 = 6.
  CHECK(a.merges() == 6u);
  // The merged state is the one of a history without the merged loops: the outermost pair and the
  // last two reversals. u[14] = 1.2 was stored at the reversal to u[15] = -0.2.
  for (double v : {u[0], u[1], u[13], u[14], u[15]}) b.apply(v);
  CHECK(same_state(a, b));
  CHECK(b.merges() == 0u);
  // max_memory = MaxMemory works and a reset clears the counter
  c.max_memory = 8;
  CHECK(a.configure(c).ok());
  for (int k = 0; k < 16; ++k) a.apply(u[k]);
  CHECK(a.memory_length() <= 8 && a.merges() > 0u);
  a.reset();
  CHECK(a.merges() == 0u && a.memory_length() == 0);
}

template <typename Scalar>
void faults() {
  using M = Model<Scalar>;
  static M m;
  CHECK(m.apply(Scalar(1)) == Scalar(0) && m.fault());  // before configure()
  flexctl_test::Rng r(13);
  CHECK(m.configure(random_table<M>(r)).ok());
  CHECK(!m.fault() && m.fault_count() == 0u);
  m.apply(Scalar(0.7));
  const Scalar y = m.output();
  const Scalar bad[] = {std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::infinity(),
                        -std::numeric_limits<Scalar>::infinity()};
  for (Scalar v : bad) {
    CHECK(m.apply(v) == y && m.fault());
    CHECK(m.trial(v) == y);
  }
  CHECK(m.fault_count() == 3u);
  CHECK(m.input() == Scalar(0.7));
  m.apply(std::numeric_limits<Scalar>::max());  // huge but finite: clamped, not a fault
  CHECK(!m.fault() && m.output() == m.span());
  m.reset(std::numeric_limits<Scalar>::quiet_NaN());
  CHECK(m.fault() && m.fault_count() == 1u && m.output() == -m.span());
}

FLEXCTL_TEST(preisach_faults_hold_the_output) {
  faults<double>();
  faults<float>();
}

template <typename M>
Status status_of(const typename M::Config& c, std::uint8_t& field) {
  const flexctl::Result r = M::validate(c);
  field = r.field;
  return r.status;
}

FLEXCTL_TEST(preisach_rejected_configs) {
  using M = Model<double, 8>;
  static M m;
  flexctl_test::Rng r(17);
  const auto good = random_table<M>(r);
  CHECK(M::validate(good).ok());
  CHECK(m.configure(good).ok());
  m.apply(0.5);
  struct Case {
    Status status;
    std::uint8_t field;
  };
  auto expect = [&](typename M::Config c, Status s, std::uint8_t f) {
    std::uint8_t got = 0;
    CHECK(status_of<M>(c, got) == s);
    CHECK(got == f);
    CHECK(std::strcmp(flexctl::field_name<M>(M::validate(c)), M::kFields[f].name) == 0);
    const double y = m.output();
    CHECK(!m.configure(c).ok());
    CHECK(m.output() == y && m.config().grid == good.grid);  // the old configuration (and state) kept
  };
  auto c = good;
  c.grid = 1;
  expect(c, Status::OutOfRange, M::kEverett);
  c.grid = kG + 1;
  expect(c, Status::TooLong, M::kEverett);
  c = good;
  c.u_min = std::nan("");
  expect(c, Status::NotFinite, M::kUMin);
  c = good;
  c.u_max = std::numeric_limits<double>::infinity();
  expect(c, Status::NotFinite, M::kUMax);
  c = good;
  c.u_max = c.u_min;
  expect(c, Status::NotOrdered, M::kUMin);  // the min side, as every controller's limits pair
  c = good;
  c.u_min = c.u_max + 1.0;
  expect(c, Status::NotOrdered, M::kUMin);
  c = good;
  c.u_min = -1.5e308, c.u_max = 1.5e308;  // h overflows
  expect(c, Status::NotFinite, M::kUMax);
  c = good;
  c.everett[5 * kG + 2] = std::nan("");
  expect(c, Status::NotFinite, M::kEverett);
  c = good;
  c.everett[3 * kG + 3] = 1e-9;  // diagonal not 0
  expect(c, Status::OutOfRange, M::kEverett);
  c = good;
  for (double& e : c.everett) e = -e;  // E_T < 0
  expect(c, Status::OutOfRange, M::kEverett);
  c = good;
  c.everett[(kG - 1) * kG + kG - 2] *= -1.0;  // a negative diagonal half-cell
  expect(c, Status::OutOfRange, M::kEverett);
  c = good;
  c.everett[9 * kG + 3] -= 2.5;  // cell (8..9, 3..4) loses mass: some mass < 0 (not monotone)
  expect(c, Status::OutOfRange, M::kEverett);
  c = good;
  c.max_memory = 1;
  expect(c, Status::OutOfRange, M::kMaxMemoryField);
  c.max_memory = 9;
  expect(c, Status::OutOfRange, M::kMaxMemoryField);
  // entries above the diagonal are never read, but must be finite (issue 20: a NaN there was accepted,
  // read back and then refused by the export)
  c = good;
  c.everett[2 * kG + 9] = 1e300;
  CHECK(M::validate(c).ok());
  c.everett[2 * kG + 9] = std::nan("");
  expect(c, Status::NotFinite, M::kEverett);
  c.everett[2 * kG + 9] = -std::numeric_limits<double>::infinity();
  expect(c, Status::NotFinite, M::kEverett);
  c = good;
  c.everett[0 * kG + kG - 1] = std::numeric_limits<double>::infinity();  // the far corner
  expect(c, Status::NotFinite, M::kEverett);
}

// E_T above DBL_MAX / 2 (issue 20): the output stays exact, i.e. a table scaled by a power of two gives the
// outputs scaled by it, bit for bit (every operation scales exactly while nothing overflows or goes
// subnormal); E_T above max (1 - 2^-20) is refused.
template <typename Scalar>
void preisach_huge_tables_stay_exact(Scalar scale) {
  using M = Model<Scalar>;
  static M small, big;
  auto c = table_of<M>(quadratic);  // E_T = 4.5
  CHECK(small.configure(c).ok());
  for (Scalar& e : c.everett) e *= scale;
  CHECK(big.configure(c).ok());
  CHECK(big.span() > std::numeric_limits<Scalar>::max() / 2);
  flexctl_test::Rng r(2020);
  for (int k = 0; k < 4000; ++k) {
    const Scalar u = Scalar(r.uniform(kLo - 0.2, kHi + 0.2));
    const Scalar ys = small.apply(u), yb = big.apply(u);
    CHECK(yb == ys * scale);
    CHECK(big.trial(u) == small.trial(u) * scale);
  }
  CHECK(big.merges() == small.merges() && big.memory_length() == small.memory_length());
  // the largest accepted E_T, and the next value up
  auto top = table_of<M>(linear);  // E(a, b) = 3 (a - b): all mass on the diagonal
  const Scalar f = M::kTotalMax / top.everett[(kG - 1) * kG];
  for (Scalar& e : top.everett) e *= f;
  top.everett[(kG - 1) * kG] = M::kTotalMax;
  CHECK(M::validate(top).ok());
  top.everett[(kG - 1) * kG] = std::nextafter(M::kTotalMax, std::numeric_limits<Scalar>::infinity());
  const flexctl::Result res = M::validate(top);
  CHECK(res.status == Status::OutOfRange && res.field == M::kEverett);
}

FLEXCTL_TEST(preisach_huge_tables_stay_exact) {
  preisach_huge_tables_stay_exact<double>(std::ldexp(1.0, 1021));  // E_T = 4.5 2^1021 = 1.0e308
  preisach_huge_tables_stay_exact<float>(std::ldexp(1.0f, 125));   // E_T = 4.5 2^125 = 1.9e38
}

// would_merge(v) is the merge decision apply(v) takes: on random histories with a small memory, it is
// true exactly when apply(v) counts a merge.
FLEXCTL_TEST(preisach_would_merge_is_the_merge_of_apply) {
  using M = Model<double, 4>;
  static M m;
  flexctl_test::Rng r(2021);
  auto c = random_table<M>(r);
  c.max_memory = 3;
  CHECK(m.configure(c).ok());
  int merges = 0;
  for (int k = 0; k < 20000; ++k) {
    const double u = r.uniform(kLo - 0.3, kHi + 0.3);
    const bool w = m.would_merge(u);
    if (u != m.input()) CHECK(m.would_merge(u > m.input() ? m.u_max() + 1.0 : m.u_min() - 1.0) == w);  // the side only
    const std::uint32_t before = m.merges();
    (void)m.apply(u);
    CHECK((m.merges() == before + 1) == w);
    merges += w;
  }
  CHECK(merges > 100);
  CHECK(!m.would_merge(std::nan("")) && !m.would_merge(m.input()));
}

// -- Borrowed storage ---------------------------------------------------------------------------------------------
template <typename Scalar, int MaxGrid = kG>
using BorrowedModel = flexctl::Preisach<Scalar, MaxGrid, 32, flexctl::Borrowed>;

// E(a, b) = (a - b)^2 / 2 on the 4 nodes of [-1, 2] (uniform density), in static const storage as firmware keeps a
// table in flash: MaxGrid = G = 4, row stride 4.
template <typename Scalar>
struct FlashEverett {
  static constexpr std::array<Scalar, 16> kTable{{Scalar(0), Scalar(0), Scalar(0), Scalar(0),        //
                                                  Scalar(0.5), Scalar(0), Scalar(0), Scalar(0),      //
                                                  Scalar(2), Scalar(0.5), Scalar(0), Scalar(0),      //
                                                  Scalar(4.5), Scalar(2), Scalar(0.5), Scalar(0)}};
};

template <typename Scalar>
void preisach_borrowed_static_table() {
  using B = BorrowedModel<Scalar, 4>;
  using H = flexctl::Preisach<Scalar, 4, 32>;
  static B b;
  static H h;
  typename B::Config c;
  c.everett = flexctl::borrow(FlashEverett<Scalar>::kTable);
  c.grid = 4;
  c.u_min = Scalar(kLo);
  c.u_max = Scalar(kHi);
  typename H::Config hc;
  hc.everett = FlashEverett<Scalar>::kTable;
  hc.grid = 4, hc.u_min = c.u_min, hc.u_max = c.u_max;
  CHECK(b.configure(c).ok() && h.configure(hc).ok());
  CHECK(b.config().everett.data == FlashEverett<Scalar>::kTable.data());  // read in place, never copied
  CHECK(b.span() == Scalar(4.5) && b.apply(Scalar(kHi)) == Scalar(4.5) && b.apply(Scalar(kLo)) == Scalar(-4.5));
  (void)h.apply(Scalar(kHi)), (void)h.apply(Scalar(kLo));
  flexctl_test::Rng r(2102);
  for (int k = 0; k < 2000; ++k) {
    const Scalar u = Scalar(r.uniform(kLo - 0.3, kHi + 0.3));
    const Scalar yb = b.apply(u), yh = h.apply(u);
    CHECK(std::memcmp(&yb, &yh, sizeof yb) == 0);
  }
  // A null view, a view without the entries G x G reads ((G - 1) MaxGrid + G): refused naming everett, the old
  // configuration kept.
  auto bad = c;
  bad.everett = {};
  CHECK(B::validate(bad).status == Status::OutOfRange && B::validate(bad).field == B::kEverett);
  CHECK(B::validate(typename B::Config{}).status == Status::OutOfRange);
  bad = c;
  bad.everett.size = 15;
  CHECK(B::validate(bad).status == Status::TooLong && B::validate(bad).field == B::kEverett);
  bad.grid = 3;  // G = 3 reads 2 * 4 + 3 = 11 entries
  bad.everett.size = 11;
  CHECK(B::validate(bad).status != Status::TooLong);
  bad.everett.size = 10;
  CHECK(B::validate(bad).status == Status::TooLong);
  CHECK(!b.configure(bad).ok());
  CHECK(b.config().everett.data == FlashEverett<Scalar>::kTable.data() && b.config().grid == 4);
}

FLEXCTL_TEST(preisach_borrowed_static_table) {
  preisach_borrowed_static_table<double>();
  preisach_borrowed_static_table<float>();
}

// Held and Borrowed over the same random table: bitwise the same outputs, memory and merges over a long random run
// (nested reversals, excursions past both ends, a small memory that merges), and the same CNIA inversions.
template <typename Scalar>
void preisach_borrowed_equals_held() {
  using H = Model<Scalar, 6>;
  using B = flexctl::Preisach<Scalar, kG, 6, flexctl::Borrowed>;
  static H h;
  static B b;
  static typename H::Config hc;  // its table is the caller's storage of the borrowed model too
  flexctl_test::Rng r(2103);
  hc = random_table<H>(r);
  hc.max_memory = 6;
  typename B::Config bc;
  bc.everett = flexctl::borrow(hc.everett);
  bc.grid = hc.grid, bc.u_min = hc.u_min, bc.u_max = hc.u_max, bc.max_memory = hc.max_memory;
  CHECK(h.configure(hc).ok() && b.configure(bc).ok());
  double phase = 0.0;
  for (int k = 0; k < 200000; ++k) {
    phase += 0.15 * r.normal();
    const Scalar u = Scalar(0.5 + 1.7 * std::sin(phase) * (0.3 + 0.7 * std::fabs(std::sin(0.01 * k))) + 0.05 * r.normal());
    const Scalar yh = h.apply(u), yb = b.apply(u);
    CHECK(std::memcmp(&yh, &yb, sizeof yh) == 0);
  }
  CHECK(h.merges() > 0u && h.merges() == b.merges() && h.memory_length() == b.memory_length());
  for (int k = 0; k < h.memory_length(); ++k) CHECK(h.memory(k) == b.memory(k));
  static flexctl::Cnia<Scalar> ih, ib;
  CHECK(ih.configure({}).ok() && ib.configure({}).ok());
  for (int k = 0; k < 20000; ++k) {
    const Scalar fd = Scalar(r.uniform(-1.05, 1.05)) * h.span();
    const Scalar uh = ih.step(h, fd), ub = ib.step(b, fd);
    CHECK(std::memcmp(&uh, &ub, sizeof uh) == 0 && ih.iterations() == ib.iterations());
  }
  CHECK(h.output() == b.output() && h.input() == b.input());
}

FLEXCTL_TEST(preisach_borrowed_equals_held) {
  preisach_borrowed_equals_held<double>();
  preisach_borrowed_equals_held<float>();
}

using flexctl_test::allocations_of;

template <typename Scalar>
void preisach_no_heap() {  // apply, trial, run, wipe-outs and merges
  using P = Model<Scalar, 8>;
  static P p;
  CHECK(allocations_of("Preisach", p, [](P& o) {
          const auto& c = flexctl_test::no_heap_model_config<Scalar>();
          CHECK(P::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset(Scalar(0.25));
          static Scalar buf[1000];
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) {
            const Scalar v = Scalar(((k * 37) % 201) - 100) / Scalar(90);
            acc += o.apply(v) + o.trial(-v);
          }
          for (int k = 0; k < 1000; ++k) buf[k] = Scalar(k % 9) / Scalar(5) - Scalar(0.8);
          o.run(buf, buf, 1000);
          for (int k = 0; k < 12; ++k) acc += o.apply(Scalar(k % 2 ? -1 : 1) * (Scalar(0.9) - Scalar(0.05) * Scalar(k)));
          CHECK(o.merges() > 0u);  // nested extrema: the memory of 4 merged
          CHECK(std::isfinite(static_cast<double>(acc + buf[999])));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_preisach() {
  preisach_no_heap<double>();
  preisach_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

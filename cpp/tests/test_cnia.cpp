// Cnia (Xu & Meckl, eq. 2): inversion within the tolerance on random models, saturation at the range ends, the
// iteration cap, faults that commit nothing, the merge gap decided exactly, rejected configs.

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_cnia(S)                                                                   \
  template class flexctl::Cnia<S>;                                                               \
  template S flexctl::Cnia<S>::step(flexctl::Preisach<S, 16, 8>&, S) noexcept;                   \
  template void flexctl::Cnia<S>::run(flexctl::Preisach<S, 16, 8>&, const S*, S*, int) noexcept;

#ifndef FLEXCTL_STRICT_ONLY
#include <cmath>
#include <cstdint>
#include <limits>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/cnia.hpp"
#include "flexctl/preisach.hpp"
#include "preisach_tables.hpp"
#include "random.hpp"

namespace {

using flexctl_test::kG;
using flexctl_test::Model;
using flexctl_test::random_table;
using flexctl::Status;

// CNIA after a merge (issue 20): max_memory = 2; the reversal of the last step merges the innermost loop and
// jumps past the target, so no input reaches it. The decision is exact: the committed u is u0 (the output
// y0 is nearer the target than the merged branch's start) or the double next to u0 (when that is nearer).
FLEXCTL_TEST(cnia_merge_gap_is_decided_exactly) {
  using M = flexctl::Preisach<double, 4, 2>;
  using C = flexctl::Cnia<double>;
  static M m;
  M::Config mc;
  mc.grid = 4, mc.u_min = -1.0, mc.u_max = 1.0, mc.max_memory = 2;
  const double e[4][4] = {{0, 0, 0, 0}, {3, 0, 0, 0}, {8, 2, 0, 0}, {14, 6, 1, 0}};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) mc.everett[i * 4 + j] = e[i][j];
  C inv;
  C::Config cc;
  cc.rel_eps = 1e-6;
  for (double target : {-2.79, -6.0}) {
    CHECK(m.configure(mc).ok() && inv.configure(cc).ok());
    for (double f : {11.2, -0.26, 3.3, 8.3, -3.74, -1.45}) {
      (void)inv.step(m, f);
      CHECK(inv.converged());
    }
    const double u0 = m.input(), y0 = m.output();
    const double u1 = std::nextafter(u0, -std::numeric_limits<double>::infinity());
    CHECK(m.would_merge(u1) && m.merges() == 1);
    const double jump = m.trial(u1);  // the merged branch's start: far below y0
    CHECK(jump < target && target < y0);
    const double u = inv.step(m, target);
    CHECK(!inv.converged() && !inv.saturated() && inv.iterations() == 2);
    if (y0 - target <= target - jump) {
      CHECK(u == u0 && m.output() == y0 && m.merges() == 1);
    } else {
      CHECK(u == u1 && m.output() == jump && m.merges() == 2);
    }
  }
}

template <typename Scalar>
void cnia_inverts_within_tolerance() {
  using M = Model<Scalar, 32>;
  using C = flexctl::Cnia<Scalar>;
  static M m;
  C inv;
  flexctl_test::Rng r(21);
  CHECK(m.configure(random_table<M>(r)).ok());
  typename C::Config cc;  // rel_eps = 0.2 %
  CHECK(inv.configure(cc).ok());
  const Scalar tol = inv.tolerance(m);
  CHECK_NEAR(tol, 0.002 * 2 * m.span(), 1e-6, 0);
  int total = 0, worst = 0;
  for (int k = 0; k < 3000; ++k) {
    const Scalar fd = Scalar(r.uniform(-0.95, 0.95)) * m.span();
    const Scalar u = inv.step(m, fd);
    CHECK(u >= m.u_min() && u <= m.u_max());
    CHECK(m.input() == u);
    CHECK(inv.iterations() <= cc.max_iterations);
    CHECK(inv.converged() && !inv.saturated());
    CHECK(std::fabs(m.output() - fd) <= tol);
    total += inv.iterations();
    worst = inv.iterations() > worst ? inv.iterations() : worst;
  }
  CHECK(m.merges() == 0u);  // random targets keep the memory short
  CHECK(total < 3000 * 8);  // Illinois: a few evaluations per step on average
  // out of reach: saturates at the ends with the flag raised
  CHECK(inv.step(m, Scalar(2) * m.span()) == m.u_max() && inv.saturated() && !inv.converged());
  CHECK(m.output() == m.span());
  CHECK(inv.step(m, -Scalar(2) * m.span()) == m.u_min() && inv.saturated());
  CHECK(inv.step(m, -std::numeric_limits<Scalar>::max()) == m.u_min() && inv.saturated() && !inv.fault());
  // a target met by the current input: no evaluation
  CHECK(inv.step(m, m.output()) == m.u_min() && inv.iterations() == 0 && inv.converged());
  // non-finite f_d: nothing committed, the last u returned, fault flagged and counted
  m.apply(Scalar(0.3));
  const Scalar y = m.output();
  CHECK(inv.step(m, std::numeric_limits<Scalar>::quiet_NaN()) == Scalar(0.3) && inv.fault());
  CHECK(m.output() == y && inv.iterations() == 0 && inv.fault_count() == 1u);
  inv.step(m, Scalar(0.1) * m.span());
  CHECK(!inv.fault() && inv.fault_count() == 1u);
  // a tight absolute eps with a small cap: never more evaluations than the cap
  cc.eps = Scalar(1e-30);
  cc.max_iterations = 3;
  CHECK(inv.configure(cc).ok());
  for (int k = 0; k < 200; ++k) {
    inv.step(m, Scalar(r.uniform(-0.9, 0.9)) * m.span());
    CHECK(inv.iterations() <= 3);
  }
  cc.max_iterations = 1;  // only the range end is evaluated: u is that end, not converged
  CHECK(inv.configure(cc).ok());
  m.reset();
  CHECK(inv.step(m, Scalar(0.2) * m.span()) == m.u_max() && inv.iterations() == 1 && !inv.converged());
}

FLEXCTL_TEST(cnia_inverts_within_tolerance) {
  cnia_inverts_within_tolerance<double>();
  cnia_inverts_within_tolerance<float>();
}

FLEXCTL_TEST(cnia_rejected_configs) {
  using C = flexctl::Cnia<double>;
  C inv;
  C::Config good;
  CHECK(C::validate(good).ok());
  CHECK(inv.configure(good).ok());
  auto expect = [&](C::Config c, Status s, std::uint8_t f) {
    const flexctl::Result r = C::validate(c);
    CHECK(r.status == s && r.field == f);
    CHECK(!inv.configure(c).ok());
    CHECK(inv.config().rel_eps == good.rel_eps && inv.config().eps == good.eps);
  };
  C::Config c = good;
  c.eps = -1e-3;
  expect(c, Status::OutOfRange, C::kEps);
  c.eps = std::nan("");
  expect(c, Status::NotFinite, C::kEps);
  c = good;
  c.rel_eps = -0.1;
  expect(c, Status::OutOfRange, C::kRelEps);
  c.rel_eps = std::numeric_limits<double>::infinity();
  expect(c, Status::NotFinite, C::kRelEps);
  c = good;
  c.rel_eps = 0;  // both 0
  expect(c, Status::OutOfRange, C::kEps);
  c = good;
  c.max_iterations = 0;
  expect(c, Status::OutOfRange, C::kMaxIterations);
  c.max_iterations = 201;
  expect(c, Status::OutOfRange, C::kMaxIterations);
  // an unconfigured model: a fault, nothing committed
  static Model<double> m;
  CHECK(inv.step(m, 0.5) == m.input() && inv.fault());
}

using flexctl_test::allocations_of;

template <typename Scalar>
void cnia_no_heap() {  // step, run, on the Preisach model of the no-heap cases (preisach_tables.hpp)
  using P = Model<Scalar, 8>;
  static P p;
  const auto& pc = flexctl_test::no_heap_model_config<Scalar>();
  CHECK(P::validate(pc).ok());
  CHECK(p.configure(pc).ok());
  using C = flexctl::Cnia<Scalar>;
  C inv;
  CHECK(allocations_of("Cnia", inv, [&](C& o) {
          typename C::Config c;
          CHECK(C::validate(c).ok());
          CHECK(o.configure(c).ok());
          p.reset();
          static Scalar buf[1000];
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) acc += o.step(p, Scalar(((k * 53) % 199) - 99) * Scalar(0.5));
          for (int k = 0; k < 1000; ++k) buf[k] = Scalar(k % 11) * Scalar(3) - Scalar(15);
          o.run(p, buf, buf, 1000);
          CHECK(std::isfinite(static_cast<double>(acc + buf[999])));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_cnia() {
  cnia_no_heap<double>();
  cnia_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

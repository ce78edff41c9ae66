// Smcpe: the law on hand-computed steps, statuses, fault path, no heap.

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_smcpe(S)           \
  template class flexctl::Smcpe<S, 1, 1>; \
  template class flexctl::Smcpe<S, 1, 4>; \
  template class flexctl::Smcpe<S, 3, 2>; \
  template class flexctl::Smcpe<S, 2, 3>;

#ifndef FLEXCTL_STRICT_ONLY
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "alloc_counter.hpp"
#include "bench_cases.hpp"
#include "check.hpp"
#include "flexctl/smcpe.hpp"
#include "random.hpp"

namespace {

template <typename Scalar>
using S14 = flexctl::Smcpe<Scalar, 1, 4>;

template <typename Scalar>
typename S14<Scalar>::Config config14() {
  typename S14<Scalar>::Config c;
  c.dt = Scalar(0.001);
  c.surface << Scalar(1), Scalar(3), Scalar(3);  // (lambda + 1)^3
  c.P << Scalar(2);
  c.k << Scalar(0.5);
  c.eps << Scalar(0.1);
  c.B << Scalar(2);
  c.u_min << Scalar(-10);
  c.u_max << Scalar(10);
  return c;
}

template <typename Scalar>
void two_steps() {
  static S14<Scalar> s;
  CHECK(s.configure(config14<Scalar>()).ok());
  typename S14<Scalar>::Measured x;
  typename S14<Scalar>::Desired xd;
  x << Scalar(0.01), Scalar(0.02), Scalar(-0.03), Scalar(0.04);
  xd << Scalar(0), Scalar(0), Scalar(0), Scalar(0), Scalar(0.5);
  // e = x; s = 0.04 + 1*0.01 + 3*0.02 + 3*(-0.03) = 0.02; xi = 1*0.02 + 3*(-0.03) + 3*0.04 = 0.05
  // first step: Psi_hat = 0, u = (-2*0.02 - 0.5*0.2 + 0.5 - 0.05) / 2 = 0.155
  const double tol = sizeof(Scalar) == 4 ? 1e-5 : 1e-13;
  CHECK_NEAR(s.step(x, xd)(0), 0.155, tol, tol);
  CHECK_NEAR(s.s()(0), 0.02, tol, tol);
  CHECK_NEAR(s.perturbation()(0), 0.0, tol, tol);
  // second step: x^(3) moves 0.04 -> 0.05: xhat^(4) = 10, Psi_hat = 10 - 2*0.155 = 9.69
  x(0, 3) = Scalar(0.05);
  // s = 0.03, sat = 0.3, xi = 0.02 - 0.09 + 0.15 = 0.08; u = 0.155 + (-0.06 - 0.15 - 10 + 0.5 - 0.08)/2 = -4.74
  CHECK_NEAR(s.step(x, xd)(0), -4.74, 10 * tol, 10 * tol);
  CHECK_NEAR(s.perturbation()(0), 9.69, 10 * tol, 10 * tol);
  // saturation: a large jump clamps at u_min and that clamped value is remembered
  x(0, 3) = Scalar(1.0);
  CHECK(s.step(x, xd)(0) == Scalar(-10));
  CHECK(s.u()(0) == Scalar(-10));
}

FLEXCTL_TEST(smcpe_hand_computed_steps) {
  two_steps<double>();
  two_steps<float>();
}

FLEXCTL_TEST(smcpe_hurwitz_routh) {
  using A3 = std::array<double, 3>;
  CHECK((flexctl::monic_hurwitz<double, 3>(A3{1, 3, 3})));
  CHECK((flexctl::monic_hurwitz<double, 3>(A3{6, 11, 6})));   // (l+1)(l+2)(l+3)
  CHECK(!(flexctl::monic_hurwitz<double, 3>(A3{10, 1, 1})));  // c2 c1 < c0
  CHECK(!(flexctl::monic_hurwitz<double, 3>(A3{1, -3, 3})));
  CHECK(!(flexctl::monic_hurwitz<double, 3>(A3{0, 3, 3})));
  using A2 = std::array<double, 2>;
  CHECK((flexctl::monic_hurwitz<double, 2>(A2{2, 3})));
  CHECK(!(flexctl::monic_hurwitz<double, 2>(A2{2, 0})));
  using A1 = std::array<double, 1>;
  CHECK((flexctl::monic_hurwitz<double, 1>(A1{0.1})));
  CHECK(!(flexctl::monic_hurwitz<double, 1>(A1{-0.1})));
  CHECK((flexctl::monic_hurwitz<double, 0>(A1{-5})));  // s = e: nothing to check
  CHECK((flexctl::monic_hurwitz<double, 3>(A3{1e308, 1e308, 1e308})));  // a1 a2 > a0, no overflow
  CHECK(!(flexctl::monic_hurwitz<double, 3>(A3{1e308, 1.0, 1.0})));
}

FLEXCTL_TEST(smcpe_rejects_bad_configs) {
  using S = S14<double>;
  using flexctl::Status;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    int which;
    double value;
    Status want;
    std::uint8_t field;
  };
  const Case cases[] = {
      {0, 0.0, Status::OutOfRange, S::kDt},        {0, nan, Status::NotFinite, S::kDt},
      {0, 5e-324, Status::NotFinite, S::kDt},      // 1/dt overflows
      {1, -1.0, Status::NotHurwitz, S::kSurface},  {1, nan, Status::NotFinite, S::kSurface},
      {2, -1.0, Status::OutOfRange, S::kP},        {2, nan, Status::NotFinite, S::kP},
      {3, -1.0, Status::OutOfRange, S::kK},        {4, 0.0, Status::OutOfRange, S::kEps},
      {4, nan, Status::NotFinite, S::kEps},        {4, 5e-324, Status::NotFinite, S::kEps},  // 1/eps overflows
      {5, 0.0, Status::Singular, S::kB},           {5, nan, Status::NotFinite, S::kB},
      {5, 1e-320, Status::NotFinite, S::kB},       // invertible, but 1/B overflows
      {6, 20.0, Status::NotOrdered, S::kUMin},     {6, nan, Status::NotFinite, S::kUMin},
      {7, inf, Status::NotFinite, S::kUMax},
  };
  for (const Case& k : cases) {
    S::Config c = config14<double>();
    switch (k.which) {
      case 0: c.dt = k.value; break;
      case 1: c.surface(0, 1) = k.value; break;
      case 2: c.P(0) = k.value; break;
      case 3: c.k(0) = k.value; break;
      case 4: c.eps(0) = k.value; break;
      case 5: c.B(0, 0) = k.value; break;
      case 6: c.u_min(0) = k.value; break;
      default: c.u_max(0) = k.value; break;
    }
    const flexctl::Result r = S::validate(c);
    CHECK(r.status == k.want);
    CHECK(r.field == k.field);
  }
  CHECK(std::string(flexctl::field_name<S>(flexctl::reject(Status::NotFinite, S::kSurface))) == "surface");
  // a singular 3x3, a huge but well-conditioned one, and a rejected configure() that keeps the old configuration
  using S3 = flexctl::Smcpe<double, 3, 2>;
  S3::Config c3;
  c3.dt = 1e-3;
  c3.surface << 1.0, 1.0, 1.0;
  c3.B << 1, 2, 3, 2, 4, 6, 0, 0, 1;
  CHECK(S3::validate(c3).status == Status::Singular);
  c3.B = 1e200 * S3::Matrix::Identity();  // det = 1e600 overflows: the scale-free test still accepts it
  CHECK(S3::validate(c3).ok());
  static S s;
  CHECK(s.configure(config14<double>()).ok());
  S::Config bad = config14<double>();
  bad.eps(0) = -1.0;
  CHECK(s.configure(bad).status == Status::OutOfRange);
  CHECK(s.config().eps(0) == 0.1);
  S::Matrix b0;
  b0 << 0.0;
  CHECK(s.set_input_matrix(b0).status == Status::Singular);
}

// Regressions: the rest value is clamped; huge finite inputs never leave a later moderate input faulting.
FLEXCTL_TEST(smcpe_rest_value_is_clamped) {
  using S = S14<double>;
  static S s;
  S::Config c = config14<double>();
  c.u_min << 0.5;
  c.u_max << 1.0;
  CHECK(s.configure(c).ok());
  S::Measured x = S::Measured::Zero();
  x(0, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK(s.step(x, S::Desired::Zero())(0) == 0.5);
  CHECK(s.fault());
}

FLEXCTL_TEST(smcpe_huge_finite_inputs_do_not_poison_the_state) {
  using S = flexctl::Smcpe<double, 1, 1>;
  static S s;
  S::Config c;
  c.dt = 1.0;
  c.P << 0.0;
  c.k << 0.0;
  c.eps << 1.0;
  c.B << 1e308;
  CHECK(s.configure(c).ok());
  const double big = 1e308, nan = std::numeric_limits<double>::quiet_NaN();
  S::Measured x;
  S::Desired xd;
  x << 0.0;
  xd << 0.0, -big;
  s.step(x, xd);
  CHECK(!s.fault());
  x << big;  // not storable: |x| > Lx
  xd << 0.0, 0.0;
  s.step(x, xd);
  CHECK(s.fault());
  x << nan;
  s.step(x, xd);
  for (int i = 0; i < 100; ++i) {
    x << 0.0;
    s.step(x, xd);
    CHECK(!s.fault());
  }
  CHECK(std::isfinite(s.perturbation()(0)));
  // an intermediate sum that overflows while the law does not: u = -1e308 is inside [-1e308, 1e308]
  static S t;
  c.B << 1.0;
  c.u_min << -1e308;
  c.u_max << 1e308;
  CHECK(t.configure(c).ok());
  x << 0.0;
  xd << 0.0, -1e308;
  CHECK(t.step(x, xd)(0) == -1e308);
  CHECK(!t.fault());
}

template <typename Scalar, int M, int N>
void one_huge_then_moderate(flexctl_test::Rng& rng) {
  using S = flexctl::Smcpe<Scalar, M, N>;
  static S s;
  typename S::Config c;
  c.dt = Scalar(1e-3);
  for (int j = 0; j < M; ++j)
    for (int i = 0; i + 1 < N; ++i) c.surface(j, i) = Scalar(i == N - 2 ? 3 : 2 + i);
  c.P.setConstant(Scalar(1));
  c.k.setConstant(Scalar(0.5));
  c.eps.setConstant(Scalar(0.1));
  for (int trial = 0; trial < 200; ++trial) {
    CHECK(s.configure(c).ok());
    typename S::Measured x;
    typename S::Desired xd;
    const int at = static_cast<int>(rng.uniform(0.0, 20.0));
    for (int k = 0; k < 40; ++k) {
      for (int i = 0; i < x.size(); ++i) x(i) = Scalar(rng.normal());
      for (int i = 0; i < xd.size(); ++i) xd(i) = Scalar(rng.normal());
      const bool huge = k == at;
      if (huge) {  // one huge finite value in any input, either sign, up to the largest float
        const double mag = std::pow(10.0, rng.uniform(0.0, 1.0)) * 0.1 * double(std::numeric_limits<Scalar>::max());
        const Scalar v = Scalar(rng.uniform(0.0, 1.0) < 0.5 ? -mag : mag);
        if (rng.uniform(0.0, 1.0) < 0.5) x(static_cast<int>(rng.uniform(0.0, double(x.size())))) = v;
        else xd(static_cast<int>(rng.uniform(0.0, double(xd.size())))) = v;
      }
      const auto& u = s.step(x, xd);
      for (int j = 0; j < M; ++j) CHECK(std::isfinite(double(u(j))) && u(j) >= c.u_min(j) && u(j) <= c.u_max(j));
      if (!huge) CHECK(!s.fault());
    }
  }
}

FLEXCTL_TEST(smcpe_one_huge_value_then_no_moderate_input_faults) {
  flexctl_test::Rng rng(11);
  one_huge_then_moderate<double, 1, 4>(rng);
  one_huge_then_moderate<double, 3, 2>(rng);
  one_huge_then_moderate<float, 1, 4>(rng);
  one_huge_then_moderate<float, 2, 3>(rng);
}

template <typename Scalar>
void fault_path() {
  static S14<Scalar> s;
  CHECK(s.configure(config14<Scalar>()).ok());
  typename S14<Scalar>::Measured x = S14<Scalar>::Measured::Constant(Scalar(0.01));
  typename S14<Scalar>::Desired xd = S14<Scalar>::Desired::Zero();
  s.step(x, xd);
  s.step(x, xd);
  const Scalar held = s.u()(0);
  const Scalar bad[] = {std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::infinity(),
                        -std::numeric_limits<Scalar>::infinity()};
  // every input position, every kind of non-finite value
  for (Scalar b : bad) {
    for (int i = 0; i < 4; ++i) {
      typename S14<Scalar>::Measured xb = x;
      xb(0, i) = b;
      CHECK(s.step(xb, xd)(0) == held);
      CHECK(s.fault());
    }
    for (int i = 0; i < 5; ++i) {
      typename S14<Scalar>::Desired xdb = xd;
      xdb(0, i) = b;
      CHECK(s.step(x, xdb)(0) == held);
      CHECK(s.fault());
    }
  }
  CHECK(s.fault_count() == 27u);
  const Scalar u = s.step(x, xd)(0);
  CHECK(!s.fault());
  CHECK(std::isfinite(static_cast<double>(u)));
  // huge finite inputs: the output stays finite and inside the limits
  x(0, 0) = std::numeric_limits<Scalar>::max();
  const Scalar h = s.step(x, xd)(0);
  CHECK(std::isfinite(static_cast<double>(h)) && h >= Scalar(-10) && h <= Scalar(10));
}

FLEXCTL_TEST(smcpe_fault_holds_and_recovers) {
  fault_path<double>();
  fault_path<float>();
}

using flexctl_test::allocations_of;

template <typename Scalar>
void smcpe_no_heap() {  // Smcpe 1x4 and 3x2
  using S = flexctl::Smcpe<Scalar, 1, 4>;
  S s;
  CHECK(allocations_of("Smcpe", s, [](S& o) {
          const auto c = flexctl_bench::smcpe_1x4_config<typename S::Config>();
          CHECK(S::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset();
          typename S::Measured x = S::Measured::Constant(Scalar(0.1));
          const typename S::Desired xd = S::Desired::Constant(Scalar(0.2));
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) {
            x(0, 0) = Scalar(k % 3) * Scalar(0.01);
            acc += o.step(x, xd)(0);
          }
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
  using S3 = flexctl::Smcpe<Scalar, 3, 2>;
  S3 s3;
  CHECK(allocations_of("Smcpe", s3, [](S3& o) {
          typename S3::Config c;
          c.dt = Scalar(1e-3);
          c.surface.setConstant(Scalar(30));
          c.P.setConstant(Scalar(10));
          c.k << Scalar(1), Scalar(2), Scalar(3);
          c.eps.setConstant(Scalar(0.05));
          c.B << Scalar(2), Scalar(0.1), Scalar(0), Scalar(0.1), Scalar(1.5), Scalar(0.2), Scalar(0), Scalar(0.2), Scalar(1);
          CHECK(o.configure(c).ok());
          const typename S3::Measured x = S3::Measured::Constant(Scalar(0.1));
          const typename S3::Desired xd = S3::Desired::Constant(Scalar(0.2));
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) acc += o.step(x, xd)(1);
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_smcpe() {
  smcpe_no_heap<double>();
  smcpe_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

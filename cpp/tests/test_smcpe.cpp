// Smcpe: the law on hand-computed steps, statuses, fault path, no heap.
#include <cmath>
#include <limits>

#include "alloc_counter.hpp"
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
  c.C << Scalar(1), Scalar(3), Scalar(3);  // (lambda + 1)^3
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
  CHECK(s.configure(config14<Scalar>()) == flexctl::Status::Ok);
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
}

FLEXCTL_TEST(smcpe_rejects_bad_configs) {
  using S = S14<double>;
  using flexctl::Status;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    int field;
    double value;
    Status want;
  };
  const Case cases[] = {
      {0, 0.0, Status::InvalidDt},          {0, nan, Status::InvalidDt},
      {1, -1.0, Status::InvalidSurface},    {1, nan, Status::InvalidSurface},
      {2, -1.0, Status::InvalidGainP},      {2, nan, Status::InvalidGainP},
      {3, -1.0, Status::InvalidGain},       {4, 0.0, Status::InvalidBoundaryLayer},
      {4, nan, Status::InvalidBoundaryLayer}, {5, 0.0, Status::SingularInputMatrix},
      {5, nan, Status::SingularInputMatrix}, {6, 20.0, Status::InvalidLimits},
      {6, nan, Status::InvalidLimits},
  };
  for (const Case& k : cases) {
    S::Config c = config14<double>();
    switch (k.field) {
      case 0: c.dt = k.value; break;
      case 1: c.C(0, 1) = k.value; break;
      case 2: c.P(0) = k.value; break;
      case 3: c.k(0) = k.value; break;
      case 4: c.eps(0) = k.value; break;
      case 5: c.B(0, 0) = k.value; break;
      default: c.u_min(0) = k.value; break;
    }
    CHECK(S::validate(c) == k.want);
  }
  // a singular 3x3 and a rejected configure() that keeps the old configuration
  using S3 = flexctl::Smcpe<double, 3, 2>;
  S3::Config c3;
  c3.dt = 1e-3;
  c3.C << 1.0, 1.0, 1.0;
  c3.B << 1, 2, 3, 2, 4, 6, 0, 0, 1;
  CHECK(S3::validate(c3) == Status::SingularInputMatrix);
  static S s;
  CHECK(s.configure(config14<double>()) == Status::Ok);
  S::Config bad = config14<double>();
  bad.eps(0) = -1.0;
  CHECK(s.configure(bad) == Status::InvalidBoundaryLayer);
  CHECK(s.config().eps(0) == 0.1);
  S::Matrix b0;
  b0 << 0.0;
  CHECK(s.set_input_matrix(b0) == Status::SingularInputMatrix);
}

template <typename Scalar>
void fault_path() {
  static S14<Scalar> s;
  CHECK(s.configure(config14<Scalar>()) == flexctl::Status::Ok);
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

template <typename Scalar, int M, int N>
std::size_t smcpe_allocations(flexctl_test::Rng& rng) {
  using S = flexctl::Smcpe<Scalar, M, N>;
  static S s;
  typename S::Config c;
  c.dt = Scalar(1e-3);
  for (int j = 0; j < M; ++j)
    for (int i = 0; i + 1 < N; ++i) c.C(j, i) = Scalar(i == N - 2 ? 3 : 2 + i);
  c.P.setConstant(Scalar(1));
  c.k.setConstant(Scalar(0.5));
  c.eps.setConstant(Scalar(0.1));
  typename S::Measured x;
  typename S::Desired xd;
  flexctl_test::NoHeap guard;
  (void)s.configure(c);
  s.reset();
  Scalar acc = 0;
  for (int k = 0; k < 5000; ++k) {
    for (int i = 0; i < x.size(); ++i) x(i) = Scalar(0.1 * rng.normal());
    for (int i = 0; i < xd.size(); ++i) xd(i) = Scalar(0.1 * rng.normal());
    acc += s.step(x, xd)(0);
    acc += s.perturbation()(0);
  }
  CHECK(std::isfinite(static_cast<double>(acc)));
  return guard.count();
}

FLEXCTL_TEST(smcpe_no_heap) {
#ifndef FLEXCTL_NO_ALLOC_COUNTER
  flexctl_test::Rng rng(3);
  CHECK((smcpe_allocations<double, 1, 4>(rng)) == 0u);
  CHECK((smcpe_allocations<float, 1, 4>(rng)) == 0u);
  CHECK((smcpe_allocations<double, 3, 2>(rng)) == 0u);
  CHECK((smcpe_allocations<float, 3, 2>(rng)) == 0u);
  CHECK((smcpe_allocations<double, 2, 3>(rng)) == 0u);
#endif
}

}  // namespace

// MirrorDescentIsm: s(0) = 0 inside the ball, the projection/Hessian closed forms outside it, the
// sliding band in closed loop, fault semantics, clamping, loss policies, bad configurations.

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_mirror_descent_ism(S)                        \
  template class flexctl::MirrorDescentIsm<S, 1>;                   \
  template class flexctl::MirrorDescentIsm<S, 3>;                   \
  template class flexctl::MirrorDescentIsm<S, 3, flexctl::LossEps>; \
  template class flexctl::MirrorDescentIsm<S, 2, flexctl::LossL1>;

#ifndef FLEXCTL_STRICT_ONLY
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/mirror_descent_ism.hpp"
#include "random.hpp"

namespace {

using flexctl::Loss;
using flexctl::Status;

template <typename Scalar, int N, class P = flexctl::LossRuntime>
using Md = flexctl::MirrorDescentIsm<Scalar, N, P>;

template <typename Scalar, int N>
typename Md<Scalar, N>::Config base_config() {
  typename Md<Scalar, N>::Config c;
  c.dt = Scalar(1e-3);
  c.radius = Scalar(1);
  c.theta = Scalar(0.5);
  c.c0 = Scalar(1);
  return c;
}

template <typename Scalar>
double tol_of() {
  return sizeof(Scalar) == 4 ? 2e-6 : 1e-14;
}

// Inside the ball: s(0) = eta - P(eta) = 0 exactly, and u(0) = -2 d2/theta + x2_ref' - a/theta - k_t Sign(0).
template <typename Scalar>
void first_step_inside() {
  using S = Md<Scalar, 2>;
  using V = typename S::Vector;
  static S m;
  typename S::Config c = base_config<Scalar, 2>();
  c.c1 = Scalar(0.5);
  CHECK(m.configure(c).ok());
  const V x1(Scalar(0.1), Scalar(-0.2)), x2(Scalar(0.3), Scalar(0.05)), z = V::Zero();
  const V x2rd(Scalar(0.7), Scalar(-0.1));
  const V u = m.step(x1, x2, z, z, x2rd);
  CHECK(m.s()(0) == Scalar(0) && m.s()(1) == Scalar(0));  // exact: no reaching phase
  CHECK(m.initial_result().ok());
  CHECK_NEAR(m.eta()(0), 0.5 * 0.3 + 0.1, tol_of<Scalar>(), tol_of<Scalar>());
  CHECK_NEAR(m.eta()(1), 0.5 * 0.05 - 0.2, tol_of<Scalar>(), tol_of<Scalar>());
  // a = sign(d1) = (1, -1); Sign(0) = 0 so k_t drops out of the first step
  CHECK_NEAR(u(0), -2.0 * 0.3 / 0.5 + 0.7 - 1.0 / 0.5, tol_of<Scalar>(), tol_of<Scalar>());
  CHECK_NEAR(u(1), -2.0 * 0.05 / 0.5 - 0.1 + 1.0 / 0.5, tol_of<Scalar>(), tol_of<Scalar>());
  CHECK(m.k() == 1);
  CHECK_NEAR(m.t(), 1e-3, tol_of<Scalar>(), 0.0);
  CHECK_NEAR(m.zeta()(0), 1e-3, tol_of<Scalar>(), 0.0);
  CHECK_NEAR(m.zeta()(1), -1e-3, tol_of<Scalar>(), 0.0);
  // second step, same inputs: w = eta - zeta, s = (dt + theta) d2 + d1 - w = dt d2 + zeta (inside the ball)
  m.step(x1, x2, z, z, x2rd);
  CHECK_NEAR(m.s()(0), 1e-3 * 0.3 + 1e-3, 10 * tol_of<Scalar>(), 10 * tol_of<Scalar>());
  CHECK_NEAR(m.s()(1), 1e-3 * 0.05 - 1e-3, 10 * tol_of<Scalar>(), 10 * tol_of<Scalar>());
}

FLEXCTL_TEST(mdism_first_step_inside_the_ball) {
  first_step_inside<double>();
  first_step_inside<float>();
}

// Outside the ball: eta = (3, 4), r = 1: P = (0.6, 0.8), s(0) = (2.4, 3.2), initial status OutOfRange on radius;
// H a = (1/5) (a - w (w.a)/25) = (0.032, -0.024) for a = (1, 1), orthogonal to w.
template <typename Scalar>
void first_step_outside() {
  using S = Md<Scalar, 2>;
  using V = typename S::Vector;
  static S m;
  CHECK(m.configure(base_config<Scalar, 2>()).ok());
  const V x1(Scalar(3), Scalar(4)), z = V::Zero();
  const V u = m.step(x1, z, z, z, z);
  const double t = 10 * tol_of<Scalar>();
  CHECK_NEAR(m.s()(0), 2.4, t, t);
  CHECK_NEAR(m.s()(1), 3.2, t, t);
  CHECK(m.initial_result().status == Status::OutOfRange);
  CHECK(std::string(flexctl::field_name<S>(m.initial_result())) == "radius");
  CHECK(!m.fault());
  // u = -H a / theta - k_t Sign(s), theta = 0.5, k_t = c0 = 1
  CHECK_NEAR(u(0), -0.064 - 1.0, t, t);
  CHECK_NEAR(u(1), 0.048 - 1.0, t, t);
  // reset() forgets the status; the next first step inside the ball is Ok again
  m.reset();
  CHECK(m.initial_result().ok() && m.k() == 0 && m.zeta()(0) == Scalar(0));
  m.step(V(Scalar(0.3), Scalar(0.4)), z, z, z, z);
  CHECK(m.initial_result().ok());
  CHECK(m.s()(0) == Scalar(0) && m.s()(1) == Scalar(0));
}

FLEXCTL_TEST(mdism_projection_and_hessian_outside_the_ball) {
  first_step_outside<double>();
  first_step_outside<float>();
}

// The Hessian closed form against a central difference of the projection (random points, both sides of r).
FLEXCTL_TEST(mdism_hessian_is_the_derivative_of_the_projection) {
  using S = Md<double, 3>;
  using V = S::Vector;
  flexctl_test::Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    static S m;
    S::Config c = base_config<double, 3>();
    c.dt = 1e-7;  // zeta moves by dt a: w(1) = w(0) - dt a, so s(1) - s(0) probes P along -a
    c.radius = rng.uniform(0.2, 2.0);
    c.c0 = 0.0;
    CHECK(m.configure(c).ok());
    const V d1(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5)), z = V::Zero();
    const V u0 = m.step(d1, z, z, z, z);  // d2 = 0: eta = d1, a = sign(d1)
    const V s0 = m.s();
    m.step(d1, z, z, z, z);
    const V s1 = m.s();
    // s = (t + theta) d2 + d1 - P(w) with d2 = 0: s1 - s0 = P(w0) - P(w0 - dt a) ~ dt H(w0) a = -dt theta (u0 - 0)
    const V ha = -c.theta * u0;  // u0 = -H a / theta (k_t = 0, d2 = 0, x2_ref' = 0)
    for (int i = 0; i < 3; ++i) CHECK_NEAR((s1(i) - s0(i)) / c.dt, ha(i), 1e-5, 1e-6);
  }
}

// Closed loop on x1'' = f + u with |f_i| < k_t: s stays in a band of size ~ dt (t + theta)(k_t + |f|),
// ||d1|| stays in the ball, and the l1 loss falls.
template <typename Scalar>
void closed_loop() {
  using S = Md<Scalar, 3>;
  using V = typename S::Vector;
  static S m;
  typename S::Config c;
  c.dt = Scalar(1e-3);
  c.radius = Scalar(0.6);
  c.theta = Scalar(0.1);
  c.c0 = Scalar(0.8);
  c.rho = Scalar(0.2);
  CHECK(m.configure(c).ok());
  flexctl_test::Rng rng(5);
  double p[3] = {0.2, -0.1, 0.05}, v[3] = {0.0, 0.5, -0.3};  // eta = 0.1 v + p: inside the ball
  const double T = 10.0, dt = 1e-3;
  double max_s = 0.0, max_d1 = 0.0, f_last = 0.0;
  const V zero = V::Zero();
  for (int k = 0; k < 10000; ++k) {
    const double t = k * dt;
    V x1, x2, r1, r2, r2d;
    for (int i = 0; i < 3; ++i) {  // reference: a circle-like path with speed and acceleration
      const double ph = t + 2.0 * i;
      r1(i) = Scalar(0.3 * std::sin(ph));
      r2(i) = Scalar(0.3 * std::cos(ph));
      r2d(i) = Scalar(-0.3 * std::sin(ph));
      x1(i) = Scalar(p[i] + r1(i));
      x2(i) = Scalar(v[i] + r2(i));
    }
    // state relative to the reference: p = x1 - r1, v = x2 - r2 (so that float rounding of r does not matter)
    const V u = m.step(x1, x2, r1, r2, r2d);
    double n = 0.0, fsum = 0.0;
    for (int i = 0; i < 3; ++i) {
      max_s = std::fmax(max_s, std::fabs(static_cast<double>(m.s()(i))));
      const double f = 0.8 * (2.0 * rng.uniform() - 1.0) / std::sqrt(3.0);
      // exact ZOH of v' = f + u - r2d over dt
      const double acc = f + static_cast<double>(u(i)) - static_cast<double>(r2d(i));
      p[i] += v[i] * dt + 0.5 * acc * dt * dt;
      v[i] += acc * dt;
      n += p[i] * p[i];
      fsum += std::fabs(p[i]);
    }
    (void)zero;
    max_d1 = std::fmax(max_d1, std::sqrt(n));
    f_last = fsum;
  }
  // per step s moves by about dt (t + theta) (k_t + |f|) and Sign pulls it back
  CHECK(max_s <= 4.0 * dt * (T + 0.1) * (1.0 + 0.8));
  CHECK(max_d1 <= 0.6);
  CHECK(f_last <= 0.02);  // from F(d1(0)) = 0.35
  CHECK(!m.fault() && m.fault_count() == 0u);
}

FLEXCTL_TEST(mdism_closed_loop_stays_on_the_surface) {
  closed_loop<double>();
  closed_loop<float>();
}

template <typename Scalar>
void faults_and_clamps() {
  using S = Md<Scalar, 3>;
  using V = typename S::Vector;
  static S m;
  typename S::Config c = base_config<Scalar, 3>();
  c.u_min = Scalar(0.25);
  c.u_max = Scalar(0.75);
  CHECK(m.configure(c).ok());
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN(), inf = std::numeric_limits<Scalar>::infinity();
  const V z = V::Zero();
  V bad = z;
  bad(1) = nan;
  CHECK(m.step(bad, z, z, z, z)(0) == Scalar(0.25));  // before the first good step: clamp(0)
  CHECK(m.fault() && m.fault_count() == 1u && m.k() == 0);
  bad(1) = inf;
  m.step(z, z, z, z, bad);
  CHECK(m.fault() && m.fault_count() == 2u && m.k() == 0);
  const V x1(Scalar(0.1), Scalar(0.2), Scalar(-0.3));
  const V u = m.step(x1, z, z, z, z);  // first good step: eta fixed here
  CHECK(!m.fault() && m.k() == 1 && m.fault_count() == 2u);
  for (int i = 0; i < 3; ++i) CHECK(u(i) >= Scalar(0.25) && u(i) <= Scalar(0.75));
  const V zeta = m.zeta(), eta = m.eta(), s = m.s();
  // a component just above the storable bound faults; the bound itself is accepted
  V big = z;
  big(2) = m.input_bound() * Scalar(2);
  CHECK(m.step(big, z, z, z, z) == u);
  CHECK(m.fault() && m.k() == 1 && m.zeta() == zeta && m.eta() == eta && m.s() == s);
  big(2) = m.input_bound();
  m.step(z, z, z, big, z);
  CHECK(!m.fault() && m.k() == 2);
  for (int i = 0; i < 3; ++i) CHECK(std::isfinite(static_cast<double>(m.u()(i))));
  // and moderate inputs after it never fault
  for (int k = 0; k < 100; ++k) {
    m.step(x1, z, z, z, z);
    CHECK(!m.fault());
  }
  CHECK(m.eta() == eta);  // eta only ever comes from the first good step
  // an unconfigured controller holds 0 and faults
  static S fresh;
  CHECK(fresh.step(z, z, z, z, z) == z && fresh.fault());
}

FLEXCTL_TEST(mdism_faults_hold_and_clamp) {
  faults_and_clamps<double>();
  faults_and_clamps<float>();
}

// input_bound = min(P2(sqrt(MAX) / (4 N (1 + theta))), P2(MAX / (2 (4/theta + 1 + N (c1 + c2))))), from frexp.
double p2(double q) {
  int e = 0;
  std::frexp(q, &e);
  return std::ldexp(1.0, e - 1);
}

FLEXCTL_TEST(mdism_input_bound_formula) {
  using S = Md<double, 3>;
  static S m;
  const double mx = std::numeric_limits<double>::max();
  struct Case {
    double theta, c1, c2;
  };
  const Case cases[] = {{0.1, 1.0, 1.0}, {100.0, 0.0, 0.0}, {1e-3, 1e200, 0.0}, {1e-200, 0.0, 0.0}};
  for (const Case& k : cases) {
    S::Config c = base_config<double, 3>();
    c.theta = k.theta;
    c.c1 = k.c1;
    c.c2 = k.c2;
    CHECK(m.configure(c).ok());
    const double quad = p2(std::sqrt(mx) / (12.0 * (1.0 + k.theta)));
    const double lin = p2(mx / (2.0 * ((4.0 / k.theta + 1.0) + 3.0 * (k.c1 + k.c2))));
    CHECK(m.input_bound() == std::fmin(quad, lin));
  }
  S::Config c = base_config<double, 3>();
  c.theta = 0.1;
  CHECK(m.configure(c).ok());
  CHECK(m.input_bound() >= 1e150);  // the contract's moderate inputs
  // huge accepted values everywhere on the first step, then moderate ones: finite, never a fault
  using V = S::Vector;
  const V h = V::Constant(m.input_bound()), hn = -h, z = V::Zero();
  m.step(h, hn, hn, h, h);
  CHECK(!m.fault());
  for (int i = 0; i < 3; ++i) CHECK(std::isfinite(m.u()(i)) && std::isfinite(m.s()(i)));
  for (int k = 0; k < 50; ++k) {
    m.step(V::Constant(0.1), z, z, z, z);
    CHECK(!m.fault());
  }
}

// eps loss: |d1_i| <= eps gives a_i = 0 (zeta does not move); the boundary layer gives s / boundary.
FLEXCTL_TEST(mdism_eps_loss_and_boundary_layer) {
  using S = Md<double, 2>;
  using V = S::Vector;
  static S m;
  S::Config c = base_config<double, 2>();
  c.loss = Loss::Eps;
  c.eps = 0.15;
  c.boundary = 0.5;
  c.radius = 0.1;  // eta outside: s(0) = eta - P(eta) != 0
  CHECK(m.configure(c).ok());
  const V x1(0.1, -0.3), z = V::Zero();
  const V u = m.step(x1, z, z, z, z);
  CHECK(m.zeta()(0) == 0.0 && m.zeta()(1) == -1e-3);  // a = (0, -1)
  // s = eta - P(eta), eta = d1, ||d1|| = sqrt(0.1): s = d1 (1 - 0.1 / sqrt(0.1))
  const double g = 1.0 - 0.1 / std::sqrt(0.1);
  CHECK_NEAR(m.s()(0), 0.1 * g, 1e-14, 1e-15);
  CHECK_NEAR(m.s()(1), -0.3 * g, 1e-14, 1e-15);
  // H a = (r/||w||) (a - w (w.a)/||w||^2), w.a = 0.3; Sign = clamp(s / 0.5)
  const double nw = std::sqrt(0.1), q = 0.3 / 0.1;
  const double ha0 = 0.1 / nw * (0.0 - 0.1 * q), ha1 = 0.1 / nw * (-1.0 + 0.3 * q);
  CHECK_NEAR(u(0), -ha0 / 0.5 - 1.0 * (0.1 * g / 0.5), 1e-14, 1e-14);
  CHECK_NEAR(u(1), -ha1 / 0.5 - 1.0 * (-0.3 * g / 0.5), 1e-14, 1e-14);
  // the compile-time policies give the same steps; a policy rejects the other loss
  static Md<double, 2, flexctl::LossEps> e;
  CHECK(e.configure(c).ok());
  CHECK(e.step(x1, z, z, z, z) == u);
  static Md<double, 2, flexctl::LossL1> l;
  CHECK(l.configure(c).status == Status::OutOfRange);
  c.loss = Loss::L1;
  CHECK(l.configure(c).ok());
  CHECK(m.configure(c).ok());
  CHECK(l.step(x1, z, z, z, z) == m.step(x1, z, z, z, z));
  CHECK(m.zeta()(0) == 1e-3);  // l1: a = sign(d1), eps ignored
}

FLEXCTL_TEST(mdism_rejects_bad_configs) {
  using S = Md<double, 3>;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Case {
    int which;
    double value;
    Status want;
    std::uint8_t field;
  };
  const Case cases[] = {
      {0, 0.0, Status::OutOfRange, S::kDt},       {0, -1.0, Status::OutOfRange, S::kDt},
      {0, nan, Status::NotFinite, S::kDt},        {0, inf, Status::NotFinite, S::kDt},
      {0, 5e-324, Status::NotFinite, S::kDt},     {1, 0.0, Status::OutOfRange, S::kRadius},
      {1, inf, Status::NotFinite, S::kRadius},    {2, -0.1, Status::OutOfRange, S::kTheta},
      {2, nan, Status::NotFinite, S::kTheta},     {3, -1.0, Status::OutOfRange, S::kC0},
      {4, inf, Status::NotFinite, S::kC1},        {5, -1e-300, Status::OutOfRange, S::kC2},
      {6, nan, Status::NotFinite, S::kRho},       {7, 2.0, Status::OutOfRange, S::kLoss},
      {8, -0.1, Status::OutOfRange, S::kEps},     {8, inf, Status::NotFinite, S::kEps},
      {9, -1.0, Status::OutOfRange, S::kBoundary}, {9, nan, Status::NotFinite, S::kBoundary},
      {10, 2.0, Status::NotOrdered, S::kUMin},    {10, 1.0, Status::NotOrdered, S::kUMin},
      {10, nan, Status::NotFinite, S::kUMin},     {10, -inf, Status::NotFinite, S::kUMin},
      {10, inf, Status::NotFinite, S::kUMin},     {11, nan, Status::NotFinite, S::kUMax},
      {11, -inf, Status::NotFinite, S::kUMax},    {11, inf, Status::NotFinite, S::kUMax},
  };
  for (const Case& k : cases) {
    S::Config c = base_config<double, 3>();
    c.u_max = 1.0;
    switch (k.which) {
      case 0: c.dt = k.value; break;
      case 1: c.radius = k.value; break;
      case 2: c.theta = k.value; break;
      case 3: c.c0 = k.value; break;
      case 4: c.c1 = k.value; break;
      case 5: c.c2 = k.value; break;
      case 6: c.rho = k.value; break;
      case 7: c.loss = static_cast<Loss>(static_cast<int>(k.value)); break;
      case 8: c.eps = k.value; break;
      case 9: c.boundary = k.value; break;
      case 10: c.u_min = k.value; break;
      default: c.u_max = k.value; break;
    }
    const flexctl::Result r = S::validate(c);
    CHECK(r.status == k.want);
    CHECK(r.field == k.field);
  }
  CHECK(std::string(flexctl::field_name<S>(flexctl::reject(Status::NotOrdered, S::kUMin))) == "u_min");
  // "no limit" is the widest finite pair (the default); a rejected configure() keeps the old configuration
  S::Config c = base_config<double, 3>();
  c.u_min = std::numeric_limits<double>::lowest();
  c.u_max = std::numeric_limits<double>::max();
  CHECK(S::validate(c).ok());
  CHECK(S::validate(S::Config{}).status == Status::OutOfRange);  // dt = 0, but the default limits pass
  S::Config d{};
  d.dt = 0.01;
  CHECK(S::validate(d).ok());
  static S m;
  CHECK(m.configure(c).ok());
  S::Config bad = c;
  bad.theta = 0.0;
  CHECK(m.configure(bad).status == Status::OutOfRange);
  CHECK(m.config().theta == 0.5 && m.configured());
}

using flexctl_test::allocations_of;

template <typename Scalar>
void mirror_descent_ism_no_heap() {  // MirrorDescentIsm 3 axes: l1 exact Sign, then eps loss with a boundary layer
  using D = flexctl::MirrorDescentIsm<Scalar, 3>;
  D d;
  CHECK(allocations_of("MirrorDescentIsm", d, [](D& o) {
          typename D::Config c;
          c.dt = Scalar(1e-3);
          c.radius = Scalar(0.6);
          c.theta = Scalar(0.1);
          c.c0 = Scalar(0.8);
          c.rho = Scalar(0.2);
          CHECK(D::validate(c).ok());
          CHECK(o.configure(c).ok());
          typename D::Vector x1 = D::Vector::Constant(Scalar(0.1));
          const typename D::Vector z = D::Vector::Zero();
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) {
            x1(0) = Scalar(k % 3) * Scalar(0.01);
            acc += o.step(x1, z, z, z, z)(0);
          }
          c.loss = flexctl::Loss::Eps;
          c.eps = Scalar(0.01);
          c.boundary = Scalar(0.05);
          CHECK(o.configure(c).ok());
          o.reset();
          for (int k = 0; k < 1000; ++k) acc += o.step(x1, z, z, z, z)(1);
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_mirror_descent_ism() {
  mirror_descent_ism_no_heap<double>();
  mirror_descent_ism_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

// The one no-heap test that covers every controller (configure, validate, reset, step, run),
// counted by alloc_counter.cpp. A file of its own so that it compiles in parallel with the soak.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "alloc_counter.hpp"
#include "bench_cases.hpp"
#include "check.hpp"
#include "flexctl/flexctl.hpp"

namespace {

// One generic check: Exercise(obj) configures, validates, resets and steps one controller;
// no allocation may happen anywhere inside (counted by alloc_counter.cpp).
// Prints "no_heap NAME: N allocations": tests/test_contract.py checks one such line per core class
// of its registry, so a controller without a case here fails there.
template <typename Controller, typename Exercise>
std::size_t allocations_of(const char* name, Controller& obj, Exercise exercise) {
  std::size_t n = 0;
  {
    flexctl_test::NoHeap guard;
    exercise(obj);
    n = guard.count();
  }
  std::printf("no_heap %s: %zu allocations\n", name, n);
  return n;
}

template <typename Scalar>
void no_heap_impulse_shaper() {  // ImpulseShaper: ZVD with split delays, step() and run()
  using S = flexctl::ImpulseShaper<Scalar, 8, 4096>;
  static S s;
  CHECK(allocations_of("ImpulseShaper", s, [](S& o) {
          typename S::Config c;
          c.count = 3;
          c.amplitudes = {Scalar(0.25), Scalar(0.5), Scalar(0.25)};
          c.times = {Scalar(0), Scalar(0.2503), Scalar(0.5006)};
          c.dt = Scalar(1e-3);
          CHECK(S::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset(Scalar(0.5));
          static Scalar buf[1000];
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) acc += o.step(Scalar(k % 7));
          for (int k = 0; k < 1000; ++k) buf[k] = Scalar(k % 5);
          o.run(buf, buf, 1000);
          CHECK(std::isfinite(static_cast<double>(acc + buf[999])));
        }) == 0u);
}

template <typename Scalar>
void no_heap_smcpe() {  // Smcpe 1x4 and 3x2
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

template <typename Scalar>
void no_heap_mirror_descent_ism() {  // MirrorDescentIsm 3 axes: l1 exact Sign, then eps loss with a boundary layer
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

template <typename Scalar>
void no_heap_repetitive_learning_smc() {  // RepetitiveLearningSmc 3 axes, N = 100, alpha = 5, T = 10 s (the bench shape)
  using R = flexctl::RepetitiveLearningSmc<Scalar, 3, 128, 2048>;
  static R r;
  CHECK(allocations_of("RepetitiveLearningSmc", r, [](R& o) {
          const auto c = flexctl_bench::repetitive_learning_config<typename R::Config>();
          CHECK(R::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset(true);
          Scalar acc = 0;
          typename R::Vector e, ed;
          for (int k = 0; k < 10000; ++k) {
            e.setConstant(Scalar(1e-3) * Scalar(k % 7));
            ed.setConstant(Scalar(1e-2) * Scalar(k % 5));
            acc += o.step(e, ed)(2);
          }
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

template <typename Scalar>
void no_heap_time_optimal_trajectory() {  // TimeOptimalTrajectory: jerk-limited, step(), sample(), at()
  using T = flexctl::TimeOptimalTrajectory<Scalar>;
  T t;
  CHECK(allocations_of("TimeOptimalTrajectory", t, [](T& o) {
          typename T::Config c;
          c.distance = Scalar(1.5707963267948966);
          c.inertia = Scalar(4.075e-3);
          c.u_max = Scalar(1);
          c.jerk_max = Scalar(500);
          c.dt = Scalar(1e-3);
          CHECK(T::validate(c).ok());
          CHECK(o.configure(c).ok());
          o.reset();
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) acc += o.step()(0) + o.sample(static_cast<std::uint64_t>(k))(1);
          acc += o.at(Scalar(0.01))(2);
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

/// The Preisach model of the Preisach and Cnia cases, and how it is configured.
template <typename Scalar>
flexctl::Preisach<Scalar, 16, 8>& model() {
  static flexctl::Preisach<Scalar, 16, 8> p;
  return p;
}
template <typename Scalar>
void configure_model(flexctl::Preisach<Scalar, 16, 8>& o) {
  using P = flexctl::Preisach<Scalar, 16, 8>;
  static typename P::Config c;
  c.grid = 16;
  c.u_min = Scalar(-1);
  c.u_max = Scalar(1);
  c.max_memory = 4;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < i; ++j) c.everett[i * 16 + j] = Scalar((i - j) * (i - j));
  CHECK(P::validate(c).ok());
  CHECK(o.configure(c).ok());
}

template <typename Scalar>
void no_heap_preisach() {  // apply, trial, run, wipe-outs and merges
  using P = flexctl::Preisach<Scalar, 16, 8>;
  P& p = model<Scalar>();
  CHECK(allocations_of("Preisach", p, [&](P& o) {
          configure_model(o);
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

template <typename Scalar>
void no_heap_cnia() {  // step, run, on the Preisach model
  auto& p = model<Scalar>();
  configure_model(p);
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

template <typename Scalar>
void no_heap_state_feedback() {  // StateFeedback 4 states, 1 input, 1 output (the bench shape): observer and measured-state forms, reset(x0)
  using F = flexctl::StateFeedback<Scalar, 4, 1, 1>;
  F f;
  CHECK(allocations_of("StateFeedback", f, [](F& o) {
          typename F::Config c;
          c.A = F::MatA::Identity() * Scalar(0.9);
          c.B.setConstant(Scalar(0.1));
          c.C.setConstant(Scalar(0.5));
          c.K.setConstant(Scalar(0.3));
          c.L.setConstant(Scalar(0.2));
          c.u_min = Scalar(-1);
          c.u_max = Scalar(1);
          CHECK(F::validate(c).ok());
          CHECK(o.configure(c).ok());
          CHECK(o.reset(F::StateVector::Constant(Scalar(0.1))));
          typename F::Output y;
          const typename F::StateVector xr = F::StateVector::Constant(Scalar(0.05));
          const typename F::Input uff = F::Input::Constant(Scalar(0.2));
          Scalar acc = 0;
          for (int k = 0; k < 10000; ++k) {
            y(0) = Scalar(k % 5) * Scalar(0.1);
            acc += o.step(y, xr, uff)(0) + o.step_state(xr, xr, uff)(0);
          }
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

template <typename Scalar>
void no_heap_command_table() {  // CommandTable 256 x 5 (the bench width), hold then repeat
  using T = flexctl::CommandTable<Scalar, 256, 5>;
  static T t;
  CHECK(allocations_of("CommandTable", t, [](T& o) {
          static typename T::Config c;
          c.rows = 200;
          for (int i = 0; i < 200; ++i)
            for (int j = 0; j < 5; ++j) c.table[i][j] = Scalar(i % 7) * Scalar(j + 1);
          c.dt = Scalar(2e-4);
          CHECK(T::validate(c).ok());
          CHECK(o.configure(c).ok());
          Scalar acc = 0;
          for (int k = 0; k < 1000; ++k) acc += o.step()(4) + o.t();
          c.end = flexctl::End::Repeat;
          CHECK(o.configure(c).ok());
          for (int k = 0; k < 1000; ++k) acc += o.step()(2);
          o.reset();
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

/// Every controller of the registry: a row without its no_heap_<stem>() above does not compile.
template <typename Scalar>
void no_heap_every_controller() {
#define NO_HEAP_ROW(stem, Class) no_heap_##stem<Scalar>();
  FLEXCTL_CONTROLLERS(NO_HEAP_ROW)
#undef NO_HEAP_ROW
}

FLEXCTL_TEST(no_heap) {
#ifndef FLEXCTL_NO_ALLOC_COUNTER
  no_heap_every_controller<double>();
  no_heap_every_controller<float>();
  // The counter itself works: every kind of allocation inside the guard is seen.
  {
    struct alignas(64) Wide {
      double v[8];
    };
    flexctl_test::NoHeap guard;
    int* volatile p = new int(3);
    CHECK(guard.count() == 1u);
    Wide* volatile w = new Wide();
    CHECK(guard.count() == 2u);
    void* volatile q = nullptr;
    CHECK(posix_memalign(const_cast<void**>(&q), 64, 128) == 0);
    CHECK(guard.count() == 3u);
    void* volatile r = std::malloc(16);
    CHECK(guard.count() == 4u);
    delete p;
    delete w;
    std::free(q);
    std::free(r);
  }
#endif
}

}  // namespace

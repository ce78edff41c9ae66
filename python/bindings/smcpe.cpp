// Binding of flexctl::Smcpe<double, M, N> for M = 1..3, N = 1..4, chosen at configure() from the
// shapes of B and surface. The virtual dispatch lives here, never in the core.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "docstrings.hpp"
#include "flexctl/smcpe.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxM = 3;
constexpr int kMaxN = 4;
using Any = flexctl::Smcpe<double, 1, 1>;  // kFields is the same for every (M, N)

/// A float64 value of at most 3 x 3 entries, kept with the shape it was given.
struct Small {
  std::array<double, kMaxM * kMaxM> v{};
  int nd = 0;
  py::ssize_t shape[2] = {1, 1};
  py::object get() const {
    if (nd == 0) return py::float_(v[0]);
    py::array a = new_f64(nd, shape);
    std::copy(v.begin(), v.begin() + (nd == 1 ? shape[0] : shape[0] * shape[1]), data_of(a));
    return std::move(a);
  }
};

// The array fields, in kFields order (dt, a float, is kept apart); their per-field shape rules.
enum { kSurface, kP, kK, kEps, kB, kUMin, kUMax, kArrays };
constexpr const char* kNames[kArrays] = {"surface", "P", "k", "eps", "B", "u_min", "u_max"};
constexpr int kAxes[] = {kP, kK, kEps, kUMin, kUMax};
bool shape_ok(int f, int nd, py::ssize_t r, py::ssize_t c) {
  if (f == kSurface) return (nd == 1 && r < kMaxN) || (nd == 2 && r >= 1 && r <= kMaxM && c < kMaxN);
  if (f == kB) return nd == 0 || (nd == 1 && r == 1) || (nd == 2 && r == c && r >= 1 && r <= kMaxM);
  return nd == 0 || (nd == 1 && r >= 1 && r <= kMaxM);
}
constexpr const char* kRules[kArrays] = {
    "shape (N-1,) or (M, N-1) with M <= 3, N <= 4", "a scalar or shape (M,)", "a scalar or shape (M,)",
    "a scalar or shape (M,)", "a scalar or a square (M, M) array with 1 <= M <= 3", "a scalar or shape (M,)",
    "a scalar or shape (M,)"};

struct Config {
  static constexpr const char* kName = "Smcpe.Config";
  double dt = 0.0;
  Small f[kArrays] = {{{}, 1, {0, 1}}, {}, {}, {{1.0}}, {{1.0}}, {{-1.0}}, {{1.0}}};  // the C++ defaults, M = N = 1

  void set(int i, py::handle obj) {
    const RealArray a = real_array(obj, kNames[i]);
    if (a.ndim > 2 || !shape_ok(i, a.ndim, a.ndim > 0 ? a.shape[0] : 1, a.ndim > 1 ? a.shape[1] : 1))
      raise_value(kNames[i], std::string("expected ") + kRules[i] + ", got shape " + shape_str(a.ndim, a.shape));
    f[i].nd = a.ndim;
    std::copy(a.shape, a.shape + a.ndim, f[i].shape);
    std::copy(a.data, a.data + a.size, f[i].v.begin());
  }
  static Config defaults() { return Config{}; }
  static Config make(py::handle dt, py::handle surface, py::handle P, py::handle k, py::handle eps, py::handle B,
                     py::handle u_min, py::handle u_max) {
    Config c;
    c.dt = real(dt, "dt");
    const py::handle v[kArrays] = {surface, P, k, eps, B, u_min, u_max};
    for (int i = 0; i < kArrays; ++i) c.set(i, v[i]);
    return c;
  }
  int m() const { return f[kB].nd == 2 ? static_cast<int>(f[kB].shape[0]) : 1; }
  int n() const { return static_cast<int>(f[kSurface].shape[f[kSurface].nd - 1]) + 1; }

  /// The cross-field shape checks (M from B, N from surface), then the typed core Config.
  template <class CC, int M, int N>
  CC to_core() const {
    const Small& s = f[kSurface];
    if (s.nd == 2 && s.shape[0] != M)
      raise_value("surface", "expected shape (N-1,) or (M, N-1) with M = " + std::to_string(M) + " (from B), got " +
                                 shape_str(s.nd, s.shape));
    for (int i : kAxes)
      if (f[i].nd == 1 && f[i].shape[0] != M)
        raise_value(kNames[i], "expected a scalar or shape (" + std::to_string(M) + ",) (M from B), got " +
                                   shape_str(f[i].nd, f[i].shape));
    CC c;
    c.dt = dt;
    decltype(c.P)* axes[] = {&c.P, &c.k, &c.eps, &c.u_min, &c.u_max};
    for (int j = 0; j < M; ++j) {
      for (int i = 0; i + 1 < N; ++i) c.surface(j, i) = s.v[(s.nd == 2 ? j * (N - 1) : 0) + i];
      for (int i = 0; i < M; ++i) c.B(j, i) = f[kB].v[j * M + i];
      for (int a = 0; a < 5; ++a) (*axes[a])(j) = f[kAxes[a]].v[f[kAxes[a]].nd == 0 ? 0 : j];
    }
    return c;
  }
  template <class CC, int M, int N>
  static Config from_core(const CC& c) {
    Config k;
    k.dt = c.dt;
    k.f[kSurface] = {{}, 2, {M, N - 1}};
    k.f[kB] = {{}, 2, {M, M}};
    const decltype(c.P)* axes[] = {&c.P, &c.k, &c.eps, &c.u_min, &c.u_max};
    for (int a = 0; a < 5; ++a) k.f[kAxes[a]] = {{}, 1, {M, 1}};
    for (int j = 0; j < M; ++j) {
      for (int i = 0; i + 1 < N; ++i) k.f[kSurface].v[j * (N - 1) + i] = c.surface(j, i);
      for (int i = 0; i < M; ++i) k.f[kB].v[j * M + i] = c.B(j, i);
      for (int a = 0; a < 5; ++a) k.f[kAxes[a]].v[j] = (*axes[a])(j);
    }
    return k;
  }
};

struct LinearPlant;

/// The (M, N)-independent interface of the binding.
class Base {
 public:
  virtual ~Base() = default;
  virtual int m() const noexcept = 0;
  virtual int n() const noexcept = 0;
  virtual flexctl::Result configure(const Config& c) = 0;
  virtual Config config() const = 0;
  virtual void step(py::handle x, py::handle xd, double* out) = 0;
  virtual py::array run(Bound& owner, py::handle x, py::handle xd) = 0;
  virtual py::tuple run_linear_plant(Bound& owner, const LinearPlant& plant, py::handle xd) = 0;
  virtual flexctl::Result set_input_matrix(py::handle b) = 0;
  virtual void reset() = 0;
  enum Vec { kU, kS, kPerturbation };
  virtual void get(Vec which, double* out) const = 0;
  virtual double input_bound() const noexcept = 0;
  virtual bool fault() const noexcept = 0;
  virtual std::uint32_t fault_count() const noexcept = 0;
};

/// (M, cols) C-order numpy -> Eigen (column-major); (cols,) accepted when M = 1.
template <int M, int Cols, class Dst>
void load(py::handle obj, const char* name, Dst& dst) {
  const RealArray a = real_array(obj, name);
  if (!(a.is(M, Cols) || (M == 1 && a.is(Cols))))
    raise_value(name, "expected shape (" + std::to_string(M) + ", " + std::to_string(Cols) + ")" +
                          (M == 1 ? " or (" + std::to_string(Cols) + ",)" : "") + ", got " + shape_str(a.ndim, a.shape));
  dst = Eigen::Map<const Eigen::Matrix<double, M, Cols, (Cols == 1 && M > 1) ? Eigen::ColMajor : Eigen::RowMajor>>(a.data);
}

/// XD of a batch: (T, M, N+1), or (T, N+1) when M = 1 and `ndim` is 2; T < 0: any length.
template <int M, int N>
py::ssize_t check_desired(const RealArray& b, int ndim, py::ssize_t T) {
  if (!(b.ndim == ndim && (T < 0 || b.shape[0] == T) && b.shape[ndim - 1] == N + 1 && (ndim == 2 || b.shape[1] == M)))
    raise_value("XD", "expected shape (" + (T < 0 ? std::string("T") : std::to_string(T)) + ", " + std::to_string(M) +
                          ", " + std::to_string(N + 1) + ")" + (M == 1 && T < 0 ? " or (T, " + std::to_string(N + 1) + ")" : "") +
                          ", got " + shape_str(b.ndim, b.shape));
  return b.shape[0];
}

/// The discrete LTI plant of run_linear_plant(): x' = A x + B u, y = C x (row-major views, checked
/// against M, N of the controller); x0 copied (zeros by default).
struct LinearPlant {
  RealArray a, b, c;
  std::vector<double> x0;
  double bound = std::numeric_limits<double>::infinity();
  py::ssize_t nx = 0;

  static LinearPlant make(int M, int N, py::handle A, py::handle B, py::handle C, py::handle x0, py::handle bound) {
    LinearPlant p;
    p.a = real_array(A, "A");
    if (!(p.a.ndim == 2 && p.a.shape[0] == p.a.shape[1] && p.a.shape[0] >= 1))
      raise_value("A", "expected a square (nx, nx) array with nx >= 1, got shape " + shape_str(p.a.ndim, p.a.shape));
    p.nx = p.a.shape[0];
    const std::string nx = std::to_string(p.nx), m = std::to_string(M);
    p.b = real_array(B, "B");
    if (!(p.b.is(p.nx, M) || (M == 1 && p.b.is(p.nx))))
      raise_value("B", "expected shape (" + nx + ", " + m + ")" + (M == 1 ? " or (" + nx + ",)" : "") + " (nx from A), got " +
                           shape_str(p.b.ndim, p.b.shape));
    p.c = real_array(C, "C");
    if (!p.c.is(M * N, p.nx))
      raise_value("C", "expected shape (" + std::to_string(M * N) + ", " + nx + ") (M*N rows in (M, N) order, nx from A), got " +
                           shape_str(p.c.ndim, p.c.shape));
    p.x0.assign(static_cast<std::size_t>(p.nx), 0.0);
    if (!x0.is_none()) {
      const RealArray v = real_array(x0, "x0");
      if (!v.is(p.nx)) raise_value("x0", "expected shape (" + nx + ",) (nx from A), got " + shape_str(v.ndim, v.shape));
      std::copy(v.data, v.data + p.nx, p.x0.begin());
    }
    p.bound = real(bound, "state_bound");
    if (!(p.bound >= 0.0)) raise_value("state_bound", "expected >= 0 (inf: no bound), got " + py::repr(bound).cast<std::string>());
    return p;
  }
};

template <int M, int N>
class Impl final : public Base {
  using Core = flexctl::Smcpe<double, M, N>;

 public:
  static flexctl::Result validate(const Config& c) { return Core::validate(c.to_core<typename Core::Config, M, N>()); }
  int m() const noexcept override { return M; }
  int n() const noexcept override { return N; }
  flexctl::Result configure(const Config& c) override { return core_.configure(c.to_core<typename Core::Config, M, N>()); }
  Config config() const override { return Config::from_core<typename Core::Config, M, N>(core_.config()); }
  void step(py::handle x, py::handle xd, double* out) override {
    typename Core::Measured xm;
    typename Core::Desired xdm;
    load<M, N>(x, "x", xm);
    load<M, N + 1>(xd, "xd", xdm);
    put(core_.step(xm, xdm), out);
  }
  py::array run(Bound& owner, py::handle x, py::handle xd) override {
    const RealArray a = real_array(x, "X"), b = real_array(xd, "XD");
    const bool flat = M == 1 && a.ndim == 2;  // (T, N) when M = 1
    const py::ssize_t T = a.ndim > 0 ? a.shape[0] : 0;
    if (!((a.ndim == 3 && a.shape[1] == M && a.shape[2] == N) || (flat && a.shape[1] == N)))
      raise_value("X", "expected shape (T, " + std::to_string(M) + ", " + std::to_string(N) + "), got " +
                           shape_str(a.ndim, a.shape));
    check_desired<M, N>(b, a.ndim, T);
    py::array out = new_f64(T, M);
    double* po = data_of(out);
    batch(owner, T * M * N, [&] {
      for (py::ssize_t t = 0; t < T; ++t) step_row(a.data + t * M * N, b.data + t * M * (N + 1), po + t * M);
    });
    return out;
  }
  py::tuple run_linear_plant(Bound& owner, const LinearPlant& p, py::handle xd) override {
    const RealArray b = real_array(xd, "XD");
    const py::ssize_t T = check_desired<M, N>(b, M == 1 && b.ndim == 2 ? 2 : 3, -1);
    const py::ssize_t nx = p.nx;
    py::array states = new_f64(T + 1, nx), inputs = new_f64(T, M);
    double* xs = data_of(states);
    double* us = data_of(inputs);
    std::copy(p.x0.begin(), p.x0.end(), xs);
    batch(owner, T * nx * (nx + M + M * N), [&] {
      double y[M * N];
      const double *A = p.a.data, *B = p.b.data, *C = p.c.data;
      py::ssize_t k = 0;
      for (; k < T; ++k) {
        const double* x = xs + k * nx;
        double* u = us + k * M;
        double* xn = xs + (k + 1) * nx;
        for (int r = 0; r < M * N; ++r) y[r] = dot(C + r * nx, x, nx);  // y = C x_k, row j*N+i = x_j^(i)
        step_row(y, b.data + k * M * (N + 1), u);                         // u_k
        bool ok = true;
        for (py::ssize_t r = 0; r < nx; ++r) {                            // x_{k+1} = A x_k + B u_k
          xn[r] = dot(A + r * nx, x, nx) + dot(B + r * M, u, M);
          ok &= std::isfinite(xn[r]) && std::abs(xn[r]) <= p.bound;
        }
        if (!ok) break;
      }
      if (k < T) {  // diverged at x_{k+1}: the rest is NaN
        const double nan = std::numeric_limits<double>::quiet_NaN();
        std::fill(xs + (k + 1) * nx, xs + (T + 1) * nx, nan);
        std::fill(us + (k + 1) * M, us + T * M, nan);
      }
    });
    return py::make_tuple(std::move(states), std::move(inputs));
  }
  flexctl::Result set_input_matrix(py::handle b) override {
    typename Core::Matrix bm;
    const RealArray a = real_array(b, "B");
    if (M == 1 && a.size == 1 && a.ndim <= 2)
      bm(0, 0) = a.data[0];
    else
      load<M, M>(b, "B", bm);
    return core_.set_input_matrix(bm);
  }
  void reset() override { core_.reset(); }
  void get(Vec which, double* out) const override {
    put(which == kU ? core_.u() : which == kS ? core_.s() : typename Core::Vector(core_.perturbation()), out);
  }
  double input_bound() const noexcept override { return core_.input_bound(); }
  bool fault() const noexcept override { return core_.fault(); }
  std::uint32_t fault_count() const noexcept override { return core_.fault_count(); }

 private:
  static void put(const typename Core::Vector& v, double* out) noexcept {
    for (int j = 0; j < M; ++j) out[j] = v(j);
  }
  /// One step on row-major x (M, N) and xd (M, N+1), u into out (M,): the body of every batch.
  void step_row(const double* x, const double* xd, double* out) noexcept {
    using RowX = Eigen::Matrix<double, M, N, (N == 1 && M > 1) ? Eigen::ColMajor : Eigen::RowMajor>;
    using RowXD = Eigen::Matrix<double, M, N + 1, Eigen::RowMajor>;
    const typename Core::Measured xm = Eigen::Map<const RowX>(x);
    const typename Core::Desired xdm = Eigen::Map<const RowXD>(xd);
    put(core_.step(xm, xdm), out);
  }
  /// a_0 b_0 + a_1 b_1 + ... in index order, n >= 1: the plant's products, rounded as
  /// flexctl.sim.run_closed_loop's Python loop rounds them (bitwise the same run).
  static double dot(const double* a, const double* b, py::ssize_t n) noexcept {
    double s = a[0] * b[0];
    for (py::ssize_t j = 1; j < n; ++j) s += a[j] * b[j];
    return s;
  }
  Core core_;
};

class Smcpe : public Bound {
 public:
  static constexpr const char* kName = "Smcpe";

  static std::unique_ptr<Smcpe> make(py::handle dt, py::handle surface, py::handle P, py::handle k, py::handle eps,
                                     py::handle B, py::handle u_min, py::handle u_max) {
    auto s = std::make_unique<Smcpe>();
    s->adopt(Config::make(dt, surface, P, k, eps, B, u_min, u_max));
    return s;
  }
  static PyResult validate(py::handle c) {
    const Config& k = arg_of<Config>(c, "config");
    return result_of<Any>(dispatch_size<kMaxM, kMaxN>(k.m(), k.n(), [&](auto M, auto N) {
      return Impl<decltype(M)::value, decltype(N)::value>::validate(k);
    }));
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) {
    if (impl_ && impl_->m() == k.m() && impl_->n() == k.n()) {
      raise_if_rejected<Any>(impl_->configure(k));
      return;
    }
    std::unique_ptr<Base> fresh = dispatch_size<kMaxM, kMaxN>(k.m(), k.n(), [](auto M, auto N) -> std::unique_ptr<Base> {
      return std::make_unique<Impl<decltype(M)::value, decltype(N)::value>>();
    });
    raise_if_rejected<Any>(fresh->configure(k));
    impl_ = std::move(fresh);  // a new (M, N): adopted only once accepted
  }
  // impl_ is set for every initialised object: make() raises unless a Config was adopted.
  const Base& core() const { return *impl_; }
  Config config() const { return impl_->config(); }
  bool configured() const { return impl_ != nullptr; }
  py::array step(py::handle x, py::handle xd) {
    py::array u = new_f64(impl_->m());
    impl_->step(x, xd, data_of(u));
    return u;
  }
  py::handle step_into(py::handle out, py::handle x, py::handle xd) {
    impl_->step(x, xd, out_array(out, "out", impl_->m()));
    return out.inc_ref();
  }
  py::array run(py::handle x, py::handle xd) { return impl_->run(*this, x, xd); }
  py::tuple run_linear_plant(py::handle A, py::handle B, py::handle C, py::handle XD, py::handle x0, py::handle bound) {
    const LinearPlant p = LinearPlant::make(impl_->m(), impl_->n(), A, B, C, x0, bound);
    return impl_->run_linear_plant(*this, p, XD);
  }
  void set_input_matrix(py::handle b) { raise_if_rejected<Any>(impl_->set_input_matrix(b)); }
  void reset() { impl_->reset(); }
  template <Base::Vec V>
  py::array vec() const {
    py::array v = new_f64(impl_->m());
    impl_->get(V, data_of(v));
    return v;
  }

 private:
  std::unique_ptr<Base> impl_;
};

}  // namespace

void bind_smcpe(py::module_& m) {
  using C = Config;
  using S = Smcpe;
  auto cls = bind_class<S>(m, "Smcpe", doc::smcpe);
  auto cfg = bind_class<C>(cls, "Config", doc::smcpe_config);
  def_config_repr<Any>(cfg);
  cfg.def(FLEXCTL_INIT(&C::defaults))
      .def(FLEXCTL_INIT(&C::make), py::arg("dt"), py::arg("surface"), py::arg("P"), py::arg("k"), py::arg("eps"),
           py::arg("B"), py::arg("u_min"), py::arg("u_max"));
  def_real(cfg, "dt", &C::dt, "Sample period, s.");
  for (int i = 0; i < kArrays; ++i)
    cfg.def_property(
        kNames[i], [i](py::handle h) { return self<C>(h).f[i].get(); },
        [i](py::handle h, py::handle v) { self<C>(h).set(i, v); }, kRules[i]);

  cls.def(FLEXCTL_INIT(&S::make), py::arg("dt"), py::arg("surface"), py::arg("P"), py::arg("k"), py::arg("eps"),
          py::arg("B"), py::arg("u_min"), py::arg("u_max"))
      .def_static("validate", &S::validate, py::arg("config"),
                  "Check a Config (ValueError only for shapes); returns a Result.")
      .def("configure", guard(&S::configure), py::arg("config"),
           "Adopt a Config (then reset()); ValueError naming the field, the old one kept, when rejected.")
      .def_property_readonly("config", guard(&S::config), "A copy of the Config in force.")
      .def_property_readonly("configured", guard(&S::configured), "True once a Config was accepted.")
      .def("step", guard(&S::step), py::arg("x"), py::arg("xd"),
           "One step: x (M, N) measured derivatives 0..N-1, xd (M, N+1) desired 0..N; returns u, a new (M,) array.")
      .def("step_into", guard(&S::step_into), py::arg("out"), py::arg("x"), py::arg("xd"),
           "step() writing u into `out`, a float64 (M,) array; returns out.")
      .def("run", guard(&S::run), py::arg("X"), py::arg("XD"),
           "Whole arrays, time first: X (T, M, N), XD (T, M, N+1) -> U (T, M).")
      .def("run_linear_plant", guard(&S::run_linear_plant), py::arg("A"), py::arg("B"), py::arg("C"), py::arg("XD"),
           py::arg("x0") = py::none(),
           py::arg("state_bound") = std::numeric_limits<double>::infinity(), doc::smcpe_run_linear_plant)
      .def("reset", guard(&S::reset), "Forget the past (u = clamp(0), estimate 0).")
      .def("set_input_matrix", guard(&S::set_input_matrix), py::arg("B"),
           "Replace the nominal input matrix (state-dependent B(X)); keeps the state.")
      .def_property_readonly("u", guard(&S::vec<Base::kU>), "Last applied input (M,).")
      .def_property_readonly("s", guard(&S::vec<Base::kS>), "Last sliding variable (M,).")
      .def_property_readonly("perturbation", guard(&S::vec<Base::kPerturbation>),
                             "Perturbation estimate Psi_hat = xhat^(N) - B u(t - dt) (eq. 9/15 without f), (M,).")
      .def_property_readonly("input_bound", core_getter<S>(&Base::input_bound), "Largest |x^(N-1)| a step accepts.")
      .def_property_readonly("fault", core_getter<S>(&Base::fault), "True when the last step faulted (u held).")
      .def_property_readonly("fault_count", core_getter<S>(&Base::fault_count), "Faulted steps since reset().")
      .def_property_readonly("M", core_getter<S>(&Base::m), "Number of coordinates.")
      .def_property_readonly("N", core_getter<S>(&Base::n), "Order of each coordinate.");
}

}  // namespace flexctl_py

// Binding of flexctl::Smcpe<double, M, N> for M = 1..3, N = 1..4, chosen at configure() from the
// shapes of B and surface.
#include <limits>
#include <string>

#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
#include "flexctl/smcpe.hpp"
#include "linear_plant.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxM = 3, kMaxN = 4;
template <int I>
using SmcpeAt = flexctl::Smcpe<double, I / kMaxN + 1, I % kMaxN + 1>;
using Any = SmcpeAt<0>;  // kFields is the same for every (M, N)
template <class C>
constexpr int kM = C::Vector::RowsAtCompileTime;
template <class C>
constexpr int kN = C::Measured::ColsAtCompileTime;

// The array fields in kFields order (dt, a float, is kept apart), with their shape rules.
enum { kSurface, kP, kK, kEps, kB, kUMin, kUMax, kArrays };
constexpr const char* kNames[kArrays] = {"surface", "P", "k", "eps", "B", "u_min", "u_max"};
constexpr const char* kRules[kArrays] = {
    "shape (N-1,) or (M, N-1) with M <= 3, N <= 4", "a scalar or shape (M,)", "a scalar or shape (M,)",
    "a scalar or shape (M,)", "a scalar or a square (M, M) array with 1 <= M <= 3", "a scalar or shape (M,)",
    "a scalar or shape (M,)"};
bool shape_ok(int f, int nd, py::ssize_t r, py::ssize_t c) {
  if (f == kSurface) return (nd == 1 && r < kMaxN) || (nd == 2 && r >= 1 && r <= kMaxM && c < kMaxN);
  if (f == kB) return nd == 0 || (nd == 1 && r == 1) || (nd == 2 && r == c && r >= 1 && r <= kMaxM);
  return nd == 0 || (nd == 1 && r >= 1 && r <= kMaxM);
}

struct Config {
  static constexpr const char* kName = "Smcpe.Config";
  using Value = Shaped<kMaxM * kMaxM>;
  double dt = 0.0;
  Value f[kArrays] = {{{}, 1, {0, 1}}, {}, {}, {{1.0}}, {{1.0}}, {{-1.0}}, {{1.0}}};  // the C++ defaults, M = N = 1

  void set(int i, py::handle v) {
    f[i].set(v, kNames[i], kRules[i], [i](int nd, py::ssize_t r, py::ssize_t c) { return shape_ok(i, nd, r, c); });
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
  int which() const { return (m() - 1) * kMaxN + n() - 1; }

  /// The cross-field shape checks (M from B, N from surface), then the typed core Config.
  template <class Tag>
  auto to_core(Tag) const {
    using C = typename Tag::type;
    constexpr int M = kM<C>, N = kN<C>;
    const Value& s = f[kSurface];
    if (s.nd == 2 && s.shape[0] != M)
      raise_value("surface", "expected shape (N-1,) or (M, N-1) with M = " + std::to_string(M) + " (from B), got " +
                                 shape_str(s.nd, s.shape));
    for (int i : {kP, kK, kEps, kUMin, kUMax})
      if (f[i].nd == 1 && f[i].shape[0] != M)
        raise_value(kNames[i], "expected a scalar or shape (" + std::to_string(M) + ",) (M from B), got " +
                                   shape_str(f[i].nd, f[i].shape));
    typename C::Config c;
    c.dt = dt;
    for (int j = 0; j < M; ++j) {
      for (int i = 0; i + 1 < N; ++i) c.surface(j, i) = s.v[(s.nd == 2 ? j * (N - 1) : 0) + i];
      for (int i = 0; i < M; ++i) c.B(j, i) = f[kB].v[j * M + i];
      c.P(j) = f[kP].at(j), c.k(j) = f[kK].at(j), c.eps(j) = f[kEps].at(j);
      c.u_min(j) = f[kUMin].at(j), c.u_max(j) = f[kUMax].at(j);
    }
    return c;
  }
  template <class CC>
  static Config from_core(const CC& c) {
    Config k;
    k.dt = c.dt;
    k.f[kSurface] = Value::of(c.surface, 2), k.f[kB] = Value::of(c.B, 2);
    k.f[kP] = Value::of(c.P, 1), k.f[kK] = Value::of(c.k, 1), k.f[kEps] = Value::of(c.eps, 1);
    k.f[kUMin] = Value::of(c.u_min, 1), k.f[kUMax] = Value::of(c.u_max, 1);
    return k;
  }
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

/// One step on row-major x (M, N) and xd (M, N+1), u into out (M,): the body of every batch.
template <class C>
void step_row(C& c, const double* x, const double* xd, double* out) noexcept {
  constexpr int M = kM<C>, N = kN<C>;
  using RowX = Eigen::Matrix<double, M, N, (N == 1 && M > 1) ? Eigen::ColMajor : Eigen::RowMajor>;
  using RowXD = Eigen::Matrix<double, M, N + 1, Eigen::RowMajor>;
  const typename C::Vector& u = c.step(Eigen::Map<const RowX>(x), Eigen::Map<const RowXD>(xd));
  for (int j = 0; j < M; ++j) out[j] = u(j);
}

class Smcpe : public SizedOver<kMaxM * kMaxN, SmcpeAt> {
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
    return Sized::validate<Any>(k.which(), [&](auto tag) { return k.to_core(tag); });
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) { Sized::adopt<Any>(k.which(), [&](auto tag) { return k.to_core(tag); }); }
  Config config() const { return visit([](auto& c) { return Config::from_core(c.config()); }); }
  int m() const { return which() / kMaxN + 1; }
  int n() const { return which() % kMaxN + 1; }

  py::array step(py::handle x, py::handle xd) {
    py::array u = new_f64(m());
    step_to(x, xd, data_of(u));
    return u;
  }
  py::handle step_into(py::handle out, py::handle x, py::handle xd) {
    step_to(x, xd, out_array(out, "out", m()));
    return out.inc_ref();
  }
  py::array run(py::handle x, py::handle xd) {
    return visit([&](auto& c) {
      constexpr int M = kM<std::decay_t<decltype(c)>>, N = kN<std::decay_t<decltype(c)>>;
      const RealArray a = real_array(x, "X"), b = real_array(xd, "XD");
      const py::ssize_t T = a.ndim > 0 ? a.shape[0] : 0;
      if (!((a.ndim == 3 && a.shape[1] == M && a.shape[2] == N) || (M == 1 && a.ndim == 2 && a.shape[1] == N)))
        raise_value("X", "expected shape (T, " + std::to_string(M) + ", " + std::to_string(N) + "), got " +
                             shape_str(a.ndim, a.shape));
      check_desired<M, N>(b, a.ndim, T);
      py::array out = new_f64(T, M);
      double* po = data_of(out);
      batch(*this, T * M * N, [&] {
        for (py::ssize_t t = 0; t < T; ++t) step_row(c, a.data + t * M * N, b.data + t * M * (N + 1), po + t * M);
      });
      return out;
    });
  }
  py::tuple run_linear_plant(py::handle A, py::handle B, py::handle C, py::handle XD, py::handle x0, py::handle bound) {
    const LinearPlant p = LinearPlant::make(m(), m() * n(), "M*N rows in (M, N) order", A, B, C, x0, bound);
    return visit([&](auto& c) {
      constexpr int M = kM<std::decay_t<decltype(c)>>, N = kN<std::decay_t<decltype(c)>>;
      const RealArray b = real_array(XD, "XD");
      const py::ssize_t T = check_desired<M, N>(b, M == 1 && b.ndim == 2 ? 2 : 3, -1);
      // y = C x_k has row j*N+i = x_j^(i): the row-major (M, N) of step_row
      return p.run<M, M * N>(*this, T, [&](const double* y, py::ssize_t k, double* u) {
        step_row(c, y, b.data + k * M * (N + 1), u);
      });
    });
  }
  void set_input_matrix(py::handle b) {
    raise_if_rejected<Any>(visit([&](auto& c) {
      constexpr int M = kM<std::decay_t<decltype(c)>>;
      typename std::decay_t<decltype(c)>::Matrix bm;
      const RealArray a = real_array(b, "B");
      if (M == 1 && a.size == 1 && a.ndim <= 2)
        bm(0, 0) = a.data[0];
      else
        load<M, M>(b, "B", bm);
      return c.set_input_matrix(bm);
    }));
  }
  void reset() { visit([](auto& c) { c.reset(); }); }

 private:
  void step_to(py::handle x, py::handle xd, double* out) {
    visit([&](auto& c) {
      using C = std::decay_t<decltype(c)>;
      typename C::Measured xm;
      typename C::Desired xdm;
      load<kM<C>, kN<C>>(x, "x", xm);
      load<kM<C>, kN<C> + 1>(xd, "xd", xdm);
      const typename C::Vector& u = c.step(xm, xdm);
      for (int j = 0; j < kM<C>; ++j) out[j] = u(j);
    });
  }
};

}  // namespace

void bind_smcpe(py::module_& m) {
  using C = Config;
  using S = Smcpe;
  const Signature<8, 8> sig{{"dt", "surface", "P", "k", "eps", "B", "u_min", "u_max"}, {}};
  auto cls = bind_class<S>(m, "Smcpe", doc::smcpe);
  auto cfg = bind_class<C>(cls, "Config", doc::smcpe_config);
  def_config_repr<Any>(cfg);
  cfg.def(FLEXCTL_INIT(&C::defaults));
  sig.def_init(cfg, &C::make);
  def_real(cfg, "dt", &C::dt, "Sample period, s.");
  for (int i = 0; i < kArrays; ++i)
    cfg.def_property(
        kNames[i], [i](py::handle h) { return self<C>(h).f[i].get(); },
        [i](py::handle h, py::handle v) { self<C>(h).set(i, v); }, kRules[i]);

  sig.def_init(cls, &S::make);
  def_contract(cls)
      .def("step", guard(&S::step), py::arg("x"), py::arg("xd"),
           "One step: x (M, N) measured derivatives 0..N-1, xd (M, N+1) desired 0..N; returns u, a new (M,) array.")
      .def("step_into", guard(&S::step_into), py::arg("out"), py::arg("x"), py::arg("xd"),
           "step() writing u into `out`, a float64 (M,) array; returns out.")
      .def("run", guard(&S::run), py::arg("X"), py::arg("XD"),
           "Whole arrays, time first: X (T, M, N), XD (T, M, N+1) -> U (T, M).")
      .def("run_linear_plant", guard(&S::run_linear_plant), py::arg("A"), py::arg("B"), py::arg("C"), py::arg("XD"),
           py::arg("x0") = py::none(), py::arg("state_bound") = std::numeric_limits<double>::infinity(),
           doc::smcpe_run_linear_plant)
      .def("reset", guard(&S::reset), "Forget the past (u = clamp(0), estimate 0).")
      .def("set_input_matrix", guard(&S::set_input_matrix), py::arg("B"),
           "Replace the nominal input matrix (state-dependent B(X)); keeps the state.")
      .def_property_readonly("u", FLEXCTL_CORE(S, c.u()), "Last applied input (M,).")
      .def_property_readonly("s", FLEXCTL_CORE(S, c.s()), "Last sliding variable (M,).")
      .def_property_readonly("perturbation", FLEXCTL_CORE(S, c.perturbation()),
                             "Perturbation estimate Psi_hat = xhat^(N) - B u(t - dt) (eq. 9/15 without f), (M,).")
      .def_property_readonly("input_bound", FLEXCTL_CORE(S, c.input_bound()), "Largest |x^(N-1)| a step accepts.")
      .def_property_readonly("M", guard(&S::m), "Number of coordinates.")
      .def_property_readonly("N", guard(&S::n), "Order of each coordinate.");
  sig.install_fast<&S::make>(cls);
}

}  // namespace flexctl_py

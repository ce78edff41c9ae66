// Binding of flexctl::RepetitiveLearningSmc<double, Axes, 512, 8192> for Axes = 1..3, chosen at
// configure() from the longest per-axis parameter.
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
#include "flexctl/repetitive_learning_smc.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxAxes = 3;
constexpr int kMaxShapes = 512;
constexpr int kMaxGrid = 8192;
template <int I>
using CoreAt = flexctl::RepetitiveLearningSmc<double, I + 1, kMaxShapes, kMaxGrid>;
using Any = CoreAt<0>;  // kFields is the same for every Axes

// The per-axis fields, in kFields order (Lambda .. integral_limit).
enum { kLambda, kGamma, kQ, kK, kKL, kDelta, kUMin, kUMax, kIntegralLimit, kPerAxis };
constexpr int kFirstAxisField = Any::kLambda;
const char* axis_name(int i) { return Any::kFields[static_cast<std::size_t>(kFirstAxisField + i)].name; }
constexpr const char* kAxisRule = "a scalar or shape (Axes,) with 1 <= Axes <= 3";

/// n_shapes / alpha: any Python or numpy integer; a negative Python int reaches the core (OutOfRange
/// there, as in the reference), a huge one saturates (TooLong / OutOfRange); float and bool: TypeError.
std::int64_t count_of(py::handle obj, const char* name) {
  PyObject* o = obj.ptr();
  if (PyLong_Check(o) && !PyBool_Check(o)) {
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(o, &overflow);
    if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
    if (overflow) return overflow > 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
    return v;
  }
  return index(obj, name);
}

struct Config {
  static constexpr const char* kName = "RepetitiveLearningSmc.Config";
  using Value = Shaped<kMaxAxes>;
  double dt = 0.0, period = 0.0, kernel_slope = 1.0;
  std::int64_t n_shapes = 2, alpha = 1;
  Value f[kPerAxis] = {{}, {}, {}, {}, {}, {{1.0}}, {{-1.0}}, {{1.0}}, {{std::numeric_limits<double>::infinity()}}};

  void set(int i, py::handle v) {
    f[i].set(v, axis_name(i), kAxisRule, [](int nd, py::ssize_t n, py::ssize_t) { return nd == 0 || (nd == 1 && n >= 1); });
  }
  static Config defaults() { return Config{}; }
  static Config make(py::handle dt, py::handle period, py::handle n_shapes, py::handle alpha, py::handle kernel_slope,
                     py::handle Lambda, py::handle Gamma, py::handle Q, py::handle K, py::handle K_L, py::handle delta,
                     py::handle u_min, py::handle u_max, py::handle integral_limit) {
    Config c;
    c.dt = real(dt, "dt");
    c.period = real(period, "period");
    c.n_shapes = count_of(n_shapes, "n_shapes");
    c.alpha = count_of(alpha, "alpha");
    c.kernel_slope = real(kernel_slope, "kernel_slope");
    const py::handle v[kPerAxis] = {Lambda, Gamma, Q, K, K_L, delta, u_min, u_max, integral_limit};
    for (int i = 0; i < kPerAxis; ++i) c.set(i, v[i]);
    return c;
  }
  /// Axes = the longest per-axis parameter.
  int axes() const {
    py::ssize_t m = 1;
    for (const Value& p : f) m = std::max(m, p.size());
    return static_cast<int>(m);
  }

  /// The cross-field length check (the first field of another length than Axes), then the core Config.
  template <class Tag>
  auto to_core(Tag) const {
    using CC = typename Tag::type::Config;
    constexpr int A = Tag::type::Vector::RowsAtCompileTime;
    for (int i = 0; i < kPerAxis; ++i)
      if (f[i].nd == 1 && f[i].size() != A && f[i].size() != 1)
        raise_value(axis_name(i), "expected a scalar or shape (" + std::to_string(A) +
                                      ",) (Axes from the longest per-axis parameter), got shape (" +
                                      std::to_string(f[i].size()) + ",)");
    CC c;
    c.dt = dt, c.period = period, c.n_shapes = n_shapes, c.alpha = alpha, c.kernel_slope = kernel_slope;
    for (int i = 0; i < kPerAxis; ++i)
      for (int a = 0; a < A; ++a) (c.*axis_field<CC>(i))(a) = f[i].at(a);
    return c;
  }
  template <class CC>
  static Config from_core(const CC& c) {
    Config k;
    k.dt = c.dt, k.period = c.period, k.n_shapes = c.n_shapes, k.alpha = c.alpha, k.kernel_slope = c.kernel_slope;
    for (int i = 0; i < kPerAxis; ++i) k.f[i] = Value::of(c.*axis_field<CC>(i), 1);
    return k;
  }
  /// The per-axis member i of a core Config, in kFields order.
  template <class CC>
  static auto axis_field(int i) {
    constexpr decltype(&CC::Lambda) m[kPerAxis] = {&CC::Lambda, &CC::Gamma, &CC::Q, &CC::K, &CC::K_L, &CC::delta,
                                                   &CC::u_min, &CC::u_max, &CC::integral_limit};
    return m[i];
  }
};

class Smc : public SizedOver<kMaxAxes, CoreAt> {
 public:
  static constexpr const char* kName = "RepetitiveLearningSmc";

  static std::unique_ptr<Smc> make(py::handle dt, py::handle period, py::handle n_shapes, py::handle alpha,
                                   py::handle kernel_slope, py::handle Lambda, py::handle Gamma, py::handle Q,
                                   py::handle K, py::handle K_L, py::handle delta, py::handle u_min, py::handle u_max,
                                   py::handle integral_limit) {
    auto s = std::make_unique<Smc>();
    s->adopt(Config::make(dt, period, n_shapes, alpha, kernel_slope, Lambda, Gamma, Q, K, K_L, delta, u_min, u_max,
                          integral_limit));
    return s;
  }
  static PyResult validate(py::handle c) {
    const Config& k = arg_of<Config>(c, "config");
    return Sized::validate<Any>(k.axes() - 1, [&](auto tag) { return k.to_core(tag); });
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) { Sized::adopt<Any>(k.axes() - 1, [&](auto tag) { return k.to_core(tag); }); }
  Config config() const { return visit([](auto& c) { return Config::from_core(c.config()); }); }
  int axes() const { return which() + 1; }

  py::array step(py::handle e, py::handle e_dot) {
    return visit([&](auto& c) {
      using V = typename std::decay_t<decltype(c)>::Vector;
      V ev, edv;
      vector_arg(e, "e", V::RowsAtCompileTime, ev.data());
      vector_arg(e_dot, "e_dot", V::RowsAtCompileTime, edv.data());
      return to_py(c.step(ev, edv));
    });
  }
  py::array run(py::handle E, py::handle EDOT) {
    return visit([&](auto& c) {
      using V = typename std::decay_t<decltype(c)>::Vector;
      constexpr int A = V::RowsAtCompileTime;
      const Records<2> r({E, EDOT}, {"E", "EDOT"}, {A, A});
      py::array out = new_f64(r.T, A);
      double* po = data_of(out);
      batch(*this, r.T * A, [&] {
        for (py::ssize_t t = 0; t < r.T; ++t) {
          const V& u = c.step(V::Map(r.row(0, t, A)), V::Map(r.row(1, t, A)));
          std::copy_n(u.data(), A, po + t * A);
        }
      });
      return out;
    });
  }
  void reset(py::handle keep) {
    if (!PyBool_Check(keep.ptr())) raise_type("keep_learning", "expected a bool", keep);
    visit([&](auto& c) { c.reset(keep.ptr() == Py_True); });
  }
  void seek(py::handle k) {
    const auto n = static_cast<std::uint64_t>(index(k, "k"));
    visit([&](auto& c) { c.seek(n); });
  }
  py::array coefficients() const {
    return visit([](auto& c) {
      const int A = axes_of(c), n = static_cast<int>(c.config().n_shapes);
      py::array out = new_f64(A, n);
      for (int j = 0; j < A; ++j)
        for (int i = 0; i < n; ++i) data_of(out)[j * n + i] = c.coefficient(j, i);
      return out;
    });
  }

 private:
  template <class C>
  static constexpr int axes_of(const C&) { return C::Vector::RowsAtCompileTime; }
};

}  // namespace

void bind_repetitive_learning_smc(py::module_& m) {
  using C = Config;
  using S = Smc;
  auto cls = bind_class<S>(m, "RepetitiveLearningSmc", doc::repetitive_learning_smc);
  auto cfg = bind_class<C>(cls, "Config", doc::repetitive_learning_smc_config);
  def_config_repr<Any>(cfg);
  const Signature<13, 14> sig{{"dt", "period", "n_shapes", "alpha", "kernel_slope", "Lambda", "Gamma", "Q", "K", "K_L",
                               "delta", "u_min", "u_max", "integral_limit"},
                              {py::float_(std::numeric_limits<double>::infinity())}};
  cfg.def(FLEXCTL_INIT(&C::defaults));
  sig.def_init(cfg, &C::make);
  def_real(cfg, "dt", &C::dt, "Sample period, s.");
  def_real(cfg, "period", &C::period, "Period T of the reference, s (a whole number of steps).");
  def_real(cfg, "kernel_slope", &C::kernel_slope, "Slope m of the triangular kernel, span 2/m (eq. 40-42).");
  cfg.def_property(
      "n_shapes", [](py::handle h) { return self<C>(h).n_shapes; },
      [](py::handle h, py::handle v) { self<C>(h).n_shapes = count_of(v, "n_shapes"); },
      "Number N of hat shape functions over one period (eq. 44), 2..512.");
  cfg.def_property(
      "alpha", [](py::handle h) { return self<C>(h).alpha; },
      [](py::handle h, py::handle v) { self<C>(h).alpha = count_of(v, "alpha"); },
      "Learning every alpha steps, grid spacing alpha dt (eq. 43, 45); P / alpha <= 8192.");
  for (int i = 0; i < kPerAxis; ++i)
    cfg.def_property(
        axis_name(i), [i](py::handle h) { return self<C>(h).f[i].get(); },
        [i](py::handle h, py::handle v) { self<C>(h).set(i, v); }, kAxisRule);
  cfg.def_property_readonly("axes", guard(&C::axes), "Axes = the longest per-axis parameter.");

  sig.def_init(cls, &S::make);
  def_contract(cls, "then reset(): learning forgotten")
      .def("step", guard(&S::step), py::arg("e"), py::arg("e_dot"),
           "One step with e = q - q_d and e_dot, (Axes,) each (scalars when Axes = 1); returns u, a new (Axes,) array.")
      .def("run", guard(&S::run), py::arg("E"), py::arg("EDOT"),
           "Whole arrays, time first: E, EDOT (T, Axes) -> U (T, Axes); the GIL is released.")
      .def("reset", guard(&S::reset), py::arg("keep_learning") = false,
           "k = 0, z = 0, s = 0, u = clamp(0), fault cleared; the coefficients are zeroed unless keep_learning.")
      .def("seek", guard(&S::seek), py::arg("k"),
           "Continue from step counter k (phase k mod P), keeping the state.")
      .def_property_readonly("u", FLEXCTL_CORE(S, c.u()), "Last applied input (Axes,).")
      .def_property_readonly("s", FLEXCTL_CORE(S, c.s()), "Last sliding variable s (eq. 46), (Axes,).")
      .def_property_readonly("feedforward", FLEXCTL_CORE(S, c.feedforward()),
                             "Last feedforward w_hat (eq. 43), (Axes,).")
      .def_property_readonly("input_bound", FLEXCTL_CORE(S, c.input_bound()),
                             "Largest |e| and |e_dot| a step accepts, per axis (Axes,).")
      .def_property_readonly("coefficients", guard(&S::coefficients), "A copy of C (eq. 44), (Axes, n_shapes).")
      .def_property_readonly("k", FLEXCTL_CORE(S, c.k()), "Steps since reset().")
      .def_property_readonly("phase", FLEXCTL_CORE(S, c.phase()), "Phase index k mod P of the next step.")
      .def_property_readonly("period_steps", FLEXCTL_CORE(S, c.period_steps()), "Steps per period P = T / dt.")
      .def_property_readonly("grid_points", FLEXCTL_CORE(S, c.grid_points()), "Learning-grid points L = P / alpha.")
      .def_property_readonly("support_points", FLEXCTL_CORE(S, c.support_points()),
                             "Grid points with K_j > 0 around a learning point (the trapezoid's support).")
      .def_property_readonly("axes", guard(&S::axes), "Number of axes.");
  sig.install_fast<&S::make>(cls);
}

}  // namespace flexctl_py

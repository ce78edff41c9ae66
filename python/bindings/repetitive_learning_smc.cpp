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
#include "fields.hpp"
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

bool per_axis_ok(int nd, py::ssize_t n, py::ssize_t) { return nd == 0 || (nd == 1 && n >= 1 && n <= kMaxAxes); }
constexpr Field per_axis(const char* name) {
  return Field::array(name, "a scalar or shape (Axes,) with 1 <= Axes <= 3", per_axis_ok).single_fills();
}

struct Spec {
  static constexpr const char* kName = "RepetitiveLearningSmc.Config";
  static constexpr const char* kSizeFrom = "Axes from the longest per-axis parameter";
  using Core = Any;
  using Default = Any::Config;
  static constexpr std::array<Field, 14> kFields{{
      Field::real("dt", "Sample period, s."),
      Field::real("period", "Period T of the reference, s (a whole number of steps)."),
      Field::count("n_shapes", "Number N of hat shape functions over one period (eq. 44), 2..512."),
      Field::count("alpha", "Learning every alpha steps, grid spacing alpha dt (eq. 43, 45); P / alpha <= 8192."),
      Field::real("kernel_slope", "Slope m of the triangular kernel, span 2/m (eq. 40-42)."),
      per_axis("Lambda"), per_axis("Gamma"), per_axis("Q"), per_axis("K"), per_axis("K_L"), per_axis("delta"),
      per_axis("u_min"), per_axis("u_max"), per_axis("integral_limit"),
  }};
  template <class C>
  static auto members(C& c) {
    return std::tie(c.dt, c.period, c.n_shapes, c.alpha, c.kernel_slope, c.Lambda, c.Gamma, c.Q, c.K, c.K_L, c.delta,
                    c.u_min, c.u_max, c.integral_limit);
  }
};
using Config = Mirror<Spec>;
/// The instantiation: Axes - 1, Axes = the longest per-axis parameter.
int axes_index(const Config& k) {
  py::ssize_t m = 1;
  for (int i = Config::index("Lambda"); i < Config::K; ++i) m = std::max(m, k.f[i].size());  // the per-axis ones
  return static_cast<int>(m) - 1;
}

class Smc : public Tuned<SizedOver<kMaxAxes, CoreAt>, Spec, Any, &axes_index> {
 public:
  static constexpr const char* kName = "RepetitiveLearningSmc";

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
      return r.run(*this, A, [&](py::ssize_t t) -> const V& { return c.step(V::Map(r.row(0, t, A)), V::Map(r.row(1, t, A))); });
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

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* repetitive_learning_smc = R"doc(
Sliding-mode repetitive learning control with a trapezoidal kernel transform, double precision.

Per axis, with ``e = q - q_d`` and the step counter ``k`` (phase ``i = k mod P``, ``P = period / dt``):

.. math::
   s = \dot e + \Lambda e + \Gamma z, \quad z = \mathrm{clip}(z + e\,dt, \pm L_z) \qquad \text{(eq. 46)}

   u = \mathrm{clip}\big(\hat w - Q s / (|s| + \delta) - K s,\ u_{min}, u_{max}\big) \qquad \text{(eq. 36)}

   \hat w(t) = h \sum_j K(t, \tau_j) \hat I(\tau_j), \quad \tau_j = j h, \ h = \alpha\,dt \qquad \text{(eq. 43)}

with the periodic triangular kernel ``K = max(0, 1 - m |tau - t|)`` of span ``2/m`` (eq. 40-42) and
``I_hat`` on ``n_shapes`` periodic hat functions (eq. 44). Every ``alpha`` steps the two coefficients
active at ``t`` learn, ``C_n -= K_L Phi_n(t) s alpha dt`` (eq. 45, ``K(t, t) = 1``), after ``u`` used the
old ones. With ``e = q - q_d`` the minus sign is the one that learns (flipped, the error grows).

Parameters
----------
dt : float
    Sample period, s.
period : float
    Period T of the reference, s; ``T / dt`` must be a whole number P of steps.
n_shapes : int
    Number N of hat shape functions (nodes at ``n T / N``), 2..512.
alpha : int
    Learning every ``alpha`` steps; must divide P, and ``P / alpha <= 8192`` grid points.
kernel_slope : float
    Slope m of the kernel (> 0), span ``2 / m <= period``.
Lambda, Gamma, Q, K, K_L : float or array_like, shape (Axes,)
    Gains (>= 0) of eq. 46, 36 and 45. Axes (1..3) is the longest per-axis parameter; scalars broadcast.
delta : float or array_like
    Smoothing of ``sgn(s)`` (> 0).
u_min, u_max : float or array_like
    Actuator limits, ``u_min < u_max``.
integral_limit : float or array_like, default max (sys.float_info.max: no bound)
    Anti-windup bound on ``|z|`` (finite, > 0).

Notes
-----
The trapezoid visits only the learning-grid points with ``K_j > 0`` (exact), and ``I_hat`` is cached on
the grid (two coefficients change per learning step). Every index is an integer, so the phase at which
the learning writes never drifts. An input with ``|e|`` or ``|e_dot|`` above ``input_bound`` (NaN and Inf
included) faults: ``u`` is held, ``fault`` set, nothing is learned, but ``k`` advances, so the learning
stays locked to the periodic reference. ``input_bound`` is the largest power of two ``X`` with
``2 S X <= max``, ``S = (1 + Lambda + Gamma)(1 + Q + K + K_L alpha) + period + 1``; ``|z|`` and ``|C|``
saturate at ``X``, so every accepted step is finite. Retune with ``configure(cfg)``.

References
----------
.. [1] "A Repetitive Learning Method Based on Sliding Mode for Robot Control" (a direct-drive R-theta-Z
   robot), ASME J. Dynamic Systems, Measurement, and Control 122(1), p. 40 (March 2000), sec. 2.2,
   eq. 36-46.
)doc";

inline constexpr const char* repetitive_learning_smc_config = R"doc(
RepetitiveLearningSmc configuration; same arguments as the constructor.

``Config()`` holds the C++ defaults (dt = period = 0: not valid). Fields read and write; the per-axis
fields are floats or 1-D arrays of 1..3 entries (their lengths are checked against each other by
validate()/configure(), values by the core only); ``n_shapes`` and ``alpha`` are integers.
)doc";

}  // namespace doc

void bind_repetitive_learning_smc(py::module_& m) {
  using C = Config;
  using S = Smc;
  auto cls = bind_class<S>(m, "RepetitiveLearningSmc", doc::repetitive_learning_smc);
  const auto sig = signature_of<Spec, 13>({py::float_(Spec::Default{}.integral_limit(0))});
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::repetitive_learning_smc_config), sig)
      .def_property_readonly("axes", [](py::handle h) { return axes_index(self<C>(h)) + 1; },
                             "Axes = the longest per-axis parameter.");
  sig.def_init(cls, &adopting<S>);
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
  def_cpp(cls, "{axes}, {config.n_shapes}, {grid_points}", {"axes"});
}

}  // namespace flexctl_py

// Binding of flexctl::MirrorDescentIsm<double, N> (runtime loss) for N = 1..3, chosen by `n` at construction.
#include <algorithm>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>

#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/mirror_descent_ism.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxN = 3;
using Any = flexctl::MirrorDescentIsm<double, 1>;  // kFields is the same for every N
using CC = flexctl::MirrorDescentIsmConfig<double>;
constexpr const char* kInputs[] = {"x1", "x2", "x1_ref", "x2_ref", "x2_ref_dot"};
constexpr const char* kBatch[] = {"X1", "X2", "X1R", "X2R", "X2RD"};

struct Spec {
  static constexpr const char* kName = "MirrorDescentIsm.Config";
  static constexpr const char* kSizeFrom = "";
  using Core = Any;
  using Default = CC;
  static constexpr std::array<Field, 13> kFields{{
      Field::real("dt", rule_of<Any>("dt")),
      Field::real("radius", rule_of<Any>("radius")),
      Field::real("theta", rule_of<Any>("theta")),
      Field::real("c0", rule_of<Any>("c0")),
      Field::real("c1", rule_of<Any>("c1")),
      Field::real("c2", rule_of<Any>("c2")),
      Field::real("rho", rule_of<Any>("rho")),
      Field::choice("loss", "'l1' or 'eps' (eq. 8).", {"l1", "eps"}).enum_in_cpp("flexctl::Loss"),
      Field::real("eps", rule_of<Any>("eps")),
      Field::real("boundary", rule_of<Any>("boundary")),
      Field::real("u_min", rule_of<Any>("u_min")),
      Field::real("u_max", rule_of<Any>("u_max")),
      Field::count("n", "the sizes _core instantiates", 1, kMaxN).binding_only(3.0),
  }};
  template <class C>
  static auto members(C& c) {
    return std::tie(c.dt, c.radius, c.theta, c.c0, c.c1, c.c2, c.rho, c.loss, c.eps, c.boundary, c.u_min, c.u_max);
  }
};
using Config = Mirror<Spec>;
constexpr int kNField = Config::index("n"), kLossField = Config::index("loss");
int n_index(const Config& k) { return static_cast<int>(k.f[kNField].n) - 1; }

template <int I>
using CoreAt = flexctl::MirrorDescentIsm<double, I + 1>;
template <class V>
constexpr int kN = V::RowsAtCompileTime;

class Ism : public Tuned<SizedOver<kMaxN, CoreAt>, Spec, Any, &n_index> {
 public:
  static constexpr const char* kName = "MirrorDescentIsm";
  int n() const { return which() + 1; }
  Config config() const {
    Config k = Tuned::config();
    k.f[kNField].n = n();
    return k;
  }
  std::string loss() const { return py::str(config().get(kLossField)); }
  py::array step(py::handle x1, py::handle x2, py::handle x1r, py::handle x2r, py::handle x2rd) {
    const py::handle in[5] = {x1, x2, x1r, x2r, x2rd};
    return visit([&](auto& c) {
      using V = typename std::decay_t<decltype(c)>::Vector;
      V v[5];
      for (int i = 0; i < 5; ++i) vector_arg(in[i], kInputs[i], kN<V>, v[i].data(), false);
      return to_py(c.step(v[0], v[1], v[2], v[3], v[4]));
    });
  }
  py::array run(py::handle x1, py::handle x2, py::handle x1r, py::handle x2r, py::handle x2rd) {
    return visit([&](auto& c) {
      using V = typename std::decay_t<decltype(c)>::Vector;
      constexpr int N = kN<V>;
      const Records<5> r({x1, x2, x1r, x2r, x2rd}, kBatch, {N, N, N, N, N}, false);
      return r.run(*this, N, [&](py::ssize_t t) -> const V& {
        return c.step(V::Map(r.row(0, t, N)), V::Map(r.row(1, t, N)), V::Map(r.row(2, t, N)), V::Map(r.row(3, t, N)),
                      V::Map(r.row(4, t, N)));
      });
    });
  }
  void reset() { visit([](auto& c) { c.reset(); }); }
};

}  // namespace

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* mirror_descent_ism = R"doc(
Mirror-descent (average subgradient) integral sliding mode control, double precision.

Nazin, Alazki & Poznyak (2023) [1]_, eq. 8-24, for ``x1' = x2``, ``x2' = f + u`` with
``||f|| <= c0 + c1 ||x1|| + c2 ||x2||`` (eq. 4). Per step (``t = k dt``, ``d1 = x1 - x1_ref``,
``d2 = x2 - x2_ref``, ``w = eta - zeta``):

.. math::

   s = (t + \theta) d_2 + d_1 - P(w), \qquad
   u = -\frac{2 d_2}{t + \theta} + \dot x_2^{ref} - \frac{H(w)\, a(d_1)}{t + \theta} - k_t \,\mathrm{Sign}(s)

(sec. 4.1, eq. 17), ``k_t = c0 + c1 ||x1|| + c2 ||x2|| + rho`` (sec. 4.2), then ``zeta += dt a(d1)`` (eq. 11).
``P`` projects onto the ball ``||d1|| <= radius`` and ``H`` is its Jacobian (eq. 20, 23).
``eta = theta d2 + d1`` is fixed by the first good step after ``reset()``; with ``||eta|| <= radius``
(eq. 19) ``s`` starts at exactly 0 and stays near it (``s' = (t + theta)(f - k_t Sign(s))``), so there
is no reaching phase; otherwise the controller still runs and ``initial_status`` is
``Status.OutOfRange`` (field ``radius``). Signs: they are not legible in the paper (eq. 11, 14, 17); this is the reading
with ``w = eta - zeta`` and ``zeta' = +a`` under which ``s(0) = 0`` and the loss descends.

Parameters
----------
dt : float
    Sample period, s.
radius : float
    Radius r of the admissible ball (> 0).
theta : float
    Regulariser (> 0). Small theta tightens Theorem 2's bound but makes the first ``|u|`` of order 1/theta.
c0, c1, c2, rho : float
    Bound on ``f`` (eq. 4) and the margin rho (>= 0).
loss : {"l1", "eps"}
    ``sum |d1_i|`` (subgradient ``sign(d1)``, ``sign(0) = 0``) or the eps-insensitive
    ``sum max(|d1_i| - eps, 0)`` of eq. 8 (subgradient 0 for ``|d1_i| <= eps``).
eps : float, default 0.0
    Dead zone of the eps loss (>= 0).
boundary : float, default 0.0
    0: exact ``Sign`` (``sign(0) = 0``); > 0: ``clip(s / boundary, -1, 1)``.
u_min, u_max : float, default -max, max (sys.float_info.max: no limit)
    Actuator limits, every axis: finite (NaN or inf: NotFinite naming the field), ``u_min < u_max``
    (else NotOrdered, naming u_min).
n : int, default 3
    Number of coordinates, 1..3.

Notes
-----
``step(x1, x2, x1_ref, x2_ref, x2_ref_dot)`` takes (n,) arrays; ``run`` takes (T, n) arrays.
A step with a NaN/Inf component, or one above ``input_bound`` in magnitude
(``min(P2(sqrt(MAX) / (4 n (1 + theta))), P2(MAX / (2 (4/theta + 1 + n (c1 + c2)))))``, P2 the largest power
of two below), or whose ``s`` or unclamped ``u`` would not be finite, holds the last output, sets
``fault`` and advances nothing (k, zeta, eta, s); the next good step resumes.

References
----------
.. [1] A. Nazin, H. Alazki, A. Poznyak (2023), "Robust tracking as constrained optimization by uncertain
   dynamic plant: mirror descent method and ASG-version of integral sliding mode control",
   Mathematics 11(19), 4112.
)doc";

inline constexpr const char* mirror_descent_ism_config = R"doc(
MirrorDescentIsm configuration; same arguments as the constructor.

``Config()`` holds the C++ defaults (dt = 0: not valid; radius = theta = 1; gains 0; u limits the
largest doubles). Fields read and write; ``loss`` is 'l1' or 'eps', ``n`` 1..3. Types and ``loss``/``n``
are checked on assignment, values by the core only (validate/configure).
)doc";

}  // namespace doc

void bind_mirror_descent_ism(py::module_& m) {
  using C = Config;
  using S = Ism;
  auto cls = bind_class<S>(m, "MirrorDescentIsm", doc::mirror_descent_ism);
  const auto sig = signature_of<Spec, 7>({py::str("l1"), py::float_(0.0), py::float_(0.0), py::float_(CC{}.u_min),
                                           py::float_(CC{}.u_max), py::int_(3)});
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::mirror_descent_ism_config), sig);
  sig.def_init(cls, &adopting<S>);
  def_contract(cls)
      .def("step", guard(&S::step), py::arg("x1"), py::arg("x2"), py::arg("x1_ref"), py::arg("x2_ref"),
           py::arg("x2_ref_dot"), "One step on (n,) arrays; returns u, a new (n,) array.")
      .def("run", guard(&S::run), py::arg("X1"), py::arg("X2"), py::arg("X1R"), py::arg("X2R"), py::arg("X2RD"),
           "Whole (T, n) arrays, time first -> U (T, n); bit for bit T step() calls.")
      .def("reset", guard(&S::reset), "Forget the past: k = 0, zeta = 0, u = clamp(0, u_min, u_max).")
      .def_property_readonly("u", FLEXCTL_CORE(S, c.u()), "Last applied input (n,).")
      .def_property_readonly("s", FLEXCTL_CORE(S, c.s()), "Last sliding variable s (sec. 4.1), (n,).")
      .def_property_readonly("zeta", FLEXCTL_CORE(S, c.zeta()), "Integral of the loss subgradient (eq. 11), (n,).")
      .def_property_readonly("eta", FLEXCTL_CORE(S, c.eta()), "theta d2(0) + d1(0) of the first good step, (n,).")
      .def_property_readonly("loss", guard(&S::loss), "'l1' or 'eps'.")
      .def_property_readonly("t", FLEXCTL_CORE(S, c.t()), "Time of the next step, k dt.")
      .def_property_readonly("k", FLEXCTL_CORE(S, c.k()), "Good steps since reset().")
      .def_property_readonly("initial_status", FLEXCTL_CORE(S, c.initial_result().status),
                             "Status.OutOfRange (field radius) when the first step had ||eta|| > radius (eq. 19).")
      .def_property_readonly("input_bound", FLEXCTL_CORE(S, c.input_bound()), "Largest |input| a step accepts.")
      .def_property_readonly("n", guard(&S::n), "Number of coordinates.");
  def_cpp(cls, "{config.n}");
}

}  // namespace flexctl_py

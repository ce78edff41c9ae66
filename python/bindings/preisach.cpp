// Binding of flexctl::Preisach<double, 128, 64> (its Config and class: preisach.hpp).
#include "preisach.hpp"


namespace flexctl_py {

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* preisach = R"doc(
Classical Preisach hysteresis operator from a tabulated Everett function, double precision.

.. math:: y = 2 P - E_T, \quad P = \sum_{k} [E(M_k, m_{k-1}) - E(M_k, m_k)] + \text{(last term)}

(Mayergoyz 1991 [1]_, the Everett representation over the memory of alternating dominant extrema; the
hysteresis H of the PZT actuator model of Xu & Meckl [2]_, Fig. 1). Classical +/-1 relays: outputs span
``[-span, span]``, ``span = E_T = E(u_max, u_min)``; a new model and ``reset()`` start in negative
saturation (the state after applying u_min); ``y(alpha) - y(alpha, beta) = 2 E(alpha, beta)`` on
first-order reversal curves.

Parameters
----------
everett : array_like, shape (G, G)
    ``everett[i, j] = E(u_i, u_j)``, the density's mass over ``u_j <= beta <= alpha <= u_i`` on the
    uniform grid ``u_i = u_min + i (u_max - u_min) / (G - 1)``, for ``i >= j``; entries above the
    diagonal are ignored, the diagonal must be 0, every cell mass >= 0 (to 64 eps E_T). 2 <= G <= 128.
u_min, u_max : float
    Input range; inputs are clamped into it (not a fault).
max_memory : int or None
    Stored extrema (2..64, default 64). When full, a reversal first merges away the innermost loop
    (``merges`` counts it).

Notes
-----
Between nodes E is bilinear on the square grid cells and linear on the diagonal half-cells; on the
nodes the model is exact. ``apply(u)`` (alias ``step``) costs one evaluation of E along a branch,
two at a reversal, plus the wiped-out extrema. A non-finite input holds the output and sets
``fault``. ``trial(u)`` gives apply's output without committing (what :class:`Cnia` searches with).

References
----------
.. [1] I. D. Mayergoyz (1991), "Mathematical Models of Hysteresis", Springer.
.. [2] Y. Xu, P. H. Meckl, robust time-optimal command shaping of piezoelectric actuators for STM
   scanning, with the continuous numerical inversion algorithm (CNIA), eq. 1-2, Table I.
)doc";

inline constexpr const char* preisach_config = R"doc(
Preisach configuration; same arguments as the Preisach constructor.

``everett`` reads back as a (G, G) float64 array (shape checked on assignment: square, G <= 128);
``max_memory`` None means the capacity, 64. Values are checked by validate()/configure() only.
)doc";

}  // namespace doc

void bind_preisach(py::module_& m) {
  using preisach::Spec;
  using C = preisach::Config;
  using P = preisach::Preisach;
  auto cls = bind_class<P>(m, "Preisach", doc::preisach);
  const auto sig = signature_of<Spec, 3>({py::none()});
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::preisach_config), sig);
  sig.def_init(cls, &adopting<P>);
  def_contract(cls, "then reset()", "True when the last input was not finite.")
      .def("apply", guard(&P::apply), py::arg("u"), "Apply input u (clamped to [u_min, u_max]); returns the output.")
      .def("step", guard(&P::apply), py::arg("u"), "Same as apply() (the controller contract's name).")
      .def("trial", guard(&P::trial), py::arg("u"), "The output apply(u) would give, without changing the state.")
      .def("run", guard(&P::run), py::arg("u"), "apply() over a 1-D array; returns the outputs.")
      .def("reset", guard(&P::reset), py::arg("u0") = py::none(),
           "Negative saturation, then apply(u0) when u0 is given (a non-finite u0 faults).")
      .def_property_readonly("output", FLEXCTL_CORE(P, c.output()), "Last output y (held while faulted).")
      .def_property_readonly("input", FLEXCTL_CORE(P, c.input()), "Current (clamped) input u.")
      .def_property_readonly("memory", guard(&P::memory), "Stored alternating extrema s_1.. (maxima first), a copy.")
      .def_property_readonly("merges", FLEXCTL_CORE(P, c.merges()), "Inner loops merged away by a full memory.")
      .def_property_readonly("span", FLEXCTL_CORE(P, c.span()), "E_T = E(u_max, u_min): outputs in [-span, span].")
      .def_property_readonly("u_min", FLEXCTL_CORE(P, c.u_min()), "Lower end of the input range.")
      .def_property_readonly("u_max", FLEXCTL_CORE(P, c.u_max()), "Upper end of the input range.")
      .def_property_readonly("_max_memory", FLEXCTL_CORE(P, std::max(2, c.config().max_memory)));  // MaxMemory >= 2
  def_cpp(cls, "{config.everett.shape[0]}, {_max_memory}");  // exported with MaxGrid = G

}

}  // namespace flexctl_py

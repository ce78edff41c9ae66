// Binding of flexctl::Preisach<double, 128, 64> (its Config and class: preisach.hpp).
#include "preisach.hpp"

#include "docstrings.hpp"

namespace flexctl_py {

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

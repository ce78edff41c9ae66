// flexctl._core: Python bindings of the header-only core.
#include "common.hpp"
#include "flexctl/flexctl.hpp"

namespace flexctl_py {
/// bind_<stem>(m) of every controller (python/bindings/<stem>.cpp), from the registry.
#define FLEXCTL_PY_DECLARE_BIND(stem, Class) void bind_##stem(py::module_& m);
FLEXCTL_CONTROLLERS(FLEXCTL_PY_DECLARE_BIND)
#undef FLEXCTL_PY_DECLARE_BIND
}  // namespace flexctl_py

PYBIND11_MODULE(_core, m) {
  m.doc() = R"doc(
flexctl C++ core (header-only C++17/Eigen), double precision, bound with pybind11.

Every controller has a ``Config`` (fields read/write), ``validate(config) -> Result`` (static),
``configure(config)`` (ValueError ``"<field>: <status> (<rule>)"``, the old configuration kept),
``config`` (a copy of the one in force) and ``configured``. Its constructor is Config + configure.
)doc";
  flexctl_py::init_common();
  flexctl_py::bind_status(m);
#define FLEXCTL_PY_BIND(stem, Class) flexctl_py::bind_##stem(m);
  FLEXCTL_CONTROLLERS(FLEXCTL_PY_BIND)
#undef FLEXCTL_PY_BIND
  flexctl_py::bind_bench_floor(m);
  // The registry of the Python layer: (stem, class) of every controller, in FLEXCTL_CONTROLLERS's order.
  pybind11::list rows;
#define FLEXCTL_PY_ROW(stem, Class) rows.append(pybind11::make_tuple(#stem, m.attr(#Class)));
  FLEXCTL_CONTROLLERS(FLEXCTL_PY_ROW)
#undef FLEXCTL_PY_ROW
  m.attr("CONTROLLERS") = pybind11::tuple(rows);
  flexctl_py::check_keyword_names(m);  // last: after every function exists
}

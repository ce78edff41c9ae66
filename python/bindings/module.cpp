// flexctl._core: Python bindings of the header-only core.
#include "common.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "flexctl C++ core (header-only, Eigen) bound with pybind11; double precision.";
  flexctl_py::bind_impulse_shaper(m);
  flexctl_py::bind_smcpe(m);
  flexctl_py::bind_time_optimal_trajectory(m);
}

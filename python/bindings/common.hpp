// Shared glue for the pybind11 bindings (never included by the core).
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/numpy.h>

#include <string>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl_py {

namespace py = pybind11;

/// Raise ValueError naming the parameter when a configure() status is not Ok.
inline void check(flexctl::Status s, const char* param_override = nullptr) {
  if (s == flexctl::Status::Ok) return;
  const char* p = param_override ? param_override : flexctl::parameter(s);
  throw py::value_error(std::string(p) + ": " + flexctl::to_string(s));
}

/// A finite float parameter, or ValueError naming it.
inline double finite(double v, const char* name) {
  if (!flexctl::is_finite(v)) throw py::value_error(std::string(name) + ": must be finite");
  return v;
}

using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

void bind_impulse_shaper(py::module_& m);
void bind_smcpe(py::module_& m);
void bind_time_optimal_trajectory(py::module_& m);

}  // namespace flexctl_py

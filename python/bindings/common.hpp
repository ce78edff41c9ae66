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

/// A C-contiguous float64 view of real numbers (ints and floats of any width); bool, complex,
/// object and string input raise TypeError naming the parameter instead of being coerced.
inline DArray real_array(py::handle obj, const char* name) {
  const std::string what = std::string(name) + ": expected real numbers";
  if (obj.is_none() || py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj) ||
      py::isinstance<py::bool_>(obj))
    throw py::type_error(what);
  py::array raw;
  try {
    raw = py::array::ensure(obj);
  } catch (py::error_already_set&) {
    throw py::type_error(what);
  }
  if (!raw) throw py::type_error(what);
  const char kind = raw.dtype().kind();
  if (kind != 'i' && kind != 'u' && kind != 'f')
    throw py::type_error(what + ", got dtype " + std::string(py::str(raw.dtype())));
  return DArray::ensure(raw);
}

/// A real scalar (0-d or a plain number), TypeError/ValueError naming the parameter otherwise.
inline double real_scalar(py::handle obj, const char* name) {
  DArray a = real_array(obj, name);
  if (a.ndim() != 0) throw py::type_error(std::string(name) + ": expected a real number");
  return a.data()[0];
}

void bind_impulse_shaper(py::module_& m);
void bind_smcpe(py::module_& m);
void bind_time_optimal_trajectory(py::module_& m);

}  // namespace flexctl_py

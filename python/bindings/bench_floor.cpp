// The floor of bench/run.py's `floor_ns`: two no-op functions that take the argument kinds of the
// controllers' step() (one real scalar; two float64 arrays) through the same converters
// (common.hpp's real / real_array) and pybind11 dispatch as the controllers, and do no arithmetic.
// A single-call figure divided by the floor of its argument kind is then the controller's cost in
// units of what the binding layer itself costs. Not public API (leading underscore).
#include "common.hpp"

namespace flexctl_py {

void bind_bench_floor(py::module_& m) {
  m.def(
      "_bench_floor_scalar", [](py::handle x) { return real(x, "x"); }, py::arg("x"),
      "Benchmark floor: read one real scalar, return it (no controller).");
  m.def(
      "_bench_floor_arrays",
      [](py::handle a, py::handle b) {
        const RealArray va = real_array(a, "a"), vb = real_array(b, "b");
        return (va.size ? va.data[0] : 0.0) + (vb.size ? vb.data[0] : 0.0);
      },
      py::arg("a"), py::arg("b"), "Benchmark floor: view two float64 arrays, return a[0] + b[0] (no controller).");
}

}  // namespace flexctl_py

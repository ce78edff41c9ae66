// The floor of bench/run.py's `floor_ns`: no-op functions that take the argument kinds of the
// controllers' step() (one real scalar; two, three or five float64 arrays: a floor of the same kind and
// count as the call it is compared with) through the same converters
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
        RealArray v[2];
        real_arrays({a, b}, {"a", "b"}, v);
        return (v[0].size ? v[0].data[0] : 0.0) + (v[1].size ? v[1].data[0] : 0.0);
      },
      py::arg("a"), py::arg("b"), "Benchmark floor: view two float64 arrays, return a[0] + b[0] (no controller).");
  m.def(
      "_bench_floor_arrays3",
      [](py::handle a, py::handle b, py::handle c) {
        RealArray v[3];
        real_arrays({a, b, c}, {"a", "b", "c"}, v);
        return (v[0].size ? v[0].data[0] : 0.0) + (v[1].size ? v[1].data[0] : 0.0) + (v[2].size ? v[2].data[0] : 0.0);
      },
      py::arg("a"), py::arg("b"), py::arg("c"), "Benchmark floor: view three float64 arrays (no controller).");
  m.def(
      "_bench_floor_arrays5",
      [](py::handle a, py::handle b, py::handle c, py::handle d, py::handle e) {
        RealArray v[5];
        real_arrays({a, b, c, d, e}, {"a", "b", "c", "d", "e"}, v);
        double sum = 0.0;
        for (const RealArray& x : v) sum += x.size ? x.data[0] : 0.0;
        return sum;
      },
      py::arg("a"), py::arg("b"), py::arg("c"), py::arg("d"), py::arg("e"),
      "Benchmark floor: view five float64 arrays (no controller).");
}

}  // namespace flexctl_py

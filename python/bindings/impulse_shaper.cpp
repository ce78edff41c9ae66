// Binding of flexctl::ImpulseShaper (double, bounded capacity).
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include "common.hpp"
#include "flexctl/impulse_shaper.hpp"

namespace flexctl_py {
namespace {

// 128 impulses (four convolved ZVDD modes need 64); 2^16 samples: a ZVDD for a
// 0.05 Hz mode at 1 kHz spans 30 s = 30000 samples.
constexpr int kMaxImpulses = 128;
constexpr int kCapacity = 1 << 16;
using Core = flexctl::ImpulseShaper<double, kMaxImpulses, kCapacity>;

flexctl::DelayRounding parse_rounding(const std::string& r) {
  if (r == "split") return flexctl::DelayRounding::Split;
  if (r == "nearest" || r == "round") return flexctl::DelayRounding::Nearest;
  throw py::value_error("rounding: must be 'split' or 'nearest', got '" + r + "'");
}

DArray as_vector(py::handle obj, const char* name) {
  DArray a;
  try {
    a = DArray::ensure(obj);
  } catch (py::error_already_set&) {
    a = DArray();
  }
  if (!a) throw py::type_error(std::string(name) + ": expected a 1-D array of floats");
  if (a.ndim() != 1) throw py::value_error(std::string(name) + ": expected a 1-D array");
  return a;
}

class PyImpulseShaper {
 public:
  PyImpulseShaper(py::handle amplitudes, py::handle times, double dt, const std::string& rounding,
                  double y_min, double y_max)
      : core_(std::make_unique<Core>()) {
    DArray a = as_vector(amplitudes, "amplitudes");
    DArray t = as_vector(times, "times");
    if (a.size() != t.size()) throw py::value_error("times: must have the same length as amplitudes");
    if (a.size() < 1) throw py::value_error("amplitudes: at least one impulse is required");
    if (a.size() > kMaxImpulses)
      throw py::value_error("amplitudes: at most " + std::to_string(kMaxImpulses) + " impulses");
    Core::Config c;
    c.count = static_cast<int>(a.size());
    for (int i = 0; i < c.count; ++i) {
      c.amplitudes[i] = a.at(i);
      c.times[i] = t.at(i);
    }
    c.dt = dt;
    c.rounding = parse_rounding(rounding);
    c.y_min = y_min;
    c.y_max = y_max;
    const flexctl::Status s = core_->configure(c);
    if (s == flexctl::Status::TooLong)
      throw py::value_error("times: the longest delay needs more than " + std::to_string(kCapacity - 1) +
                            " samples of history (capacity of flexctl._core.ImpulseShaper)");
    check(s, s == flexctl::Status::InvalidLimits ? "y_min/y_max" : nullptr);
  }

  double step(double x) { return core_->step(x); }

  DArray run(DArray x) {
    if (x.ndim() != 1) throw py::value_error("x: expected a 1-D array");
    const py::ssize_t n = x.size();
    DArray y(n);
    const double* in = x.data();
    double* out = y.mutable_data();
    {
      py::gil_scoped_release nogil;
      for (py::ssize_t i = 0; i < n; ++i) out[i] = core_->step(in[i]);
    }
    return y;
  }

  void reset(double x0) { core_->reset(x0); }

  py::tuple taps() const {
    const int n = core_->tap_count();
    py::array_t<long long> d(n);
    DArray w(n);
    for (int j = 0; j < n; ++j) {
      d.mutable_at(j) = core_->tap_delay(j);
      w.mutable_at(j) = core_->tap_weight(j);
    }
    return py::make_tuple(d, w);
  }

  int delay_samples() const { return core_->delay_samples(); }
  bool fault() const { return core_->fault(); }
  unsigned fault_count() const { return core_->fault_count(); }

 private:
  std::unique_ptr<Core> core_;  // ~0.5 MiB of history: on the heap of the Python object, not the stack
};

}  // namespace

void bind_impulse_shaper(py::module_& m) {
  const double lo = std::numeric_limits<double>::lowest();
  const double hi = std::numeric_limits<double>::max();
  py::class_<PyImpulseShaper>(m, "ImpulseShaper", R"doc(
Runtime impulse-train shaper (seed 000 eq. 7): y_k = sum_i A_i x(t_k - t_i).

ImpulseShaper(shaper, dt, rounding="split") or ImpulseShaper(amplitudes, times, dt, rounding="split").
Amplitudes are normalised by their sum. rounding="split" divides a delay that falls between two samples
linearly between them (linear interpolation of the delayed input); "nearest" rounds it to the nearest sample.
Capacity: 128 impulses and 65535 samples of delay. y_min/y_max clamp the output. A non-finite input holds the
last output and sets `fault`.
)doc")
      .def(py::init([](py::handle amplitudes, py::handle times, double dt, const std::string& rounding, double y_min,
                       double y_max) {
             return new PyImpulseShaper(amplitudes, times, dt, rounding, y_min, y_max);
           }),
           py::arg("amplitudes"), py::arg("times"), py::arg("dt"), py::arg("rounding") = "split",
           py::arg("y_min") = lo, py::arg("y_max") = hi)
      .def(py::init([](py::handle shaper, double dt, const std::string& rounding, double y_min, double y_max) {
             if (!py::hasattr(shaper, "amplitudes") || !py::hasattr(shaper, "times"))
               throw py::type_error("shaper: expected an object with 'amplitudes' and 'times' (flexctl.shaping.Shaper)");
             return new PyImpulseShaper(shaper.attr("amplitudes"), shaper.attr("times"), dt, rounding, y_min, y_max);
           }),
           py::arg("shaper"), py::arg("dt"), py::arg("rounding") = "split", py::arg("y_min") = lo,
           py::arg("y_max") = hi)
      .def("step", &PyImpulseShaper::step, py::arg("x"), "Push one sample, return the shaped sample.")
      .def("run", &PyImpulseShaper::run, py::arg("x"), "Shape a whole 1-D array (loop in C++); state carries over.")
      .def("reset", &PyImpulseShaper::reset, py::arg("x0") = 0.0, "Fill the history with x0.")
      .def_property_readonly("taps", &PyImpulseShaper::taps, "(delays in samples, weights) of the realised FIR.")
      .def_property_readonly("delay_samples", &PyImpulseShaper::delay_samples, "Longest delay in samples.")
      .def_property_readonly("fault", &PyImpulseShaper::fault, "True when the last input was not finite.")
      .def_property_readonly("fault_count", &PyImpulseShaper::fault_count, "Faulted steps since reset().");
}

}  // namespace flexctl_py

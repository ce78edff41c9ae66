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
  DArray a = real_array(obj, name);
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

  DArray run(py::handle obj) {
    DArray x = as_vector(obj, "x");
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

// ImpulseShaper(shaper, dt, rounding="split", y_min=..., y_max=...) or
// ImpulseShaper(amplitudes, times, dt, rounding="split", y_min=..., y_max=...), positional or keyword.
PyImpulseShaper* make(const py::args& args, const py::kwargs& kw) {
  const bool by_shaper = kw.contains("shaper") || (args.size() >= 1 && py::hasattr(args[0], "amplitudes"));
  const char* const with_shaper[] = {"shaper", "dt", "rounding", "y_min", "y_max"};
  const char* const with_arrays[] = {"amplitudes", "times", "dt", "rounding", "y_min", "y_max"};
  const char* const* names = by_shaper ? with_shaper : with_arrays;
  const std::size_t count = by_shaper ? 5 : 6;
  if (args.size() > count) throw py::type_error("ImpulseShaper: too many positional arguments");
  py::dict got;
  for (std::size_t i = 0; i < args.size(); ++i) got[names[i]] = args[i];
  for (auto item : kw) {
    const std::string key = py::str(item.first);
    bool known = false;
    for (std::size_t i = 0; i < count; ++i) known = known || key == names[i];
    if (!known) throw py::type_error("ImpulseShaper: unexpected argument '" + key + "'");
    if (got.contains(item.first)) throw py::type_error("ImpulseShaper: '" + key + "' given twice");
    got[item.first] = item.second;
  }
  for (std::size_t i = 0; i < (by_shaper ? 2u : 3u); ++i)
    if (!got.contains(names[i])) throw py::type_error(std::string("ImpulseShaper: missing '") + names[i] + "'");
  py::object amplitudes, times;
  if (by_shaper) {
    py::object shaper = got["shaper"];
    if (!py::hasattr(shaper, "amplitudes") || !py::hasattr(shaper, "times"))
      throw py::type_error("shaper: expected an object with 'amplitudes' and 'times' (flexctl.shaping.Shaper)");
    amplitudes = shaper.attr("amplitudes");
    times = shaper.attr("times");
  } else {
    amplitudes = got["amplitudes"];
    times = got["times"];
  }
  std::string rounding = "split";
  if (got.contains("rounding")) {
    if (!py::isinstance<py::str>(got["rounding"])) throw py::type_error("rounding: expected 'split' or 'nearest'");
    rounding = py::str(got["rounding"]);
  }
  const double y_min = got.contains("y_min") ? real_scalar(got["y_min"], "y_min") : std::numeric_limits<double>::lowest();
  const double y_max = got.contains("y_max") ? real_scalar(got["y_max"], "y_max") : std::numeric_limits<double>::max();
  return new PyImpulseShaper(amplitudes, times, real_scalar(got["dt"], "dt"), rounding, y_min, y_max);
}

}  // namespace

void bind_impulse_shaper(py::module_& m) {
  py::class_<PyImpulseShaper>(m, "ImpulseShaper", R"doc(
Runtime impulse-train shaper (seed 000 eq. 7): y_k = sum_i A_i x(t_k - t_i).

ImpulseShaper(shaper, dt, rounding="split", y_min=-inf, y_max=inf) or
ImpulseShaper(amplitudes, times, dt, rounding="split", y_min=-inf, y_max=inf) (positional or keyword).
Amplitudes are normalised by their sum. rounding="split" divides a delay that falls between two samples
linearly between them (linear interpolation of the delayed input); "nearest" rounds it to the nearest sample.
Capacity: 128 impulses and 65535 samples of delay. y_min/y_max clamp the output. A non-finite input holds the
last output and sets `fault`.
)doc")
      .def(py::init([](py::args args, const py::kwargs& kw) { return make(args, kw); }))
      .def("step", &PyImpulseShaper::step, py::arg("x"), "Push one sample, return the shaped sample.")
      .def("run", &PyImpulseShaper::run, py::arg("x"), "Shape a whole 1-D array (loop in C++); state carries over.")
      .def("reset", &PyImpulseShaper::reset, py::arg("x0") = 0.0, "Fill the history with x0.")
      .def_property_readonly("taps", &PyImpulseShaper::taps, "(delays in samples, weights) of the realised FIR.")
      .def_property_readonly("delay_samples", &PyImpulseShaper::delay_samples, "Longest delay in samples.")
      .def_property_readonly("fault", &PyImpulseShaper::fault, "True when the last input was not finite.")
      .def_property_readonly("fault_count", &PyImpulseShaper::fault_count, "Faulted steps since reset().");
}

}  // namespace flexctl_py

// Binding of flexctl::ImpulseShaper<double, 128, 65536>.
#include <algorithm>
#include <limits>
#include <memory>

#include "common.hpp"
#include "docstrings.hpp"
#include "flexctl/impulse_shaper.hpp"

namespace flexctl_py {
namespace {

// 128 impulses (four convolved ZVDD modes need 64); 2^16 samples: a ZVDD for a
// 0.05 Hz mode at 1 kHz spans 30 s = 30000 samples.
constexpr int kMaxImpulses = 128;
constexpr int kCapacity = 1 << 16;
using Core = flexctl::ImpulseShaper<double, kMaxImpulses, kCapacity>;
using Array = std::array<double, kMaxImpulses>;

/// An object with `amplitudes` and `times` (flexctl.shaping.Shaper). Loads without conversion
/// only when both attributes exist, so ImpulseShaper(amplitudes, times, dt) picks the other overload.
struct ShaperArg {
  py::handle obj;
};

struct Config {
  static constexpr const char* kName = "ImpulseShaper.Config";
  Core::Config c;
  int n_times = 0;  // len(times): must equal c.count = len(amplitudes)

  static int load(py::handle v, const char* name, Array& dst) {
    const RealArray a = real_array(v, name);
    if (a.ndim != 1) raise_value(name, "expected a 1-D array, got shape " + shape_str(a.ndim, a.shape));
    if (a.size > kMaxImpulses)
      raise_value(name, "at most " + std::to_string(kMaxImpulses) + " impulses (capacity of flexctl._core."
                        "ImpulseShaper), got " + std::to_string(a.size));
    dst.fill(0.0);
    std::copy(a.data, a.data + a.size, dst.begin());
    return static_cast<int>(a.size);
  }
  static py::array get(const Array& src, int n) {
    py::array a = new_f64(n);
    std::copy(src.begin(), src.begin() + n, data_of(a));
    return a;
  }
  py::array amplitudes() const { return get(c.amplitudes, c.count); }
  void set_amplitudes(py::handle v) { c.count = load(v, "amplitudes", c.amplitudes); }
  py::array times() const { return get(c.times, n_times); }
  void set_times(py::handle v) { n_times = load(v, "times", c.times); }
  int count() const { return c.count; }
  const char* rounding() const { return c.rounding == flexctl::DelayRounding::Nearest ? "nearest" : "split"; }
  void set_rounding(py::handle v) {
    if (!PyUnicode_Check(v.ptr())) raise_type("rounding", "expected 'split' or 'nearest'", v);
    const std::string r = py::str(v);
    if (r != "split" && r != "nearest" && r != "round") raise_value("rounding", "must be 'split' or 'nearest', got '" + r + "'");
    c.rounding = r == "split" ? flexctl::DelayRounding::Split : flexctl::DelayRounding::Nearest;
  }
  /// The binding-level shape checks (the core checks the values).
  const Core::Config& checked() const {
    if (c.count < 1) raise_value("amplitudes", "at least one impulse is required");
    if (n_times != c.count)
      raise_value("times", "must have the same length as amplitudes (" + std::to_string(n_times) + " != " +
                               std::to_string(c.count) + ")");
    return c;
  }

  static Config defaults() { return Config{}; }
  static Config make(py::handle a, py::handle t, py::handle dt, py::handle rounding, py::handle lo, py::handle hi) {
    Config k;
    k.set_amplitudes(a), k.set_times(t), k.set_rounding(rounding);
    k.c.dt = real(dt, "dt"), k.c.y_min = real(lo, "y_min"), k.c.y_max = real(hi, "y_max");
    return k;
  }
  static Config from_shaper(ShaperArg s, py::handle dt, py::handle rounding, py::handle lo, py::handle hi) {
    if (!py::hasattr(s.obj, "amplitudes") || !py::hasattr(s.obj, "times"))
      raise_type("shaper", "expected an object with 'amplitudes' and 'times' (flexctl.shaping.Shaper)", s.obj);
    return make(s.obj.attr("amplitudes"), s.obj.attr("times"), dt, rounding, lo, hi);
  }
};

class Shaper : public Bound {
 public:
  static constexpr const char* kName = "ImpulseShaper";
  static std::unique_ptr<Shaper> from(const Config& c) {
    auto s = std::make_unique<Shaper>();
    s->adopt(c);
    return s;
  }
  static std::unique_ptr<Shaper> make(py::handle a, py::handle t, py::handle dt, py::handle r, py::handle lo,
                                      py::handle hi) {
    return from(Config::make(a, t, dt, r, lo, hi));
  }
  static std::unique_ptr<Shaper> from_shaper(ShaperArg s, py::handle dt, py::handle r, py::handle lo, py::handle hi) {
    return from(Config::from_shaper(s, dt, r, lo, hi));
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& c) { raise_if_rejected<Core>(core_->configure(c.checked())); }
  Config config() const { return Config{core_->config(), core_->config().count}; }
  double step(py::handle x) { return core_->step(real(x, "x")); }
  py::array run(py::handle x) {
    const RealArray in = real_array(x, "x");
    if (in.ndim != 1) raise_value("x", "expected a 1-D array, got shape " + shape_str(in.ndim, in.shape));
    py::array y = new_f64(in.size);
    double* out = data_of(y);
    constexpr py::ssize_t kChunk = std::numeric_limits<int>::max();
    batch(*this, in.size, [&] {
      for (py::ssize_t i = 0; i < in.size; i += kChunk)
        core_->run(in.data + i, out + i, static_cast<int>(std::min(in.size - i, kChunk)));
    });
    return y;
  }
  void reset(py::handle x0) { core_->reset(real(x0, "x0")); }
  py::tuple taps() const {
    const int n = core_->tap_count();
    py::array_t<long long> d(n);
    py::array w = new_f64(n);
    for (int j = 0; j < n; ++j) d.mutable_at(j) = core_->tap_delay(j), data_of(w)[j] = core_->tap_weight(j);
    return py::make_tuple(d, w);
  }
  const Core& core() const { return *core_; }

 private:
  std::unique_ptr<Core> core_ = std::make_unique<Core>();  // ~1 MiB of history: on the heap
};

constexpr double kLowest = std::numeric_limits<double>::lowest();
constexpr double kMax = std::numeric_limits<double>::max();

}  // namespace
}  // namespace flexctl_py

namespace pybind11::detail {
template <>
struct type_caster<flexctl_py::ShaperArg> {
  PYBIND11_TYPE_CASTER(flexctl_py::ShaperArg, const_name("flexctl.shaping.Shaper"));
  bool load(handle src, bool convert) {
    // First pass: only real shapers. Second pass: anything, so that the error names `shaper`.
    if (!convert && !(hasattr(src, "amplitudes") && hasattr(src, "times"))) return false;
    value.obj = src;
    return true;
  }
  static handle cast(const flexctl_py::ShaperArg& s, return_value_policy, handle) { return s.obj.inc_ref(); }
};
}  // namespace pybind11::detail

namespace flexctl_py {

void bind_impulse_shaper(py::module_& m) {
  using C = Config;
  using S = Shaper;
  auto cls = bind_class<S>(m, "ImpulseShaper", doc::impulse_shaper);
  auto cfg = bind_class<C>(cls, "Config", doc::impulse_shaper_config);
  def_config_repr<Core>(cfg);
  cfg.def(FLEXCTL_INIT(&C::defaults))
      .def(FLEXCTL_INIT(&C::from_shaper), py::arg("shaper"), py::arg("dt"), py::arg("rounding") = "split",
           py::arg("y_min") = kLowest, py::arg("y_max") = kMax)
      .def(FLEXCTL_INIT(&C::make), py::arg("amplitudes"), py::arg("times"), py::arg("dt"),
           py::arg("rounding") = "split", py::arg("y_min") = kLowest, py::arg("y_max") = kMax)
      .def_property("amplitudes", guard(&C::amplitudes), guard(&C::set_amplitudes), "Impulse amplitudes A_i.")
      .def_property("times", guard(&C::times), guard(&C::set_times), "Impulse times t_i, s.")
      .def_property_readonly("count", guard(&C::count), "Number of impulses, len(amplitudes).")
      .def_property("rounding", guard(&C::rounding), guard(&C::set_rounding), "'split' or 'nearest'.");
  def_real(cfg, "dt", &C::c, &Core::Config::dt, "Sample period, s.");
  def_real(cfg, "y_min", &C::c, &Core::Config::y_min, "Lower output limit.");
  def_real(cfg, "y_max", &C::c, &Core::Config::y_max, "Upper output limit.");

  cls.def(FLEXCTL_INIT(&S::from_shaper),
          py::arg("shaper"), py::arg("dt"), py::arg("rounding") = "split", py::arg("y_min") = kLowest,
          py::arg("y_max") = kMax)
      .def(FLEXCTL_INIT(&S::make),
           py::arg("amplitudes"), py::arg("times"), py::arg("dt"), py::arg("rounding") = "split",
           py::arg("y_min") = kLowest, py::arg("y_max") = kMax)
      .def_static("validate", [](py::handle c) { return result_of<Core>(Core::validate(arg_of<C>(c, "config").checked())); },
                  py::arg("config"), "Check a Config without raising for bad values; returns a Result.")
      .def("configure", guard(&S::configure), py::arg("config"),
           "Adopt a Config (then reset(0)); ValueError naming the field, the old one kept, when rejected.")
      .def_property_readonly("config", guard(&S::config), "A copy of the Config in force.")
      .def_property_readonly("configured", core_getter<S>(&Core::configured), "True once a Config was accepted.")
      .def("step", guard(&S::step), py::arg("x"), "Push one sample, return the shaped sample (a float).")
      .def("run", guard(&S::run), py::arg("x"), "Shape a 1-D array (bit for bit n step() calls); the state carries over.")
      .def("reset", guard(&S::reset), py::arg("x0") = 0.0, "Fill the history with x0 (faults if not storable).")
      .def_property_readonly("taps", guard(&S::taps), "(delays in samples, weights) of the realised FIR.")
      .def_property_readonly("delay_samples", core_getter<S>(&Core::delay_samples), "Longest delay in samples.")
      .def_property_readonly("input_bound", core_getter<S>(&Core::input_bound),
                             "Largest storable |input| (a power of two): larger inputs fault.")
      .def_property_readonly("fault", core_getter<S>(&Core::fault), "True when the last input was not stored.")
      .def_property_readonly("fault_count", core_getter<S>(&Core::fault_count), "Faulted steps since reset().");
}

}  // namespace flexctl_py

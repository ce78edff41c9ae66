// Binding of flexctl::ImpulseShaper<double, 128, 65536>.
#include <algorithm>
#include <limits>
#include <memory>

#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "sized.hpp"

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

class Shaper : public Sized<Core> {  // ~1 MiB of history: on the heap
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
  static PyResult validate(py::handle c) { return result_of<Core>(Core::validate(arg_of<Config>(c, "config").checked())); }
  void adopt(const Config& c) { Sized::adopt<Core>(0, [&](auto) -> const Core::Config& { return c.checked(); }); }
  Config config() const { return Config{core().config(), core().config().count}; }
  double step(py::handle x) { return core().step(real(x, "x")); }
  py::array run(py::handle x) {
    const RealArray in = real_array(x, "x");
    if (in.ndim != 1) raise_value("x", "expected a 1-D array, got shape " + shape_str(in.ndim, in.shape));
    py::array y = new_f64(in.size);
    double* out = data_of(y);
    constexpr py::ssize_t kChunk = std::numeric_limits<int>::max();
    batch(*this, in.size, [&] {
      for (py::ssize_t i = 0; i < in.size; i += kChunk)
        core().run(in.data + i, out + i, static_cast<int>(std::min(in.size - i, kChunk)));
    });
    return y;
  }
  void reset(py::handle x0) { core().reset(real(x0, "x0")); }
  py::tuple taps() const {
    const int n = core().tap_count();
    py::array_t<long long> d(n);
    py::array w = new_f64(n);
    for (int j = 0; j < n; ++j) d.mutable_at(j) = core().tap_delay(j), data_of(w)[j] = core().tap_weight(j);
    return py::make_tuple(d, w);
  }
 private:
  Core& core() {
    return visit([](Core& c) -> Core& { return c; });
  }
  const Core& core() const {
    return visit([](const Core& c) -> const Core& { return c; });
  }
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
  const Signature<2, 5> from_shaper{{"shaper", "dt", "rounding", "y_min", "y_max"},
                                    {py::str("split"), py::float_(kLowest), py::float_(kMax)}};
  const Signature<3, 6> from_arrays{{"amplitudes", "times", "dt", "rounding", "y_min", "y_max"},
                                    {py::str("split"), py::float_(kLowest), py::float_(kMax)}};
  cfg.def(FLEXCTL_INIT(&C::defaults));
  from_shaper.def_init(cfg, &C::from_shaper);
  from_arrays.def_init(cfg, &C::make);
  cfg.def_property("amplitudes", guard(&C::amplitudes), guard(&C::set_amplitudes), "Impulse amplitudes A_i.")
      .def_property("times", guard(&C::times), guard(&C::set_times), "Impulse times t_i, s.")
      .def_property_readonly("count", guard(&C::count), "Number of impulses, len(amplitudes).")
      .def_property("rounding", guard(&C::rounding), guard(&C::set_rounding), "'split' or 'nearest'.");
  def_real(cfg, "dt", &C::c, &Core::Config::dt, "Sample period, s.");
  def_real(cfg, "y_min", &C::c, &Core::Config::y_min, "Lower output limit.");
  def_real(cfg, "y_max", &C::c, &Core::Config::y_max, "Upper output limit.");

  from_shaper.def_init(cls, &S::from_shaper);
  from_arrays.def_init(cls, &S::make);
  def_contract(cls, "then reset(0)", "True when the last input was not stored.")
      .def("step", guard(&S::step), py::arg("x"), "Push one sample, return the shaped sample (a float).")
      .def("run", guard(&S::run), py::arg("x"), "Shape a 1-D array (bit for bit n step() calls); the state carries over.")
      .def("reset", guard(&S::reset), py::arg("x0") = 0.0, "Fill the history with x0 (faults if not storable).")
      .def_property_readonly("taps", guard(&S::taps), "(delays in samples, weights) of the realised FIR.")
      .def_property_readonly("delay_samples", FLEXCTL_CORE(S, c.delay_samples()), "Longest delay in samples.")
      .def_property_readonly("input_bound", FLEXCTL_CORE(S, c.input_bound()),
                             "Largest storable |input| (a power of two): larger inputs fault.");
}

}  // namespace flexctl_py

// Binding of flexctl::ImpulseShaper<double, 128, 65536>.
#include <algorithm>
#include <limits>
#include <memory>

#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

// 128 impulses (four convolved ZVDD modes need 64); 2^16 samples: a ZVDD for a
// 0.05 Hz mode at 1 kHz spans 30 s = 30000 samples.
constexpr int kMaxImpulses = 128;
constexpr int kCapacity = 1 << 16;
using Core = flexctl::ImpulseShaper<double, kMaxImpulses, kCapacity>;

bool impulses_ok(int nd, py::ssize_t r, py::ssize_t) { return nd == 1 && r >= 1 && r <= kMaxImpulses; }

struct Spec {  // count = len(amplitudes); times must have as many
  static constexpr const char* kName = "ImpulseShaper.Config";
  static constexpr const char* kSizeFrom = "count from amplitudes";
  using Core = flexctl_py::Core;
  using Default = Core::Config;
  static constexpr std::array<Field, 6> kFields{{
      Field::array("amplitudes", "a 1-D array of 1 to 128 amplitudes A_i", impulses_ok),
      Field::array("times", "a 1-D array of 1 to 128 impulse times t_i, s, as many as amplitudes", impulses_ok),
      Field::real("dt", "Sample period, s."),
      Field::choice("rounding", "'split' or 'nearest'.", {"split", "nearest"}).alias_for("round", 1).enum_in_cpp(
          "flexctl::DelayRounding"),
      Field::real("y_min", "Lower output limit."),
      Field::real("y_max", "Upper output limit."),
  }};
  template <class C>
  static auto members(C& c) {
    return std::tuple_cat(std::make_tuple(counted(c.amplitudes, c.count), counted(c.times, c.count, "amplitudes")),
                          std::tie(c.dt, c.rounding, c.y_min, c.y_max));
  }
};
using Config = Mirror<Spec>;
constexpr int kAmplitudes = Config::index("amplitudes");

/// An object with `amplitudes` and `times` (flexctl.shaping.Shaper). Loads without conversion
/// only when both attributes exist, so ImpulseShaper(amplitudes, times, dt) picks the other overload.
struct ShaperArg {
  py::handle obj;
};
Config config_from_shaper(ShaperArg s, py::handle dt, py::handle rounding, py::handle lo, py::handle hi) {
  if (!py::hasattr(s.obj, "amplitudes") || !py::hasattr(s.obj, "times"))
    raise_type("shaper", "expected an object with 'amplitudes' and 'times' (flexctl.shaping.Shaper)", s.obj);
  const py::object a = s.obj.attr("amplitudes"), t = s.obj.attr("times");
  const py::handle h[] = {a, t, dt, rounding, lo, hi};
  return Config::make(h);
}
/// The Config's two forms, (shaper, ...) before (amplitudes, ...) (def_fields's signature).
struct Forms {
  const Signature<2, 5>& shaper;
  const Signature<3, 6>& arrays;
  template <class Cls, class F>
  void def_init(Cls& cls, F make) const {
    shaper.def_init(cls, &config_from_shaper);
    arrays.def_init(cls, make);
  }
};

class Shaper : public Tuned<Sized<Core>, Spec, Core> {  // ~1 MiB of history: on the heap
 public:
  static constexpr const char* kName = "ImpulseShaper";
  static std::unique_ptr<Shaper> from(ShaperArg s, py::handle dt, py::handle r, py::handle lo, py::handle hi) {
    auto p = std::make_unique<Shaper>();
    p->adopt(config_from_shaper(s, dt, r, lo, hi));
    return p;
  }
  double step(py::handle x) { return core().step(real(x, "x")); }
  py::array run(py::handle x) {
    const RealArray in = real_array(x, "x");
    if (in.ndim != 1) raise_value("x", "expected a 1-D array, got shape " + shape_str(in.ndim, in.shape));
    py::array y = new_f64(1, &in.size, "x");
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

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* impulse_shaper = R"doc(
Runtime impulse-train shaper, a sparse FIR on a bounded delay line.

.. math:: y_k = \sum_i A_i \, x(t_k - t_i), \qquad \sum_i A_i = 1

(Jalili & Olgac 1998 [1]_, eq. 7; the designs of :mod:`flexctl.shaping` follow Singhose et al. 1994/1997
and Singhose, Derezinski & Singer 1996).

Parameters
----------
amplitudes, times : array_like
    Impulse amplitudes (normalised by their sum) and times in s (>= 0, ascending), at most 128.
    Or ``ImpulseShaper(shaper, dt, ...)`` with a :class:`flexctl.shaping.Shaper`.
dt : float
    Sample period, s.
rounding : {"split", "nearest"}
    A delay between two samples is split linearly between them ("split": linear interpolation of
    the delayed input) or rounded to the nearest sample.
y_min, y_max : float, default -max, max (sys.float_info.max: no limit)
    Output limits: finite (NaN or inf: NotFinite naming the field), ``y_min < y_max`` (else NotOrdered,
    naming y_min).

Notes
-----
Capacity: 128 impulses, 65535 samples of delay. An input with ``|x| > input_bound`` (NaN and Inf
included) is not stored: the last output is held, ``fault`` is set and ``fault_count`` counts it.
The constructor is ``ImpulseShaper.Config(...)`` followed by ``configure()``; retune in place with
``configure(cfg)`` (when it raises, the old configuration stays in force).

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
)doc";

inline constexpr const char* impulse_shaper_config = R"doc(
ImpulseShaper configuration; same arguments as the ImpulseShaper constructor.

``Config()`` holds the C++ defaults (no impulses, dt = 0). Fields read and write; ``amplitudes`` and
``times`` are float64 arrays of at most 128 entries, ``count`` follows ``amplitudes``. Shapes are
checked on assignment and by validate()/configure(), values by the core only.
)doc";

}  // namespace doc

void bind_impulse_shaper(py::module_& m) {
  using C = Config;
  using S = Shaper;
  auto cls = bind_class<S>(m, "ImpulseShaper", doc::impulse_shaper);
  const Signature<2, 5> shaper{{"shaper", "dt", "rounding", "y_min", "y_max"},
                               {py::str("split"), py::float_(kLowest), py::float_(kMax)}};
  const auto arrays = signature_of<Spec, 3>({py::str("split"), py::float_(kLowest), py::float_(kMax)});
  auto cfg = def_fields<Spec>(bind_class<C>(cls, "Config", doc::impulse_shaper_config), Forms{shaper, arrays});
  cfg.def_property_readonly("count", [](py::handle h) { return self<C>(h).f[kAmplitudes].size(); },
                            "Number of impulses, len(amplitudes).");

  shaper.def_init(cls, &S::from);
  arrays.def_init(cls, &adopting<S>);
  def_contract(cls, "then reset(0)", "True when the last input was not stored.")
      .def("step", guard(&S::step), py::arg("x"), "Push one sample, return the shaped sample (a float).")
      .def("run", guard(&S::run), py::arg("x"), "Shape a 1-D array (bit for bit n step() calls); the state carries over.")
      .def("reset", guard(&S::reset), py::arg("x0") = 0.0, "Fill the history with x0 (faults if not storable).")
      .def_property_readonly("taps", guard(&S::taps), "(delays in samples, weights) of the realised FIR.")
      .def_property_readonly("delay_samples", FLEXCTL_CORE(S, c.delay_samples()), "Longest delay in samples.")
      .def_property_readonly("input_bound", FLEXCTL_CORE(S, c.input_bound()),
                             "Largest storable |input| (a power of two): larger inputs fault.")
      // the exported Capacity: the longest realised delay <= Capacity - 1, a sample more for float's rounding
      .def_property_readonly("_capacity", FLEXCTL_CORE(S, std::max(2, c.delay_samples() + 2)));
  def_cpp(cls, "{config.count}, {_capacity}");
}

}  // namespace flexctl_py

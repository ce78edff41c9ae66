// Binding of flexctl::TimeOptimalTrajectory<double>.
#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/time_optimal_trajectory.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

using Core = flexctl::TimeOptimalTrajectory<double>;

void copy_row(const Core::Derivatives& d, double* row) noexcept {
  for (int i = 0; i < 5; ++i) row[i] = d(i);
}

struct Spec {
  static constexpr const char* kName = "TimeOptimalTrajectory.Config";
  static constexpr const char* kSizeFrom = "";
  using Core = flexctl_py::Core;
  using Default = Core::Config;
  static constexpr std::array<Field, 6> kFields{{
      Field::real("distance", "Move D."),
      Field::real("inertia", "Rigid-body inertia I."),
      Field::real("u_max", "Actuator bound."),
      Field::real("gamma", "Inertia scaling (eq. 24)."),
      // 0 means "no limit" in C++; from Python that is None, so an explicit 0 must not drop the limit
      Field::real("jerk_max", "Jerk bound, or None for no limit.").none_is(0.0, true),
      Field::real("dt", "Sample period, s."),
  }};
  template <class C>
  static auto members(C& c) { return std::tie(c.distance, c.inertia, c.u_max, c.gamma, c.jerk_max, c.dt); }
};
using Config = Mirror<Spec>;

class Trajectory : public Tuned<Single<Core>, Spec, Core> {
 public:
  static constexpr const char* kName = "TimeOptimalTrajectory";
  py::array step() {
    py::array out = new_f64(5);
    copy_row(core_.step(), data_of(out));
    return out;
  }
  py::array sample(py::handle k) {
    if (PyLong_Check(k.ptr()) || PyObject_IsInstance(k.ptr(), globals().np_integer) == 1) {  // bool: TypeError
      py::array out = new_f64(1, 5);
      copy_row(core_.sample(static_cast<std::uint64_t>(index(k, "k"))), data_of(out));
      return out;
    }
    const IndexArray ks = index_array(k, "k");
    py::array out = new_f64(ks.size, 5);
    double* o = data_of(out);
    batch(*this, ks.size, [&] {
      for (py::ssize_t i = 0; i < ks.size; ++i) copy_row(core_.sample(static_cast<std::uint64_t>(ks.data[i])), o + 5 * i);
    });
    return out;
  }
  py::array run(py::handle n_obj) {
    const std::int64_t n = index(n_obj, "n");
    if (n > PY_SSIZE_T_MAX / 40) raise_value("n", "too large: the (n, 5) float64 result cannot be allocated");
    py::array out = new_f64(static_cast<py::ssize_t>(n), 5, "n");
    double* o = data_of(out);
    batch(*this, n, [&] {
      for (std::int64_t i = 0; i < n; ++i) copy_row(core_.step(), o + 5 * i);
    });
    return out;
  }
  void reset() { core_.reset(); }
};

}  // namespace

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* trajectory = R"doc(
Time-optimal rest-to-rest profile of the rigidised plant, optionally jerk-limited, sampled at t = k dt.

Bang-bang (Jalili & Olgac 1998 [1]_, eq. 23-25): theta'' = u / (gamma I), |u| <= u_max, duration
``2 sqrt(gamma I |D| / u_max)``; gamma = 0 is the raw step. With ``jerk_max`` the time-optimal profile
under |x''| <= u_max / (gamma I) and |x'''| <= jerk_max. Same profile as
:class:`flexctl.trajectory.TimeOptimal`.

Parameters
----------
distance : float
    Move D (negative moves backwards).
inertia : float
    Rigid-body inertia I (> 0).
u_max : float
    Actuator bound (> 0).
gamma : float, default 1.0
    Inertia scaling of eq. 24 (>= 0).
dt : float, default 1e-3
    Sample period, s.
jerk_max : float or None, default None
    Jerk bound (> 0); None: no jerk limit.

Notes
-----
Rows are derivatives 0..4 (position, velocity, acceleration, jerk, snap; impulses are omitted, so the
bang-bang jerk and every snap are 0), right-continuous at phase boundaries; t = k dt from an integer
counter. The constructor is ``TimeOptimalTrajectory.Config(...)`` followed by ``configure()``.

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
)doc";

inline constexpr const char* trajectory_config = R"doc(
TimeOptimalTrajectory configuration; same arguments as the constructor.

Fields read and write as floats; ``jerk_max`` is None for no jerk limit (0 in the C++ Config, so an
explicit 0 is refused). ``Config()`` holds the C++ defaults (inertia = u_max = dt = 0: not valid).
)doc";

}  // namespace doc

void bind_time_optimal_trajectory(py::module_& m) {
  using C = Config;
  using T = Trajectory;
  auto cls = bind_class<T>(m, "TimeOptimalTrajectory", doc::trajectory);
  // dt before jerk_max (the keyword order of the reference twin too); the defaults are the core Config{}'s
  const auto sig = signature_of<Spec, 3>({"distance", "inertia", "u_max", "gamma", "dt", "jerk_max"},
                                         {py::float_(Spec::Default{}.gamma), py::float_(Spec::Default{}.dt), py::none()});
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::trajectory_config), sig);
  sig.def_init(cls, &adopting<T>);
  def_contract<false>(cls)  // no run-time input: no fault
      .def("step", guard(&T::step), "Derivatives 0..4 at t = index * dt, shape (5,); then index += 1.")
      .def("sample", guard(&T::sample), py::arg("k"),
           "Derivatives at t = k dt for an integer or a 1-D integer array k, shape (n, 5); index unchanged.")
      .def("run", guard(&T::run), py::arg("n"), "n consecutive step()s, shape (n, 5); the counter continues.")
      .def("reset", guard(&T::reset), "Rewind to k = 0.")
      .def_property_readonly("duration", FLEXCTL_CORE(T, c.duration()), "Time to reach distance and rest, s.")
      .def_property_readonly("peak_acceleration", FLEXCTL_CORE(T, c.peak_acceleration()), "Largest |acceleration|.")
      .def_property_readonly("jerk_time", FLEXCTL_CORE(T, c.jerk_time()), "Length of each jerk ramp, s (0: bang-bang).")
      .def_property_readonly("constant_acceleration_time", FLEXCTL_CORE(T, c.constant_acceleration_time()),
                             "Length of each constant-acceleration phase, s.")
      .def_property_readonly("dt", FLEXCTL_CORE(T, c.dt()), "Sample period, s.")
      .def_property_readonly("index", FLEXCTL_CORE(T, c.index()), "Index k of the next step().");
}

}  // namespace flexctl_py

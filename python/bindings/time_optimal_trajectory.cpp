// Binding of flexctl::TimeOptimalTrajectory<double>.
#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
#include "flexctl/time_optimal_trajectory.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

using Core = flexctl::TimeOptimalTrajectory<double>;
using CC = Core::Config;
struct Real { const char* name; double CC::*m; const char* doc; };
constexpr Real kReals[] = {{"distance", &CC::distance, "Move D."}, {"inertia", &CC::inertia, "Rigid-body inertia I."},
                           {"u_max", &CC::u_max, "Actuator bound."}, {"gamma", &CC::gamma, "Inertia scaling (eq. 24)."},
                           {"dt", &CC::dt, "Sample period, s."}};

void copy_row(const Core::Derivatives& d, double* row) noexcept {
  for (int i = 0; i < 5; ++i) row[i] = d(i);
}

struct Config {
  static constexpr const char* kName = "TimeOptimalTrajectory.Config";
  CC c;  // jerk_max 0 is Python's None (no jerk limit)

  static Config defaults() { return Config{}; }
  static Config make(py::handle d, py::handle i, py::handle u, py::handle g, py::handle dt, py::handle j) {
    Config k;
    const py::handle v[] = {d, i, u, g, dt};
    for (int f = 0; f < 5; ++f) k.c.*kReals[f].m = real(v[f], kReals[f].name);
    k.set_jerk_max(j);
    return k;
  }
  py::object jerk_max() const { return c.jerk_max == 0.0 ? py::object(py::none()) : py::float_(c.jerk_max); }
  void set_jerk_max(py::handle v) {
    c.jerk_max = v.is_none() ? 0.0 : real(v, "jerk_max");
    // 0 means "no limit" in C++; from Python that is None, so an explicit 0 must not drop the limit.
    if (c.jerk_max == 0.0 && !v.is_none()) raise_value("jerk_max", "must be > 0, or None for no jerk limit");
  }
};

class Trajectory : public Single<Core> {
 public:
  static constexpr const char* kName = "TimeOptimalTrajectory";
  static std::unique_ptr<Trajectory> make(py::handle d, py::handle i, py::handle u, py::handle g, py::handle dt,
                                          py::handle j) {
    auto t = std::make_unique<Trajectory>();
    t->adopt(Config::make(d, i, u, g, dt, j));
    return t;
  }
  static PyResult validate(py::handle c) { return result_of<Core>(Core::validate(arg_of<Config>(c, "config").c)); }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& c) { raise_if_rejected<Core>(core_.configure(c.c)); }
  Config config() const { return Config{core_.config()}; }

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

void bind_time_optimal_trajectory(py::module_& m) {
  using C = Config;
  using T = Trajectory;
  auto cls = bind_class<T>(m, "TimeOptimalTrajectory", doc::trajectory);
  auto cfg = bind_class<C>(cls, "Config", doc::trajectory_config);
  def_config_repr<Core>(cfg);
  const Signature<3, 6> sig{{"distance", "inertia", "u_max", "gamma", "dt", "jerk_max"},
                            {py::float_(1.0), py::float_(1e-3), py::none()}};
  cfg.def(FLEXCTL_INIT(&C::defaults));
  sig.def_init(cfg, &C::make);
  cfg.def_property("jerk_max", guard(&C::jerk_max), guard(&C::set_jerk_max), "Jerk bound, or None for no limit.");
  for (const Real& f : kReals) def_real(cfg, f.name, &C::c, f.m, f.doc);

  sig.def_init(cls, &T::make);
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
  sig.install_fast<&T::make>(cls);
}

}  // namespace flexctl_py

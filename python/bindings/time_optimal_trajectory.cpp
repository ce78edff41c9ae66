// Binding of flexctl::TimeOptimalTrajectory<double>.
#include <pybind11/stl.h>

#include <cstdint>
#include <optional>
#include <string>

#include "common.hpp"
#include "flexctl/time_optimal_trajectory.hpp"

namespace flexctl_py {
namespace {

using Core = flexctl::TimeOptimalTrajectory<double>;

void copy_row(const Core::Derivatives& d, double* row) {
  for (int i = 0; i < 5; ++i) row[i] = d(i);
}

class PyTimeOptimalTrajectory {
 public:
  PyTimeOptimalTrajectory(double distance, double inertia, double u_max, double gamma, double dt,
                          std::optional<double> jerk_max) {
    Core::Config c;
    c.distance = distance;
    c.inertia = inertia;
    c.u_max = u_max;
    c.gamma = gamma;
    c.dt = dt;
    if (jerk_max) {
      // 0 means "no limit" in the C++ Config; from Python that is spelled None.
      if (!flexctl::is_finite(*jerk_max) || !(*jerk_max > 0.0))
        throw py::value_error("jerk_max: must be finite and > 0, or None for no jerk limit");
      c.jerk_max = *jerk_max;
    }
    const flexctl::Status s = core_.configure(c);
    check(s, s == flexctl::Status::InvalidTrajectory ? "distance/inertia/u_max/gamma" : nullptr);
  }

  DArray step() {
    DArray out(5);
    copy_row(core_.step(), out.mutable_data());
    return out;
  }

  DArray sample_one(long long k) const {
    if (k < 0) throw py::value_error("k: must be >= 0");
    DArray out({py::ssize_t(1), py::ssize_t(5)});
    copy_row(core_.sample(static_cast<std::uint64_t>(k)), out.mutable_data());
    return out;
  }

  DArray sample_many(py::handle ks) const {
    // Integer indices only: a float array must not be truncated silently by a forcecast.
    py::array raw = py::array::ensure(ks);
    if (!raw) {
      PyErr_Clear();
      throw py::type_error("k: expected an integer or an array of integers");
    }
    if (raw.ndim() > 1) throw py::value_error("k: expected an integer or a 1-D array of integers");
    const char kind = raw.dtype().kind();
    if (raw.size() > 0 && kind != 'i' && kind != 'u') throw py::type_error("k: expected integer sample indices");
    using IArray = py::array_t<long long, py::array::c_style | py::array::forcecast>;
    IArray k = IArray::ensure(raw);
    if (!k) throw py::error_already_set();
    const py::ssize_t n = k.size();
    const long long* in = k.data();
    for (py::ssize_t i = 0; i < n; ++i)
      if (in[i] < 0) throw py::value_error("k: must be >= 0");
    DArray out({n, py::ssize_t(5)});
    double* o = out.mutable_data();
    {
      py::gil_scoped_release nogil;
      for (py::ssize_t i = 0; i < n; ++i) copy_row(core_.sample(static_cast<std::uint64_t>(in[i])), o + 5 * i);
    }
    return out;
  }

  DArray run(long long n) {
    if (n < 0) throw py::value_error("n: must be >= 0");
    DArray out({py::ssize_t(n), py::ssize_t(5)});
    double* o = out.mutable_data();
    {
      py::gil_scoped_release nogil;
      for (long long i = 0; i < n; ++i) copy_row(core_.step(), o + 5 * i);
    }
    return out;
  }

  void reset() { core_.reset(); }
  double duration() const { return core_.duration(); }
  double peak_acceleration() const { return core_.peak_acceleration(); }
  double dt() const { return core_.dt(); }
  std::uint64_t index() const { return core_.index(); }

 private:
  Core core_;
};

}  // namespace

void bind_time_optimal_trajectory(py::module_& m) {
  py::class_<PyTimeOptimalTrajectory>(m, "TimeOptimalTrajectory", R"doc(
Time-optimal rest-to-rest profile of the rigidised plant theta'' = u / (gamma I), |u| <= u_max (seed 000 eq. 23-25),
optionally jerk-limited, sampled at t = k dt from an integer counter.

TimeOptimalTrajectory(distance, inertia, u_max, gamma=1.0, dt=1e-3, jerk_max=None).
Bang-bang: duration 2 sqrt(gamma I |D| / u_max); gamma = 0 is the raw step. With jerk_max the time-optimal
profile under |x''| <= u_max / (gamma I) and |x'''| <= jerk_max. Rows are derivatives 0..4 (position, velocity,
acceleration, jerk, snap; impulses are omitted, so the bang-bang jerk and every snap are 0), right-continuous
at phase boundaries. Same profile as flexctl.trajectory.TimeOptimal.
)doc")
      .def(py::init<double, double, double, double, double, std::optional<double>>(), py::arg("distance"),
           py::arg("inertia"), py::arg("u_max"), py::arg("gamma") = 1.0, py::arg("dt") = 1e-3,
           py::arg("jerk_max") = py::none())
      .def("step", &PyTimeOptimalTrajectory::step, "Derivatives 0..4 at t = index * dt, shape (5,); then index += 1.")
      .def(
          "sample",
          [](const PyTimeOptimalTrajectory& self, py::object k) {
            if (py::isinstance<py::bool_>(k)) throw py::type_error("k: expected an integer or an array of integers");
            if (py::isinstance<py::int_>(k)) return self.sample_one(k.cast<long long>());
            return self.sample_many(k);
          },
          py::arg("k"), "Derivatives at t = k dt for an integer or a 1-D integer array k, shape (n, 5); index unchanged.")
      .def("run", &PyTimeOptimalTrajectory::run, py::arg("n"),
           "n consecutive step()s (loop in C++), shape (n, 5); the counter continues.")
      .def("reset", &PyTimeOptimalTrajectory::reset, "Rewind to k = 0.")
      .def_property_readonly("duration", &PyTimeOptimalTrajectory::duration, "Time to reach distance and rest, s.")
      .def_property_readonly("peak_acceleration", &PyTimeOptimalTrajectory::peak_acceleration,
                             "Largest |acceleration| of the profile.")
      .def_property_readonly("dt", &PyTimeOptimalTrajectory::dt, "Sample period, s.")
      .def_property_readonly("index", &PyTimeOptimalTrajectory::index, "Index k of the next step().");
}

}  // namespace flexctl_py

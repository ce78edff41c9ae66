// Binding of flexctl::Smcpe<double, M, N> for M = 1..3, N = 1..4, chosen at
// construction from the shapes of B and the surface. The dispatch (a virtual
// interface) lives here in the binding, never in the core.
#include <memory>
#include <string>

#include "common.hpp"
#include "flexctl/smcpe.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxM = 3;
constexpr int kMaxN = 4;

struct Parsed {
  int m = 1, n = 1;
  double dt = 0.0;
  double b[kMaxM][kMaxM] = {};
  double c[kMaxM][kMaxN] = {};
  double p[kMaxM] = {}, k[kMaxM] = {}, eps[kMaxM] = {}, lo[kMaxM] = {}, hi[kMaxM] = {};
};

void per_axis(py::handle obj, const char* name, int m, double* out) {
  DArray a = real_array(obj, name);
  if (!a) throw py::type_error(std::string(name) + ": expected a number or an array of length M");
  if (a.ndim() == 0) {
    for (int j = 0; j < m; ++j) out[j] = a.data()[0];
  } else if (a.ndim() == 1 && a.size() == m) {
    for (int j = 0; j < m; ++j) out[j] = a.data()[j];
  } else {
    throw py::value_error(std::string(name) + ": expected a scalar or shape (" + std::to_string(m) + ",)");
  }
}

Parsed parse(double dt, py::handle surface, py::handle P, py::handle k, py::handle eps, py::handle B,
             py::handle u_min, py::handle u_max) {
  Parsed r;
  r.dt = dt;
  DArray b = real_array(B, "B");
  if (!b) throw py::type_error("B: expected a number or an (M, M) array");
  if (b.ndim() == 0 || (b.ndim() == 1 && b.size() == 1)) {
    r.m = 1;
    r.b[0][0] = b.data()[0];
  } else if (b.ndim() == 2 && b.shape(0) == b.shape(1) && b.shape(0) >= 1 && b.shape(0) <= kMaxM) {
    r.m = static_cast<int>(b.shape(0));
    for (int i = 0; i < r.m; ++i)
      for (int j = 0; j < r.m; ++j) r.b[i][j] = b.at(i, j);
  } else {
    throw py::value_error("B: expected a scalar or a square (M, M) array with M <= " + std::to_string(kMaxM));
  }
  DArray c = real_array(surface, "surface");
  if (!c) throw py::type_error("surface: expected an array of coefficients");
  if (c.ndim() == 1) {
    r.n = static_cast<int>(c.size()) + 1;
    if (r.n > kMaxN) throw py::value_error("surface: at most " + std::to_string(kMaxN - 1) + " coefficients");
    for (int j = 0; j < r.m; ++j)
      for (int i = 0; i + 1 < r.n; ++i) r.c[j][i] = c.data()[i];
  } else if (c.ndim() == 2 && c.shape(0) == r.m) {
    r.n = static_cast<int>(c.shape(1)) + 1;
    if (r.n > kMaxN) throw py::value_error("surface: at most " + std::to_string(kMaxN - 1) + " coefficients");
    for (int j = 0; j < r.m; ++j)
      for (int i = 0; i + 1 < r.n; ++i) r.c[j][i] = c.at(j, i);
  } else {
    throw py::value_error("surface: expected shape (N-1,) or (M, N-1) with M = " + std::to_string(r.m));
  }
  per_axis(P, "P", r.m, r.p);
  per_axis(k, "k", r.m, r.k);
  per_axis(eps, "eps", r.m, r.eps);
  per_axis(u_min, "u_min", r.m, r.lo);
  per_axis(u_max, "u_max", r.m, r.hi);
  return r;
}

const char* param_of(flexctl::Status s) {
  return s == flexctl::Status::InvalidLimits ? "u_min/u_max" : flexctl::parameter(s);
}

class Base {
 public:
  virtual ~Base() = default;
  virtual py::array step(py::handle x, py::handle xd) = 0;
  virtual py::array run(py::handle x, py::handle xd) = 0;
  virtual void reset() = 0;
  virtual void set_input_matrix(py::handle b) = 0;
  virtual py::array s() const = 0;
  virtual py::array perturbation() const = 0;
  virtual py::array u() const = 0;
  virtual bool fault() const = 0;
  virtual unsigned fault_count() const = 0;
  virtual int m() const = 0;
  virtual int n() const = 0;
};

template <int M, int N>
class Impl final : public Base {
  using Core = flexctl::Smcpe<double, M, N>;

 public:
  explicit Impl(const Parsed& p) {
    typename Core::Config c;
    c.dt = p.dt;
    for (int j = 0; j < M; ++j) {
      for (int i = 0; i + 1 < N; ++i) c.C(j, i) = p.c[j][i];
      for (int i = 0; i < M; ++i) c.B(j, i) = p.b[j][i];
      c.P(j) = p.p[j];
      c.k(j) = p.k[j];
      c.eps(j) = p.eps[j];
      c.u_min(j) = p.lo[j];
      c.u_max(j) = p.hi[j];
    }
    const flexctl::Status s = core_.configure(c);
    check(s, param_of(s));
  }

  py::array step(py::handle x, py::handle xd) override {
    typename Core::Measured xm;
    typename Core::Desired xdm;
    load(x, "x", N, xm.data());
    load(xd, "xd", N + 1, xdm.data());
    return vec(core_.step(xm, xdm));
  }

  py::array run(py::handle x, py::handle xd) override {
    DArray a = real_array(x, "X"), b = real_array(xd, "XD");
    const bool flat = M == 1 && a.ndim() == 2;
    if (!(a.ndim() == 3 || flat) || a.shape(a.ndim() - 1) != N || (!flat && a.shape(1) != M))
      throw py::value_error("X: expected shape (T, " + std::to_string(M) + ", " + std::to_string(N) + ")");
    if (b.ndim() != a.ndim() || b.shape(0) != a.shape(0) || b.shape(b.ndim() - 1) != N + 1 ||
        (!flat && b.shape(1) != M))
      throw py::value_error("XD: expected shape (T, " + std::to_string(M) + ", " + std::to_string(N + 1) + ")");
    const py::ssize_t T = a.shape(0);
    py::array_t<double> out({T, static_cast<py::ssize_t>(M)});
    const double* pa = a.data();
    const double* pb = b.data();
    double* po = out.mutable_data();
    {
      py::gil_scoped_release nogil;
      // (an M x 1 block is the same memory either way; Eigen wants column vectors ColMajor)
      using RowX = Eigen::Matrix<double, M, N, (N == 1 && M > 1) ? Eigen::ColMajor : Eigen::RowMajor>;
      using RowXD = Eigen::Matrix<double, M, N + 1, Eigen::RowMajor>;
      for (py::ssize_t t = 0; t < T; ++t) {
        // numpy rows are (M, N) C-order blocks: map them as row-major and convert once.
        const typename Core::Measured xm = Eigen::Map<const RowX>(pa + t * M * N);
        const typename Core::Desired xdm = Eigen::Map<const RowXD>(pb + t * M * (N + 1));
        const auto& u = core_.step(xm, xdm);
        for (int j = 0; j < M; ++j) po[t * M + j] = u(j);
      }
    }
    return out;
  }

  void reset() override { core_.reset(); }

  void set_input_matrix(py::handle b) override {
    DArray a = real_array(b, "B");
    typename Core::Matrix m;
    if (M == 1 && a.size() == 1) {
      m(0, 0) = a.data()[0];
    } else if (a.ndim() == 2 && a.shape(0) == M && a.shape(1) == M) {
      for (int i = 0; i < M; ++i)
        for (int j = 0; j < M; ++j) m(i, j) = a.at(i, j);
    } else {
      throw py::value_error("B: expected shape (" + std::to_string(M) + ", " + std::to_string(M) + ")");
    }
    check(core_.set_input_matrix(m), "B");
  }

  py::array s() const override { return vec(core_.s()); }
  py::array perturbation() const override { return vec(core_.perturbation()); }
  py::array u() const override { return vec(core_.u()); }
  bool fault() const override { return core_.fault(); }
  unsigned fault_count() const override { return core_.fault_count(); }
  int m() const override { return M; }
  int n() const override { return N; }

 private:
  static py::array vec(const typename Core::Vector& v) {
    py::array_t<double> out(M);
    for (int j = 0; j < M; ++j) out.mutable_at(j) = v(j);
    return out;
  }

  // (M, cols) C-order numpy -> column-major Eigen storage; (cols,) accepted when M = 1.
  static void load(py::handle obj, const char* name, int cols, double* dst) {
    DArray a = real_array(obj, name);
    const bool ok = (a.ndim() == 2 && a.shape(0) == M && a.shape(1) == cols) ||
                    (M == 1 && a.ndim() == 1 && a.size() == cols);
    if (!ok)
      throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(M) + ", " +
                            std::to_string(cols) + ")");
    const double* p = a.data();
    for (int j = 0; j < M; ++j)
      for (int i = 0; i < cols; ++i) dst[i * M + j] = p[j * cols + i];
  }

  Core core_;
};

template <int M>
std::unique_ptr<Base> make_n(const Parsed& p) {
  switch (p.n) {
    case 1: return std::make_unique<Impl<M, 1>>(p);
    case 2: return std::make_unique<Impl<M, 2>>(p);
    case 3: return std::make_unique<Impl<M, 3>>(p);
    default: return std::make_unique<Impl<M, 4>>(p);
  }
}

std::unique_ptr<Base> make(const Parsed& p) {
  switch (p.m) {
    case 1: return make_n<1>(p);
    case 2: return make_n<2>(p);
    default: return make_n<3>(p);
  }
}

class PySmcpe {
 public:
  PySmcpe(py::handle dt, py::handle surface, py::handle P, py::handle k, py::handle eps, py::handle B,
          py::handle u_min, py::handle u_max)
      : impl_(make(parse(real_scalar(dt, "dt"), surface, P, k, eps, B, u_min, u_max))) {}
  std::unique_ptr<Base> impl_;
};

}  // namespace

void bind_smcpe(py::module_& m) {
  py::class_<PySmcpe>(m, "Smcpe", R"doc(
Sliding mode control with perturbation estimation (seed 000 sec. 3, eq. 9, 12, 15), double precision.

Smcpe(dt, surface, P, k, eps, B, u_min, u_max). M coordinates (from B: scalar or (M, M), M <= 3) of order N
(from surface: (N-1,) broadcast, or (M, N-1); N <= 4). Per step
u = clip(u_prev + B^-1 [-P s - k sat(s/eps) - xhat^(N) + xd^(N) - xi], u_min, u_max); on the first step after
reset() Psi_hat = 0 (the full law with f = 0). The estimator loop needs every eigenvalue of B_true B^-1 in (0, 2).
)doc")
      .def(py::init<py::handle, py::handle, py::handle, py::handle, py::handle, py::handle, py::handle, py::handle>(),
           py::arg("dt"), py::arg("surface"), py::arg("P"), py::arg("k"), py::arg("eps"), py::arg("B"),
           py::arg("u_min"), py::arg("u_max"))
      .def("step", [](PySmcpe& s, py::handle x, py::handle xd) { return s.impl_->step(x, xd); }, py::arg("x"),
           py::arg("xd"), "One step: x (M, N) measured derivatives, xd (M, N+1) desired; returns u (M,).")
      .def("run", [](PySmcpe& s, py::handle x, py::handle xd) { return s.impl_->run(x, xd); }, py::arg("X"),
           py::arg("XD"), "Whole arrays, time on the first axis: X (T, M, N), XD (T, M, N+1) -> U (T, M).")
      .def("reset", [](PySmcpe& s) { s.impl_->reset(); }, "Forget the past (u_prev = 0, Psi_hat = 0).")
      .def("set_input_matrix", [](PySmcpe& s, py::handle b) { s.impl_->set_input_matrix(b); }, py::arg("B"),
           "Replace the nominal input matrix (state-dependent B(X)); keeps the state.")
      .def_property_readonly("s", [](const PySmcpe& s) { return s.impl_->s(); }, "Last sliding variable (M,).")
      .def_property_readonly("perturbation", [](const PySmcpe& s) { return s.impl_->perturbation(); },
                             "Last perturbation estimate Psi_hat = xhat^(N) - B u(t - dt) (M,).")
      .def_property_readonly("u", [](const PySmcpe& s) { return s.impl_->u(); }, "Last applied input (M,).")
      .def_property_readonly("fault", [](const PySmcpe& s) { return s.impl_->fault(); },
                             "True when the last input was not finite (output held).")
      .def_property_readonly("fault_count", [](const PySmcpe& s) { return s.impl_->fault_count(); })
      .def_property_readonly("M", [](const PySmcpe& s) { return s.impl_->m(); })
      .def_property_readonly("N", [](const PySmcpe& s) { return s.impl_->n(); });
}

}  // namespace flexctl_py

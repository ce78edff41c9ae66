// Binding of flexctl::Smcpe<double, M, N> for M = 1..3, N = 1..4, chosen at configure() from the
// shapes of B and surface.
#include <algorithm>
#include <limits>
#include <string>

#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/smcpe.hpp"
#include "linear_plant.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxM = 3, kMaxN = 4;
template <int I>
using SmcpeAt = flexctl::Smcpe<double, I / kMaxN + 1, I % kMaxN + 1>;
using Any = SmcpeAt<0>;  // kFields is the same for every (M, N)
template <class C>
constexpr int kM = C::Vector::RowsAtCompileTime;
template <class C>
constexpr int kN = C::Measured::ColsAtCompileTime;

bool surface_ok(int nd, py::ssize_t r, py::ssize_t c) {
  return (nd == 1 && r < kMaxN) || (nd == 2 && r >= 1 && r <= kMaxM && c < kMaxN);
}
bool square_ok(int nd, py::ssize_t r, py::ssize_t c) {
  return nd == 0 || (nd == 1 && r == 1) || (nd == 2 && r == c && r >= 1 && r <= kMaxM);
}
bool per_m_ok(int nd, py::ssize_t r, py::ssize_t) { return nd == 0 || (nd == 1 && r >= 1 && r <= kMaxM); }
constexpr const char* kPerM = "a scalar or shape (M,)";

struct Spec {
  static constexpr const char* kName = "Smcpe.Config";
  static constexpr const char* kSizeFrom = "M from B, N - 1 from surface";
  using Core = Any;
  using Default = Any::Config;
  static constexpr std::array<Field, 8> kFields{{
      Field::real("dt", "Sample period, s."),
      Field::array("surface", "shape (N-1,) or (M, N-1) with M <= 3, N <= 4", surface_ok).as_matrix(),
      Field::array("P", kPerM, per_m_ok),
      Field::array("k", kPerM, per_m_ok),
      Field::array("eps", kPerM, per_m_ok),
      Field::array("B", "a scalar or a square (M, M) array with 1 <= M <= 3", square_ok).as_matrix(),
      Field::array("u_min", kPerM, per_m_ok),
      Field::array("u_max", kPerM, per_m_ok),
  }};
  template <class C>
  static auto members(C& c) { return std::tie(c.dt, c.surface, c.P, c.k, c.eps, c.B, c.u_min, c.u_max); }
};
using Config = Mirror<Spec>;
constexpr int kB = Config::index("B"), kSurface = Config::index("surface");
/// The instantiation of a Config: M from B, N from surface.
int instantiation(const Config& k) {
  return (static_cast<int>(k.f[kB].rows()) - 1) * kMaxN + static_cast<int>(k.f[kSurface].cols());
}

/// (M, cols) C-order numpy -> Eigen (column-major); (cols,) accepted when M = 1.
template <int M, int Cols, class Dst>
void load(py::handle obj, const char* name, Dst& dst) {
  const RealArray a = real_array(obj, name);
  if (!(a.is(M, Cols) || (M == 1 && a.is(Cols))))
    raise_value(name, "expected shape (" + std::to_string(M) + ", " + std::to_string(Cols) + ")" +
                          (M == 1 ? " or (" + std::to_string(Cols) + ",)" : "") + ", got " + shape_str(a.ndim, a.shape));
  dst = Eigen::Map<const Eigen::Matrix<double, M, Cols, (Cols == 1 && M > 1) ? Eigen::ColMajor : Eigen::RowMajor>>(a.data);
}

/// One step on row-major x (M, N) and xd (M, N+1): the body of every batch.
template <class C>
const typename C::Vector& step_row(C& c, const double* x, const double* xd) noexcept {
  constexpr int M = kM<C>, N = kN<C>;
  using RowX = Eigen::Matrix<double, M, N, (N == 1 && M > 1) ? Eigen::ColMajor : Eigen::RowMajor>;
  using RowXD = Eigen::Matrix<double, M, N + 1, Eigen::RowMajor>;
  return c.step(Eigen::Map<const RowX>(x), Eigen::Map<const RowXD>(xd));
}

class Smcpe : public Tuned<SizedOver<kMaxM * kMaxN, SmcpeAt>, Spec, Any, &instantiation> {
 public:
  static constexpr const char* kName = "Smcpe";
  int m() const { return which() / kMaxN + 1; }
  int n() const { return which() % kMaxN + 1; }

  py::array step(py::handle x, py::handle xd) {
    py::array u;
    step_to(x, xd, [&] { return data_of(u = new_f64(m())); });
    return u;
  }
  py::handle step_into(py::handle out, py::handle x, py::handle xd) {
    step_to(x, xd, [&] { return out_array(out, "out", m()); });
    return out.inc_ref();
  }
  py::array run(py::handle x, py::handle xd) {
    return visit([&](auto& c) {
      constexpr int M = kM<std::decay_t<decltype(c)>>, N = kN<std::decay_t<decltype(c)>>;
      const Records<2> r({x, xd}, {"X", "XD"}, {N, N + 1}, false, {M, M});
      return r.run(*this, M, [&](py::ssize_t t) -> decltype(auto) {
        return step_row(c, r.row(0, t, M * N), r.row(1, t, M * (N + 1)));
      });
    });
  }
  py::tuple run_linear_plant(py::handle A, py::handle B, py::handle C, py::handle XD, py::handle x0, py::handle bound) {
    const LinearPlant p = LinearPlant::make(m(), m() * n(), "M*N rows in (M, N) order", A, B, C, x0, bound);
    return visit([&](auto& c) {
      constexpr int M = kM<std::decay_t<decltype(c)>>, N = kN<std::decay_t<decltype(c)>>;
      const Records<1> r({XD}, {"XD"}, {N + 1}, false, {M});
      // y = C x_k has row j*N+i = x_j^(i): the row-major (M, N) of step_row
      return p.run<M, M * N>(*this, r.T, [&](const double* y, py::ssize_t k, double* u) {
        const auto& v = step_row(c, y, r.row(0, k, M * (N + 1)));
        std::copy_n(v.data(), M, u);
      });
    });
  }
  void set_input_matrix(py::handle b) {
    raise_if_rejected<Any>(visit([&](auto& c) {
      typename std::decay_t<decltype(c)>::Matrix bm;
      Value v;  // B's own rule, then the M in force
      v.set(b, Spec::kFields[kB]);
      v.put(bm, Spec::kFields[kB], "M in force");
      return c.set_input_matrix(bm);
    }));
  }
  void reset() { visit([](auto& c) { c.reset(); }); }

 private:
  /// x and xd copied, then out() (the output array: taken once no more Python runs), then the step.
  template <class Out>
  void step_to(py::handle x, py::handle xd, Out&& out_of) {
    visit([&](auto& c) {
      using C = std::decay_t<decltype(c)>;
      typename C::Measured xm;
      typename C::Desired xdm;
      load<kM<C>, kN<C>>(x, "x", xm);
      load<kM<C>, kN<C> + 1>(xd, "xd", xdm);
      double* out = out_of();
      const typename C::Vector& u = c.step(xm, xdm);
      for (int j = 0; j < kM<C>; ++j) out[j] = u(j);
    });
  }
};

}  // namespace

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* smcpe = R"doc(
Sliding mode control with perturbation estimation (SMCPE), double precision.

Jalili & Olgac (1998) [1]_, sec. 3, eq. 9-15, after Elmali & Olgac (1992) [2]_. Per step
``u = clip(u_prev + B^-1 [w - xhat^(N)], u_min, u_max)`` with ``w = -P s - k sat(s/eps) + xd^(N) - xi``
(eq. 12 with the estimate of eq. 9/15 substituted, f cancels) and ``xhat^(N)`` the backward difference
of ``x^(N-1)``; with no previous sample the stored estimate is reused (0 after ``reset()``).

Parameters
----------
dt : float
    Sample period, s.
surface : array_like, shape (N-1,) or (M, N-1)
    Coefficients C_0..C_{N-2} of each Hurwitz surface row (C_{N-1} = 1 implied); N <= 4.
P, k, eps : float or array_like, shape (M,)
    Linear reaching gain, switching gain, boundary-layer width.
B : float or array_like, shape (M, M)
    Nominal input matrix (M <= 3), invertible.
u_min, u_max : float or array_like, shape (M,)
    Actuator limits.

Notes
-----
The estimator loop needs every eigenvalue of B_true B^-1 in (0, 2). A step whose input is not finite,
or too large to difference (``|x^(N-1)| > input_bound``), or whose law overflows, holds u and faults.
The constructor is ``Smcpe.Config(...)`` followed by ``configure()``; a Config of another shape
re-instantiates the controller.

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
.. [2] H. Elmali, N. Olgac (1992), "Sliding mode control with perturbation estimation (SMCPE): a new
   approach", International Journal of Control.
)doc";

inline constexpr const char* smcpe_config = R"doc(
Smcpe configuration; same arguments as the Smcpe constructor.

Fields read and write. Scalars broadcast over the M axes (read back as float, arrays as float64
arrays of the shape given). M comes from B, N from surface; per-field shapes are checked on
assignment, their agreement by validate()/configure(), values by the core. ``Config()`` holds the
C++ defaults (M = N = 1, dt = 0).
)doc";

inline constexpr const char* smcpe_run_linear_plant = R"doc(
Closed loop of this SMCPE with a discrete LTI plant, the whole run in C++ (for fast parameter sweeps).

SMCPE of Jalili & Olgac (1998) [1]_, sec. 3; the plant is linear, time-invariant and discrete
(for example the ZOH discretisation of a continuous model). Per step k = 0..T-1::

    y   = C x_k                      # reshaped to the (M, N) measured derivatives
    u_k = step(y, XD[k])             # this controller's own step(): state, fault, fault_count
    x_{k+1} = A x_k + B u_k

The same as that loop written in Python with :meth:`step` (``flexctl.sim.run_closed_loop``), up to the
rounding of the matrix products (summed in index order here). The GIL is released for long runs; the
controller's state carries over as with :meth:`run`.

Parameters
----------
A : array_like, shape (nx, nx)
    Discrete state matrix (float64; other real dtypes are converted).
B : array_like, shape (nx, M) (or (nx,) when M = 1)
    Discrete input matrix.
C : array_like, shape (M*N, nx)
    Measurement: row ``j*N + i`` gives derivative i of coordinate j (row-major (M, N) order).
XD : array_like, shape (T, M, N+1) (or (T, N+1) when M = 1)
    Desired derivatives 0..N at each step.
x0 : array_like, shape (nx,), optional
    Initial state (zeros by default).
state_bound : float, default inf
    Divergence bound (>= 0): when some ``|x_{k+1}|`` exceeds it or is not finite, the run stops and
    ``states[k+1:]`` and ``U[k+1:]`` are NaN (``U[k]`` is the input that was applied).

Returns
-------
states : numpy.ndarray, shape (T+1, nx)
    x_0 .. x_T.
U : numpy.ndarray, shape (T, M)
    The applied inputs u_0 .. u_{T-1}.

Raises
------
TypeError
    A parameter that is not real numbers or is missing (A, B, C and XD are required; their None defaults
    only let an object whose ``__init__`` never ran report that first), naming it.
ValueError
    A shape that does not fit (A square, B (nx, M), C (M*N, nx), XD (T, M, N+1), x0 (nx,)) or a negative or
    NaN ``state_bound``, naming the parameter.

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
)doc";

}  // namespace doc

void bind_smcpe(py::module_& m) {
  using C = Config;
  using S = Smcpe;
  const auto sig = signature_of<Spec, 8>();
  auto cls = bind_class<S>(m, "Smcpe", doc::smcpe);
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::smcpe_config), sig);
  sig.def_init(cls, &adopting<S>);
  def_contract(cls)
      .def("step", guard(&S::step), py::arg("x"), py::arg("xd"),
           "One step: x (M, N) measured derivatives 0..N-1, xd (M, N+1) desired 0..N; returns u, a new (M,) array.")
      .def("step_into", guard(&S::step_into), py::arg("out"), py::arg("x"), py::arg("xd"),
           "step() writing u into `out`, a float64 (M,) array; returns out.")
      .def("run", guard(&S::run), py::arg("X"), py::arg("XD"),
           "Whole arrays, time first: X (T, M, N), XD (T, M, N+1) -> U (T, M).")
      .def("run_linear_plant", guard(&S::run_linear_plant), py::arg("A"), py::arg("B"), py::arg("C"), py::arg("XD"),
           py::arg("x0") = py::none(), py::arg("state_bound") = std::numeric_limits<double>::infinity(),
           doc::smcpe_run_linear_plant)
      .def("reset", guard(&S::reset), "Forget the past (u = clamp(0), estimate 0).")
      .def("set_input_matrix", guard(&S::set_input_matrix), py::arg("B"),
           "Replace the nominal input matrix (state-dependent B(X)); keeps the state.")
      .def_property_readonly("u", FLEXCTL_CORE(S, c.u()), "Last applied input (M,).")
      .def_property_readonly("s", FLEXCTL_CORE(S, c.s()), "Last sliding variable (M,).")
      .def_property_readonly("perturbation", FLEXCTL_CORE(S, c.perturbation()),
                             "Perturbation estimate Psi_hat = xhat^(N) - B u(t - dt) (eq. 9/15 without f), (M,).")
      .def_property_readonly("input_bound", FLEXCTL_CORE(S, c.input_bound()), "Largest |x^(N-1)| a step accepts.")
      .def_property_readonly("M", guard(&S::m), "Number of coordinates.")
      .def_property_readonly("N", guard(&S::n), "Order of each coordinate.");
  def_cpp(cls, "{M}, {N}");
}

}  // namespace flexctl_py

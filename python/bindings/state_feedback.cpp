// Binding of flexctl::StateFeedback<double, NX, NU, NY>, chosen at configure() from the shapes of
// A, B and C: the exact StateFeedback<double, nx, 1, 1> for the common single-input single-output
// case (nu = ny = 1, nx = 1..8), one bounded-capacity StateFeedback<double, 8, 2, 2> for every other
// nx = 1..8, nu = 1..2, ny = 1..2, which receives the matrices zero-padded (Padded): the padded states
// start at 0 and stay 0 (their rows of A, B and L are 0), the padded inputs and outputs only meet
// zero columns, and every added term of the index-order sums is an exact +0, so the first nx / nu
// components are those of the exact instantiation (up to the sign of a zero).
#include <algorithm>
#include <limits>
#include <string>

#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/state_feedback.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxX = 8, kMaxU = 2, kMaxY = 2;
using Any = flexctl::StateFeedback<double, kMaxX, kMaxU, kMaxY>;  // the padded capacity; kFields as every size

bool a_ok(int nd, py::ssize_t r, py::ssize_t c) { return nd == 2 && r == c && r >= 1 && r <= kMaxX; }
bool b_ok(int nd, py::ssize_t, py::ssize_t c) { return nd == 1 || (nd == 2 && c >= 1 && c <= kMaxU); }
bool c_ok(int nd, py::ssize_t r, py::ssize_t) { return nd == 1 || (nd == 2 && r >= 1 && r <= kMaxY); }
bool any_ok(int nd, py::ssize_t, py::ssize_t) { return nd == 1 || nd == 2; }

enum { kA, kB, kC, kK, kL };  // the matrices, first in kFields
struct Spec {
  static constexpr const char* kName = "StateFeedback.Config";
  static constexpr const char* kSizeFrom = "nx from A, nu from B, ny from C";
  using Core = Any;
  using Default = flexctl::StateFeedback<double, 1, 1, 1>::Config;
  static constexpr std::array<Field, 7> kFields{{
      Field::array("A", "a square (nx, nx) array with 1 <= nx <= 8", a_ok).as_matrix(),
      Field::array("B", "shape (nx,) or (nx, nu) with 1 <= nu <= 2", b_ok).as_matrix().kept_2d('c'),
      Field::array("C", "shape (nx,) or (ny, nx) with 1 <= ny <= 2", c_ok).as_matrix().kept_2d('r'),
      Field::array("K", "shape (nx,) when nu = 1, or (nu, nx)", any_ok).as_matrix().kept_2d('r'),
      Field::array("L", "shape (nx,) when ny = 1, or (nx, ny)", any_ok).as_matrix().kept_2d('c'),
      Field::real("u_min", "Lower limit of every input."),
      Field::real("u_max", "Upper limit of every input."),
  }};
  template <class C>
  static auto members(C& c) {
    if constexpr (std::is_same_v<std::remove_const_t<C>, Any::Config>)  // the capacity: zero padded
      return std::tuple_cat(std::make_tuple(padded(c.A), padded(c.B), padded(c.C), padded(c.K), padded(c.L)),
                            std::tie(c.u_min, c.u_max));
    else
      return std::tie(c.A, c.B, c.C, c.K, c.L, c.u_min, c.u_max);
  }
};
using Config = Mirror<Spec>;

struct Sizes {
  py::ssize_t nx, nu, ny;
};
Sizes sizes_of(const Config& k) { return {k.f[kA].rows(), k.f[kB].cols(), k.f[kC].rows()}; }
/// (rows, cols) of matrix i at sizes s.
std::array<py::ssize_t, 2> dims(int i, Sizes s) {
  const py::ssize_t rc[5][2] = {{s.nx, s.nx}, {s.nx, s.nu}, {s.ny, s.nx}, {s.nu, s.nx}, {s.nx, s.ny}};
  return {rc[i][0], rc[i][1]};
}
/// Matrix i (2-D: 1-D vectors are kept as columns or rows) must have the shape of sizes s.
void check(const Value& v, int i, Sizes s, const char* why) {
  const std::array<py::ssize_t, 2> d = dims(i, s);
  if (v.shape[0] != d[0] || v.shape[1] != d[1])
    raise_value(Spec::kFields[i].name, "expected shape " + shape_str(2, d.data()) + " (" + why + "), got shape " +
                                           shape_str(v.nd, v.shape));
}

}  // namespace

// The sizes come from A, B and C together: a new Config sets them (K and L must agree), a matrix set on its
// own keeps them; a default Config reads back 1 x 1 matrices.
template <>
Config Config::defaults() {
  return from_core(Spec::Default{});
}
template <>
Config Config::make(const py::handle* h) {
  Config k = defaults();
  for (int i = 0; i < K; ++i) k.f[i].set(h[i], Spec::kFields[i]);
  for (int i = kB; i <= kL; ++i) check(k.f[i], i, sizes_of(k), Spec::kSizeFrom);
  return k;
}
template <>
void Config::set(int i, py::handle v) {
  Value x;
  x.set(v, Spec::kFields[i]);
  if (i <= kL) check(x, i, sizes_of(*this), "the sizes in force; a new Config changes them");
  f[i] = std::move(x);
}

namespace {

/// Instantiation I: the exact StateFeedback<double, I + 1, 1, 1> for I < kMaxX, the padded capacity after.
template <int I>
using CoreAt = std::conditional_t<(I < kMaxX), flexctl::StateFeedback<double, I + 1, 1, 1>, Any>;

/// The exact StateFeedback<double, nx, 1, 1> when nu = ny = 1, the padded capacity otherwise.
int instantiation(Sizes s) { return s.nu == 1 && s.ny == 1 ? static_cast<int>(s.nx) - 1 : kMaxX; }

class Feedback : public SizedOver<kMaxX + 1, CoreAt> {
 public:
  static constexpr const char* kName = "StateFeedback";
  using Config = flexctl_py::Config;
  static PyResult validate(py::handle c) {
    const Config& k = arg_of<Config>(c, "config");
    return Sized::validate<Any>(instantiation(sizes_of(k)), to_core_of(k));
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) {
    const Sizes s = sizes_of(k);
    Sized::adopt<Any>(instantiation(s), to_core_of(k));
    nx_ = static_cast<int>(s.nx), nu_ = static_cast<int>(s.nu), ny_ = static_cast<int>(s.ny);
  }
  Config config() const {  // the padded capacity read back at the sizes in force
    Config k = visit([](const auto& c) { return Config::from_core(c.config()); });
    for (int i = kA; i <= kL; ++i) {
      const std::array<py::ssize_t, 2> d = dims(i, {nx_, nu_, ny_});
      k.f[i] = leading(k.f[i], d[0], d[1]);
    }
    return k;
  }
  /// The observer form (Measured = false: y) or the measured-state form (x).
  template <bool Measured>
  py::array step(py::handle y, py::handle xr, py::handle uff) {
    double yv[kMaxX] = {}, xv[kMaxX] = {}, uv[kMaxU] = {};
    vector_arg(y, Measured ? "x" : "y", Measured ? nx_ : ny_, yv);
    vector_arg(xr, "x_ref", nx_, xv);
    vector_arg(uff, "u_ff", nu_, uv);
    return visit([&](auto& c) {
      using Core = std::decay_t<decltype(c)>;
      const auto xref = Core::StateVector::Map(xv);
      const auto ff = Core::Input::Map(uv);
      if constexpr (Measured)
        return vec(c.step_state(Core::StateVector::Map(yv), xref, ff).data(), nu_);
      else
        return vec(c.step(Core::Output::Map(yv), xref, ff).data(), nu_);
    });
  }
  py::array run(py::handle Y, py::handle XR, py::handle UFF) {
    const Records<3> r({Y, XR, UFF}, {"Y", "XR", "UFF"}, {ny_, nx_, nu_});
    return visit([&](auto& c) {
      using Core = std::decay_t<decltype(c)>;
      // an exact instantiation: row lengths known at compile time
      constexpr bool exact = !std::is_same_v<Core, Any>;
      const int nx = exact ? Core::StateVector::RowsAtCompileTime : nx_, nu = exact ? 1 : nu_, ny = exact ? 1 : ny_;
      typename Core::Output yv = Core::Output::Zero();
      typename Core::StateVector xv = Core::StateVector::Zero();
      typename Core::Input uv = Core::Input::Zero();
      return r.run(*this, nu, [&](py::ssize_t t) -> decltype(auto) {
        std::copy_n(r.row(0, t, ny), ny, yv.data());
        std::copy_n(r.row(1, t, nx), nx, xv.data());
        std::copy_n(r.row(2, t, nu), nu, uv.data());
        return c.step(yv, xv, uv);
      });
    });
  }
  void reset(py::handle x0) {
    if (x0.is_none()) return visit([](auto& c) { c.reset(); });
    double x[kMaxX] = {};
    vector_arg(x0, "x0", nx_, x);
    if (!visit([&](auto& c) { return c.reset(std::decay_t<decltype(c)>::StateVector::Map(x)); }))
      raise_value("x0", "every component must be finite with |x0| <= sqrt(max) / 64");
  }
  py::array x_hat() const { return visit([&](auto& c) { return vec(c.x_hat().data(), nx_); }); }
  py::array u() const { return visit([&](auto& c) { return vec(c.u().data(), nu_); }); }
  int nx() const { return nx_; }
  int nu() const { return nu_; }
  int ny() const { return ny_; }

 private:
  static py::array vec(const double* v, int n) {
    py::array a = new_f64(n);
    std::copy(v, v + n, data_of(a));
    return a;
  }
  int nx_ = 1, nu_ = 1, ny_ = 1;
};

}  // namespace

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* state_feedback = R"doc(
Discrete state feedback with a prediction observer: the feedback block of the PZT scanner's closed loop
(Xu & Meckl, robust time-optimal command shaping for STM scanning, Fig. 8 [1]_), observer after Franklin,
Powell & Workman [2]_.

Observer form (``step``): ``u = clamp(u_ff - K (x_hat - x_ref), u_min, u_max)``, then
``x_hat = A x_hat + B u + L (y - C x_hat)`` with the clamped u (the observer sees what was applied).
Measured-state form (``step_state``): ``u = clamp(u_ff - K (x - x_ref))``, ``x_hat = x``.
Same definition as :class:`flexctl.reference.StateFeedback`.

Parameters
----------
A : array_like, (nx, nx)
    Discrete model x(k+1) = A x(k) + B u(k), y = C x; 1 <= nx <= 8.
B : array_like, (nx, nu) or (nx,)
    Input matrix; 1 <= nu <= 2 (a 1-D B is one input).
C : array_like, (ny, nx) or (nx,)
    Output matrix; 1 <= ny <= 2 (a 1-D C is one output).
K : array_like, (nu, nx) or (nx,)
    State-feedback gain (e.g. ``scipy.signal.place_poles(A, B, poles).gain_matrix``).
L : array_like, (nx, ny) or (nx,)
    Observer gain (e.g. ``place_poles(A.T, C.T, poles).gain_matrix.T``).
u_min, u_max : float, default -max, max (sys.float_info.max: no limit)
    Limits of every input: finite (NaN or inf: NotFinite naming the field), u_min < u_max (else NotOrdered,
    naming u_min).

Notes
-----
Every matrix entry, input and state component must be finite with magnitude <= ``bound`` =
sqrt(max) / 64. A step whose inputs (or, observer form, whose next estimate) break that faults: u is
held (clamp(0, u_min, u_max) before the first good step), x_hat and k do not change, ``fault`` is set
and ``fault_count`` counts it; the next good step resumes. Products are index-order sums.

References
----------
.. [1] Xu & Meckl, robust time-optimal and time-energy-optimal command shaping of piezoelectric
   actuators for scanning tunneling microscopy (Fig. 8: closed loop with the shaped command).
.. [2] G. F. Franklin, J. D. Powell, M. L. Workman, "Digital Control of Dynamic Systems" (prediction
   estimator).
)doc";

inline constexpr const char* state_feedback_config = R"doc(
StateFeedback configuration; same arguments as the constructor.

The sizes nx, nu, ny are taken from A, B and C when the Config is made; a matrix assigned later must
keep its shape. ``Config()`` is the 1-state zero model (valid, but inert).
)doc";

}  // namespace doc

void bind_state_feedback(py::module_& m) {
  using C = Config;
  using S = Feedback;
  auto cls = bind_class<S>(m, "StateFeedback", doc::state_feedback);
  const auto sig = signature_of<Spec, 5>({py::float_(Spec::Default{}.u_min), py::float_(Spec::Default{}.u_max)});
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::state_feedback_config), sig)
      .def_property_readonly("nx", [](py::handle h) { return sizes_of(self<C>(h)).nx; }, "States (from A).")
      .def_property_readonly("nu", [](py::handle h) { return sizes_of(self<C>(h)).nu; }, "Inputs (from B).")
      .def_property_readonly("ny", [](py::handle h) { return sizes_of(self<C>(h)).ny; }, "Outputs (from C).");
  sig.def_init(cls, &adopting<S>);
  def_contract(cls)
      .def("step", guard(&S::step<false>), py::arg("y"), py::arg("x_ref"), py::arg("u_ff"),
           "Observer form: u = clamp(u_ff - K (x_hat - x_ref)), then x_hat = A x_hat + B u + L (y - C x_hat); "
           "returns u, a new (nu,) array.")
      .def("step_state", guard(&S::step<true>), py::arg("x"), py::arg("x_ref"), py::arg("u_ff"),
           "Measured-state form: u = clamp(u_ff - K (x - x_ref)), x_hat = x; returns u (nu,).")
      .def("run", guard(&S::run), py::arg("Y"), py::arg("XR"), py::arg("UFF"),
           "Observer form over (T, ny), (T, nx), (T, nu) records -> U (T, nu); bit for bit T step() calls.")
      .def("reset", guard(&S::reset), py::arg("x0") = py::none(),
           "x_hat = x0 (zeros when None), k = 0, fault cleared, u = clamp(0, u_min, u_max).")
      .def_property_readonly("x_hat", guard(&S::x_hat), "State estimate (nx,).")
      .def_property_readonly("u", guard(&S::u), "Last applied input (nu,).")
      .def_property_readonly("k", FLEXCTL_CORE(S, c.k()), "Good steps since reset().")
      .def_property_readonly("bound", [](py::handle h) { (void)self<S>(h); return Any::bound(); },
                             "sqrt(max) / 64: the largest |entry|, |input| and |state| accepted.")
      .def_property_readonly("nx", guard(&S::nx), "States.")
      .def_property_readonly("nu", guard(&S::nu), "Inputs.")
      .def_property_readonly("ny", guard(&S::ny), "Measured outputs.");
  def_cpp(cls, "{nx}, {nu}, {ny}", {"nx", "nu", "ny"});
}

}  // namespace flexctl_py

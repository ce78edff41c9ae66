// Binding of flexctl::StateFeedback<double, NX, NU, NY>, chosen at configure() from the shapes of
// A, B and C: the exact StateFeedback<double, nx, 1, 1> for the common single-input single-output
// case (nu = ny = 1, nx = 1..8), one bounded-capacity StateFeedback<double, 8, 2, 2> for every other
// nx = 1..8, nu = 1..2, ny = 1..2. The Config is kept
// zero-padded to the capacity; the padded instantiation runs on it as is: the padded states
// start at 0 and stay 0 (their rows of A, B and L are 0), the padded inputs and outputs only meet
// zero columns, and every added term of the index-order sums is an exact +0, so the first nx / nu
// components are those of the exact instantiation (up to the sign of a zero).
#include <algorithm>
#include <limits>
#include <memory>
#include <string>

#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
#include "flexctl/state_feedback.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxX = 8, kMaxU = 2, kMaxY = 2;
using Any = flexctl::StateFeedback<double, kMaxX, kMaxU, kMaxY>;  // the padded capacity; kFields as every size
using CC = Any::Config;
constexpr const char* kMats[] = {"A", "B", "C", "K", "L"};
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Config {
  static constexpr const char* kName = "StateFeedback.Config";
  CC c;
  int nx = 1, nu = 1, ny = 1;

  static Config defaults() { return Config{}; }
  static Config make(py::handle A, py::handle B, py::handle C, py::handle K, py::handle L, py::handle u_min,
                     py::handle u_max) {
    Config k;
    k.set_shapes(A, B, C, K, L);
    k.c.u_min = real(u_min, "u_min");
    k.c.u_max = real(u_max, "u_max");
    return k;
  }

  // (rows, cols) of matrix f for the sizes in force.
  void dims(int f, int& r, int& c) const {
    const int rc[5][2] = {{nx, nx}, {nx, nu}, {ny, nx}, {nu, nx}, {nx, ny}};
    r = rc[f][0], c = rc[f][1];
  }
  // Sizes from the arrays (A square; 1-D B, C, K, L are NU = 1 / NY = 1 vectors), the first
  // inconsistent matrix in the order A, B, C, K, L named; then the entries copied, padded with 0.
  void set_shapes(py::handle A, py::handle B, py::handle C, py::handle K, py::handle L) {
    const RealArray a[5] = {real_array(A, "A"), real_array(B, "B"), real_array(C, "C"), real_array(K, "K"),
                            real_array(L, "L")};
    auto bad = [&](int f, const std::string& want) {
      raise_value(kMats[f], "expected " + want + ", got shape " + shape_str(a[f].ndim, a[f].shape));
    };
    if (!(a[0].ndim == 2 && a[0].shape[0] == a[0].shape[1] && a[0].shape[0] >= 1 && a[0].shape[0] <= kMaxX))
      bad(0, "a square (nx, nx) array with 1 <= nx <= 8");
    const py::ssize_t n = a[0].shape[0];
    const std::string ns = std::to_string(n);
    py::ssize_t m = 0, p = 0;
    if (a[1].is(n)) m = 1;
    else if (a[1].ndim == 2 && a[1].shape[0] == n && a[1].shape[1] >= 1 && a[1].shape[1] <= kMaxU) m = a[1].shape[1];
    else bad(1, "shape (" + ns + ",) or (" + ns + ", nu) with 1 <= nu <= 2");
    if (a[2].is(n)) p = 1;
    else if (a[2].ndim == 2 && a[2].shape[1] == n && a[2].shape[0] >= 1 && a[2].shape[0] <= kMaxY) p = a[2].shape[0];
    else bad(2, "shape (" + ns + ",) or (ny, " + ns + ") with 1 <= ny <= 2");
    if (!((m == 1 && a[3].is(n)) || a[3].is(m, n))) bad(3, "shape (" + std::to_string(m) + ", " + ns + ")" + (m == 1 ? " or (" + ns + ",)" : ""));
    if (!((p == 1 && a[4].is(n)) || a[4].is(n, p))) bad(4, "shape (" + ns + ", " + std::to_string(p) + ")" + (p == 1 ? " or (" + ns + ",)" : ""));
    nx = static_cast<int>(n), nu = static_cast<int>(m), ny = static_cast<int>(p);
    for (int f = 0; f < 5; ++f) copy_in(f, a[f]);
  }
  template <class M>
  static void fill(M& dst, const double* src, int r, int c) {
    dst.setZero();
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) dst(i, j) = src[i * c + j];
  }
  void copy_in(int f, const RealArray& a) {
    int r, cols;
    dims(f, r, cols);
    switch (f) {
      case 0: fill(c.A, a.data, r, cols); break;
      case 1: fill(c.B, a.data, r, cols); break;
      case 2: fill(c.C, a.data, r, cols); break;
      case 3: fill(c.K, a.data, r, cols); break;
      default: fill(c.L, a.data, r, cols); break;
    }
  }
  template <class M>
  static py::array get(const M& src, int r, int cols) {
    py::array out = new_f64(r, cols);
    double* o = data_of(out);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < cols; ++j) o[i * cols + j] = src(i, j);
    return out;
  }
  py::array matrix(int f) const {
    int r, cols;
    dims(f, r, cols);
    switch (f) {
      case 0: return get(c.A, r, cols);
      case 1: return get(c.B, r, cols);
      case 2: return get(c.C, r, cols);
      case 3: return get(c.K, r, cols);
      default: return get(c.L, r, cols);
    }
  }
  // A matrix assigned on its own keeps the sizes: the shape must be the one in force.
  void set_matrix(int f, py::handle v) {
    const RealArray a = real_array(v, kMats[f]);
    int r, cols;
    dims(f, r, cols);
    const bool vec = (f == 1 || f == 3) ? nu == 1 : (f == 2 || f == 4) ? ny == 1 : false;
    if (!(a.is(r, cols) || (vec && a.is(nx))))
      raise_value(kMats[f], "expected shape (" + std::to_string(r) + ", " + std::to_string(cols) + ") (the sizes in force; "
                            "a new Config changes them), got " + shape_str(a.ndim, a.shape));
    copy_in(f, a);
  }
};

/// Instantiation I: the exact StateFeedback<double, I + 1, 1, 1> for I < kMaxX, the padded capacity after.
template <int I>
using CoreAt = std::conditional_t<(I < kMaxX), flexctl::StateFeedback<double, I + 1, 1, 1>, Any>;
/// The sizes of a core (NX, NU, NY).
template <class Core>
constexpr int kNX = Core::State::RowsAtCompileTime;
template <class Core>
constexpr int kNU = Core::Input::RowsAtCompileTime;
template <class Core>
constexpr int kNY = Core::Output::RowsAtCompileTime;

class Feedback : public SizedOver<kMaxX + 1, CoreAt> {
 public:
  static constexpr const char* kName = "StateFeedback";
  static std::unique_ptr<Feedback> make(py::handle A, py::handle B, py::handle C, py::handle K, py::handle L,
                                        py::handle lo, py::handle hi) {
    auto s = std::make_unique<Feedback>();
    s->adopt(Config::make(A, B, C, K, L, lo, hi));
    return s;
  }
  static PyResult validate(py::handle c) { return result_of<Any>(Any::validate(arg_of<Config>(c, "config").c)); }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) {  // the leading blocks of the padded Config
    Sized::adopt<Any>(k.nu == 1 && k.ny == 1 ? k.nx - 1 : kMaxX, [&](auto tag) {
      using Core = typename decltype(tag)::type;
      constexpr int NX = kNX<Core>, NU = kNU<Core>, NY = kNY<Core>;
      typename Core::Config c;
      c.A = k.c.A.template topLeftCorner<NX, NX>(), c.B = k.c.B.template topLeftCorner<NX, NU>();
      c.C = k.c.C.template topLeftCorner<NY, NX>(), c.K = k.c.K.template topLeftCorner<NU, NX>();
      c.L = k.c.L.template topLeftCorner<NX, NY>(), c.u_min = k.c.u_min, c.u_max = k.c.u_max;
      return c;
    });
    nx_ = k.nx, nu_ = k.nu, ny_ = k.ny;
  }
  Config config() const {
    Config k{CC{}, nx_, nu_, ny_};
    visit([&](const auto& core) {
      using Core = std::decay_t<decltype(core)>;
      constexpr int NX = kNX<Core>, NU = kNU<Core>, NY = kNY<Core>;
      const typename Core::Config& c = core.config();
      k.c.A.template topLeftCorner<NX, NX>() = c.A, k.c.B.template topLeftCorner<NX, NU>() = c.B;
      k.c.C.template topLeftCorner<NY, NX>() = c.C, k.c.K.template topLeftCorner<NU, NX>() = c.K;
      k.c.L.template topLeftCorner<NX, NY>() = c.L, k.c.u_min = c.u_min, k.c.u_max = c.u_max;
    });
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
      const auto xref = Core::State::Map(xv);
      const auto ff = Core::Input::Map(uv);
      if constexpr (Measured)
        return vec(c.step_state(Core::State::Map(yv), xref, ff).data(), nu_);
      else
        return vec(c.step(Core::Output::Map(yv), xref, ff).data(), nu_);
    });
  }
  py::array run(py::handle Y, py::handle XR, py::handle UFF) {
    const Records<3> r({Y, XR, UFF}, {"Y", "XR", "UFF"}, {ny_, nx_, nu_});
    py::array res = new_f64(r.T, nu_);
    double* o = data_of(res);
    visit([&](auto& c) {
      using Core = std::decay_t<decltype(c)>;
      // an exact instantiation: row lengths known at compile time
      constexpr bool exact = kNU<Core> == 1 && kNY<Core> == 1;
      const int nx = exact ? kNX<Core> : nx_, nu = exact ? 1 : nu_, ny = exact ? 1 : ny_;
      batch(*this, r.T * nx, [&] {
        typename Core::Output yv = Core::Output::Zero();
        typename Core::State xv = Core::State::Zero();
        typename Core::Input uv = Core::Input::Zero();
        for (py::ssize_t t = 0; t < r.T; ++t) {
          std::copy_n(r.row(0, t, ny), ny, yv.data());
          std::copy_n(r.row(1, t, nx), nx, xv.data());
          std::copy_n(r.row(2, t, nu), nu, uv.data());
          const auto& u = c.step(yv, xv, uv);
          std::copy(u.data(), u.data() + nu, o + t * nu);
        }
      });
    });
    return res;
  }
  void reset(py::handle x0) {
    if (x0.is_none()) return visit([](auto& c) { c.reset(); });
    double x[kMaxX] = {};
    vector_arg(x0, "x0", nx_, x);
    if (!visit([&](auto& c) { return c.reset(std::decay_t<decltype(c)>::State::Map(x)); }))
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

void bind_state_feedback(py::module_& m) {
  using C = Config;
  using S = Feedback;
  auto cls = bind_class<S>(m, "StateFeedback", doc::state_feedback);
  auto cfg = bind_class<C>(cls, "Config", doc::state_feedback_config);
  def_config_repr<Any>(cfg);
  const Signature<5, 7> sig{{"A", "B", "C", "K", "L", "u_min", "u_max"}, {py::float_(-kInf), py::float_(kInf)}};
  cfg.def(FLEXCTL_INIT(&C::defaults));
  sig.def_init(cfg, &C::make);
  for (int f = 0; f < 5; ++f)
    cfg.def_property(
        kMats[f], [f](py::handle h) { return self<C>(h).matrix(f); },
        [f](py::handle h, py::handle v) { self<C>(h).set_matrix(f, v); }, Any::kFields[f].rule);
  def_real(cfg, "u_min", &C::c, &CC::u_min, "Lower limit of every input.");
  def_real(cfg, "u_max", &C::c, &CC::u_max, "Upper limit of every input.");
  cfg.def_property_readonly("nx", [](py::handle h) { return self<C>(h).nx; }, "States (from A).")
      .def_property_readonly("nu", [](py::handle h) { return self<C>(h).nu; }, "Inputs (from B).")
      .def_property_readonly("ny", [](py::handle h) { return self<C>(h).ny; }, "Outputs (from C).");

  sig.def_init(cls, &S::make);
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
  sig.install_fast<&S::make>(cls);
}

}  // namespace flexctl_py

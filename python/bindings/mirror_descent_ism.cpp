// Binding of flexctl::MirrorDescentIsm<double, N> (runtime loss) for N = 1..3, chosen by `n` at construction.
#include <algorithm>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>

#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
#include "flexctl/mirror_descent_ism.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxN = 3;
using Any = flexctl::MirrorDescentIsm<double, 1>;  // kFields is the same for every N
using CC = flexctl::MirrorDescentIsmConfig<double>;
struct Real { const char* name; double CC::*m; };
constexpr Real kReals[] = {{"dt", &CC::dt}, {"radius", &CC::radius}, {"theta", &CC::theta}, {"c0", &CC::c0},
                           {"c1", &CC::c1}, {"c2", &CC::c2}, {"rho", &CC::rho}, {"eps", &CC::eps},
                           {"boundary", &CC::boundary}, {"u_min", &CC::u_min}, {"u_max", &CC::u_max}};
constexpr const char* kInputs[] = {"x1", "x2", "x1_ref", "x2_ref", "x2_ref_dot"};
constexpr const char* kBatch[] = {"X1", "X2", "X1R", "X2R", "X2RD"};

struct Config {
  static constexpr const char* kName = "MirrorDescentIsm.Config";
  CC c;
  int n = 3;

  static Config defaults() { return Config{}; }
  static Config make(py::handle dt, py::handle radius, py::handle theta, py::handle c0, py::handle c1, py::handle c2,
                     py::handle rho, py::handle loss, py::handle eps, py::handle boundary, py::handle u_min,
                     py::handle u_max, py::handle n) {
    Config k;
    const py::handle v[] = {dt, radius, theta, c0, c1, c2, rho, eps, boundary, u_min, u_max};
    for (int f = 0; f < 11; ++f) k.c.*kReals[f].m = real(v[f], kReals[f].name);
    k.set_loss(loss);
    k.set_n(n);
    return k;
  }
  const char* loss() const { return c.loss == flexctl::Loss::Eps ? "eps" : "l1"; }
  void set_loss(py::handle v) {
    if (!PyUnicode_Check(v.ptr())) raise_type("loss", "expected 'l1' or 'eps'", v);
    const std::string s = py::str(v);
    if (s != "l1" && s != "eps") raise_value("loss", "must be 'l1' or 'eps', got '" + s + "'");
    c.loss = s == "eps" ? flexctl::Loss::Eps : flexctl::Loss::L1;
  }
  int get_n() const { return n; }
  void set_n(py::handle v) {
    const std::int64_t m = index(v, "n");
    if (m < 1 || m > kMaxN) raise_value("n", "expected 1 <= n <= 3 (the sizes _core instantiates), got " + std::to_string(m));
    n = static_cast<int>(m);
  }
};

template <int I>
using CoreAt = flexctl::MirrorDescentIsm<double, I + 1>;
template <class V>
constexpr int kN = V::RowsAtCompileTime;

class Ism : public SizedOver<kMaxN, CoreAt> {
 public:
  static constexpr const char* kName = "MirrorDescentIsm";
  static std::unique_ptr<Ism> make(py::handle dt, py::handle r, py::handle th, py::handle c0, py::handle c1,
                                   py::handle c2, py::handle rho, py::handle loss, py::handle eps, py::handle b,
                                   py::handle lo, py::handle hi, py::handle n) {
    auto s = std::make_unique<Ism>();
    s->adopt(Config::make(dt, r, th, c0, c1, c2, rho, loss, eps, b, lo, hi, n));
    return s;
  }
  static PyResult validate(py::handle c) { return result_of<Any>(Any::validate(arg_of<Config>(c, "config").c)); }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) { Sized::adopt<Any>(k.n - 1, [&](auto) { return k.c; }); }
  int n() const { return which() + 1; }
  Config config() const { return Config{visit([](auto& c) { return c.config(); }), n()}; }
  const char* loss() const { return Config{visit([](auto& c) { return c.config(); }), 1}.loss(); }
  py::array step(py::handle x1, py::handle x2, py::handle x1r, py::handle x2r, py::handle x2rd) {
    const py::handle in[5] = {x1, x2, x1r, x2r, x2rd};
    return visit([&](auto& c) {
      using V = typename std::decay_t<decltype(c)>::Vector;
      V v[5];
      for (int i = 0; i < 5; ++i) vector_arg(in[i], kInputs[i], kN<V>, v[i].data(), false);
      return to_py(c.step(v[0], v[1], v[2], v[3], v[4]));
    });
  }
  py::array run(py::handle x1, py::handle x2, py::handle x1r, py::handle x2r, py::handle x2rd) {
    return visit([&](auto& c) {
      using V = typename std::decay_t<decltype(c)>::Vector;
      constexpr int N = kN<V>;
      const Records<5> r({x1, x2, x1r, x2r, x2rd}, kBatch, {N, N, N, N, N}, false);
      py::array out = new_f64(r.T, N);
      double* po = data_of(out);
      batch(*this, r.T * N, [&] {
        for (py::ssize_t t = 0; t < r.T; ++t) {
          const V& u = c.step(V::Map(r.row(0, t, N)), V::Map(r.row(1, t, N)), V::Map(r.row(2, t, N)),
                              V::Map(r.row(3, t, N)), V::Map(r.row(4, t, N)));
          std::copy_n(u.data(), N, po + t * N);
        }
      });
      return out;
    });
  }
  void reset() { visit([](auto& c) { c.reset(); }); }
};

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

void bind_mirror_descent_ism(py::module_& m) {
  using C = Config;
  using S = Ism;
  auto cls = bind_class<S>(m, "MirrorDescentIsm", doc::mirror_descent_ism);
  auto cfg = bind_class<C>(cls, "Config", doc::mirror_descent_ism_config);
  def_config_repr<Any>(cfg);
  py::object repr = cfg.attr("__repr__");  // n is not a core field: appended, so that the repr pastes back
  py::delattr(cfg, "__repr__");            // (a second def() would only add an overload)
  cfg.def("__repr__", [repr](py::handle h) {
    std::string r = py::str(repr(h));
    return r.insert(r.size() - 1, ", n=" + std::to_string(self<C>(h).n));
  });
  const Signature<7, 13> sig{{"dt", "radius", "theta", "c0", "c1", "c2", "rho", "loss", "eps", "boundary", "u_min",
                              "u_max", "n"},
                             {py::str("l1"), py::float_(0.0), py::float_(0.0), py::float_(-kInf), py::float_(kInf),
                              py::int_(3)}};
  cfg.def(FLEXCTL_INIT(&C::defaults));
  sig.def_init(cfg, &C::make);
  cfg.def_property("loss", guard(&C::loss), guard(&C::set_loss), "'l1' or 'eps' (eq. 8).")
      .def_property("n", guard(&C::get_n), guard(&C::set_n), "Number of coordinates, 1..3.");
  for (const Real& f : kReals) def_real(cfg, f.name, &C::c, f.m, Any::kFields[&f - kReals + (&f - kReals >= 7)].rule);

  sig.def_init(cls, &S::make);
  def_contract(cls)
      .def("step", guard(&S::step), py::arg("x1"), py::arg("x2"), py::arg("x1_ref"), py::arg("x2_ref"),
           py::arg("x2_ref_dot"), "One step on (n,) arrays; returns u, a new (n,) array.")
      .def("run", guard(&S::run), py::arg("X1"), py::arg("X2"), py::arg("X1R"), py::arg("X2R"), py::arg("X2RD"),
           "Whole (T, n) arrays, time first -> U (T, n); bit for bit T step() calls.")
      .def("reset", guard(&S::reset), "Forget the past: k = 0, zeta = 0, u = clamp(0, u_min, u_max).")
      .def_property_readonly("u", FLEXCTL_CORE(S, c.u()), "Last applied input (n,).")
      .def_property_readonly("s", FLEXCTL_CORE(S, c.s()), "Last sliding variable s (sec. 4.1), (n,).")
      .def_property_readonly("zeta", FLEXCTL_CORE(S, c.zeta()), "Integral of the loss subgradient (eq. 11), (n,).")
      .def_property_readonly("eta", FLEXCTL_CORE(S, c.eta()), "theta d2(0) + d1(0) of the first good step, (n,).")
      .def_property_readonly("loss", guard(&S::loss), "'l1' or 'eps'.")
      .def_property_readonly("t", FLEXCTL_CORE(S, c.t()), "Time of the next step, k dt.")
      .def_property_readonly("k", FLEXCTL_CORE(S, c.k()), "Good steps since reset().")
      .def_property_readonly("initial_status", FLEXCTL_CORE(S, c.initial_result().status),
                             "Status.OutOfRange (field radius) when the first step had ||eta|| > radius (eq. 19).")
      .def_property_readonly("input_bound", FLEXCTL_CORE(S, c.input_bound()), "Largest |input| a step accepts.")
      .def_property_readonly("n", guard(&S::n), "Number of coordinates.");
  sig.install_fast<&S::make>(cls);
}

}  // namespace flexctl_py

// Binding of flexctl::Preisach<double, 128, 64> and flexctl::Cnia<double>.
#include <algorithm>
#include <limits>
#include <memory>
#include <string>

#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
#include "flexctl/cnia.hpp"
#include "flexctl/preisach.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxGrid = 128;
constexpr int kMaxMemory = 64;
using Core = flexctl::Preisach<double, kMaxGrid, kMaxMemory>;
using Inverse = flexctl::Cnia<double>;

py::array vector_of(int n, double (*get)(const Core&, int), const Core& c) {
  py::array a = new_f64(n);
  for (int k = 0; k < n; ++k) data_of(a)[k] = get(c, k);
  return a;
}

/// a 1-D real array (name) -> a new array of f(sample) (the batch loop runs without the GIL)
template <class W, class F>
py::array batch_1d(W& w, py::handle x, const char* name, F&& f) {
  const RealArray in = real_array(x, name);
  if (in.ndim != 1) raise_value(name, "expected a 1-D array, got shape " + shape_str(in.ndim, in.shape));
  py::array y = new_f64(1, &in.size, name);
  double* out = data_of(y);
  batch(w, in.size, [&] {
    for (py::ssize_t i = 0; i < in.size; ++i) out[i] = f(in.data[i]);
  });
  return y;
}

struct Config {
  static constexpr const char* kName = "Preisach.Config";
  Core::Config c;

  py::array everett() const {
    py::array a = new_f64(c.grid, c.grid);
    for (int i = 0; i < c.grid; ++i) std::copy_n(&c.everett[i * kMaxGrid], c.grid, data_of(a) + i * c.grid);
    return a;
  }
  void set_everett(py::handle v) {
    const RealArray a = real_array(v, "everett");
    if (a.ndim != 2 || a.shape[0] != a.shape[1])
      raise_value("everett", "expected a square (G, G) array, got shape " + shape_str(a.ndim, a.shape));
    if (a.shape[0] > kMaxGrid)
      raise_value("everett", std::string(flexctl::to_string(flexctl::Status::TooLong)) + " (" + Core::kFields[0].rule +
                                 "); G = " + std::to_string(a.shape[0]) + " > " + std::to_string(kMaxGrid));
    c.grid = static_cast<int>(a.shape[0]);
    c.everett.fill(0.0);
    for (int i = 0; i < c.grid; ++i) std::copy_n(a.data + i * c.grid, c.grid, &c.everett[i * kMaxGrid]);
  }
  py::object max_memory() const { return py::int_(c.max_memory); }
  void set_max_memory(py::handle v) {
    c.max_memory = v.is_none() ? kMaxMemory : static_cast<int>(std::min<std::int64_t>(index(v, "max_memory"), 1 << 30));
  }
  static Config defaults() { return Config{}; }
  static Config make(py::handle e, py::handle lo, py::handle hi, py::handle mm) {
    Config k;
    k.set_everett(e), k.c.u_min = real(lo, "u_min"), k.c.u_max = real(hi, "u_max"), k.set_max_memory(mm);
    return k;
  }
};

class Preisach : public Sized<Core> {  // 128 KiB of table: on the heap
 public:
  static constexpr const char* kName = "Preisach";
  static std::unique_ptr<Preisach> make(py::handle e, py::handle lo, py::handle hi, py::handle mm) {
    auto p = std::make_unique<Preisach>();
    p->adopt(Config::make(e, lo, hi, mm));
    return p;
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  static PyResult validate(py::handle c) { return result_of<Core>(Core::validate(arg_of<Config>(c, "config").c)); }
  void adopt(const Config& c) { Sized::adopt<Core>(0, [&](auto) -> const Core::Config& { return c.c; }); }
  Config config() const { return Config{core().config()}; }
  double apply(py::handle u) { return core().apply(real(u, "u")); }
  double trial(py::handle u) const { return core().trial(real(u, "u")); }
  py::array run(py::handle u) { return batch_1d(*this, u, "u", [this](double v) { return core().apply(v); }); }
  void reset(py::handle u0) { u0.is_none() ? core().reset() : core().reset(real(u0, "u0")); }
  py::array memory() const {
    return vector_of(core().memory_length(), [](const Core& c, int k) { return c.memory(k); }, core());
  }
};

struct CniaConfig {
  static constexpr const char* kName = "Cnia.Config";
  Inverse::Config c;
  static CniaConfig defaults() { return CniaConfig{}; }
  static CniaConfig make(py::handle eps, py::handle rel_eps, py::handle max_iterations) {
    if (!eps.is_none() && !rel_eps.is_none()) raise_value("eps", "give eps or rel_eps, not both");
    CniaConfig k;
    k.c.eps = eps.is_none() ? 0.0 : real(eps, "eps");
    k.c.rel_eps = !eps.is_none() ? 0.0 : rel_eps.is_none() ? 0.002 : real(rel_eps, "rel_eps");
    k.c.max_iterations = static_cast<int>(std::min<std::int64_t>(index(max_iterations, "max_iterations"), 1 << 30));
    return k;
  }
  int max_iterations() const { return c.max_iterations; }
  void set_max_iterations(py::handle v) {
    c.max_iterations = static_cast<int>(std::min<std::int64_t>(index(v, "max_iterations"), 1 << 30));
  }
};

class Cnia : public Single<Inverse> {
 public:
  static constexpr const char* kName = "Cnia";
  static std::unique_ptr<Cnia> make(py::handle model, py::handle eps, py::handle rel, py::handle it) {
    (void)arg_of<Preisach>(model, "model");
    auto c = std::make_unique<Cnia>();
    c->model_ = py::reinterpret_borrow<py::object>(model);
    c->adopt(CniaConfig::make(eps, rel, it));
    return c;
  }
  void configure(py::handle c) {  // then reset(), the model's state included
    const Lease<Preisach> m = model();  // first: refused with nothing changed while another call holds the model
    adopt(arg_of<CniaConfig>(c, "config"));
    (*m).core().reset();
  }
  static PyResult validate(py::handle c) { return result_of<Inverse>(Inverse::validate(arg_of<CniaConfig>(c, "config").c)); }
  void adopt(const CniaConfig& c) { raise_if_rejected<Inverse>(core_.configure(c.c)); }
  CniaConfig config() const { return CniaConfig{core_.config()}; }
  double step(py::handle f) {
    const double fd = real(f, "f_d");
    return core_.step((*model()).core(), fd);
  }
  py::array run(py::handle f) {
    const Lease<Preisach> m = model();  // held: no conversion of f_d may reconfigure it
    struct Busy {  // the model is written too: no other thread may read it meanwhile
      Preisach& m;
      explicit Busy(Preisach& p) : m(p) { m.busy = true; }
      ~Busy() { m.busy = false; }
    } busy{*m};
    return batch_1d(*this, f, "f_d", [this, &m](double v) { return core_.step((*m).core(), v); });
  }
  void reset(py::handle u0) {
    (*model()).reset(u0);
    core_.reset();
  }
  double tolerance() { return core_.tolerance(self<Preisach>(model_).core()); }
  py::object model_object() const { return model_; }

 private:
  /// The model, held for a call that writes it (refused while a run() or a call of its own holds it).
  Lease<Preisach> model() const { return Lease<Preisach>(model_); }
  py::object model_;
};

}  // namespace

void bind_preisach(py::module_& m) {
  using C = Config;
  using P = Preisach;
  auto cls = bind_class<P>(m, "Preisach", doc::preisach);
  auto cfg = bind_class<C>(cls, "Config", doc::preisach_config);
  def_config_repr<Core>(cfg);
  const Signature<3, 4> sig{{"everett", "u_min", "u_max", "max_memory"}, {py::none()}};
  cfg.def(FLEXCTL_INIT(&C::defaults));
  sig.def_init(cfg, &C::make);
  cfg.def_property("everett", guard(&C::everett), guard(&C::set_everett), "Everett table E(u_i, u_j), (G, G).")
      .def_property("max_memory", guard(&C::max_memory), guard(&C::set_max_memory), "Stored extrema before merging.");
  def_real(cfg, "u_min", &C::c, &Core::Config::u_min, "Lower end of the input range.");
  def_real(cfg, "u_max", &C::c, &Core::Config::u_max, "Upper end of the input range.");

  sig.def_init(cls, &P::make);
  def_contract(cls, "then reset()", "True when the last input was not finite.")
      .def("apply", guard(&P::apply), py::arg("u"), "Apply input u (clamped to [u_min, u_max]); returns the output.")
      .def("step", guard(&P::apply), py::arg("u"), "Same as apply() (the controller contract's name).")
      .def("trial", guard(&P::trial), py::arg("u"), "The output apply(u) would give, without changing the state.")
      .def("run", guard(&P::run), py::arg("u"), "apply() over a 1-D array; returns the outputs.")
      .def("reset", guard(&P::reset), py::arg("u0") = py::none(),
           "Negative saturation, then apply(u0) when u0 is given (a non-finite u0 faults).")
      .def_property_readonly("output", FLEXCTL_CORE(P, c.output()), "Last output y (held while faulted).")
      .def_property_readonly("input", FLEXCTL_CORE(P, c.input()), "Current (clamped) input u.")
      .def_property_readonly("memory", guard(&P::memory), "Stored alternating extrema s_1.. (maxima first), a copy.")
      .def_property_readonly("merges", FLEXCTL_CORE(P, c.merges()), "Inner loops merged away by a full memory.")
      .def_property_readonly("span", FLEXCTL_CORE(P, c.span()), "E_T = E(u_max, u_min): outputs in [-span, span].")
      .def_property_readonly("u_min", FLEXCTL_CORE(P, c.u_min()), "Lower end of the input range.")
      .def_property_readonly("u_max", FLEXCTL_CORE(P, c.u_max()), "Upper end of the input range.");

  using K = CniaConfig;
  using I = Cnia;
  auto inv = bind_class<I>(m, "Cnia", doc::cnia);
  auto icfg = bind_class<K>(inv, "Config", doc::cnia_config);
  def_config_repr<Inverse>(icfg);
  const Signature<0, 3> isig{{"eps", "rel_eps", "max_iterations"}, {py::none(), py::none(), py::int_(60)}};
  const Signature<1, 4> csig{{"model", "eps", "rel_eps", "max_iterations"}, {py::none(), py::none(), py::int_(60)}};
  icfg.def(FLEXCTL_INIT(&K::defaults));
  isig.def_init(icfg, &K::make);
  icfg.def_property("max_iterations", guard(&K::max_iterations), guard(&K::set_max_iterations), "Evaluation cap.");
  def_real(icfg, "eps", &K::c, &Inverse::Config::eps, "Absolute tolerance (0: rel_eps is used).");
  def_real(icfg, "rel_eps", &K::c, &Inverse::Config::rel_eps, "Tolerance as a fraction of the span 2 E_T.");

  csig.def_init(inv, &I::make, py::keep_alive<1, 2>());
  def_contract(inv, "then reset(), the model's state too", "True when the last f_d was not finite.")
      .def("step", guard(&I::step), py::arg("f_d"), "Invert one desired output, commit it to the model; returns u.")
      .def("run", guard(&I::run), py::arg("f_d"), "step() over a 1-D array; returns the inputs u.")
      .def("reset", guard(&I::reset), py::arg("u0") = py::none(), "model.reset(u0), and clear the counters.")
      .def_property_readonly("model", guard(&I::model_object), "The Preisach model inverted (and written).")
      .def_property_readonly("tolerance", guard(&I::tolerance), "eps, or rel_eps * 2 * model.span.")
      .def_property_readonly("iterations", FLEXCTL_CORE(I, c.iterations()), "Model evaluations of the last step.")
      .def_property_readonly("saturated", FLEXCTL_CORE(I, c.saturated()), "Last f_d was out of reach.")
      .def_property_readonly("converged", FLEXCTL_CORE(I, c.converged()), "Last step met the tolerance.");
}

}  // namespace flexctl_py

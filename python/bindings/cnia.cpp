// Binding of flexctl::Cnia<double>, the inverse of a bound Preisach model (preisach.hpp).
#include <memory>

#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/cnia.hpp"
#include "preisach.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

using Core = flexctl::Cnia<double>;
using preisach::Preisach;

struct Spec {
  static constexpr const char* kName = "Cnia.Config";
  static constexpr const char* kSizeFrom = "";
  using Core = flexctl_py::Core;
  using Default = Core::Config;
  static constexpr std::array<Field, 3> kFields{{
      Field::real("eps", "Absolute tolerance (0: rel_eps is used).").none_is(0.0),
      Field::real("rel_eps", "Tolerance as a fraction of the span 2 E_T.").none_is(Core::Config{}.rel_eps),
      Field::count("max_iterations", "Evaluation cap.", 0),
  }};
  template <class C>
  static auto members(C& c) { return std::tie(c.eps, c.rel_eps, c.max_iterations); }
  /// One tolerance: eps, or rel_eps (its default when neither is given).
  static constexpr int kEps = 0, kRel = 1;  // checked below: the fields' order
  static void check_given(const py::handle* h) {
    if (!h[kEps].is_none() && !h[kRel].is_none()) raise_value("eps", "give eps or rel_eps, not both");
  }
  static void after_make(Mirror<Spec>& k, const py::handle* h) {
    if (!h[kEps].is_none()) k.f[kRel].v.assign(1, 0.0);
  }
};
using Config = Mirror<Spec>;
static_assert(Config::index("eps") == Spec::kEps && Config::index("rel_eps") == Spec::kRel, "Spec's indices");

class Cnia : public Tuned<Single<Core>, Spec, Core> {
 public:
  static constexpr const char* kName = "Cnia";
  static std::unique_ptr<Cnia> make(py::handle model, py::handle eps, py::handle rel, py::handle it) {
    (void)arg_of<Preisach>(model, "model");
    auto c = std::make_unique<Cnia>();
    c->model_ = py::reinterpret_borrow<py::object>(model);
    const py::handle h[] = {eps, rel, it};
    c->adopt(Config::make(h));
    return c;
  }
  void configure(py::handle c) {  // then reset(), the model's state included
    const Lease<Preisach> m = model();  // first: refused with nothing changed while another call holds the model
    adopt(arg_of<Config>(c, "config"));
    (*m).core().reset();
  }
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

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* cnia = R"doc(
Continuous numerical inversion (CNIA) of a :class:`Preisach` model.

Finds ``u`` in ``[u_min, u_max]`` with ``|Gamma(u) - f_d| <= tol`` (Xu & Meckl [1]_, eq. 2) from the
model's current memory, by Illinois regula falsi (bisection when the secant point leaves the bracket)
on the monotone reversal branch ``[u0, u_max]`` (``f_d`` above the output) or ``[u_min, u0]``, at most
``max_iterations`` model evaluations; then commits ``u`` to the model (``model.output`` follows).

Parameters
----------
model : Preisach
    The model inverted; kept alive and written by every step.
eps : float, optional
    Absolute tolerance in output units (> 0).
rel_eps : float, optional
    Tolerance as a fraction of the output span ``2 E_T`` (default 0.002, the 0.2 % of the paper).
    Give ``eps`` or ``rel_eps``, not both.
max_iterations : int
    Cap on model evaluations per step, 1..200.

Notes
-----
A desired output beyond the reachable range returns u_max or u_min with ``saturated`` set. A
non-finite ``f_d`` commits nothing, returns ``model.input`` and sets ``fault``. With a full memory the
next reversal merges an inner loop, so the branch may jump at u0 and miss ``f_d``: the search then ends
at the cap with ``converged`` False. ``reset(u0)`` resets the model too.

References
----------
.. [1] Y. Xu, P. H. Meckl, robust time-optimal command shaping of piezoelectric actuators for STM
   scanning, with the continuous numerical inversion algorithm (CNIA), eq. 2.
)doc";

inline constexpr const char* cnia_config = R"doc(
Cnia configuration: ``Config(eps=None, rel_eps=None, max_iterations=60)`` as the constructor.

Fields read and write: ``eps`` (0: use ``rel_eps``), ``rel_eps``, ``max_iterations``.
)doc";

}  // namespace doc

void bind_cnia(py::module_& m) {
  using C = Config;
  using I = Cnia;
  auto cls = bind_class<I>(m, "Cnia", doc::cnia);
  const py::object dflt[] = {py::none(), py::none(), py::int_(Core::Config{}.max_iterations)};
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::cnia_config), signature_of<Spec, 0>({dflt[0], dflt[1], dflt[2]}));
  const Signature<1, 4> sig{{"model", "eps", "rel_eps", "max_iterations"}, {dflt[0], dflt[1], dflt[2]}};
  sig.def_init(cls, &I::make, py::keep_alive<1, 2>());
  def_contract(cls, "then reset(), the model's state too", "True when the last f_d was not finite.")
      .def("step", guard(&I::step), py::arg("f_d"), "Invert one desired output, commit it to the model; returns u.")
      .def("run", guard(&I::run), py::arg("f_d"), "step() over a 1-D array; returns the inputs u.")
      .def("reset", guard(&I::reset), py::arg("u0") = py::none(), "model.reset(u0), and clear the counters.")
      .def_property_readonly("model", guard(&I::model_object), "The Preisach model inverted (and written).")
      .def_property_readonly("tolerance", guard(&I::tolerance), "eps, or rel_eps * 2 * model.span.")
      .def_property_readonly("iterations", FLEXCTL_CORE(I, c.iterations()), "Model evaluations of the last step.")
      .def_property_readonly("saturated", FLEXCTL_CORE(I, c.saturated()), "Last f_d was out of reach.")
      .def_property_readonly("converged", FLEXCTL_CORE(I, c.converged()), "Last step met the tolerance.");
  def_cpp(cls, "", {}, "model");
}

}  // namespace flexctl_py

// Binding of flexctl::CommandTable<double, 65536, W> for W = 1..8, chosen at configure() from the
// table's width. Each instantiation owns its table (a heap-allocated Python object).
#include <algorithm>
#include <memory>
#include <string>

#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/command_table.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxRows = 65536;
constexpr int kMaxW = 8;
template <int W>
using CoreW = flexctl::CommandTable<double, kMaxRows, W>;
template <int I>
using CoreAt = CoreW<I + 1>;
using Any = CoreW<1>;  // kFields is the same for every width
template <class C>
constexpr int kWidth = C::width();

bool table_ok(int nd, py::ssize_t t, py::ssize_t w) {
  return (nd == 1 || nd == 2) && t >= 1 && t <= kMaxRows && w >= 1 && w <= kMaxW;
}

struct Spec {
  static constexpr const char* kName = "CommandTable.Config";
  static constexpr const char* kSizeFrom = "W from table";
  using Core = Any;
  using Default = flexctl::CommandTable<double, 1, 1>::Config;  // the core's defaults, without 512 KiB of rows
  static constexpr std::array<Field, 3> kFields{{
      Field::array("table", "a (T,) or (T, W) array of 1 <= T <= 65536 rows (one per sample), 1 <= W <= 8 columns",
                   table_ok).kept_2d('c'),
      Field::choice("end", "'hold' or 'repeat'.", {"hold", "repeat"}).enum_in_cpp("flexctl::End"),
      Field::real("dt", "Sample period, s (t = k dt)."),
  }};
  template <class C>
  static auto members(C& c) { return std::tuple_cat(std::make_tuple(counted(c.table, c.rows)), std::tie(c.end, c.dt)); }
};
using Config = Mirror<Spec>;

constexpr int kTable = Config::index("table"), kEnd = Config::index("end");
/// The instantiation: W - 1, W from the table.
int width_index(const Config& k) { return static_cast<int>(k.f[kTable].cols()) - 1; }

class Table : public Tuned<SizedOver<kMaxW, CoreAt>, Spec, Any, &width_index, true> {  // a table of up to 4 MiB
 public:
  static constexpr const char* kName = "CommandTable";
  int width() const { return which() + 1; }
  py::array step() {
    return visit([](auto& c) {
      constexpr int W = kWidth<std::decay_t<decltype(c)>>;
      py::array out = new_f64(W);
      const auto row = c.step();
      std::copy(row.data(), row.data() + W, data_of(out));
      return out;
    });
  }
  py::array run(py::handle n_obj) {
    const std::int64_t n = index(n_obj, "n");
    if (n > PY_SSIZE_T_MAX / (8 * kMaxW)) raise_value("n", "too large: the (n, W) float64 result cannot be allocated");
    return visit([&](auto& c) {
      constexpr int W = kWidth<std::decay_t<decltype(c)>>;
      py::array out = new_f64(static_cast<py::ssize_t>(n), W, "n");
      double* o = data_of(out);
      batch(*this, static_cast<py::ssize_t>(n), [&] {
        for (std::int64_t i = 0; i < n; ++i) {
          const auto row = c.step();
          std::copy(row.data(), row.data() + W, o + i * W);
        }
      });
      return out;
    });
  }
  void reset() { visit([](auto& c) { c.reset(); }); }
};

}  // namespace

// Docstrings (numpy style).
namespace doc {

inline constexpr const char* command_table = R"doc(
A fixed table of command rows played one per sample: the shaped feedforward u_ff(k) and the nominal
reference (x_ref(k), y_d(k)) of the closed loop of Xu & Meckl (Fig. 8), designed offline
(:mod:`flexctl.shaping`). No run-time input.

Parameters
----------
table : array_like, (T, W) or (T,)
    1 <= T <= 65536 rows of 1 <= W <= 8 finite values (a 1-D table is one column).
dt : float
    Sample period, s (> 0; only for ``t = k dt``).
end : {'hold', 'repeat'}, default 'hold'
    After the last row: hold it (index = min(k, T - 1)) or start again (index = k mod T).

Notes
-----
``step()`` returns row ``index`` then k += 1; ``run(n)`` is n steps, shape (n, W). ``done`` is
``end == 'hold' and k >= T``. Same definition as :class:`flexctl.reference.CommandTable`.
)doc";

inline constexpr const char* command_table_config = R"doc(
CommandTable configuration; same arguments as the constructor. ``table`` reads back as (T, W).
)doc";

}  // namespace doc

void bind_command_table(py::module_& m) {
  using C = Config;
  using T = Table;
  auto cls = bind_class<T>(m, "CommandTable", doc::command_table);
  const auto sig = signature_of<Spec, 2>({"table", "dt", "end"}, {py::str("hold")});  // dt required: before end
  def_fields<Spec>(bind_class<C>(cls, "Config", doc::command_table_config), sig)
      .def_property_readonly("rows", [](py::handle h) { return self<C>(h).f[kTable].rows(); }, "T.")
      .def_property_readonly("width", [](py::handle h) { return self<C>(h).f[kTable].cols(); }, "W.");
  sig.def_init(cls, &adopting<T>);
  def_contract(cls, "then reset()", "Always False (no run-time input).")
      .def("step", guard(&T::step), "The row `index` (W,), then k += 1.")
      .def("run", guard(&T::run), py::arg("n"), "n consecutive step()s, shape (n, W); the counter continues.")
      .def("reset", guard(&T::reset), "Back to the first row: k = 0.")
      .def_property_readonly("k", FLEXCTL_CORE(T, c.k()), "step() calls since reset().")
      .def_property_readonly("t", FLEXCTL_CORE(T, c.t()), "Time of the next step, k dt.")
      .def_property_readonly("index", FLEXCTL_CORE(T, c.index()), "The row the next step() outputs.")
      .def_property_readonly("done", FLEXCTL_CORE(T, c.done()), "end == 'hold' and k >= rows.")
      .def_property_readonly("rows", FLEXCTL_CORE(T, c.rows()), "T, the table's rows.")
      .def_property_readonly("width", guard(&T::width), "W, values per row.")
      .def_property_readonly("duration", FLEXCTL_CORE(T, static_cast<double>(c.rows()) * c.config().dt),
                             "rows * dt, s: one pass through the table.")
      .def_property_readonly("end", FLEXCTL_CORE(T, Spec::kFields[kEnd].choices[static_cast<std::size_t>(c.config().end)]),
                             "'hold' or 'repeat'.")
      .def_property_readonly("dt", FLEXCTL_CORE(T, c.config().dt), "Sample period, s.");
  def_cpp(cls, "{config.rows}, {config.width}", {"width"});  // exported with MaxRows = T
}

}  // namespace flexctl_py

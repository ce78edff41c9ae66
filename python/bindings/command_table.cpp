// Binding of flexctl::CommandTable<double, 65536, W> for W = 1..8, chosen at configure() from the
// table's width. Each instantiation owns its table (a heap-allocated Python object).
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "declare.hpp"
#include "docstrings.hpp"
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

struct Config {
  static constexpr const char* kName = "CommandTable.Config";
  std::vector<double> data;  // rows x width, row-major
  int rows = 0, width = 1;
  flexctl::End end = flexctl::End::Hold;
  double dt = 0.0;

  static Config defaults() { return Config{}; }
  static Config make(py::handle table, py::handle dt, py::handle end) {
    Config k;
    k.set_table(table);
    k.dt = real(dt, "dt");
    k.set_end(end);
    return k;
  }
  void set_table(py::handle v) {
    const RealArray a = real_array(v, "table");
    if (a.ndim != 1 && a.ndim != 2)
      raise_value("table", "expected a 1-D (T,) or 2-D (T, W) array, got shape " + shape_str(a.ndim, a.shape));
    const py::ssize_t t = a.shape[0], w = a.ndim == 2 ? a.shape[1] : 1;
    if (t < 1) raise_value("table", "expected at least one row, got shape " + shape_str(a.ndim, a.shape));
    if (t > kMaxRows)
      raise_value("table", "more than " + std::to_string(kMaxRows) + " rows (the capacity of _core), got shape " +
                               shape_str(a.ndim, a.shape));
    if (w < 1 || w > kMaxW)
      raise_value("table", "expected 1 <= W <= 8 columns, got shape " + shape_str(a.ndim, a.shape));
    data.assign(a.data, a.data + a.size);
    rows = static_cast<int>(t), width = static_cast<int>(w);
  }
  py::array table() const {
    py::array out = new_f64(rows, width);
    std::copy(data.begin(), data.end(), data_of(out));
    return out;
  }
  const char* get_end() const { return end == flexctl::End::Repeat ? "repeat" : "hold"; }
  void set_end(py::handle v) {
    if (!PyUnicode_Check(v.ptr())) raise_type("end", "expected 'hold' or 'repeat'", v);
    const std::string s = py::str(v);
    if (s != "hold" && s != "repeat") raise_value("end", "must be 'hold' or 'repeat', got '" + s + "'");
    end = s == "repeat" ? flexctl::End::Repeat : flexctl::End::Hold;
  }
  /// The core Config of the width of Tag's core (heap: up to 4 MiB).
  template <class Tag>
  auto to_core(Tag) const {
    constexpr int W = kWidth<typename Tag::type>;
    auto c = std::make_unique<typename CoreW<W>::Config>();
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < W; ++j) c->table[i][j] = data[static_cast<std::size_t>(i) * W + j];
    c->rows = static_cast<std::uint32_t>(rows);
    c->end = end;
    c->dt = dt;
    return c;
  }
  template <int W>
  static Config from_core(const typename CoreW<W>::Config& c) {
    Config k;
    k.rows = static_cast<int>(c.rows), k.width = W, k.end = c.end, k.dt = c.dt;
    k.data.resize(static_cast<std::size_t>(k.rows) * W);
    for (int i = 0; i < k.rows; ++i)
      for (int j = 0; j < W; ++j) k.data[static_cast<std::size_t>(i) * W + j] = c.table[i][j];
    return k;
  }
};

class Table : public SizedOver<kMaxW, CoreAt> {
 public:
  static constexpr const char* kName = "CommandTable";
  static std::unique_ptr<Table> make(py::handle table, py::handle dt, py::handle end) {
    auto t = std::make_unique<Table>();
    t->adopt(Config::make(table, dt, end));
    return t;
  }
  static PyResult validate(py::handle c) {
    const Config& k = arg_of<Config>(c, "config");
    return Sized::validate<Any>(k.width - 1, [&](auto tag) { return k.to_core(tag); });
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) { Sized::adopt<Any>(k.width - 1, [&](auto tag) { return k.to_core(tag); }); }
  int width() const { return which() + 1; }
  Config config() const {
    return visit([](auto& c) { return Config::from_core<kWidth<std::decay_t<decltype(c)>>>(c.config()); });
  }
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
      py::array out = new_f64(static_cast<py::ssize_t>(n), W);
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
  const char* end() const { return visit([](auto& c) { return c.config().end == flexctl::End::Repeat ? "repeat" : "hold"; }); }
};

}  // namespace

void bind_command_table(py::module_& m) {
  using C = Config;
  using T = Table;
  auto cls = bind_class<T>(m, "CommandTable", doc::command_table);
  auto cfg = bind_class<C>(cls, "Config", doc::command_table_config);
  def_config_repr<Any>(cfg);
  const Signature<2, 3> sig{{"table", "dt", "end"}, {py::str("hold")}};
  cfg.def(FLEXCTL_INIT(&C::defaults));
  sig.def_init(cfg, &C::make);
  cfg.def_property("table", guard(&C::table), guard(&C::set_table), "The (T, W) table, one row per sample.")
      .def_property("end", guard(&C::get_end), guard(&C::set_end), "'hold' or 'repeat'.")
      .def_property_readonly("rows", [](py::handle h) { return self<C>(h).rows; }, "T.")
      .def_property_readonly("width", [](py::handle h) { return self<C>(h).width; }, "W.");
  def_real(cfg, "dt", &C::dt, "Sample period, s (t = k dt).");

  sig.def_init(cls, &T::make);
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
      .def_property_readonly("end", guard(&T::end), "'hold' or 'repeat'.")
      .def_property_readonly("dt", FLEXCTL_CORE(T, c.config().dt), "Sample period, s.");
  sig.install_fast<&T::make>(cls);
}

}  // namespace flexctl_py

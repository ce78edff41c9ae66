// Binding of flexctl::CommandTable<double, 65536, W> for W = 1..8, chosen at configure() from the
// table's width. Each instantiation owns its table (a heap-allocated Python object).
#include <algorithm>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "common.hpp"
#include "docstrings.hpp"
#include "flexctl/command_table.hpp"

namespace flexctl_py {
namespace {

constexpr int kMaxRows = 65536;
constexpr int kMaxW = 8;
template <int W>
using CoreW = flexctl::CommandTable<double, kMaxRows, W>;
using Any = CoreW<1>;  // kFields is the same for every width
template <int W>
using Ptr = std::unique_ptr<CoreW<W>>;
using Cores = std::variant<Ptr<1>, Ptr<2>, Ptr<3>, Ptr<4>, Ptr<5>, Ptr<6>, Ptr<7>, Ptr<8>>;  // width = index + 1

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
  /// The core Config of width W (heap: up to 4 MiB).
  template <int W>
  std::unique_ptr<typename CoreW<W>::Config> to_core() const {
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
  /// f(integral_constant<W>) for this width.
  template <class F>
  decltype(auto) with_width(F&& f) const {
    return dispatch_size<1, kMaxW>(1, width, [&](auto, auto W) { return f(W); });
  }
  flexctl::Result validate() const {
    return with_width([&](auto W) { return CoreW<decltype(W)::value>::validate(*to_core<decltype(W)::value>()); });
  }
};

class Table : public Bound {
 public:
  static constexpr const char* kName = "CommandTable";
  static std::unique_ptr<Table> make(py::handle table, py::handle dt, py::handle end) {
    auto t = std::make_unique<Table>();
    t->adopt(Config::make(table, dt, end));
    return t;
  }
  static std::unique_ptr<Table> make_fast(PyObject* const* a) { return make(a[0], a[1], a[2]); }
  template <class F>
  decltype(auto) visit(F&& f) const { return std::visit([&](auto& p) -> decltype(auto) { return f(*p); }, *core_); }
  template <class F>
  decltype(auto) visit(F&& f) { return std::visit([&](auto& p) -> decltype(auto) { return f(*p); }, *core_); }

  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) {  // a new width is adopted only once its configuration is accepted
    k.with_width([&](auto W) {
      constexpr int w = decltype(W)::value;
      auto cc = k.to_core<w>();
      if (core_ && width() == w) return raise_if_rejected<Any>(std::get<Ptr<w>>(*core_)->configure(*cc));
      auto fresh = std::make_unique<CoreW<w>>();
      raise_if_rejected<Any>(fresh->configure(*cc));
      core_ = std::make_unique<Cores>(std::in_place_type<Ptr<w>>, std::move(fresh));
    });
  }
  int width() const { return static_cast<int>(core_->index()) + 1; }
  Config config() const {
    return visit([](auto& c) { return Config::from_core<std::decay_t<decltype(c)>::width()>(c.config()); });
  }
  bool configured() const { return core_ != nullptr; }
  py::array step() {
    return visit([](auto& c) {
      constexpr int W = std::decay_t<decltype(c)>::width();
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
      constexpr int W = std::decay_t<decltype(c)>::width();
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
  std::uint64_t k() const { return visit([](auto& c) { return c.k(); }); }
  double t() const { return visit([](auto& c) { return c.t(); }); }
  std::uint32_t index_() const { return visit([](auto& c) { return c.index(); }); }
  bool done() const { return visit([](auto& c) { return c.done(); }); }
  std::uint32_t rows() const { return visit([](auto& c) { return c.rows(); }); }
  double duration() const { return visit([](auto& c) { return static_cast<double>(c.rows()) * c.config().dt; }); }
  const char* end() const { return visit([](auto& c) { return c.config().end == flexctl::End::Repeat ? "repeat" : "hold"; }); }
  double dt() const { return visit([](auto& c) { return c.config().dt; }); }
  bool fault() const { return visit([](auto& c) { return c.fault(); }); }
  std::uint32_t fault_count() const { return visit([](auto& c) { return c.fault_count(); }); }

 private:
  std::unique_ptr<Cores> core_;
};

}  // namespace

void bind_command_table(py::module_& m) {
  using C = Config;
  using T = Table;
  auto cls = bind_class<T>(m, "CommandTable", doc::command_table);
  auto cfg = bind_class<C>(cls, "Config", doc::command_table_config);
  def_config_repr<Any>(cfg);
  cfg.def(FLEXCTL_INIT(&C::defaults))
      .def(FLEXCTL_INIT(&C::make), py::arg("table"), py::arg("dt"), py::arg("end") = "hold")
      .def_property("table", guard(&C::table), guard(&C::set_table), "The (T, W) table, one row per sample.")
      .def_property("end", guard(&C::get_end), guard(&C::set_end), "'hold' or 'repeat'.")
      .def_property_readonly("rows", [](py::handle h) { return self<C>(h).rows; }, "T.")
      .def_property_readonly("width", [](py::handle h) { return self<C>(h).width; }, "W.");
  def_real(cfg, "dt", &C::dt, "Sample period, s (t = k dt).");

  cls.def(FLEXCTL_INIT(&T::make), py::arg("table"), py::arg("dt"), py::arg("end") = "hold")
      .def_static("validate", [](py::handle c) { return result_of<Any>(arg_of<C>(c, "config").validate()); },
                  py::arg("config"), "Check a Config without raising for bad values; returns a Result.")
      .def("configure", guard(&T::configure), py::arg("config"),
           "Adopt a Config (then reset()); ValueError naming the field, the old one kept, when rejected.")
      .def_property_readonly("config", guard(&T::config), "A copy of the Config in force.")
      .def_property_readonly("configured", guard(&T::configured), "True once a Config was accepted.")
      .def("step", guard(&T::step), "The row `index` (W,), then k += 1.")
      .def("run", guard(&T::run), py::arg("n"), "n consecutive step()s, shape (n, W); the counter continues.")
      .def("reset", guard(&T::reset), "Back to the first row: k = 0.")
      .def_property_readonly("k", guard(&T::k), "step() calls since reset().")
      .def_property_readonly("t", guard(&T::t), "Time of the next step, k dt.")
      .def_property_readonly("index", guard(&T::index_), "The row the next step() outputs.")
      .def_property_readonly("done", guard(&T::done), "end == 'hold' and k >= rows.")
      .def_property_readonly("rows", guard(&T::rows), "T, the table's rows.")
      .def_property_readonly("width", guard(&T::width), "W, values per row.")
      .def_property_readonly("duration", guard(&T::duration), "rows * dt, s: one pass through the table.")
      .def_property_readonly("end", guard(&T::end), "'hold' or 'repeat'.")
      .def_property_readonly("dt", guard(&T::dt), "Sample period, s.")
      .def_property_readonly("fault", guard(&T::fault), "Always False (no run-time input).")
      .def_property_readonly("fault_count", guard(&T::fault_count), "Always 0.");
  FastInit<T, 3>::install(cls, &T::make_fast, {"table", "dt", "end"}, {py::object(), py::object(), py::str("hold")});
}

}  // namespace flexctl_py

// The declarative half of every binding (never included by the core): one signature per controller for
// its three constructors, the contract members every controller binds alike, and read-only properties
// computed from the core in force.
#pragma once

#include <algorithm>
#include <array>
#include <initializer_list>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include "common.hpp"

namespace flexctl_py {

/// An __init__ signature: K parameter names, the first R required, the others with defaults. Declared
/// once per controller, it gives the Config's __init__ and the controller's __init__ (pybind11 wants required
/// and defaulted arguments as different types: hence R at compile time).
template <int R, int K>
struct Signature {
  std::array<const char*, K> names;
  std::array<py::object, K - R> defaults;
  /// A factory of the K arguments as an array gets argument i at h[slot[i]] (the Spec's order of the
  /// fields, when the keyword order differs from it: required first).
  std::array<int, K> slot = identity();

  /// cls.__init__(names...) from factory f (extra: more pybind11 attributes, e.g. keep_alive).
  template <class Cls, class F, class... Extra>
  void def_init(Cls& cls, F f, const Extra&... extra) const {
    def_init(cls, f, std::make_index_sequence<R>{}, std::make_index_sequence<K - R>{}, extra...);
  }
  /// The same from a factory of the K arguments as an array, f(const py::handle*).
  template <class Cls, class W>
  void def_init(Cls& cls, W (*f)(const py::handle*)) const {
    def_array_init(cls, f, std::make_index_sequence<R>{}, std::make_index_sequence<K - R>{});
  }

 private:
  template <class Cls, class F, std::size_t... I, std::size_t... J, class... Extra>
  void def_init(Cls& cls, F f, std::index_sequence<I...>, std::index_sequence<J...>, const Extra&... extra) const {
    cls.def(FLEXCTL_INIT(f), py::arg(names[I])..., py::arg_v(names[R + J], defaults[J])..., extra...);
  }
  template <std::size_t>
  using Arg = py::handle;
  static constexpr std::array<int, K> identity() {
    std::array<int, K> s{};
    for (int i = 0; i < K; ++i) s[static_cast<std::size_t>(i)] = i;
    return s;
  }
  template <class Cls, class W, std::size_t... I, std::size_t... J>
  void def_array_init(Cls& cls, W (*f)(const py::handle*), std::index_sequence<I...>, std::index_sequence<J...>) const {
    using V = typename made<W>::type;
    cls.def(
        "__init__",
        [f, slot = slot](py::detail::value_and_holder& v_h, Arg<I>... a, Arg<R + J>... b) {
          const py::handle given[] = {a..., b...};
          py::handle h[K];
          for (int i = 0; i < K; ++i) h[slot[static_cast<std::size_t>(i)]] = given[i];
          construct_once<V>(v_h, [&] { return f(h); });
        },
        py::detail::is_new_style_constructor(), py::arg(names[I])..., py::arg_v(names[R + J], defaults[J])...);
  }
};

/// S made from the K arguments of its Signature: S::Config::make(h), then adopted (the controller's
/// keyword constructor).
template <class S>
std::unique_ptr<S> adopting(const py::handle* h) {
  auto s = std::make_unique<S>();
  s->adopt(S::Config::make(h));
  return s;
}

/// A vector argument of n reals: shape (n,), or a scalar too when n == 1 and scalar_ok.
inline void vector_arg(py::handle obj, const char* name, int n, double* dst, bool scalar_ok = true) {
  const RealArray a = real_array(obj, name);
  if (!(a.is(n) || (scalar_ok && n == 1 && a.ndim == 0)))
    raise_value(name, "expected shape (" + std::to_string(n) + ",)" + (scalar_ok && n == 1 ? " or a scalar" : "") +
                          ", got " + shape_str(a.ndim, a.shape));
  std::copy(a.data, a.data + n, dst);
}

/// A 1-D real array (argument `name`) -> a new array of f(sample) (the batch loop runs without the GIL when long).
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

/// The time-first records of a batch run(): array i of shape (T, n[i]), or (T,) when n[i] == 1 and flat_ok;
/// with rows[i] > 0, (T, rows[i], n[i]) too (and then (T, n[i]) only when rows[i] == 1); T from the first
/// array. ValueError naming the first array that does not fit.
template <int K>
struct Records {
  RealArray a[K];
  py::ssize_t T = 0;
  const char* first = "";  ///< the first array's name (T's)
  static constexpr int kFlat[K] = {};

  Records(const py::handle (&obj)[K], const char* const (&name)[K], const int (&n)[K], bool flat_ok = true,
          const int (&rows)[K] = kFlat) {
    first = name[0];
    real_arrays(obj, name, a);
    for (int i = 0; i < K; ++i) {
      const RealArray& r = a[i];
      const bool fits = (r.ndim == 2 && r.shape[1] == n[i] && rows[i] <= 1) ||
                        (r.ndim == 3 && rows[i] > 0 && r.shape[1] == rows[i] && r.shape[2] == n[i]) ||
                        (flat_ok && n[i] == 1 && rows[i] <= 1 && r.ndim == 1);
      if (fits && (i == 0 || r.shape[0] == T)) {
        T = r.shape[0];
        continue;
      }
      const std::string t = i == 0 ? "T" : std::to_string(T), cols = std::to_string(n[i]);
      raise_value(name[i], "expected shape (" + t + ", " + (rows[i] > 0 ? std::to_string(rows[i]) + ", " : "") + cols + ")" +
                               (rows[i] == 1 ? " or (" + t + ", " + cols + ")" : "") +
                               (flat_ok && n[i] == 1 && rows[i] <= 1 ? " or (" + t + ",)" : "") +
                               (i == 0 ? std::string() : std::string(" (T from ") + name[0] + ")") + ", got " +
                               shape_str(r.ndim, r.shape));
    }
  }
  /// Row t of array i (n values: the product of its trailing dimensions).
  const double* row(int i, py::ssize_t t, int n) const noexcept { return a[i].data + t * n; }
  /// The batch itself: out[t] = the first n_out entries of step(t) (the core's output vector), for t < T,
  /// into a new (T, n_out) array; the GIL released when long (w marked busy).
  template <class W, class Step>
  py::array run(W& w, int n_out, Step&& step) const {
    py::array out = new_f64(T, n_out, first);
    double* o = data_of(out);
    batch(w, T * n_out, [&] {
      for (py::ssize_t t = 0; t < T; ++t) std::copy_n(step(t).data(), n_out, o + t * n_out);
    });
    return out;
  }
};

/// A core value as Python sees it: a fixed-size Eigen vector becomes a new float64 array, the rest is
/// left to pybind11.
template <class T>
auto to_py(T&& v) {
  using D = std::decay_t<T>;
  if constexpr (std::is_base_of_v<Eigen::EigenBase<D>, D>) {
    static_assert(D::ColsAtCompileTime == 1, "vectors only");
    py::array a = new_f64(static_cast<py::ssize_t>(D::RowsAtCompileTime));
    for (int i = 0; i < D::RowsAtCompileTime; ++i) data_of(a)[i] = v(i);
    return a;
  } else {
    return std::forward<T>(v);
  }
}

/// A read-only property of S: f(core in force), guarded, converted by to_py.
template <class S, class F>
auto on_core(F f) {
  return [f](py::handle h) { return self<S>(h).visit([&](const auto& c) { return to_py(f(c)); }); };
}
/// on_core<S> of an expression in `c`, the core (a generic lambda: every size of a Sized has its own type).
#define FLEXCTL_CORE(S, expr) ::flexctl_py::on_core<S>([](const auto& c) { return expr; })

/// The contract members, bound alike for every controller (see the module docstring): validate (static,
/// S::validate), configure (S::configure), config, configured, and with Fault (a core with run-time input)
/// fault and fault_count (the core's).
template <bool Fault = true, class S>
py::class_<S>& def_contract(py::class_<S>& cls, const char* then = "then reset()",
                            const char* fault = "True when the last step faulted (u held).") {
  cls.def_static("validate", &S::validate, py::arg("config"),
                 "Check a Config without raising for bad values (ValueError only for a shape the Config cannot "
                 "hold); returns a Result.")
      .def("configure", [](py::handle h, py::handle c) { (*Lease<S>(h)).configure(c); }, py::arg("config"),
           (std::string("Adopt a Config (") + then + "); ValueError naming the field, the old one kept, when rejected.")
               .c_str())
      .def_property_readonly("config", [](py::handle h) { return self<S>(h).config(); }, "A copy of the Config in force.")
      .def_property_readonly("configured", [](py::handle h) { return self<S>(h).configured(); },
                             "True once a Config was accepted.");
  if constexpr (Fault)
    cls.def_property_readonly("fault", FLEXCTL_CORE(S, c.fault()), fault)
        .def_property_readonly("fault_count", FLEXCTL_CORE(S, c.fault_count()), "Faulted steps since reset().");
  return cls;
}

/// What flexctl.export reads of a controller class beyond its Config's fields (Config._cpp, def_fields), as the
/// class attribute _cpp: "sizes", the C++ template arguments after the Scalar as a str.format of the
/// controller's attributes ("{M}, {N}", "{config.rows}, {config.width}"; the class is flexctl::<its name>);
/// "derived", the Config's derived attributes that are such template arguments, not Config members
/// ("width"; the binding-only fields are so too); "model", an attribute holding a controller this one
/// needs (Cnia's Preisach), exported alongside it. A controller without one is flexctl::<name><Scalar>.
template <class Cls>
void def_cpp(Cls& cls, const char* sizes, std::initializer_list<const char*> derived = {}, const char* model = nullptr) {
  py::dict d;
  d["sizes"] = sizes;
  py::tuple t(derived.size());
  std::size_t i = 0;
  for (const char* n : derived) t[i++] = n;
  d["derived"] = t;
  d["model"] = model ? py::object(py::str(model)) : py::object(py::none());
  cls.attr("_cpp") = d;
}

}  // namespace flexctl_py

// Shared binding layer of flexctl._core (never included by the core).
//
// Every controller binding is built from the same pieces:
//   * argument converters (real, real_array, index): one rule set for every parameter, a
//     zero-allocation fast path for Python floats/ints and float64 C-contiguous numpy arrays,
//     and TypeError/ValueError messages that start with the parameter name (built only on
//     failure);
//   * raise_if_rejected<Core>(Result): the ValueError "field: status (rule)" from the core's
//     own kFields, so no binding renames a field;
//   * guard(&Wrapper::method): every method/property checks that __init__ ran (an object made
//     by cls.__new__(cls) raises TypeError instead of running on unconstructed memory) and that
//     no batch run() of the same object is in progress in another thread;
//   * init(factory): __init__ from a factory (Config, then configure());
//   * batch(): long loops release the GIL;
//   * dispatch_size<MaxM, MaxN>(m, n, f): runtime shape -> compile-time instantiation.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "flexctl/status.hpp"  // only the shared contract: each binding includes its own controller's header

namespace flexctl_py {

namespace py = pybind11;
using py::detail::npy_api;

// -- module-wide handles (set once by init_common() at import) --------------------------------

struct Globals {
  const npy_api* api = nullptr;
  PyObject* f64 = nullptr;         // dtype('float64'), one reference kept
  PyObject* np_integer = nullptr;  // numpy.integer, one reference kept
};
inline Globals& globals() {
  static Globals g;
  return g;
}
void init_common();

// -- errors: messages are built here, on the failure path only ----------------------------------

[[noreturn]] inline void raise_type(const char* name, const char* what, py::handle got = py::handle()) {
  std::string msg = std::string(name) + ": " + what;
  if (got) msg += std::string(", got ") + Py_TYPE(got.ptr())->tp_name;
  throw py::type_error(msg);
}
[[noreturn]] inline void raise_value(const char* name, const std::string& what) {
  throw py::value_error(std::string(name) + ": " + what);
}
/// The text of a str (or a str subclass) as UTF-8, read from the object itself: no __str__ runs, so a
/// subclass cannot show one value and be another; what UTF-8 cannot encode (lone surrogates) is escaped.
inline std::string utf8_of(py::handle s) {
  PyObject* b = PyUnicode_AsEncodedString(s.ptr(), "utf-8", "backslashreplace");
  if (!b) throw py::error_already_set();
  std::string out(PyBytes_AS_STRING(b), static_cast<std::size_t>(PyBytes_GET_SIZE(b)));
  Py_DECREF(b);
  return out;
}
/// utf8_of for a message: NUL and other control characters escaped (a message is a C string), at most the
/// first 60 bytes and "..." (a message does not repeat a 10 MB value).
inline std::string shown(py::handle s) {
  std::string out;
  const std::string text = utf8_of(s);
  for (const char ch : text) {
    if (out.size() >= 60 && (static_cast<unsigned char>(ch) & 0xC0) != 0x80) return out + "...";  // at a character
    if (static_cast<unsigned char>(ch) < 0x20) {
      const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[(ch >> 4) & 0xf];
      out += hex[ch & 0xf];
    } else {
      out += ch;
    }
  }
  return out;
}
inline std::string shape_str(int nd, const py::ssize_t* shape) {
  if (nd > 64) return "(an array of " + std::to_string(nd) + " dimensions)";
  std::string s = "(";
  for (int i = 0; i < nd; ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (nd == 1 ? ",)" : ")");
}

// -- converters ----------------------------------------------------------------------------------

/// A read-only C-contiguous float64 view, its shape copied (numpy frees its own copy of the shape when
/// the array is reshaped in place). Fast path (a float64, aligned, native-order, C-contiguous ndarray):
/// points into the caller's array, which `keep` pins; no Python runs in it. Otherwise `keep` owns the
/// converted copy (a conversion that may run Python). A view must not outlive a later conversion of the
/// same call (that Python may resize the array's base under it): several arrays go through real_arrays().
struct RealArray {
  static constexpr int kMaxDims = 64;  // numpy's NPY_MAXDIMS (32 before numpy 2)
  const double* data = nullptr;
  py::ssize_t shape[kMaxDims];
  py::ssize_t size = 1;
  int ndim = 0;
  py::object keep;

  bool is(py::ssize_t n0) const noexcept { return ndim == 1 && shape[0] == n0; }
  bool is(py::ssize_t n0, py::ssize_t n1) const noexcept { return ndim == 2 && shape[0] == n0 && shape[1] == n1; }
};

namespace detail {
inline bool fast_f64(PyObject* o, int extra_flags) noexcept {
  const Globals& g = globals();
  if (!PyObject_TypeCheck(o, g.api->PyArray_Type_)) return false;
  const auto* a = py::detail::array_proxy(o);
  const auto* d = py::detail::array_descriptor_proxy(a->descr);
  const int need = npy_api::NPY_ARRAY_C_CONTIGUOUS_ | npy_api::NPY_ARRAY_ALIGNED_ | extra_flags;
  constexpr char kSwapped = PY_LITTLE_ENDIAN ? '>' : '<';
  return d->type_num == npy_api::NPY_DOUBLE_ && d->byteorder != kSwapped && (a->flags & need) == need;
}
inline void fill_view(PyObject* o, RealArray& v) noexcept {
  const auto* a = py::detail::array_proxy(o);
  v.data = reinterpret_cast<const double*>(a->data);
  v.ndim = a->nd;
  v.size = 1;
  for (int i = 0; i < a->nd && i < RealArray::kMaxDims; ++i) v.size *= (v.shape[i] = a->dimensions[i]);
}
/// Objects that numpy would read as numbers but that are not real numbers to us.
inline bool never_real(PyObject* o) noexcept {
  return o == Py_None || PyBool_Check(o) || PyUnicode_Check(o) || PyBytes_Check(o) || PyByteArray_Check(o) ||
         PyMemoryView_Check(o) || PyComplex_Check(o);
}
py::array as_ndarray(py::handle obj, const char* name);
RealArray real_array_slow(py::handle obj, const char* name);
double real_slow(py::handle obj, const char* name);
std::int64_t index_slow(py::handle obj, const char* name);
}  // namespace detail

/// Real numbers of any shape (ints and floats of any width, numpy or Python); bool, str, bytes,
/// bytearray, memoryview, complex, object arrays and None raise TypeError naming `name`.
inline RealArray real_array(py::handle obj, const char* name) {
  if (detail::fast_f64(obj.ptr(), 0)) {
    RealArray v;
    detail::fill_view(obj.ptr(), v);
    v.keep = py::reinterpret_borrow<py::object>(obj);
    return v;
  }
  return detail::real_array_slow(obj, name);
}

/// real_array() of K arguments: first every conversion that may run Python, then the views (which run
/// none), so that no Python of this call runs while a view exists.
template <int K>
void real_arrays(const py::handle (&obj)[K], const char* const (&name)[K], RealArray (&out)[K]) {
  bool viewed[K];
  for (int i = 0; i < K; ++i)
    if (!(viewed[i] = detail::fast_f64(obj[i].ptr(), 0))) out[i] = detail::real_array_slow(obj[i], name[i]);
  for (int i = 0; i < K; ++i)
    if (viewed[i]) out[i] = real_array(obj[i], name[i]);  // a cast of an ndarray at worst: no Python
}

/// A real scalar (Python float/int read with the C API; numpy scalars and 0-d arrays too).
inline double real(py::handle obj, const char* name) {
  PyObject* o = obj.ptr();
  if (PyFloat_Check(o)) return PyFloat_AS_DOUBLE(o);
  if (PyLong_CheckExact(o)) {
    const double v = PyLong_AsDouble(o);
    if (v == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      raise_value(name, "integer too large for a float64");
    }
    return v;
  }
  return detail::real_slow(obj, name);
}

/// A non-negative 64-bit integer (Python int or numpy integer; bool and float are TypeErrors).
inline std::int64_t index(py::handle obj, const char* name) {
  PyObject* o = obj.ptr();
  if (PyLong_CheckExact(o)) {
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(o, &overflow);
    if (!overflow && v >= 0) return v;
    if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
  }
  return detail::index_slow(obj, name);
}

/// Non-negative 64-bit sample indices: an integer or a 0-/1-D integer array (bool, float and
/// object arrays are TypeErrors, an empty array of any dtype is accepted; values outside
/// [0, 2**63 - 1] raise ValueError naming `name`).
struct IndexArray {
  const std::int64_t* data = nullptr;
  py::ssize_t size = 0;
  py::object keep;
};
IndexArray index_array(py::handle obj, const char* name);

/// A new uninitialised C-contiguous float64 array.
inline py::array new_f64(int nd, const py::ssize_t* shape) {
  const Globals& g = globals();
  Py_INCREF(g.f64);  // stolen by NewFromDescr
  PyObject* a = g.api->PyArray_NewFromDescr_(g.api->PyArray_Type_, g.f64, nd, shape, nullptr, nullptr, 0, nullptr);
  if (!a) throw py::error_already_set();
  return py::reinterpret_steal<py::array>(a);
}
inline py::array new_f64(py::ssize_t n0) { return new_f64(1, &n0); }
inline py::array new_f64(py::ssize_t n0, py::ssize_t n1) {
  const py::ssize_t s[2] = {n0, n1};
  return new_f64(2, s);
}
/// Raise the pending MemoryError again as "name: <what> cannot be allocated" (other errors unchanged).
[[noreturn]] inline void raise_memory(py::error_already_set& e, const char* name, const std::string& what) {
  if (!e.matches(PyExc_MemoryError)) throw;
  PyErr_SetString(PyExc_MemoryError, (std::string(name) + ": " + what + " cannot be allocated").c_str());
  throw py::error_already_set();
}
/// new_f64 for a result sized by argument `name`: a MemoryError names it.
inline py::array new_f64(int nd, const py::ssize_t* shape, const char* name) {
  try {
    return new_f64(nd, shape);
  } catch (py::error_already_set& e) {
    raise_memory(e, name, "the " + shape_str(nd, shape) + " float64 result");
  }
}
inline py::array new_f64(py::ssize_t n0, py::ssize_t n1, const char* name) {
  const py::ssize_t s[2] = {n0, n1};
  return new_f64(2, s, name);
}
inline double* data_of(const py::array& a) noexcept {
  return reinterpret_cast<double*>(py::detail::array_proxy(a.ptr())->data);
}
/// A writable float64 C-contiguous array of exactly n elements (the `out` of step_into): taken after every
/// other argument is converted (no Python runs between it and the write).
inline double* out_array(py::handle obj, const char* name, py::ssize_t n) {
  if (!detail::fast_f64(obj.ptr(), npy_api::NPY_ARRAY_WRITEABLE_)) {
    if (!PyObject_TypeCheck(obj.ptr(), globals().api->PyArray_Type_))
      raise_type(name, "expected a writable C-contiguous float64 numpy array", obj);
    const py::array a = py::reinterpret_borrow<py::array>(obj);
    raise_type(name, ("expected a writable C-contiguous float64 numpy array, got one of dtype " +
                      std::string(py::str(a.dtype())) + (a.writeable() ? "" : ", read-only") +
                      (a.flags() & npy_api::NPY_ARRAY_C_CONTIGUOUS_ ? "" : ", not C-contiguous"))
                         .c_str());
  }
  RealArray v;
  detail::fill_view(obj.ptr(), v);
  if (v.ndim != 1 || v.size != n) raise_value(name, "expected shape (" + std::to_string(n) + ",), got " +
                                                        shape_str(v.ndim, v.shape));
  return const_cast<double*>(v.data);
}

// -- Status / Result ------------------------------------------------------------------------------

/// flexctl::Result with the controller's field name and rule resolved (what Python sees).
struct PyResult {
  static constexpr const char* kName = "Result";
  flexctl::Result r;
  const char* field = "";
  const char* rule = "";
};
template <class Core>
PyResult result_of(flexctl::Result r) noexcept {
  return PyResult{r, flexctl::field_name<Core>(r), flexctl::field_rule<Core>(r)};
}
std::string message_of(const PyResult& r);
/// Raise ValueError "field: to_string(status) (rule)" when the core rejected a config.
template <class Core>
inline void raise_if_rejected(flexctl::Result r) {
  if (!r.ok()) throw py::value_error(message_of(result_of<Core>(r)));
}

// -- the __init__ / busy guard ----------------------------------------------------------------------
//
// pybind11 hands a method of an object made by cls.__new__(cls) a pointer to freshly allocated,
// unconstructed memory. So every bound method takes `self` as a handle and finds the C++ object
// itself: TypeError unless self is an initialised instance of the class.

/// Base of every bound controller: `busy` while a batch runs without the GIL; `calls`, the calls that
/// hold it (a Lease): a method that converts arguments or changes the state holds its object from before
/// the first argument is read until its result is made, so that Python run by a conversion
/// (`__array__`, `__float__`, `__index__`, a buffer export) cannot reconfigure, reset or run the object
/// under a call that already chose its core instance and sizes: that call-back raises instead.
struct Bound {
  bool busy = false;
  int calls = 0;
};

/// The Python type of W (set by bind_class<W>()).
template <class W>
PyTypeObject*& type_slot() {
  static PyTypeObject* t = nullptr;
  return t;
}
template <class W, class... Extra>
py::class_<W> bind_class(py::handle scope, const char* name, const char* doc) {
  py::class_<W> cls(scope, name, doc);
  auto* t = reinterpret_cast<PyTypeObject*>(cls.ptr());
  type_slot<W>() = t;
  if (PyType_Check(scope.ptr())) {  // a nested class (Smcpe.Config): C-level messages name it in full
    const std::string full = std::string(reinterpret_cast<PyTypeObject*>(scope.ptr())->tp_name) + "." + name;
    char* kept = new char[full.size() + 1];  // lives as long as the type (an extension's types are never freed)
    std::memcpy(kept, full.c_str(), full.size() + 1);
    t->tp_name = kept;
  }
  return cls;
}

/// The C++ object of an initialised W, nullptr otherwise (not a W, or __init__ did not run).
template <class W>
W* instance_of(py::handle h) noexcept {
  PyTypeObject* t = type_slot<W>();
  if (!t || !PyObject_TypeCheck(h.ptr(), t)) return nullptr;
  auto* inst = reinterpret_cast<py::detail::instance*>(h.ptr());
  if (inst->simple_layout)
    return inst->simple_holder_constructed ? static_cast<W*>(inst->simple_value_holder[0]) : nullptr;
  auto vh = inst->get_value_and_holder(py::detail::get_type_info(typeid(W)), false);
  return vh && vh.holder_constructed() ? vh.template value_ptr<W>() : nullptr;
}

/// An initialised W passed as argument `name` (TypeError naming it otherwise).
template <class W>
W& arg_of(py::handle h, const char* name) {
  W* w = instance_of<W>(h);
  if (w) return *w;
  if (type_slot<W>() && PyObject_TypeCheck(h.ptr(), type_slot<W>()))
    raise_type(name, (std::string(W::kName) + ".__init__ was not called").c_str());
  raise_type(name, (std::string("expected ") + W::kName).c_str(), h);
}

/// `self` of a method: TypeError "<Class>: __init__ was not called" for an uninitialised object.
template <class W>
W& self(py::handle h) {
  W* w = instance_of<W>(h);
  if (!w) {
    if (type_slot<W>() && PyObject_TypeCheck(h.ptr(), type_slot<W>())) raise_type(W::kName, "__init__ was not called");
    raise_type(W::kName, "expected an instance of this class as self", h);
  }
  if constexpr (std::is_base_of_v<Bound, W>) {
    if (w->busy) throw std::runtime_error(std::string(W::kName) + ": in use by a run() in progress (another thread's, or "
                                                                  "the Cnia's whose argument is being converted)");
  }
  return *w;
}

/// `self` of a call that converts arguments or changes the state: the object held (Bound::calls) until
/// the Lease ends. RuntimeError "<Class>: in use ..." when another call holds it already: a conversion of
/// one of that call's arguments called back into the object (or another thread did meanwhile).
template <class W>
class Lease {
 public:
  explicit Lease(py::handle h) : w_(self<W>(h)) {
    if constexpr (std::is_base_of_v<Bound, W>) {
      if (w_.calls > 0)
        throw std::runtime_error(std::string(W::kName) +
                                 ": in use by another call on this object (called back from one of its arguments' "
                                 "conversions, or from another thread)");
      ++w_.calls;
    }
  }
  ~Lease() {
    if constexpr (std::is_base_of_v<Bound, W>) --w_.calls;
  }
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;
  W& operator*() const noexcept { return w_; }

 private:
  W& w_;
};

/// A bound method or property getter/setter from a member function: self<W>() for a getter (const, no
/// argument: nothing it does runs Python), a Lease for the rest.
template <class W, class R, class... A>
auto guard(R (W::*f)(A...)) {
  return [f](py::handle h, A... a) -> R { return ((*Lease<W>(h)).*f)(std::forward<A>(a)...); };
}
template <class W, class R, class... A>
auto guard(R (W::*f)(A...) const) {
  return [f](py::handle h, A... a) -> R {
    if constexpr (sizeof...(A) == 0)
      return (self<W>(h).*f)();
    else
      return ((*Lease<W>(h)).*f)(std::forward<A>(a)...);
  };
}

/// __init__ from a factory returning W or std::unique_ptr<W>. A second __init__ of an initialised object
/// is ignored (retune with configure()): before the factory runs, and after it, when a conversion of one
/// of its arguments initialised the object meanwhile (constructing over the holder in force would leak it
/// under a call still running on it).
template <class R>
struct made { using type = R; };
template <class W>
struct made<std::unique_ptr<W>> { using type = W; };
/// The body of every pybind11 __init__ of W: make() (the factory's result), constructed once.
template <class W, class Make>
void construct_once(py::detail::value_and_holder& v_h, Make&& make) {
  if (v_h.holder_constructed()) return;
  auto made = make();
  if (v_h.holder_constructed()) return;
  py::detail::initimpl::construct<py::class_<W>>(v_h, std::move(made), false);
}
template <class R, class... A>
auto init(R (*make)(A...)) {
  return [make](py::detail::value_and_holder& v_h, A... a) {
    construct_once<typename made<R>::type>(v_h, [&] { return make(std::forward<A>(a)...); });
  };
}
#define FLEXCTL_INIT(factory) "__init__", ::flexctl_py::init(factory), ::pybind11::detail::is_new_style_constructor()

// -- batch loops ------------------------------------------------------------------------------------

/// Run f() with the GIL released when `work` (samples) is large enough to pay for it. The
/// object is marked busy meanwhile, so other threads get an error instead of a data race.
template <class W, class F>
void batch(W& w, py::ssize_t work, F&& f) {
  if (work < 2048) {
    f();
    return;
  }
  w.busy = true;
  {
    py::gil_scoped_release nogil;
    f();  // noexcept core code only
  }
  w.busy = false;
}

// -- runtime shape -> compile-time instantiation ---------------------------------------------------

namespace detail {
template <int MaxN, class F, int... I>
decltype(auto) dispatch_table(int i, F& f, std::integer_sequence<int, I...>) {
  using R = decltype(f(std::integral_constant<int, 1>{}, std::integral_constant<int, 1>{}));
  using Fn = R (*)(F&);
  static constexpr Fn table[] = {[](F& g) -> R {
    return g(std::integral_constant<int, I / MaxN + 1>{}, std::integral_constant<int, I % MaxN + 1>{});
  }...};
  return table[i](f);
}
}  // namespace detail

/// f(integral_constant<M>, integral_constant<N>) for 1 <= m <= MaxM, 1 <= n <= MaxN (checked by
/// the caller): one jump table, every (M, N) instantiated once.
template <int MaxM, int MaxN, class F>
decltype(auto) dispatch_size(int m, int n, F&& f) {
  return detail::dispatch_table<MaxN>((m - 1) * MaxN + (n - 1), f, std::make_integer_sequence<int, MaxM * MaxN>{});
}

/// Every pybind11 function of module m checks its keyword names before pybind11's dispatcher (common.cpp).
void check_keyword_names(py::module_& m);
void bind_status(py::module_& m);
/// bind_<stem>(m) of every controller (python/bindings/<stem>.cpp) is declared from the registry in module.cpp,
/// the one file that includes flexctl/flexctl.hpp (every other file parses only its own controller's header).
void bind_bench_floor(py::module_& m);  // bench/run.py's floor_ns (bench_floor.cpp)

}  // namespace flexctl_py

// Shared binding layer: the slow (converting) paths of the argument converters, and the
// Status / Result types every validate() / configure() reports with.
#include "common.hpp"


#include <pybind11/detail/function_record_pyobject.h>

namespace flexctl_py {

namespace {
// A C-contiguous, aligned copy (or view) of raw with element type descr (a stolen reference),
// converted as numpy's forcecast does; the caller owns the new reference.
PyObject* contiguous(const py::array& raw, PyObject* descr, const char* name) {
  PyObject* c = globals().api->PyArray_FromAny_(
      raw.ptr(), descr, 0, 0,
      npy_api::NPY_ARRAY_C_CONTIGUOUS_ | npy_api::NPY_ARRAY_ALIGNED_ | npy_api::NPY_ARRAY_FORCECAST_ |
          npy_api::NPY_ARRAY_ENSUREARRAY_,
      nullptr);
  if (!c) {
    py::error_already_set e;  // a broadcast array of a huge shape: its copy
    raise_memory(e, name, "a C-contiguous float64 copy of shape " + shape_str(static_cast<int>(raw.ndim()), raw.shape()));
  }
  return c;
}
}  // namespace

void init_common() {
  Globals& g = globals();
  g.api = &npy_api::get();
  g.f64 = g.api->PyArray_DescrFromType_(npy_api::NPY_DOUBLE_);
  if (!g.f64) throw py::error_already_set();
  g.np_integer = py::object(py::module_::import("numpy").attr("integer")).release().ptr();
}

namespace detail {

constexpr const char* kReal = "expected real numbers (int or float)";

/// Any array-like as an ndarray, TypeError naming `name` when numpy cannot read it as numbers.
py::array as_ndarray(py::handle obj, const char* name) {
  if (never_real(obj.ptr())) raise_type(name, kReal, obj);
  const Globals& g = globals();
  PyObject* a = g.api->PyArray_FromAny_(obj.ptr(), nullptr, 0, 0, 0, nullptr);
  if (!a) {
    py::error_already_set err;  // e.g. a ragged nested list
    // what the object's own conversion code raised (an __array__ calling back into a busy object, ...) is its own
    if (!err.matches(PyExc_TypeError) && !err.matches(PyExc_ValueError)) throw err;
    throw py::type_error(std::string(name) + ": " + kReal + " (" + err.what() + ")");
  }
  return py::reinterpret_steal<py::array>(a);
}

RealArray real_array_slow(py::handle obj, const char* name) {
  if (PyLong_CheckExact(obj.ptr())) {  // any size, read as real() reads it (numpy makes an object array of 2**64)
    const double v = real(obj, name);
    py::array a = new_f64(0, nullptr);
    *data_of(a) = v;
    RealArray r;
    fill_view(a.ptr(), r);
    r.keep = std::move(a);
    return r;
  }
  py::array raw = as_ndarray(obj, name);
  const char kind = raw.dtype().kind();
  if (kind != 'i' && kind != 'u' && kind != 'f') {
    throw py::type_error(std::string(name) + ": " + kReal + ", got dtype " +
                         std::string(py::str(raw.dtype())));
  }
  const Globals& g = globals();
  Py_INCREF(g.f64);  // stolen
  PyObject* c = contiguous(raw, g.f64, name);
  RealArray v;
  v.keep = py::reinterpret_steal<py::object>(c);
  fill_view(c, v);
  return v;
}

double real_slow(py::handle obj, const char* name) {
  if (PyLong_Check(obj.ptr()) && !PyBool_Check(obj.ptr())) {  // an int subclass (IntEnum, ...)
    const double v = PyLong_AsDouble(obj.ptr());
    if (v == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      raise_value(name, "integer too large for a float64");
    }
    return v;
  }
  if (never_real(obj.ptr())) raise_type(name, "expected a real number (int or float)", obj);
  RealArray v = real_array_slow(obj, name);
  if (v.ndim != 0)
    raise_type(name, ("expected a real number, got an array of shape " + shape_str(v.ndim, v.shape)).c_str());
  return v.data[0];
}

std::int64_t index_slow(py::handle obj, const char* name) {
  PyObject* o = obj.ptr();
  const bool integer = (PyLong_Check(o) && !PyBool_Check(o)) || PyObject_IsInstance(o, globals().np_integer) == 1;
  if (!integer) raise_type(name, "expected an integer (int or numpy integer)", obj);
  py::object i = py::reinterpret_steal<py::object>(PyNumber_Index(o));
  if (!i) {
    py::error_already_set e;  // an object that only claims to be a numpy integer (its __class__)
    if (!e.matches(PyExc_TypeError)) throw;
    raise_type(name, "expected an integer (int or numpy integer)", obj);
  }
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
  if (overflow || v < 0)
    raise_value(name, "must be in [0, 2**63 - 1], got " + std::string(py::str(i)));
  return v;
}

}  // namespace detail

IndexArray index_array(py::handle obj, const char* name) {
  if (detail::never_real(obj.ptr()) || PyFloat_Check(obj.ptr()))
    raise_type(name, "expected an integer or an array of integers", obj);
  py::array raw = detail::as_ndarray(obj, name);
  if (raw.ndim() > 1) raise_value(name, "expected an integer or a 1-D array of integers, got shape " +
                                            shape_str(static_cast<int>(raw.ndim()), raw.shape()));
  const char kind = raw.dtype().kind();
  if (raw.size() > 0 && kind != 'i' && kind != 'u')
    throw py::type_error(std::string(name) + ": expected integer sample indices, got dtype " +
                         std::string(py::str(raw.dtype())));
  const bool u64 = kind == 'u' && raw.itemsize() == 8;  // read as uint64: a cast to int64 would wrap
  const Globals& g = globals();
  PyObject* c = contiguous(raw, g.api->PyArray_DescrFromType_(u64 ? npy_api::NPY_UINT64_ : npy_api::NPY_INT64_), name);
  IndexArray v;
  v.keep = py::reinterpret_steal<py::object>(c);
  const auto* a = py::detail::array_proxy(c);
  v.data = reinterpret_cast<const std::int64_t*>(a->data);
  v.size = raw.size();
  for (py::ssize_t i = 0; i < v.size; ++i) {  // a uint64 >= 2**63 reads as a negative int64
    if (v.data[i] < 0) {
      const std::string got = u64 ? std::to_string(static_cast<std::uint64_t>(v.data[i])) : std::to_string(v.data[i]);
      raise_value(name, "must be in [0, 2**63 - 1], got " + got);
    }
  }
  return v;
}

namespace {
// pybind11's dispatcher formats a keyword name into its "incompatible arguments" message as UTF-8 outside any
// try block: a name UTF-8 cannot encode (a lone surrogate, f(**{"\udcff": 1})) throws out of it and aborts the
// process. Every pybind11 function of the module is entered through these first (the same dispatcher after a
// check of the names), so such a call is a TypeError naming the keyword instead.
using Fast = PyObject* (*)(PyObject*, PyObject* const*, Py_ssize_t, PyObject*);
using Varargs = PyObject* (*)(PyObject*, PyObject*, PyObject*);
Fast g_fast = nullptr;
Varargs g_varargs = nullptr;

bool encodable(PyObject* key) noexcept {
  if (PyUnicode_Check(key) && PyUnicode_AsUTF8AndSize(key, nullptr)) return true;
  PyErr_Clear();
  try {
    const std::string msg = "'" + shown(key) + "': not a parameter name (keyword names must be UTF-8 encodable)";
    PyErr_SetString(PyExc_TypeError, msg.c_str());
  } catch (...) {
    PyErr_SetString(PyExc_TypeError, "a keyword name is not UTF-8 encodable");
  }
  return false;
}
PyObject* fast_entry(PyObject* self, PyObject* const* args, Py_ssize_t n, PyObject* kwnames) {
  for (Py_ssize_t i = 0; kwnames && i < PyTuple_GET_SIZE(kwnames); ++i)
    if (!encodable(PyTuple_GET_ITEM(kwnames, i))) return nullptr;
  return g_fast(self, args, n, kwnames);
}
PyObject* varargs_entry(PyObject* self, PyObject* args, PyObject* kwargs) {
  Py_ssize_t pos = 0;
  PyObject *key, *value;
  while (kwargs && PyDict_Next(kwargs, &pos, &key, &value))
    if (!encodable(key)) return nullptr;
  return g_varargs(self, args, kwargs);
}

void enter_checked(PyObject* f) {
  if (!f || !PyCFunction_Check(f) || !py::detail::function_record_ptr_from_PyObject(PyCFunction_GET_SELF(f)))
    return;  // not pybind11's
  PyMethodDef* def = reinterpret_cast<PyCFunctionObject*>(f)->m_ml;  // pybind11's own, one per function
  const int kinds = def->ml_flags & (METH_VARARGS | METH_FASTCALL | METH_KEYWORDS);
  if (kinds == (METH_FASTCALL | METH_KEYWORDS) && reinterpret_cast<void*>(def->ml_meth) != reinterpret_cast<void*>(&fast_entry)) {
    g_fast = reinterpret_cast<Fast>(reinterpret_cast<void (*)()>(def->ml_meth));
    def->ml_meth = reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&fast_entry));
  } else if (kinds == (METH_VARARGS | METH_KEYWORDS) &&
             reinterpret_cast<void*>(def->ml_meth) != reinterpret_cast<void*>(&varargs_entry)) {
    g_varargs = reinterpret_cast<Varargs>(reinterpret_cast<void (*)()>(def->ml_meth));
    def->ml_meth = reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&varargs_entry));
  }
}
void enter_checked_member(py::handle v) {
  if (PyObject_TypeCheck(v.ptr(), &PyInstanceMethod_Type)) return enter_checked(PyInstanceMethod_GET_FUNCTION(v.ptr()));
  if (PyObject_TypeCheck(v.ptr(), &PyStaticMethod_Type) || PyObject_TypeCheck(v.ptr(), &PyProperty_Type)) {
    for (const char* part : {"__func__", "fget", "fset"})
      if (py::hasattr(v, part)) enter_checked(py::getattr(v, part).ptr());
    return;
  }
  enter_checked(v.ptr());
}
/// Every function of `dict`, and of the classes in it that the module defines (nested ones too).
void enter_checked_in(PyObject* dict, const std::string& module) {
  Py_ssize_t pos = 0;
  PyObject *key, *v;
  while (PyDict_Next(dict, &pos, &key, &v)) {
    if (PyType_Check(v)) {
      const py::object mod = py::getattr(v, "__module__", py::none());
      if (!mod.is_none() && std::string(py::str(mod)) == module && key != nullptr && std::string(py::str(key)) != "__class__")
        enter_checked_in(reinterpret_cast<PyTypeObject*>(v)->tp_dict, module);
      continue;
    }
    enter_checked_member(v);
  }
}
}  // namespace

void check_keyword_names(py::module_& m) { enter_checked_in(PyModule_GetDict(m.ptr()), PyModule_GetName(m.ptr())); }

std::string message_of(const PyResult& r) {
  if (r.r.ok()) return "";
  return std::string(r.field) + ": " + flexctl::to_string(r.r.status) + " (" + r.rule + ")";
}


void bind_status(py::module_& m) {
  py::enum_<flexctl::Status> status(m, "Status", R"doc(
Why a configuration was rejected (``Ok`` accepts it); generic across controllers.

The field of the :class:`Result` says which Config member the code is about. ``description`` is
the core's fixed text (``flexctl::to_string``), used in every ValueError message.
)doc");
  for (int i = 0; i < flexctl::kStatusCount; ++i) status.value(flexctl::name(static_cast<flexctl::Status>(i)), static_cast<flexctl::Status>(i));
  status.def_property_readonly(
      "description", [](flexctl::Status s) { return flexctl::to_string(s); }, "The core's text for this status.");

  bind_class<PyResult>(m, "Result", R"doc(
Outcome of ``validate()``: a :class:`Status` and the name of the Config field at fault.

``bool(result)`` is True when the configuration is accepted. ``message`` is the text
``configure()`` would raise as ValueError: ``"<field>: <status description> (<rule>)"``.
)doc")
      .def_property_readonly("status", [](py::handle r) { return self<PyResult>(r).r.status; }, "The Status (Ok when accepted).")
      .def_property_readonly("field", [](py::handle r) { return self<PyResult>(r).field; },
                             "Name of the Config field at fault ('' when accepted).")
      .def_property_readonly("field_index", [](py::handle r) { return self<PyResult>(r).r.field; },
                             "Index of that field in the controller's kFields (0 when accepted).")
      .def_property_readonly("rule", [](py::handle r) { return self<PyResult>(r).rule; },
                             "What the field must satisfy ('' when accepted).")
      .def_property_readonly("message", [](py::handle r) { return message_of(self<PyResult>(r)); }, "The ValueError message configure() raises ('' when accepted).")
      .def("__bool__", [](py::handle r) { return self<PyResult>(r).r.ok(); })
      .def("__repr__", [](py::handle p) {
        const PyResult& r = self<PyResult>(p);
        const char* name = flexctl::name(r.r.status);
        return r.r.ok() ? std::string("Result(Status.Ok)")
                        : std::string("Result(Status.") + name + ", field='" + r.field + "')";
      });
}

}  // namespace flexctl_py

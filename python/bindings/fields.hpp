// The Python Config of a controller, declared as a field table (never included by the core).
//
// A Python Config holds each field as Python gave it (a float, an integer, one of a few names, or an
// array in the shape given), so that it reads back as written and can be set before the sizes are
// known. The core Config of the size in force is filled from it through the core Config's member list
// (Spec::members(c), a std::tie in kFields order), each array checked against the member's compile-time
// shape. A binding declares its fields once and writes no getter, setter, constructor or copy of its own.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "common.hpp"
#include "declare.hpp"

namespace flexctl_py {

/// How Python gives a field.
enum class Kind : unsigned char {
  Real,    ///< a float (real())
  Count,   ///< an integer: a Python int saturates to int64, a numpy integer as index(); in [lo, hi] if given
  Array,   ///< reals of 0-2 dimensions, kept in the shape given; `ok` says which shapes
  Choice,  ///< one of `choices` (a str); the value is its index (`alias` stands for choice `alias_of`)
};

/// One field of a Python Config: its name (the core's kFields name, or a binding-only one such as `n`),
/// how it is given, and its docstring (for an Array, the shapes it accepts: also the message when refused).
/// Made with the named factories (Field::real, Field::count, Field::choice, Field::array) and refined with
/// the chained ones (matrix(), single(), kept_2d(), none_is(), binding_only()).
struct Field {
  const char* name = "";
  Kind kind = Kind::Real;
  const char* doc = "";
  bool (*ok)(int nd, py::ssize_t rows, py::ssize_t cols) = nullptr;  ///< Array: accepted shapes (rows = cols = 1 for missing axes)
  bool matrix = false;  ///< Array: a matrix (read back 2-D even with one column; a (cols,) array fills every row)
  bool single = false;  ///< Array: a (1,) array fills every entry of a vector, as a scalar does
  std::array<const char*, 3> choices{};  ///< Choice: the names, index = enum value
  const char* alias = nullptr;           ///< Choice: another name, for choices[alias_of]
  int alias_of = 0;
  std::int64_t lo = std::numeric_limits<std::int64_t>::min(), hi = std::numeric_limits<std::int64_t>::max();
  double init = 0.0;  ///< default of a binding-only field (one the core Config has no member for)
  char one_d = 0;     ///< Array: a 1-D (n,) array kept 2-D, as the column (n, 1) ('c') or the row (1, n) ('r')
  bool own = false;   ///< binding-only: not a member of the core Config (after the core's fields)
  bool nullable = false;   ///< None is accepted, as the value `none`
  bool none_back = false;  ///< ... and `none` reads back as None (so `none` itself cannot be given)
  double none = 0.0;
  py::ssize_t cap = 0;          ///< Array: at most `cap` rows (0: no bound), the core's TooLong beyond
  const char* cap_rule = "";    ///< ... the core's rule for it
  const char* cpp_enum = nullptr;  ///< Choice: the core's enum type (its enumerators: the choices capitalised)

  /// A float (real()).
  static constexpr Field real(const char* name, const char* doc) { return with(name, Kind::Real, doc); }
  /// An integer in [lo, hi] (a Python int beyond int64 saturates, then fails the range).
  static constexpr Field count(const char* name, const char* doc, std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                               std::int64_t hi = std::numeric_limits<std::int64_t>::max()) {
    Field f = with(name, Kind::Count, doc);
    f.lo = lo, f.hi = hi;
    return f;
  }
  /// One of up to three names (a str), the value its index (the core's enumerator).
  static constexpr Field choice(const char* name, const char* doc, std::array<const char*, 3> names) {
    Field f = with(name, Kind::Choice, doc);
    f.choices = names;
    return f;
  }
  /// Reals of 0-2 dimensions in a shape `ok` accepts (`doc` says which: the message when refused).
  static constexpr Field array(const char* name, const char* doc, bool (*ok)(int, py::ssize_t, py::ssize_t)) {
    Field f = with(name, Kind::Array, doc);
    f.ok = ok;
    return f;
  }
  constexpr Field as_matrix() const { return but([](Field& f) { f.matrix = true; }); }
  constexpr Field single_fills() const { return but([](Field& f) { f.single = true; }); }
  /// A 1-D (n,) array kept 2-D, as the column (n, 1) ('c') or the row (1, n) ('r').
  constexpr Field kept_2d(char how) const {
    Field g = *this;
    g.one_d = how;
    return g;
  }
  /// Choice: `name` also stands for choices[of].
  constexpr Field alias_for(const char* other, int of) const {
    Field g = *this;
    g.alias = other, g.alias_of = of;
    return g;
  }
  /// None given means `value`; with `reads_back`, `value` reads back as None and cannot be given itself (the
  /// core's "0: no limit" is Python's None).
  constexpr Field none_is(double value, bool reads_back = false) const {
    Field g = *this;
    g.nullable = true, g.none = value, g.none_back = reads_back;
    return g;
  }
  /// Array: at most `rows` rows, refused beyond as the core's TooLong with its `rule` (a compile-time capacity).
  constexpr Field at_most(py::ssize_t rows, const char* rule) const {
    Field g = *this;
    g.cap = rows, g.cap_rule = rule;
    return g;
  }
  /// Choice: the core member is the enum `type` (e.g. "flexctl::DelayRounding"), whose enumerators are the
  /// choices capitalised ("split" -> Split): how flexctl.export spells the value in C++.
  constexpr Field enum_in_cpp(const char* type) const {
    Field g = *this;
    g.cpp_enum = type;
    return g;
  }
  /// A field of the binding only (a size the core has as a template parameter), `init` by default.
  constexpr Field binding_only(double value) const {
    Field g = *this;
    g.own = true, g.init = value;
    return g;
  }

 private:
  static constexpr Field with(const char* name, Kind kind, const char* doc) {
    Field f;
    f.name = name, f.kind = kind, f.doc = doc;
    return f;
  }
  template <class F>
  constexpr Field but(F set) const {
    Field g = *this;
    set(g);
    return g;
  }
};

namespace detail {
constexpr bool same(const char* a, const char* b) {
  while (*a && *a == *b) ++a, ++b;
  return *a == *b;
}
}  // namespace detail

/// The rule Core::kFields states for field `name` ("" when it names none): a field's docstring.
template <class Core>
constexpr const char* rule_of(const char* name) {
  for (const flexctl::FieldInfo& f : Core::kFields)
    if (detail::same(f.name, name)) return f.rule;
  return "";
}

/// Index of field `name` in `fields` (-1: none): for constants such as `constexpr int kB = field_index(...)`.
template <std::size_t K>
constexpr int field_index(const std::array<Field, K>& fields, const char* name) {
  for (std::size_t i = 0; i < K; ++i)
    if (detail::same(fields[i].name, name)) return static_cast<int>(i);
  return -1;
}

/// The fields follow the core's kFields: the core's fields first, named and ordered as in Core::kFields (a
/// field the core derives, such as the shaper's count, may be left out), then the binding-only ones, which
/// the core does not name.
template <class Core, std::size_t K>
constexpr bool follows_core(const std::array<Field, K>& fields) {
  std::size_t j = 0;
  bool own = false;
  for (std::size_t i = 0; i < K; ++i) {
    bool in_core = false;
    for (const flexctl::FieldInfo& c : Core::kFields) in_core = in_core || detail::same(c.name, fields[i].name);
    if (fields[i].own) {
      if (in_core) return false;
      own = true;
      continue;
    }
    if (own) return false;
    while (j < Core::kFields.size() && !detail::same(Core::kFields[j].name, fields[i].name)) ++j;
    if (j == Core::kFields.size()) return false;
    ++j;
  }
  return true;
}

/// A field's value as Python gave it.
struct Value {
  std::vector<double> v = std::vector<double>(1, 0.0);  ///< row-major entries; v[0] of a Real
  int nd = 0;
  py::ssize_t shape[2] = {1, 1};
  std::int64_t n = 0;  ///< Count, Choice

  py::ssize_t size() const noexcept { return static_cast<py::ssize_t>(v.size()); }
  py::ssize_t rows() const noexcept { return nd == 2 ? shape[0] : 1; }
  py::ssize_t cols() const noexcept { return nd == 0 ? 1 : shape[nd - 1]; }

  void set(py::handle obj, const Field& f) {
    if (f.nullable && obj.is_none()) {
      v.assign(1, f.none), nd = 0, n = static_cast<std::int64_t>(f.none);
      return;
    }
    set_given(obj, f);
    if (f.none_back && (f.kind == Kind::Count ? static_cast<double>(n) : v[0]) == f.none)
      raise_value(f.name, "must not be " + py::repr(obj).cast<std::string>() + ": None stands for it (" + f.doc + ")");
  }
  py::object get(const Field& f) const {
    if (f.none_back && (f.kind == Kind::Count ? static_cast<double>(n) : v[0]) == f.none) return py::none();
    return get_given(f);
  }

 private:
  void set_given(py::handle obj, const Field& f) {
    switch (f.kind) {
      case Kind::Real: v.assign(1, real(obj, f.name)); return;
      case Kind::Count: return set_count(obj, f);
      case Kind::Choice: return set_choice(obj, f);
      case Kind::Array: return set_array(obj, f);
    }
  }
  py::object get_given(const Field& f) const {
    if (f.kind == Kind::Count) return py::int_(n);
    if (f.kind == Kind::Choice) return py::str(f.choices[static_cast<std::size_t>(n)]);
    if (nd == 0) return py::float_(v[0]);
    py::array a = new_f64(nd, shape);
    std::copy(v.begin(), v.end(), data_of(a));
    return std::move(a);
  }

 public:

  // From a core Config member: a scalar, an integer, an enum, a vector (1-D) or a matrix (2-D).
  static Value of(double x, const Field&) { return Value{}.with(x); }
  template <class I, std::enable_if_t<std::is_integral_v<I> || std::is_enum_v<I>, int> = 0>
  static Value of(I x, const Field&) {
    Value r;
    r.n = static_cast<std::int64_t>(x);
    return r;
  }
  template <class S, int R, int C, int O, int MR, int MC>
  static Value of(const Eigen::Matrix<S, R, C, O, MR, MC>& m, const Field& f) {
    Value r;
    r.nd = C == 1 && !f.matrix ? 1 : 2;
    r.shape[0] = R, r.shape[1] = C;
    r.v.resize(static_cast<std::size_t>(R * C));
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < C; ++j) r.v[static_cast<std::size_t>(i * C + j)] = m(i, j);
    return r;
  }
  /// A default read back: a single entry as a scalar (as the keyword constructor's defaults are written).
  Value scalar_if_single() const {
    if (nd == 0 || size() != 1) return *this;
    return Value{}.with(v[0]);
  }

  // Into a core Config member, checked against its shape (`from`: where its sizes come from).
  void put(double& m, const Field&, const char*) const { m = v[0]; }
  template <class I, std::enable_if_t<std::is_integral_v<I> || std::is_enum_v<I>, int> = 0>
  void put(I& m, const Field&, const char*) const {
    if constexpr (std::is_enum_v<I>) {
      m = static_cast<I>(n);
    } else {  // saturated: a count beyond the member's type fails the core's range check, not wraps into it
      using L = std::numeric_limits<I>;
      m = n < static_cast<std::int64_t>(L::min()) ? L::min()
          : static_cast<std::uint64_t>(n) > static_cast<std::uint64_t>(L::max()) && n > 0 ? L::max()
                                                                                           : static_cast<I>(n);
    }
  }
  /// A scalar (every entry); (C,) for every row, or a column (R,) when C = 1; (R, C).
  template <class S, int R, int C, int O, int MR, int MC>
  void put(Eigen::Matrix<S, R, C, O, MR, MC>& m, const Field& f, const char* from) const {
    const bool row = nd == 1 && shape[0] == C && (f.matrix || f.single || R == 1), column = nd == 1 && C == 1 && shape[0] == R;
    if (!(nd == 0 || row || column || (nd == 2 && shape[0] == R && shape[1] == C)))
      raise_value(f.name, "expected " + std::string(C == 1 ? "a scalar or shape (" + std::to_string(R) + ",)"
                                                           : shape_str(2, std::array<py::ssize_t, 2>{R, C}.data())) +
                              " (" + from + "), got shape " + shape_str(nd, shape));
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < C; ++j) m(i, j) = nd == 0 ? v[0] : v[static_cast<std::size_t>(column ? i : row ? j : i * C + j)];
  }

  /// Into / from a proxy of core members (Counted, Padded: a member whose Python shape is not its type's).
  template <class P, class = typename P::FieldProxy>
  void put(const P& m, const Field& f, const char* from) const {
    m.put_from(*this, f, from);
  }
  template <class P, class = typename P::FieldProxy>
  static Value of(const P& m, const Field& f) {
    return m.value(f);
  }

 private:
  Value with(double x) && {
    v.assign(1, x);
    return std::move(*this);
  }
  void set_count(py::handle obj, const Field& f) {
    std::int64_t c = 0;
    PyObject* o = obj.ptr();
    if (PyLong_Check(o) && !PyBool_Check(o)) {
      int overflow = 0;
      c = PyLong_AsLongLongAndOverflow(o, &overflow);
      if (c == -1 && PyErr_Occurred()) throw py::error_already_set();
      if (overflow) c = overflow > 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
    } else {
      c = index(obj, f.name);
    }
    if (c < f.lo || c > f.hi)
      raise_value(f.name, "expected " + std::to_string(f.lo) + " <= " + f.name + " <= " + std::to_string(f.hi) + " (" +
                              f.doc + "), got " + std::to_string(c));
    n = c;
  }
  void set_choice(py::handle obj, const Field& f) {
    std::string names = std::string("'") + f.choices[0] + "'";
    int k = 1;
    for (; k < 3 && f.choices[k]; ++k) names += std::string(k + 1 < 3 && f.choices[k + 1] ? ", '" : " or '") + f.choices[k] + "'";
    if (!PyUnicode_Check(obj.ptr())) raise_type(f.name, ("expected " + names).c_str(), obj);
    const std::string s = utf8_of(obj);
    for (int i = 0; i < k; ++i)
      if (s == f.choices[i]) return void(n = i);
    if (f.alias && s == f.alias) return void(n = f.alias_of);
    raise_value(f.name, "must be " + names + ", got '" + shown(obj) + "'");
  }
  void set_array(py::handle obj, const Field& f) {
    const RealArray a = real_array(obj, f.name);
    if (a.ndim > 2 || (f.ok && !f.ok(a.ndim, a.ndim > 0 ? a.shape[0] : 1, a.ndim > 1 ? a.shape[1] : 1)))
      raise_value(f.name, std::string("expected ") + f.doc + ", got shape " + shape_str(a.ndim, a.shape));
    if (f.cap && a.ndim > 0 && a.shape[0] > f.cap)
      raise_value(f.name, std::string(flexctl::to_string(flexctl::Status::TooLong)) + " (" + f.cap_rule + "); " +
                              std::to_string(a.shape[0]) + " > " + std::to_string(f.cap));
    nd = a.ndim;
    shape[0] = shape[1] = 1;
    std::copy(a.shape, a.shape + a.ndim, shape);
    v.assign(a.data, a.data + a.size);
    if (nd == 1 && f.one_d) as_2d(f.one_d);
  }

  void as_2d(char how) {
    nd = 2;
    if (how == 'r') std::swap(shape[0], shape[1]);
  }
};

template <class Spec, class = void>
constexpr bool kAcross = false;
template <class Spec>
constexpr bool kAcross<Spec, std::void_t<decltype(&Spec::check_given), decltype(&Spec::after_make)>> = true;

/// The Python Config of a controller from Spec: `kName`, `Core` (the core class whose kFields the fields
/// follow: checked at compile time), `kFields` (std::array<Field, K>), `kSizeFrom` (where the sizes come
/// from, said when an array does not fit them), `Default` (the core Config whose values are the Python
/// defaults), `members(c)` (a std::tie of the core Config's members for the first fields, in order; the
/// fields after them are binding-only) and, optionally, a rule across the keyword constructor's arguments:
/// `check_given(h)` (before they are converted) and `after_make(k, h)` (on the converted fields).
template <class Spec>
struct Mirror {
  static constexpr const char* kName = Spec::kName;
  static constexpr int K = static_cast<int>(Spec::kFields.size());
  static_assert(follows_core<typename Spec::Core>(Spec::kFields),
                "the Spec's fields are the core's kFields, by name and in order, then the binding-only ones");
  std::array<Value, K> f;

  /// Index of field `name` (a constant expression; -1: no such field).
  static constexpr int index(const char* name) { return field_index(Spec::kFields, name); }

  Mirror() {
    for (int i = 0; i < K; ++i) f[i].v[0] = Spec::kFields[i].init, f[i].n = static_cast<std::int64_t>(Spec::kFields[i].init);
  }
  static Mirror defaults() {
    Mirror k = from_core(typename Spec::Default{});
    for (Value& v : k.f) v = v.scalar_if_single();
    return k;
  }
  /// From K Python objects in kFields order.
  static Mirror make(const py::handle* h) {
    if constexpr (kAcross<Spec>) Spec::check_given(h);  // a rule across the arguments, before any conversion
    Mirror k = defaults();
    for (int i = 0; i < K; ++i) k.set(i, h[i]);
    if constexpr (kAcross<Spec>) Spec::after_make(k, h);
    return k;
  }
  void set(int i, py::handle v) { f[i].set(v, Spec::kFields[i]); }
  py::object get(int i) const { return f[i].get(Spec::kFields[i]); }

  /// The core Config CC filled from the fields (ValueError naming the first that does not fit CC's sizes).
  template <class CC>
  CC to_core() const {
    CC c;
    fill(c);
    return c;
  }
  /// to_core() on the heap: a core Config too large for the stack (a long CommandTable).
  template <class CC>
  std::unique_ptr<CC> to_new_core() const {
    auto c = std::make_unique<CC>();
    fill(*c);
    return c;
  }
  /// The fields read back from a core Config (binding-only fields left at their defaults).
  template <class CC>
  static Mirror from_core(const CC& c) {
    Mirror k;
    each(Spec::members(c), [&](const auto& m, int i) { k.f[i] = Value::of(m, Spec::kFields[i]); });
    return k;
  }

 private:
  template <class CC>
  void fill(CC& c) const {
    each(Spec::members(c), [&](auto& m, int i) { f[i].put(m, Spec::kFields[i], Spec::kSizeFrom); });
  }
  template <class Tuple, class F>
  static void each(Tuple&& t, F&& fn) {
    std::apply([&](auto&... m) {
      int i = 0;
      (fn(m, i++), ...);
    }, t);
  }
};

/// to_core for Sized::adopt / Sized::validate: tag<Core> -> Core::Config from the Mirror k.
template <class M>
auto to_core_of(const M& k) {
  return [&k](auto tag) { return k.template to_core<typename decltype(tag)::type::Config>(); };
}

/// to_core_of(k) with the core Config on the heap (Mirror::to_new_core).
template <class M>
auto to_new_core_of(const M& k) {
  return [&k](auto tag) { return k.template to_new_core<typename decltype(tag)::type::Config>(); };
}

/// The keyword signature of Spec's fields, in order, the first R required (the others take `defaults`).
template <class Spec, int R, std::size_t D = Spec::kFields.size() - R>
auto signature_of(std::array<py::object, D> defaults = {}) {
  constexpr int K = static_cast<int>(Spec::kFields.size());
  Signature<R, K> sig{{}, std::move(defaults)};
  for (int i = 0; i < K; ++i) sig.names[static_cast<std::size_t>(i)] = Spec::kFields[static_cast<std::size_t>(i)].name;
  return sig;
}
/// The keyword signature of Spec's fields in the keyword order `order` (every field once, by name; the
/// first R required): for a core order with a required field after an optional one (CommandTable's dt).
template <class Spec, int R, std::size_t K = Spec::kFields.size()>
auto signature_of(const std::array<const char*, K>& order, std::array<py::object, K - R> defaults = {}) {
  Signature<R, static_cast<int>(K)> sig{order, std::move(defaults)};
  for (std::size_t i = 0; i < K; ++i) {
    sig.slot[i] = Mirror<Spec>::index(order[i]);
    if (sig.slot[i] < 0) throw std::logic_error(std::string("signature_of: no field ") + order[i]);
  }
  return sig;
}

/// The instantiation of a binding with a single one (the default Index of Tuned).
template <class Spec>
int only_instance(const Mirror<Spec>&) {
  return 0;
}

/// The contract members of a controller over a Mirror Config, on top of Base (a Sized or Single):
/// validate, configure, adopt and config, the instantiation for a Config being Index(k); with Heap the
/// core Config is made on the heap (to_new_core_of: a Config too large for the stack).
template <class Base, class Spec, class Any, int (*Index)(const Mirror<Spec>&) = &only_instance<Spec>,
          bool Heap = false>
struct Tuned : Base {
  using Config = Mirror<Spec>;
  static PyResult validate(py::handle c) {
    const Config& k = arg_of<Config>(c, "config");
    return Base::template validate<Any>(Index(k), core_of(k));
  }
  void configure(py::handle c) { adopt(arg_of<Config>(c, "config")); }
  void adopt(const Config& k) { Base::template adopt<Any>(Index(k), core_of(k)); }
  Config config() const { return this->visit([](auto& c) { return Config::from_core(c.config()); }); }

 private:
  static auto core_of(const Config& k) {
    if constexpr (Heap)
      return to_new_core_of(k);
    else
      return to_core_of(k);
  }
};

template <class M>
struct Padded;

namespace detail {
/// A core Config member's C++ layout for flexctl.export when its Python shape is not its type's: a proxy's
/// kCppLayout ("rows": member[i][j]; "square:<count>": a (G, G) table at member[i * G + j], G in <count>), ""
/// for a plain member.
template <class T, class = void>
constexpr const char* kCppLayout = "";
template <class T>
constexpr const char* kCppLayout<T, std::void_t<decltype(T::kCppLayout)>> = T::kCppLayout;
/// The member is an Eigen matrix (or a Padded one): a Config holding one is not a literal type.
template <class T>
constexpr bool kEigen = std::is_base_of_v<Eigen::EigenBase<T>, T>;
template <class M>
constexpr bool kEigen<Padded<M>> = true;
constexpr const char* kKindNames[] = {"real", "count", "array", "choice"};

template <class Spec, std::size_t... I>
py::dict cpp_form(std::index_sequence<I...>) {
  using Members = decltype(Spec::members(std::declval<typename Spec::Default&>()));
  const char* layouts[] = {kCppLayout<std::decay_t<std::tuple_element_t<I, Members>>>..., ""};
  constexpr bool literal = !(kEigen<std::decay_t<std::tuple_element_t<I, Members>>> || ...);
  py::dict fields;
  for (std::size_t i = 0; i < Spec::kFields.size(); ++i) {
    const Field& f = Spec::kFields[i];
    py::dict d;
    d["kind"] = kKindNames[static_cast<int>(f.kind)];
    d["own"] = f.own;
    d["layout"] = i < sizeof...(I) ? layouts[i] : "";
    d["enum"] = f.cpp_enum ? py::object(py::str(f.cpp_enum)) : py::object(py::none());
    d["none"] = f.nullable ? py::object(py::float_(f.none)) : py::object(py::none());
    d["none_back"] = f.none_back;
    py::list choices;
    for (const char* c : f.choices)
      if (c) choices.append(c);
    d["choices"] = py::tuple(choices);
    fields[f.name] = d;
  }
  py::dict out;
  out["literal"] = literal;
  out["fields"] = fields;
  return out;
}
}  // namespace detail

/// Config._cpp, what flexctl.export (and the stub writer) read of a Python Config: "literal" (the core Config
/// holds no Eigen matrix, so it is a literal type) and "fields", name -> {"kind": "real" / "count" / "array" /
/// "choice", "own" (binding-only: a template parameter in C++), "layout" (detail::kCppLayout), "enum" (the
/// core's enum type of a Choice), "choices" (its names), "none" (the value None stands for, or None),
/// "none_back" (that value reads back as None)}.
template <class Spec>
py::dict cpp_form() {
  using Members = decltype(Spec::members(std::declval<typename Spec::Default&>()));
  return detail::cpp_form<Spec>(std::make_index_sequence<std::tuple_size_v<Members>>{});
}

/// Config.__repr__, the one of every Config: "Smcpe.Config(dt=0.001, surface=array(...), ...)", the core's
/// kFields the Python Config has as attributes (a derived one such as the shaper's count included), then its
/// binding-only fields, so that a retuned Config can be read (and pasted) at a glance.
template <class Spec>
std::string repr_of(py::handle h) {
  std::string out = std::string(Spec::kName) + "(";
  bool first = true;
  auto show = [&](const char* name) {
    out += (first ? "" : ", ") + std::string(name) + "=" + py::repr(h.attr(name)).template cast<std::string>();
    first = false;
  };
  for (const flexctl::FieldInfo& f : Spec::Core::kFields)
    if (py::hasattr(h, f.name)) show(f.name);
  for (const Field& f : Spec::kFields)
    if (f.own) show(f.name);
  return out + ")";
}

/// Spec's fields as read/write properties of cls (Mirror<Spec>), __repr__ (repr_of), and __init__(defaults)
/// plus __init__(fields...) from sig (a Signature over the same names).
template <class Spec, class Sig>
py::class_<Mirror<Spec>> def_fields(py::class_<Mirror<Spec>> cls, const Sig& sig) {
  using M = Mirror<Spec>;
  cls.def(FLEXCTL_INIT(&M::defaults));
  sig.def_init(cls, &M::make);
  cls.def("__repr__", [](py::handle h) {
    (void)self<M>(h);
    return repr_of<Spec>(h);
  });
  cls.attr("_cpp") = cpp_form<Spec>();
  for (int i = 0; i < M::K; ++i) {
    const Field& f = Spec::kFields[i];
    auto set = [i](py::handle h, py::handle v) { self<M>(h).set(i, v); };
    if (f.none_back)  // float or None
      cls.def_property(f.name, [i](py::handle h) { return self<M>(h).get(i); }, set, f.doc);
    else if (f.kind == Kind::Real)  // typed getters: the stub says float / int / str
      cls.def_property(f.name, [i](py::handle h) { return self<M>(h).f[i].v[0]; }, set, f.doc);
    else if (f.kind == Kind::Count)
      cls.def_property(f.name, [i](py::handle h) { return self<M>(h).f[i].n; }, set, f.doc);
    else if (f.kind == Kind::Choice)
      cls.def_property(f.name, [i](py::handle h) { return std::string(py::str(self<M>(h).get(i))); }, set, f.doc);
    else
      cls.def_property(f.name, [i](py::handle h) { return self<M>(h).get(i); }, set, f.doc);
  }
  return cls;
}

/// The first `n` entries of a core std::array in use, `n` another member of the core Config (for
/// Spec::members: counted(c.amplitudes, c.count)): a field of any length up to the array's capacity.
/// Scalar entries make a 1-D field (n,), std::array rows of W a 2-D field (n, W). With `same_as` (the
/// field that sets n, put before this one) n is not set but checked: as many entries as that field.
template <class A, class N>
struct Counted {
  using FieldProxy = void;
  A& a;
  N& n;
  const char* same_as = nullptr;

  void put_from(const Value& x, const Field& f, const char*) const {
    constexpr py::ssize_t cap = static_cast<py::ssize_t>(std::tuple_size<A>::value), w = kWidth;
    const py::ssize_t rows = x.nd == 0 ? 1 : x.shape[0];
    if (rows > cap)
      raise_value(f.name, "at most " + std::to_string(cap) + " entries (the capacity of _core), got " + std::to_string(rows));
    if (x.size() != rows * w)
      raise_value(f.name, "expected " + std::to_string(w) + " columns, got shape " + shape_str(x.nd, x.shape));
    if (same_as && rows != static_cast<py::ssize_t>(n))
      raise_value(f.name, std::string("must have the same length as ") + same_as + " (" + std::to_string(rows) +
                              " != " + std::to_string(n) + ")");
    n = static_cast<N>(rows);
    for (py::ssize_t i = 0; i < rows; ++i)
      for (int j = 0; j < kWidth; ++j) entry(a[static_cast<std::size_t>(i)], j) = x.v[static_cast<std::size_t>(i * w + j)];
  }
  Value value(const Field&) const {
    Value r;
    r.nd = kRows ? 2 : 1;
    r.shape[0] = static_cast<py::ssize_t>(n), r.shape[1] = kWidth;
    r.v.resize(static_cast<std::size_t>(n) * kWidth);
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
      for (int j = 0; j < kWidth; ++j) r.v[i * kWidth + static_cast<std::size_t>(j)] = entry(a[i], j);
    return r;
  }

 private:
  using E = std::remove_const_t<typename A::value_type>;
  static constexpr bool kRows = !std::is_arithmetic_v<E>;
  template <class T>
  struct width : std::integral_constant<int, 1> {};
  template <class T, std::size_t W>
  struct width<std::array<T, W>> : std::integral_constant<int, static_cast<int>(W)> {};
  static constexpr int kWidth = width<E>::value;
  template <class T>
  static auto& entry(T& e, [[maybe_unused]] int j) {
    if constexpr (kRows)
      return e[static_cast<std::size_t>(j)];
    else
      return e;
  }

 public:
  /// flexctl.export: rows of W are a std::array of rows in C++ (member[i][j]); 1-D entries are member[i].
  static constexpr const char* kCppLayout = kRows ? "rows" : "";
};
template <class A, class N>
Counted<A, N> counted(A& a, N& n, const char* same_as = nullptr) {
  return {a, n, same_as};
}

/// A core matrix of a bounded capacity (one instantiation for several sizes): the field fills its leading
/// rows x cols block, the rest is 0; it reads back whole (leading() takes the block of the sizes in force).
template <class M>
struct Padded {
  using FieldProxy = void;
  M& m;

  void put_from(const Value& x, const Field& f, const char* from) const {
    const py::ssize_t r = x.rows(), c = x.cols();
    if (r > m.rows() || c > m.cols())
      raise_value(f.name, "expected at most " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) + " (" +
                              from + "), got shape " + shape_str(x.nd, x.shape));
    m.setZero();
    for (py::ssize_t i = 0; i < r; ++i)
      for (py::ssize_t j = 0; j < c; ++j) m(i, j) = x.v[static_cast<std::size_t>(i * c + j)];
  }
  Value value(const Field& f) const { return Value::of(m, f); }
};
template <class M>
Padded<M> padded(M& m) {
  return {m};
}
/// The leading r x c block of a 2-D value (a Padded matrix read back at the sizes in force).
inline Value leading(const Value& x, py::ssize_t r, py::ssize_t c) {
  Value b;
  b.nd = 2, b.shape[0] = r, b.shape[1] = c;
  b.v.resize(static_cast<std::size_t>(r * c));
  for (py::ssize_t i = 0; i < r; ++i)
    for (py::ssize_t j = 0; j < c; ++j) b.v[static_cast<std::size_t>(i * c + j)] = x.v[static_cast<std::size_t>(i * x.cols() + j)];
  return b;
}

}  // namespace flexctl_py

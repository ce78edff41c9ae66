// A bound controller instantiated at one of several compile-time sizes (never included by the core).
//
// The core is templated on its sizes (Smcpe<Scalar, M, N>, StateFeedback<Scalar, NX, NU, NY>, ...) and
// Python gives them at run time, in the shapes of a Config. Sized<Cores...> holds the one instantiation in
// force, each alternative on the heap at its own size, and visits it: a jump table, no virtual interface
// to write. A class with a single core is Sized<Core> (on the heap) or Single<Core> (inline).
#pragma once

#include <memory>
#include <type_traits>
#include <utility>
#include <variant>

#include "common.hpp"

namespace flexctl_py {

/// f(integral_constant<I>) for 0 <= i < Count (checked by the caller): one jump table.
template <int Count, class F>
decltype(auto) dispatch_index(int i, F&& f) {
  return dispatch_size<1, Count>(1, i + 1, [&](auto, auto N) -> decltype(auto) {
    return f(std::integral_constant<int, decltype(N)::value - 1>{});
  });
}

template <class... Cores>
class Sized : public Bound {
 public:
  static constexpr int kCount = sizeof...(Cores);
  template <int I>
  using CoreAt = std::tuple_element_t<I, std::tuple<Cores...>>;

  /// f(core) on the instantiation in force.
  template <class F>
  decltype(auto) visit(F&& f) {
    return std::visit([&](auto& p) -> decltype(auto) { return f(*p); }, cores_);
  }
  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit([&](const auto& p) -> decltype(auto) { return f(std::as_const(*p)); }, cores_);
  }
  /// The core of a Sized with a single instantiation (after the constructor's adopt()).
  template <int N = kCount, class = std::enable_if_t<N == 1>>
  CoreAt<0>& core() noexcept {
    return *std::get<0>(cores_);
  }
  template <int N = kCount, class = std::enable_if_t<N == 1>>
  const CoreAt<0>& core() const noexcept {
    return *std::get<0>(cores_);
  }
  /// Index of the instantiation in force.
  int which() const noexcept { return static_cast<int>(cores_.index()); }
  bool configured() const noexcept {
    return std::visit([](const auto& p) { return p && p->configured(); }, cores_);
  }

  /// Adopt a configuration for alternative i: to_core(tag<Core>) gives the core Config (by value or by
  /// pointer; it may raise for a cross-field shape). The instantiation in force is reconfigured in place;
  /// another one replaces it only once it accepted the Config (ValueError naming the field otherwise, the
  /// old configuration kept).
  template <class Any, class ToCore>
  void adopt(int i, ToCore&& to_core) {
    dispatch_index<kCount>(i, [&](auto I) {
      using Core = CoreAt<decltype(I)::value>;
      const auto made = to_core(tag<Core>{});
      const auto& config = deref(made);
      constexpr int k = decltype(I)::value;
      if (which() == k && std::get<k>(cores_)) return raise_if_rejected<Any>(std::get<k>(cores_)->configure(config));
      auto fresh = std::make_unique<Core>();
      raise_if_rejected<Any>(fresh->configure(config));
      cores_.template emplace<k>(std::move(fresh));
    });
  }
  /// Core::validate(to_core(tag<Core>)) for alternative i, as the Python Result.
  template <class Any, class ToCore>
  static PyResult validate(int i, ToCore&& to_core) {
    return result_of<Any>(dispatch_index<kCount>(i, [&](auto I) {
      using Core = CoreAt<decltype(I)::value>;
      const auto made = to_core(tag<Core>{});
      return Core::validate(deref(made));
    }));
  }

  template <class Core>
  struct tag {
    using type = Core;
  };

 private:
  template <class T>
  static const T& deref(const T& t) noexcept {
    return t;
  }
  template <class T>
  static const T& deref(const std::unique_ptr<T>& p) noexcept {
    return *p;
  }
  std::variant<std::unique_ptr<Cores>...> cores_;
};

/// A bound controller with one instantiation, held inline (Sized<Core> holds it on the heap: for cores of
/// large capacity).
template <class Core>
class Single : public Bound {
 public:
  template <class F>
  decltype(auto) visit(F&& f) {
    return f(core_);
  }
  template <class F>
  decltype(auto) visit(F&& f) const {
    return f(core_);
  }
  bool configured() const noexcept { return core_.configured(); }

  /// Sized::adopt / Sized::validate of the one alternative (i is 0).
  template <class Any, class ToCore>
  void adopt(int, ToCore&& to_core) {
    const auto made = to_core(tag<Core>{});
    raise_if_rejected<Any>(core_.configure(made));
  }
  template <class Any, class ToCore>
  static PyResult validate(int, ToCore&& to_core) {
    return result_of<Any>(Core::validate(to_core(tag<Core>{})));
  }
  template <class C>
  struct tag {
    using type = C;
  };

 protected:
  Core core_;
};

namespace detail {
template <class Seq, template <int> class Of>
struct SizedFrom;
template <int... I, template <int> class Of>
struct SizedFrom<std::integer_sequence<int, I...>, Of> {
  using type = Sized<Of<I>...>;
};
}  // namespace detail

/// Sized<Of<0>, ..., Of<Count - 1>>.
template <int Count, template <int> class Of>
using SizedOver = typename detail::SizedFrom<std::make_integer_sequence<int, Count>, Of>::type;

}  // namespace flexctl_py

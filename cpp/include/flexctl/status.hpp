// flexctl/status.hpp - the result every validate()/configure() returns.
//
// A small generic code (in the spirit of CMSIS-DSP's arm_status) plus the index of
// the Config field at fault, reported by the controller's own check. Two bytes in
// all, so firmware can log it; each controller names its fields in kFields, so
// field_name<Controller>(r) gives the string without any table outside the class.
#pragma once

#include <cstdint>
#include <type_traits>

#include "flexctl/numeric.hpp"

namespace flexctl {

/// Why a configuration was rejected (Ok = 0 accepts it). Generic across controllers:
/// the field index of Result says which Config member the code is about.
enum class Status : std::uint8_t {
  Ok = 0,         ///< accepted
  NotFinite,      ///< NaN/Inf in the field (any entry), or a quantity derived from it (1/dt, B^-1, a plan time)
  OutOfRange,     ///< finite, but outside its interval (dt <= 0, a negative gain, a count out of 1..Max)
  NotOrdered,     ///< must be ascending / min < max (an inverted or equal pair names its min side)
  NotHurwitz,     ///< a polynomial that must be strictly Hurwitz is not
  Singular,       ///< a matrix that must be invertible is (numerically) singular
  TooLong,        ///< does not fit a compile-time capacity
};

/// Number of Status values (the last one plus one): lets tests and bindings enumerate them.
inline constexpr int kStatusCount = static_cast<int>(Status::TooLong) + 1;

/// Outcome of validate()/configure(): a Status and the index of the Config field at fault
/// (an index into the controller's kFields; 0 and meaningless when ok()).
struct Result {
  Status status = Status::Ok;  ///< Ok, or the reason
  std::uint8_t field = 0;      ///< index into Controller::kFields of the field at fault

  /// True when the configuration was accepted.
  constexpr bool ok() const noexcept { return status == Status::Ok; }
};
static_assert(sizeof(Result) == 2, "Result is meant to be logged in two bytes");

/// A rejection of field index f for reason s.
constexpr Result reject(Status s, std::uint8_t f) noexcept { return Result{s, f}; }

/// The enumerator's own name ("Ok", "NotFinite", ...), e.g. for a binding's enum.
constexpr const char* name(Status s) noexcept {
  switch (s) {
    case Status::Ok: return "Ok";
    case Status::NotFinite: return "NotFinite";
    case Status::OutOfRange: return "OutOfRange";
    case Status::NotOrdered: return "NotOrdered";
    case Status::NotHurwitz: return "NotHurwitz";
    case Status::Singular: return "Singular";
    case Status::TooLong: return "TooLong";
  }
  return "";
}

/// Short fixed description of a status (static storage, never null).
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::NotFinite: return "must be finite (and so must the quantities derived from it)";
    case Status::OutOfRange: return "out of range";
    case Status::NotOrdered: return "must be ascending (min < max)";
    case Status::NotHurwitz: return "must be a strictly Hurwitz polynomial";
    case Status::Singular: return "must be invertible (not singular or ill-conditioned)";
    case Status::TooLong: return "exceeds the compile-time capacity";
  }
  return "unknown status";
}

// -- The checks every validate() is made of ------------------------------------------------------------
// One rule for every controller: a NaN or an infinity in any real field (a scalar, or any entry of a
// vector, matrix or table) is NotFinite naming that field; a limits pair (u_min/u_max, y_min/y_max)
// with min >= max is NotOrdered naming the min side. A field is a Scalar, or a container of them with
// data() and size() (a fixed-size Eigen matrix, column-major, or a std::array): every entry is checked.

/// Number of Scalar entries of a field (1 for a Scalar).
template <class F>
constexpr std::size_t entry_count(const F& v) noexcept {
  if constexpr (std::is_floating_point_v<F>) {
    (void)v;
    return 1;
  } else {
    return static_cast<std::size_t>(v.size());
  }
}
/// Entry i of a field (the value itself for a Scalar).
template <class F>
constexpr auto entry(const F& v, std::size_t i) noexcept {
  if constexpr (std::is_floating_point_v<F>) {
    (void)i;
    return v;
  } else {
    return v.data()[i];
  }
}

/// NotFinite unless every entry of v is finite: the sum of e * 0 over the entries is 0 when all are
/// finite and NaN otherwise (StorableGuard::finite's test; a multiply-add per entry where is_finite()
/// is three comparisons, which kept every validate() of a matrix field larger).
template <class F>
constexpr Result check_finite(const F& v, std::uint8_t f) noexcept {
  using S = decltype(entry(v, 0));
  S bad = S(0);
  for (std::size_t i = 0; i < entry_count(v); ++i) bad += entry(v, i) * S(0);
  return bad == bad ? Result{} : reject(Status::NotFinite, f);
}

/// Finite (NotFinite), and every entry >= 0 (OutOfRange).
template <class F>
constexpr Result check_non_negative(const F& v, std::uint8_t f) noexcept {
  const Result r = check_finite(v, f);
  if (!r.ok()) return r;
  for (std::size_t i = 0; i < entry_count(v); ++i)
    if (!(entry(v, i) >= decltype(entry(v, i))(0))) return reject(Status::OutOfRange, f);
  return Result{};
}

/// Finite (NotFinite), and every entry > 0 (OutOfRange).
template <class F>
constexpr Result check_positive(const F& v, std::uint8_t f) noexcept {
  const Result r = check_finite(v, f);
  if (!r.ok()) return r;
  for (std::size_t i = 0; i < entry_count(v); ++i)
    if (!(entry(v, i) > decltype(entry(v, i))(0))) return reject(Status::OutOfRange, f);
  return Result{};
}

/// The sample-period check: finite, > 0, and 1/v finite (NotFinite: 1/dt overflows). Also any other
/// field a controller divides by (Smcpe's eps).
template <class F>
constexpr Result check_dt(const F& v, std::uint8_t f) noexcept {
  const Result r = check_positive(v, f);
  if (!r.ok()) return r;
  for (std::size_t i = 0; i < entry_count(v); ++i) {
    using S = decltype(entry(v, i));
    if (!is_finite(S(1) / entry(v, i))) return reject(Status::NotFinite, f);
  }
  return Result{};
}

/// A limits pair: lo finite (NotFinite naming f_lo), hi finite (naming f_hi), and lo < hi entry by
/// entry (NotOrdered naming f_lo, the min side, whether inverted or equal).
template <class F>
constexpr Result check_limits(const F& lo, const F& hi, std::uint8_t f_lo, std::uint8_t f_hi) noexcept {
  const Result a = check_finite(lo, f_lo);
  if (!a.ok()) return a;
  const Result b = check_finite(hi, f_hi);
  if (!b.ok()) return b;
  for (std::size_t i = 0; i < entry_count(lo); ++i)
    if (!(entry(lo, i) < entry(hi, i))) return reject(Status::NotOrdered, f_lo);
  return Result{};
}

/// One entry of a controller's kFields: the Config member's name and what it must satisfy.
struct FieldInfo {
  const char* name;  ///< the Config member, spelled as in the struct and as the Python keyword
  const char* rule;  ///< what a valid value is, e.g. "finite, > 0"
};

/// Name of the Config field a result refers to, from the controller's own kFields ("" when ok).
template <class Controller>
constexpr const char* field_name(Result r) noexcept {
  return r.ok() || r.field >= Controller::kFields.size() ? "" : Controller::kFields[r.field].name;
}

/// What that field must satisfy ("" when ok).
template <class Controller>
constexpr const char* field_rule(Result r) noexcept {
  return r.ok() || r.field >= Controller::kFields.size() ? "" : Controller::kFields[r.field].rule;
}

}  // namespace flexctl

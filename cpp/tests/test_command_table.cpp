// CommandTable: hold and repeat playback row by row against index = min(k, T - 1) and k mod T, t = k dt,
// done, reset, (status, field) of every invalid field,
// configure keeping the old table, zeros before configure(), in float and double; the Borrowed storage
// (a caller-owned table read in place: a static const one, bitwise the Held form over a long run, its
// null / short views refused). (No-heap: the case at the end, run by test_no_heap.cpp.)

// Its explicit instantiations for Scalar S, compiled with the strict flags by strict_instantiations.cpp (which
// includes this file with FLEXCTL_STRICT_ONLY defined: only these lines).
#define FLEXCTL_STRICT_command_table(S)            \
  template class flexctl::CommandTable<S, 100, 5>; \
  template class flexctl::CommandTable<S, 1, 1>;

#ifndef FLEXCTL_STRICT_ONLY
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "flexctl/command_table.hpp"
#include "random.hpp"

namespace {

template <typename Scalar>
using CT = flexctl::CommandTable<Scalar, 64, 3>;

template <typename Scalar>
typename CT<Scalar>::Config table_config(std::uint32_t rows, flexctl::End end) {
  typename CT<Scalar>::Config c;
  for (std::uint32_t i = 0; i < rows; ++i)
    for (int j = 0; j < 3; ++j) c.table[i][j] = Scalar(static_cast<int>(i) * 10 + j) * Scalar(0.5);
  c.rows = rows;
  c.end = end;
  c.dt = Scalar(2e-4);
  return c;
}

template <typename Scalar>
void playback() {
  static CT<Scalar> t;  // the object holds its table: static, like firmware
  for (std::uint32_t rows : {1u, 2u, 7u, 64u}) {
    for (flexctl::End end : {flexctl::End::Hold, flexctl::End::Repeat}) {
      const auto c = table_config<Scalar>(rows, end);
      CHECK(t.configure(c).ok());
      CHECK(t.rows() == rows && t.k() == 0u && t.index() == 0u && !t.done());
      for (std::uint64_t k = 0; k < 3 * rows + 5; ++k) {
        const std::uint64_t idx = end == flexctl::End::Hold ? (k < rows ? k : rows - 1) : k % rows;
        CHECK(t.index() == idx);
        CHECK(t.t() == static_cast<Scalar>(k) * c.dt);
        const auto row = t.step();
        for (int j = 0; j < 3; ++j) CHECK(row(j) == c.table[idx][j]);
        CHECK(t.k() == k + 1);
        CHECK(t.done() == (end == flexctl::End::Hold && k + 1 >= rows));
        CHECK(!t.fault() && t.fault_count() == 0u);
      }
      t.reset();
      CHECK(t.k() == 0u && t.index() == 0u && t.step()(0) == c.table[0][0]);
    }
  }
}

FLEXCTL_TEST(command_table_playback) {
  playback<double>();
  playback<float>();
}

template <typename Scalar>
void invalid_fields() {
  using T = CT<Scalar>;
  static typename T::Config c;
  auto expect = [](const typename T::Config& cc, flexctl::Status st, const char* field) {
    const flexctl::Result r = T::validate(cc);
    CHECK(r.status == st);
    CHECK(std::string_view(flexctl::field_name<T>(r)) == field);
  };
  c = table_config<Scalar>(5, flexctl::End::Hold);
  CHECK(T::validate(c).ok());
  c.rows = 0;
  expect(c, flexctl::Status::OutOfRange, "table");
  c.rows = 65;
  expect(c, flexctl::Status::TooLong, "table");
  c.rows = 5;
  c.table[4][2] = std::numeric_limits<Scalar>::quiet_NaN();
  expect(c, flexctl::Status::NotFinite, "table");
  c.table[4][2] = -std::numeric_limits<Scalar>::infinity();
  expect(c, flexctl::Status::NotFinite, "table");
  c.table[0][0] = std::numeric_limits<Scalar>::infinity();
  expect(c, flexctl::Status::NotFinite, "table");
  c.table[0][0] = Scalar(0);
  c.table[4][2] = std::numeric_limits<Scalar>::max();
  CHECK(T::validate(c).ok());
  c.table[5][0] = std::numeric_limits<Scalar>::quiet_NaN();  // beyond rows: ignored
  CHECK(T::validate(c).ok());
  c.end = static_cast<flexctl::End>(2);
  expect(c, flexctl::Status::OutOfRange, "end");
  c.end = flexctl::End::Repeat;
  for (Scalar dt : {Scalar(0), Scalar(-1)}) {
    c.dt = dt;
    expect(c, flexctl::Status::OutOfRange, "dt");
  }
  for (Scalar dt : {std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::infinity(),
                    std::numeric_limits<Scalar>::denorm_min()}) {
    c.dt = dt;
    expect(c, flexctl::Status::NotFinite, "dt");
  }
  // configure() keeps the old table on failure; before the first one, step() gives zeros and k stays
  static T t;
  CHECK(t.step()(1) == Scalar(0) && t.k() == 0u && !t.configured());
  CHECK(t.configure(table_config<Scalar>(3, flexctl::End::Hold)).ok());
  t.step();
  CHECK(!t.configure(c).ok());
  CHECK(t.rows() == 3u && t.k() == 1u && t.config().end == flexctl::End::Hold);
}

FLEXCTL_TEST(command_table_invalid_fields) {
  invalid_fields<double>();
  invalid_fields<float>();
}

// -- Borrowed storage ---------------------------------------------------------------------------------------------
template <typename Scalar>
using CTBorrowed = flexctl::CommandTable<Scalar, 64, 3, flexctl::Borrowed>;

// A table in static const storage, as firmware keeps one in flash.
template <typename Scalar>
struct FlashRows {
  static constexpr std::array<std::array<Scalar, 3>, 4> kRows{{
      {{Scalar(1), Scalar(-2), Scalar(0.5)}},
      {{Scalar(3), Scalar(0.25), Scalar(-1)}},
      {{Scalar(-4), Scalar(8), Scalar(2)}},
      {{Scalar(0), Scalar(1e30), Scalar(-0.125)}},
  }};
};

template <typename Scalar>
void borrowed_static_table() {
  static CTBorrowed<Scalar> t;
  CHECK(t.step()(0) == Scalar(0) && t.step()(2) == Scalar(0) && t.k() == 0u);  // zeros before configure()
  typename CTBorrowed<Scalar>::Config c;
  c.table = flexctl::borrow(FlashRows<Scalar>::kRows);
  c.rows = 4;
  c.end = flexctl::End::Repeat;
  c.dt = Scalar(1e-3);
  CHECK(t.configure(c).ok());
  CHECK(t.config().table.data == FlashRows<Scalar>::kRows.data());  // read in place, never copied
  for (std::uint64_t k = 0; k < 11; ++k) {
    const auto row = t.step();
    for (int j = 0; j < 3; ++j) CHECK(row(j) == FlashRows<Scalar>::kRows[k % 4][static_cast<std::size_t>(j)]);
    CHECK(row.data() == FlashRows<Scalar>::kRows[k % 4].data());
  }
  // A null view, a view shorter than rows: refused naming table, the old configuration kept.
  auto bad = c;
  bad.table = {};
  CHECK(CTBorrowed<Scalar>::validate(bad).status == flexctl::Status::OutOfRange);
  CHECK(std::string_view(flexctl::field_name<CTBorrowed<Scalar>>(CTBorrowed<Scalar>::validate(bad))) == "table");
  CHECK(CTBorrowed<Scalar>::validate(typename CTBorrowed<Scalar>::Config{}).status == flexctl::Status::OutOfRange);
  bad = c;
  bad.table.size = 3;
  CHECK(CTBorrowed<Scalar>::validate(bad).status == flexctl::Status::TooLong);
  bad.rows = 3;  // the rows in use fit the view
  CHECK(CTBorrowed<Scalar>::validate(bad).ok());
  bad = c;
  bad.table = {FlashRows<Scalar>::kRows.data(), 0};
  CHECK(!t.configure(bad).ok());
  CHECK(t.config().table.data == FlashRows<Scalar>::kRows.data() && t.rows() == 4u && t.configured());
}

FLEXCTL_TEST(command_table_borrowed_static_table) {
  borrowed_static_table<double>();
  borrowed_static_table<float>();
}

// Held and Borrowed over the same random rows: bitwise the same outputs (and k, index, t) over a long run with
// random resets, re-configurations and both ends.
template <typename Scalar>
void borrowed_equals_held() {
  static std::array<std::array<Scalar, 3>, 64> rows;  // the caller's storage
  static CT<Scalar> held;
  static CTBorrowed<Scalar> borrowed;
  flexctl_test::Rng r(2101);
  std::uint64_t steps = 0;
  for (int round = 0; round < 8; ++round) {
    const auto n = static_cast<std::uint32_t>(r.integer(1, 64));
    typename CT<Scalar>::Config h;
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < 3; ++j) h.table[i][j] = rows[i][j] = Scalar(r.normal() * 100.0);
    h.rows = n;
    h.end = round % 2 ? flexctl::End::Repeat : flexctl::End::Hold;
    h.dt = Scalar(r.uniform(1e-5, 1e-2));
    typename CTBorrowed<Scalar>::Config b;
    b.table = flexctl::borrow(rows);
    b.rows = h.rows, b.end = h.end, b.dt = h.dt;
    CHECK(held.configure(h).ok() && borrowed.configure(b).ok());
    for (int k = 0; k < 25000; ++k, ++steps) {
      if (r.uniform() < 1e-3) held.reset(), borrowed.reset();
      CHECK(held.t() == borrowed.t() && held.index() == borrowed.index());
      const auto a = held.step();
      const auto c = borrowed.step();
      CHECK(std::memcmp(a.data(), c.data(), sizeof(Scalar) * 3) == 0);
      CHECK(held.k() == borrowed.k() && held.done() == borrowed.done());
    }
  }
  CHECK(steps == 200000u);
}

FLEXCTL_TEST(command_table_borrowed_equals_held) {
  borrowed_equals_held<double>();
  borrowed_equals_held<float>();
}

using flexctl_test::allocations_of;

template <typename Scalar>
void command_table_no_heap() {  // CommandTable 256 x 5 (the bench width), hold then repeat
  using T = flexctl::CommandTable<Scalar, 256, 5>;
  static T t;
  CHECK(allocations_of("CommandTable", t, [](T& o) {
          static typename T::Config c;
          c.rows = 200;
          for (int i = 0; i < 200; ++i)
            for (int j = 0; j < 5; ++j) c.table[i][j] = Scalar(i % 7) * Scalar(j + 1);
          c.dt = Scalar(2e-4);
          CHECK(T::validate(c).ok());
          CHECK(o.configure(c).ok());
          Scalar acc = 0;
          for (int k = 0; k < 1000; ++k) acc += o.step()(4) + o.t();
          c.end = flexctl::End::Repeat;
          CHECK(o.configure(c).ok());
          for (int k = 0; k < 1000; ++k) acc += o.step()(2);
          o.reset();
          CHECK(std::isfinite(static_cast<double>(acc)));
        }) == 0u);
}

}  // namespace

// The no-heap case, float and double (test_no_heap.cpp runs one per controller of FLEXCTL_CONTROLLERS).
namespace flexctl_test {
void no_heap_command_table() {
  command_table_no_heap<double>();
  command_table_no_heap<float>();
}
}  // namespace flexctl_test
#endif  // FLEXCTL_STRICT_ONLY

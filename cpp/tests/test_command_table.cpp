// CommandTable: hold and repeat playback row by row against index = min(k, T - 1) and k mod T, t = k dt,
// done, reset, (status, field) of every invalid field,
// configure keeping the old table, zeros before configure(), in float and double.
// (No-heap: test_no_heap.cpp.)
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>

#include "check.hpp"
#include "flexctl/command_table.hpp"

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
  expect(c, flexctl::Status::OutOfRange, "table");
  c.table[4][2] = -std::numeric_limits<Scalar>::infinity();
  expect(c, flexctl::Status::OutOfRange, "table");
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

}  // namespace

// flexctl/command_table.hpp - a fixed table of command rows played one per sample: the shaped
// feedforward u_ff(k) and the nominal reference (state x_ref(k), output y_d(k)) of the closed loop
// of Xu & Meckl's robust time-optimal command shaping of piezoactuators for STM scanning (Fig. 8),
// designed offline (eq. 6 and 14-19 of that paper, flexctl.shaping) and replayed at run time.
//
// Row k of the playback (k = 0, 1, ... counts step() calls since reset()):
//   end = Hold:   index = min(k, T - 1)   (the last row is held: a move ends at rest)
//   end = Repeat: index = k mod T         (a periodic scan: one row per sample, forever)
// step() outputs row index, then k += 1 (k is a Step: it saturates at kStepMax = 2^63 - 1 and never
// wraps to 0, numeric.hpp). The index is kept alongside k and advanced by one compare-and-select per
// step (k mod T as a 64-bit division would be a library call on a 32-bit core); both agree for every
// k below kStepMax. t = step_time(k, dt), the product of the integer counter and dt (never
// accumulated). No run-time input: no fault is possible (fault() is always false, fault_count() 0),
// and every output is a finite table entry.
//
// Storage (the TableStorage parameter): Held (the default, what the Python binding uses) keeps the
// table in the Config, copied in by configure(); Borrowed makes Config::table a TableRef to rows the
// caller owns (const, e.g. a static const array in flash; borrow(array) forms it), read in place. The
// step code is the same (one pointer to the rows, table_data()); configure() refuses a null view
// (OutOfRange) and a view shorter than `rows` (TooLong), both naming `table`.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// What CommandTable plays after its last row.
enum class End : std::uint8_t {
  Hold = 0,    ///< keep outputting the last row
  Repeat = 1,  ///< start again at row 0 (k mod T)
};

/// Fixed command table player (Xu & Meckl, Fig. 8: u_ff and the nominal state, one row per sample).
///
/// @tparam Scalar  float or double
/// @tparam MaxRows capacity in rows (samples), >= 1
/// @tparam Width   values per row (e.g. NU feedforward inputs + NX reference states), >= 1
/// @tparam TableStorage Held (the table in the Config) or Borrowed (a TableRef to caller-owned rows)
template <typename Scalar, int MaxRows, int Width, class TableStorage = Held>
class CommandTable {
  static_assert(MaxRows >= 1 && Width >= 1, "CommandTable needs MaxRows >= 1 and Width >= 1");

 public:
  using Row = Eigen::Matrix<Scalar, Width, 1>;  ///< one output row
  using TableRow = std::array<Scalar, Width>;  ///< one stored row
  /// rows x Width: a std::array (Held, zeros by default) or a TableRef<TableRow> (Borrowed)
  using Storage = typename TableStorage::template Table<TableRow, static_cast<std::size_t>(MaxRows)>;

  /// Config fields, in the order validate() checks them (index = Field).
  static constexpr std::array<FieldInfo, 3> kFields{{
      {"table", "1 <= rows <= MaxRows (and <= the borrowed view's size), every entry finite"},
      {"end", "'hold' or 'repeat' (End::Hold, End::Repeat)"},
      {"dt", "finite, > 0, with 1/dt finite"},
  }};
  /// Index of each Config field in kFields (Result::field).
  enum Field : std::uint8_t { kTable = 0, kEnd, kDt };

  /// The table and how it is played (member names are the Python keywords; `rows` is the table's length).
  struct Config {
    Storage table{};         ///< rows 0..rows-1 are played; the rest is ignored (Borrowed: a view)
    std::uint32_t rows = 0;  ///< T, the number of rows in use
    End end = End::Hold;     ///< after the last row: hold it, or repeat from row 0
    Scalar dt = Scalar(0);   ///< sample period, s (only for t() = k dt)
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    const TableRow* const tab = table_data(c.table);
    if (tab == nullptr) return reject(Status::OutOfRange, kTable);  // a Borrowed view of nothing
    if (c.rows == 0) return reject(Status::OutOfRange, kTable);
    if (c.rows > static_cast<std::uint32_t>(MaxRows)) return reject(Status::TooLong, kTable);
    if (c.rows > table_size(c.table)) return reject(Status::TooLong, kTable);  // a short Borrowed view
    for (std::uint32_t i = 0; i < c.rows; ++i) {
      const Result r = check_finite(tab[i], kTable);
      if (!r.ok()) return r;
    }
    if (c.end != End::Hold && c.end != End::Repeat) return reject(Status::OutOfRange, kEnd);
    return check_dt(c.dt, kDt);
  }

  /// Accept a configuration (Held: the table is copied; Borrowed: the view is kept, the rows are read in
  /// place from then on); on failure the previous one stays in force.
  /// A successful configure() is followed by reset().
  Result configure(const Config& c) noexcept {
    const Result r = validate(c);
    if (!r.ok()) return r;
    cfg_ = c;
    configured_ = true;
    reset();
    return r;
  }

  /// Back to the first row: k = 0.
  void reset() noexcept {
    k_ = 0;
    index_ = 0;
  }

  /// Row index of the table (see the header comment), then k += 1. Before a successful configure():
  /// zeros, and the counter does not move.
  Eigen::Map<const Row> step() noexcept {
    const Eigen::Map<const Row> row(table_data(cfg_.table)[index_].data());
    if (!configured_) return row;
    advance(k_);
    const std::uint32_t next = index_ + 1;
    const std::uint32_t last = cfg_.rows - 1;
    const bool repeat = cfg_.end == End::Repeat;
    index_ = index_ < last ? next : (repeat ? 0u : last);
    return row;
  }

  /// Row the next step() outputs.
  std::uint32_t index() const noexcept { return index_; }
  /// step() calls since reset() (saturating at kStepMax).
  Step k() const noexcept { return k_; }
  /// Time of the next step, step_time(k, dt) = k dt.
  Scalar t() const noexcept { return step_time(k_, cfg_.dt); }
  /// End::Hold and every row played (k >= T): the output stays the last row.
  bool done() const noexcept { return configured_ && cfg_.end == End::Hold && k_ >= cfg_.rows; }
  /// T, the rows in use (0 before configure()).
  std::uint32_t rows() const noexcept { return cfg_.rows; }
  /// Values per row.
  static constexpr int width() noexcept { return Width; }
  /// Always false: there is no run-time input to fault on.
  bool fault() const noexcept { return false; }
  /// Always 0.
  std::uint32_t fault_count() const noexcept { return 0; }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }
  /// The configuration in force (Config{} before the first successful configure(); Borrowed: a view of
  /// one row of zeros, with rows = 0).
  const Config& config() const noexcept { return cfg_; }

 private:
  // Before configure(), step() reads row 0 of cfg_.table: Held, the zeros of Config{}; Borrowed, this
  // row of zeros (a Config{} views nothing), so the step code has no test of the storage.
  static constexpr TableRow kZeroRow{};
  static constexpr Config initial_config() noexcept {
    if constexpr (std::is_same_v<TableStorage, Borrowed>) {
      Config c{};
      c.table = Storage{&kZeroRow, 1};
      return c;
    } else {
      return Config{};
    }
  }

  Config cfg_ = initial_config();
  Step k_ = 0;
  std::uint32_t index_ = 0;
  bool configured_ = false;
};

}  // namespace flexctl

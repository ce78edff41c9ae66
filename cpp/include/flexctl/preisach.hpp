// flexctl/preisach.hpp - classical Preisach hysteresis operator from a tabulated Everett function.
//
// The classical Preisach operator (Mayergoyz 1991, "Mathematical Models of Hysteresis", ch. 1; as the
// hysteresis part H of the PZT actuator model of Xu & Meckl, Fig. 1) superposes +/-1 relays
// R_{alpha,beta} (up at alpha, down at beta, alpha >= beta) weighted by a density mu >= 0:
//
//   y(t) = integral_{alpha >= beta} mu(alpha, beta) R_{alpha,beta}[u](t) d alpha d beta.
//
// With the Everett function E(alpha, beta) = the mass of mu over the triangle beta <= b' <= a' <= alpha
// and the memory of alternating dominant extrema s_0 = u_min < ... (the staircase left by the
// wiping-out property), the operator is the finite sum (Mayergoyz 1991, the Everett representation)
//
//   P = sum_{odd i, i + 1 <= L - 1} [E(s_i, s_{i-1}) - E(s_i, s_{i+1})]
//       + E(u, s_{L-1})                               (ascending: the last extremum is a minimum)
//       + E(s_{L-1}, s_{L-2}) - E(s_{L-1}, u)          (descending: the last extremum is a maximum)
//   y = 2 P - E_T,   E_T = E(u_max, u_min)
//
// so negative saturation gives -E_T, positive saturation +E_T, and the first-order reversal identity
// y(alpha) - y(alpha, beta) = 2 E(alpha, beta) holds.
//
// Table. On the uniform grid u_i = u_min + i h, h = (u_max - u_min) / (G - 1), everett[i, j] =
// E(u_i, u_j) for i >= j (row-major, row stride MaxGrid; the values above the diagonal are never read
// but must be finite like every entry of the G x G table, so that a configuration read back or
// exported is a valid one; the diagonal must be 0). Between nodes E is bilinear on the square cells and linear on the diagonal
// half-cells (whose diagonal vertices are 0); on the nodes the model is exact:
//   x = (a - u_min) / h, i = min(floor(x), G - 2), fa = x - i   (b: y, j, fb)
//   i > j:  (1-fa)(1-fb) E(i,j) + fa(1-fb) E(i+1,j) + (1-fa) fb E(i,j+1) + fa fb E(i+1,j+1)
//   i == j: E(i+1,i) max(fa - fb, 0)
// configure() requires every cell mass >= -64 eps E_T (a non-negative density: the Everett function
// is then monotone and every branch of the operator non-decreasing in u).
//
// Range. The output is formed as y = P + (P - E_T), never as 2 P - E_T: P lies in [0, E_T] up to the
// negative mass allowed above (G^2 / 2 cells of at most 64 eps E_T: below 2^-32 E_T) and rounding, so
// no intermediate exceeds E_T (1 + 2^-30). configure() refuses E_T > max (1 - 2^-20) (max the largest
// Scalar), so for every accepted table nothing overflows and the output is exact to rounding.
//
// Decisions. Every discrete decision of apply() (reversal, a merge of the innermost loop, each
// wipe-out, the range ends) compares the input with the input before it and with stored extrema:
// inputs, never computed quantities, so any two implementations given the same inputs take the same
// decisions. The arithmetic is written in one fixed order (the interpolation's four products summed
// left to right; the memory sums acc[k] in stack order; P + (P - E_T)); the reference
// (flexctl.reference.Preisach) performs the same IEEE operations in the same order, so on binary64
// without floating-point contraction (no fused multiply-add) the two outputs are equal to the bit.
// would_merge(v) exposes the merge decision, for an inversion (see Cnia).
//
// Cost. acc[k] holds the sum of the memory terms up to stack entry k (acc[0] = 0, acc[odd k] =
// acc[k-1] + E(s_k, s_{k-1}), acc[even k] = acc[k-1] - E(s_{k-1}, s_k)), written once when the entry is
// pushed. Then P = acc[L-1] + E(u, s_{L-1}) (ascending) or acc[L-1] - E(s_{L-1}, u) (descending): an
// input that moves along a branch costs one evaluation of E, a reversal one more, and a wipe-out
// O(wiped entries). Memory is bounded: when MaxMemory (or max_memory) extrema are stored and a
// reversal needs one more, the innermost pair (the smallest inner loop) is merged away first, and
// merges() counts it. trial(v) gives the output apply(v) would give, bit for bit, without changing
// anything (what an inversion searches with).
//
// Storage (the TableStorage parameter): Held (the default, what the Python binding uses) keeps the
// table in the Config, copied in by configure(); Borrowed makes Config::everett a TableRef to a table
// the caller owns (const, e.g. a static const array in flash; borrow(array) forms it), read in place,
// with the same layout (row stride MaxGrid: for a G x G table in flash, instantiate MaxGrid = G). The
// evaluation is the same code (one pointer to the table, table_data()); configure() refuses a null
// view (OutOfRange) and a view with fewer than (G - 1) MaxGrid + G entries (TooLong), naming everett.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// Classical Preisach operator on a G x G Everett table, with a bounded memory of dominant extrema.
///
/// @tparam Scalar     float or double
/// @tparam MaxGrid    largest table size G (Config::grid <= MaxGrid)
/// @tparam MaxMemory  largest number of stored extrema (Config::max_memory <= MaxMemory)
/// @tparam TableStorage Held (the table in the Config) or Borrowed (a TableRef to a caller-owned table)
template <typename Scalar, int MaxGrid, int MaxMemory, class TableStorage = Held>
class Preisach {
  static_assert(MaxGrid >= 2, "MaxGrid must be >= 2");
  static_assert(MaxGrid <= 4096, "MaxGrid * MaxGrid must stay a sensible table");
  static_assert(MaxMemory >= 2, "MaxMemory must be >= 2");

 public:
  /// The Config fields, in the order of Field; names are the members' (and Python's keywords).
  /// The table size `grid` is part of `everett` (its shape in Python) and reported as `everett`.
  static constexpr std::array<FieldInfo, 4> kFields{{
      {"everett", "G x G with 2 <= G <= MaxGrid (and inside the borrowed view), every entry finite, "
                  "zero diagonal, 0 < E(u_max, u_min) <= max (1 - 2^-20), cell masses >= 0"},
      {"u_min", "finite, < u_max"},
      {"u_max", "finite, > u_min, (u_max - u_min) / (G - 1) finite and > 0"},
      {"max_memory", "2..MaxMemory"},
  }};
  /// Indices into kFields.
  enum Field : std::uint8_t { kEverett = 0, kUMin, kUMax, kMaxMemoryField };

  /// Number of stack entries: s_0 = u_min plus up to MaxMemory extrema.
  static constexpr int kStack = MaxMemory + 1;
  /// Largest accepted E_T: max (1 - 2^-20), max the largest finite Scalar (see the header's Range).
  static constexpr Scalar kTotalMax =
      std::numeric_limits<Scalar>::max() * (Scalar(1) - Scalar(1) / Scalar(1024 * 1024));

  /// The table member: MaxGrid x MaxGrid entries (Held) or a TableRef<Scalar> to them (Borrowed).
  using Table = typename TableStorage::template Table<Scalar, static_cast<std::size_t>(MaxGrid) * MaxGrid>;

  /// The model: Everett table on a uniform grid over [u_min, u_max].
  struct Config {
    Table everett{};                                   ///< E(u_i, u_j) at [i * MaxGrid + j], i >= j
    int grid = 0;                                      ///< G, table size, 2..MaxGrid
    Scalar u_min = Scalar(0);                          ///< lower end of the input range
    Scalar u_max = Scalar(0);                          ///< upper end of the input range
    int max_memory = MaxMemory;                        ///< stored extrema before merging, 2..MaxMemory
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    if (table_data(c.everett) == nullptr) return reject(Status::OutOfRange, kEverett);  // Borrowed: no table
    if (c.grid < 2) return reject(Status::OutOfRange, kEverett);
    if (c.grid > MaxGrid) return reject(Status::TooLong, kEverett);
    // the entries read: up to row G - 1, column G - 1 (always inside a Held table)
    if (table_size(c.everett) < static_cast<std::size_t>(c.grid - 1) * MaxGrid + static_cast<std::size_t>(c.grid))
      return reject(Status::TooLong, kEverett);
    const Result lim = check_limits(c.u_min, c.u_max, kUMin, kUMax);
    if (!lim.ok()) return lim;
    const Scalar h = step_of(c);
    if (!is_finite(h)) return reject(Status::NotFinite, kUMax);
    if (!(h > Scalar(0))) return reject(Status::OutOfRange, kUMax);
    const int g = c.grid;
    for (int i = 0; i < g; ++i)  // the whole G x G table, above the diagonal too
      for (int j = 0; j < g; ++j)
        if (!is_finite(at(c, i, j))) return reject(Status::NotFinite, kEverett);
    for (int i = 0; i < g; ++i)
      if (at(c, i, i) != Scalar(0)) return reject(Status::OutOfRange, kEverett);
    const Scalar total = at(c, g - 1, 0);
    if (!(total > Scalar(0))) return reject(Status::OutOfRange, kEverett);
    // Headroom for P + (P - E_T) and the interpolation's sums (see the header): 2^-20 of the range.
    if (total > kTotalMax) return reject(Status::OutOfRange, kEverett);
    // Rounding slack of a table computed from a density: 64 eps E_T.
    const Scalar tol = Scalar(64) * std::numeric_limits<Scalar>::epsilon() * total;
    for (int k = 0; k + 1 < g; ++k)  // diagonal half-cells
      if (!(at(c, k + 1, k) >= -tol)) return reject(Status::OutOfRange, kEverett);
    for (int i = 1; i < g; ++i)  // square cells (i-1, i) x (j, j+1)
      for (int j = 0; j + 2 <= i; ++j) {
        const Scalar m = at(c, i, j) - at(c, i - 1, j) - at(c, i, j + 1) + at(c, i - 1, j + 1);
        if (!(m >= -tol)) return reject(Status::OutOfRange, kEverett);  // also NaN from an overflow
      }
    if (c.max_memory < 2 || c.max_memory > MaxMemory) return reject(Status::OutOfRange, kMaxMemoryField);
    return Result{};
  }

  /// Accept a configuration; on failure the previous one stays in force.
  /// A successful configure() is followed by reset() (negative saturation).
  Result configure(const Config& c) noexcept {
    const Result r = validate(c);
    if (!r.ok()) return r;
    config_ = c;
    h_ = step_of(c);
    total_ = at(c, c.grid - 1, 0);
    {  // the output at u_max from s = [u_min], as evaluate() computes it (bitwise)
      const Scalar p = Scalar(0) + everett(c.u_max, c.u_min);
      const Scalar y = p + (p - total_);
      y_top_ = y == y ? clamp(y, -total_, total_) : total_;
    }
    configured_ = true;
    reset_default();
    return r;
  }

  /// The configuration in force (Config{} before the first successful configure()).
  const Config& config() const noexcept { return configured_ ? config_ : default_config(); }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }

  /// Negative saturation (the state after applying u_min; merges and faults cleared).
  void reset() noexcept { reset_default(); }

  /// Negative saturation, then apply(u0); a non-finite u0 leaves negative saturation and flags a fault.
  void reset(Scalar u0) noexcept {
    reset_default();
    if (!is_finite(u0)) {
      fault_ = true;
      fault_count_ = 1;
      return;
    }
    (void)apply(u0);
  }

  /// Apply input v (clamped into [u_min, u_max]; saturation is not a fault) and return the output,
  /// always finite and inside [-span(), span()]. A non-finite v changes nothing: the last output is
  /// held and fault() is set until the next finite input. Before configure(): returns 0, faults.
  Scalar apply(Scalar v) noexcept {
    if (!configured_ || !is_finite(v)) return hold(y_, fault_, fault_count_);
    fault_ = false;
    Move m;
    const Scalar y = evaluate(v, m);
    if (m.push >= 0 && m.push < m.length) {
      s_[m.push] = m.push_value;
      acc_[m.push] = m.push_acc;
    }
    length_ = m.length;
    if (m.input != u_) pending_valid_ = false;  // a new state (v == u changes nothing)
    if (m.merged && merges_ != std::numeric_limits<std::uint32_t>::max()) ++merges_;
    u_ = m.input;
    y_ = y;
    return y;
  }

  /// The controller contract's name for apply().
  Scalar step(Scalar v) noexcept { return apply(v); }

  /// True when apply(v) would merge the innermost loop away: v (clamped) reverses the input with a
  /// full memory (max_memory extrema stored) and the input has moved since the last extremum. A
  /// comparison of inputs only (see the header's Decisions); false for a non-finite v or before
  /// configure(). It depends on the direction of v from input() only, not on how far it goes.
  bool would_merge(Scalar v) const noexcept {
    if (!configured_ || !is_finite(v)) return false;
    v = clamp(v, config_.u_min, config_.u_max);
    return v != u_ && merges_on(reverses(v));
  }

  /// The output apply(v) would return (bitwise), without changing the state; the held output
  /// for a non-finite v (or before configure()). A full memory merges in apply(), so trial()
  /// includes that merge too: the output can jump at v = input() then.
  Scalar trial(Scalar v) const noexcept {
    if (!configured_ || !is_finite(v)) return y_;
    Move m;
    return evaluate(v, m);
  }

  /// n inputs at once: out[i] is what the i-th of n apply(in[i]) calls returns. out may alias in.
  void run(const Scalar* in, Scalar* out, int n) noexcept {
    for (int i = 0; i < n; ++i) out[i] = apply(in[i]);
  }

  /// The last output y (held while faulted).
  Scalar output() const noexcept { return y_; }
  /// The current (clamped) input u.
  Scalar input() const noexcept { return u_; }
  /// E_T = E(u_max, u_min): outputs lie in [-span(), span()] (0 before configure()).
  Scalar span() const noexcept { return total_; }
  /// Lower end of the input range.
  Scalar u_min() const noexcept { return config_.u_min; }
  /// Upper end of the input range.
  Scalar u_max() const noexcept { return config_.u_max; }
  /// Number of stored extrema n (the stack without s_0 = u_min).
  int memory_length() const noexcept { return length_ > 0 ? length_ - 1 : 0; }
  /// Stored extremum k (0-based, k < memory_length()): s_{k+1}; odd k+1 are maxima.
  Scalar memory(int k) const noexcept { return s_[k + 1]; }
  /// True when the input is rising (the last stored entry is a minimum, or s_0 only).
  bool ascending() const noexcept { return ((length_ - 1) & 1) == 0; }
  /// How often a full memory merged away its innermost loop since reset().
  std::uint32_t merges() const noexcept { return merges_; }
  /// True when the last apply() had a non-finite input (or came before configure()).
  bool fault() const noexcept { return fault_; }
  /// Faulted apply() calls since the last reset().
  std::uint32_t fault_count() const noexcept { return fault_count_; }

  /// The interpolated Everett function E(a, b) for u_min <= b <= a <= u_max (see the header).
  Scalar everett(Scalar a, Scalar b) const noexcept {
    const Scalar* const e = table_data(config_.everett);
    const int top = config_.grid - 2;
    const Scalar x = (a - config_.u_min) / h_;
    const Scalar y = (b - config_.u_min) / h_;
    int i = static_cast<int>(x);  // x >= 0: truncation is floor
    int j = static_cast<int>(y);
    i = i < top ? i : top;
    j = j < top ? j : top;
    const Scalar fa = x - Scalar(i);
    const Scalar fb = y - Scalar(j);
    if (i > j) {
      const Scalar* const r0 = e + i * MaxGrid;
      const Scalar* const r1 = r0 + MaxGrid;
      return (Scalar(1) - fa) * (Scalar(1) - fb) * r0[j] + fa * (Scalar(1) - fb) * r1[j] +
             (Scalar(1) - fa) * fb * r0[j + 1] + fa * fb * r1[j + 1];
    }
    if (i < j) return Scalar(0);  // a < b: outside the Preisach triangle
    const Scalar d = fa - fb;
    return e[(i + 1) * MaxGrid + i] * (d > Scalar(0) ? d : Scalar(0));
  }

 private:
  // What apply(v) does to the stack: its new length, at most one pushed entry (at index push,
  // -1 for none) and the new input. Entries below push are untouched.
  struct Move {
    int length = 1;
    int push = -1;
    Scalar push_value = Scalar(0);
    Scalar push_acc = Scalar(0);
    Scalar input = Scalar(0);
    bool merged = false;
  };

  static const Config& default_config() noexcept {
    static const Config d{};
    return d;
  }
  // All-zero defaults: a static instance lands in .bss, not as a flash image in .data.
  static constexpr Config zero_config() noexcept {
    Config c{};
    c.max_memory = 0;
    return c;
  }

  static Scalar at(const Config& c, int i, int j) noexcept {
    return table_data(c.everett)[static_cast<std::size_t>(i * MaxGrid + j)];
  }
  static Scalar step_of(const Config& c) noexcept { return (c.u_max - c.u_min) / Scalar(c.grid - 1); }

  void reset_default() noexcept {
    s_[0] = config_.u_min;
    acc_[0] = Scalar(0);
    length_ = 1;
    u_ = config_.u_min;
    y_ = -total_;
    merges_ = 0;
    fault_ = false;
    fault_count_ = 0;
    pending_valid_ = false;
  }

  // True when a (clamped) v != u reverses the direction of the input.
  bool reverses(Scalar v) const noexcept {
    const bool asc = ((length_ - 1) & 1) == 0;
    return asc ? v < u_ : v > u_;
  }
  // The merge decision of a move that does (reversal) or does not reverse: a full memory, and an
  // input that moved since the last extremum (else the reversal drops that extremum instead).
  bool merges_on(bool reversal) const noexcept {
    return reversal && u_ != s_[length_ - 1] && length_ - 1 == config_.max_memory;
  }

  // The memory update of apply() (reversal, merge, wipe-out) on a virtual stack, and its output.
  Scalar evaluate(Scalar v, Move& m) const noexcept {
    v = clamp(v, config_.u_min, config_.u_max);
    m.input = v;
    m.length = length_;
    if (v == u_) return y_;
    int len = length_;
    const bool reversal = reverses(v);
    m.merged = merges_on(reversal);
    if (v == config_.u_max || v == config_.u_min) {
      // A range end wipes the whole memory out: the output is the saturation value (precomputed
      // with the very expression the general path ends with), in O(1) instead of O(memory).
      m.length = 1;
      return v == config_.u_max ? y_top_ : -total_;
    }
    if (reversal) {
      if (u_ == s_[len - 1]) {
        --len;  // no movement since the last extremum: it is no extremum (len >= 2 here, see apply)
      } else {
        if (m.merged) len -= 2;  // the innermost loop (s_{L-2}, s_{L-1}) merged away
        // u becomes the newest extremum, at index len. Its memory sum depends on the state only:
        // computed once per state (an inversion tries many reversal inputs from one state).
        if (!pending_valid_) {
          pending_acc_ = (len & 1) ? acc_[len - 1] + everett(u_, s_[len - 1]) : acc_[len - 1] - everett(s_[len - 1], u_);
          pending_valid_ = true;
        }
        m.push = len;
        m.push_value = u_;
        m.push_acc = pending_acc_;
        ++len;
      }
    }
    // Wiping-out: every extremum the input passes (and its partner) is forgotten. s_{len-2} is
    // always an untouched entry (the pushed one, if any, is at len - 1 or gone).
    if (((len - 1) & 1) == 0) {
      while (len >= 3 && v >= s_[len - 2]) len -= 2;
    } else {
      while (len >= 2 && v <= s_[len - 2]) len -= 2;
      if (len == 0) len = 1;  // back to s = [u_min], ascending
    }
    m.length = len;
    const int t = len - 1;
    const bool pushed = t == m.push;
    const Scalar top = pushed ? m.push_value : s_[t];
    const Scalar base = pushed ? m.push_acc : acc_[t];
    const Scalar p = (t & 1) ? base - everett(top, v) : base + everett(v, top);
    // 2 P - E_T written as P + (P - E_T): no overflow for any accepted E_T
    const Scalar y = p + (p - total_);
    return y == y ? clamp(y, -total_, total_) : y_;
  }

  Config config_ = zero_config();
  Scalar h_ = Scalar(0);
  Scalar total_ = Scalar(0);
  Scalar y_top_ = Scalar(0);  // the output in positive saturation
  std::array<Scalar, kStack> s_{};    // s_0 = u_min, then alternating maxima (odd) and minima (even)
  std::array<Scalar, kStack> acc_{};  // memory sums up to each entry (see the header)
  int length_ = 0;                    // L, entries in use (1..kStack once configured)
  Scalar u_ = Scalar(0);
  Scalar y_ = Scalar(0);
  std::uint32_t merges_ = 0;
  std::uint32_t fault_count_ = 0;
  bool fault_ = false;
  bool configured_ = false;
  // The memory sum of u as the newest extremum, should the next input reverse (a cache of
  // evaluate(): written by the const trial() too, so an inversion evaluates it once per step).
  mutable Scalar pending_acc_ = Scalar(0);
  mutable bool pending_valid_ = false;
};

}  // namespace flexctl

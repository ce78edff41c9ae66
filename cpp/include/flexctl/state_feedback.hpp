// flexctl/state_feedback.hpp - discrete state feedback with a prediction observer: the feedback
// block of the PZT scanner's closed loop in Xu & Meckl's robust time-optimal command shaping of
// piezoactuators for STM scanning (Fig. 8: pole placement around the shaped command), with the
// prediction estimator of Franklin, Powell & Workman, "Digital Control of Dynamic Systems"
// (x_hat(k+1) = A x_hat(k) + B u(k) + L (y(k) - C x_hat(k))).
//
// Plant model x(k+1) = A x(k) + B u(k), y(k) = C x(k) (NX states, NU inputs, NY outputs); the
// shaped feedforward u_ff(k) and the nominal state x_ref(k) it produces come from a CommandTable.
// Per step (observer form), with the estimate x_hat of the current state:
//   u = clamp(u_ff - K (x_hat - x_ref), u_min, u_max)               (componentwise)
//   x_next = A x_hat + B u + L (y - C x_hat)
// The observer is driven by the clamped u: it predicts with the input the plant received, so
// saturation does not bias the estimate. K and L are designed offline (e.g. pole placement,
// scipy.signal.place_poles on (A, B) and on (A', C')); the estimator error obeys
// e(k+1) = (A - L C) e(k), the regulator x(k+1) = (A - B K) x(k) (separation principle).
// Measured-state form (step_state): u = clamp(u_ff - K (x - x_ref)); x_hat = x.
//
// Evaluation order (the reference flexctl.reference.StateFeedback uses the same): every
// matrix-vector product is a plain sum in index order j = 0..n-1, ((M_i0 v_0 + M_i1 v_1) + ...),
// and the terms are added left to right as written: x_next_i = ((A x_hat)_i + (B u)_i) + (L r)_i
// with r = y - C x_hat; u_i = u_ff_i - (K d)_i with d = x_hat - x_ref.
//
// Storable bound. BOUND = sqrt(max) / 64 (max the largest Scalar) caps every matrix entry (validate),
// every input component and every state component: a product of two such values is <= max / 4096,
// so no sum of this controller overflows for NX, NU, NY <= 64.
// Faults: a step faults when an input component (y, x_ref, u_ff; x in step_state) is NaN or larger
// than BOUND in magnitude, or (observer form) when a component of x_next is: the last output is held
// (clamp(0, u_min, u_max) before the first good step), x_hat and k do not change, fault() is set and
// fault_count() counts it (saturating); the next good step resumes and clears the flag. k, the good
// steps since reset(), is a Step (numeric.hpp: saturates at 2^63 - 1).
// Cost: NU (NX) + NX (NX + NU + NY) + NY NX multiply-adds per observer step (NX = 4, NU = NY = 1: 32),
// no branch on the data: the fault decision accumulates max |v| and the NaN/Inf detector v * 0 over the
// components (StorableGuard, numeric.hpp) and branches once.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// Discrete state feedback u = u_ff - K (x_hat - x_ref) with a prediction observer (Xu & Meckl, Fig. 8).
///
/// @tparam Scalar float or double
/// @tparam NX     states, 1..64
/// @tparam NU     inputs, 1..64
/// @tparam NY     measured outputs, 1..64
template <typename Scalar, int NX, int NU = 1, int NY = 1>
class StateFeedback {
  static_assert(NX >= 1 && NX <= 64 && NU >= 1 && NU <= 64 && NY >= 1 && NY <= 64,
                "StateFeedback needs 1 <= NX, NU, NY <= 64");

 public:
  using StateVector = Eigen::Matrix<Scalar, NX, 1>;  ///< x, x_hat, x_ref
  using Input = Eigen::Matrix<Scalar, NU, 1>;   ///< u, u_ff
  using Output = Eigen::Matrix<Scalar, NY, 1>;  ///< y
  using MatA = Eigen::Matrix<Scalar, NX, NX>;   ///< A
  using MatB = Eigen::Matrix<Scalar, NX, NU>;   ///< B
  using MatC = Eigen::Matrix<Scalar, NY, NX>;   ///< C
  using MatK = Eigen::Matrix<Scalar, NU, NX>;   ///< K
  using MatL = Eigen::Matrix<Scalar, NX, NY>;   ///< L

  /// Config fields, in the order validate() checks them (index = Field).
  static constexpr std::array<FieldInfo, 7> kFields{{
      {"A", "(nx, nx), every entry finite with |a| <= sqrt(max) / 64"},
      {"B", "(nx, nu), every entry finite with |b| <= sqrt(max) / 64"},
      {"C", "(ny, nx), every entry finite with |c| <= sqrt(max) / 64"},
      {"K", "(nu, nx), every entry finite with |k| <= sqrt(max) / 64"},
      {"L", "(nx, ny), every entry finite with |l| <= sqrt(max) / 64"},
      {"u_min", "finite, u_min < u_max"},
      {"u_max", "finite"},
  }};
  /// Index of each Config field in kFields (Result::field).
  enum Field : std::uint8_t { kA = 0, kB, kC, kK, kL, kUMin, kUMax };

  /// Model, gains and actuator limits (member names are the Python keywords).
  struct Config {
    MatA A = MatA::Zero();  ///< state transition of the discrete model
    MatB B = MatB::Zero();  ///< input matrix
    MatC C = MatC::Zero();  ///< output matrix
    MatK K = MatK::Zero();  ///< state-feedback gain
    MatL L = MatL::Zero();  ///< prediction-observer gain
    Scalar u_min = std::numeric_limits<Scalar>::lowest();  ///< lower limit of every input (default: none)
    Scalar u_max = std::numeric_limits<Scalar>::max();     ///< upper limit of every input (default: none)
  };

  /// sqrt(max) / 64: the largest |entry|, |input| and |state| accepted (see the header comment).
  static Scalar bound() noexcept { return std::sqrt(std::numeric_limits<Scalar>::max()) / Scalar(64); }

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    const Scalar b = bound();
    Result r = entries_within(c.A, b, kA);
    if (r.ok()) r = entries_within(c.B, b, kB);
    if (r.ok()) r = entries_within(c.C, b, kC);
    if (r.ok()) r = entries_within(c.K, b, kK);
    if (r.ok()) r = entries_within(c.L, b, kL);
    if (r.ok()) r = check_limits(c.u_min, c.u_max, kUMin, kUMax);
    return r;
  }

  /// Accept a configuration; on failure the previous one stays in force. A successful configure()
  /// is followed by reset() (x_hat = 0).
  Result configure(const Config& c) noexcept {
    const Result r = validate(c);
    if (!r.ok()) return r;
    cfg_ = c;
    bound_ = bound();
    configured_ = true;
    reset();
    return r;
  }

  /// x_hat = 0, k = 0, fault cleared, fault_count = 0, held u = clamp(0, u_min, u_max).
  void reset() noexcept { start(StateVector::Zero()); }

  /// As reset(), with x_hat = x0. Returns false (and changes nothing) when a component of x0 is NaN
  /// or larger than bound() in magnitude.
  bool reset(const StateVector& x0) noexcept {
    StorableGuard<Scalar> g;
    for (int i = 0; i < NX; ++i) g.add(x0(i));
    if (!g.ok(bound_)) return false;
    start(x0);
    return true;
  }

  /// Observer form: the measured output y, the nominal state x_ref and the feedforward u_ff of this
  /// sample. Returns the clamped u and advances the estimate; a faulted step holds the last u.
  const Input& step(const Output& y, const StateVector& x_ref, const Input& u_ff) noexcept {
    if (!configured_) return hold();
    StorableGuard<Scalar> in;
    inputs(in, x_ref, u_ff);
    for (int i = 0; i < NY; ++i) in.add(y(i));
    Input u;
    control(st_.x_hat, x_ref, u_ff, u);
    Scalar r[NY];  // innovation y - C x_hat
    for (int i = 0; i < NY; ++i) r[i] = y(i) - dot_row(cfg_.C, i, st_.x_hat);
    StateVector next;
    StorableGuard<Scalar> nx;
    for (int i = 0; i < NX; ++i) {
      Scalar ax = Scalar(0), bu = Scalar(0), lr = Scalar(0);
      for (int j = 0; j < NX; ++j) ax += cfg_.A(i, j) * st_.x_hat(j);
      for (int j = 0; j < NU; ++j) bu += cfg_.B(i, j) * u(j);
      for (int j = 0; j < NY; ++j) lr += cfg_.L(i, j) * r[j];
      next(i) = (ax + bu) + lr;
      nx.add(next(i));
    }
    if (!(in.ok(bound_) && nx.ok(bound_))) return hold();
    st_.x_hat = next;
    return accept(u);
  }

  /// Measured-state form: u = clamp(u_ff - K (x - x_ref)), then x_hat = x (faults on the inputs only).
  const Input& step_state(const StateVector& x, const StateVector& x_ref, const Input& u_ff) noexcept {
    if (!configured_) return hold();
    StorableGuard<Scalar> in;
    inputs(in, x_ref, u_ff);
    for (int i = 0; i < NX; ++i) in.add(x(i));
    if (!in.ok(bound_)) return hold();
    Input u;
    control(x, x_ref, u_ff, u);
    st_.x_hat = x;
    return accept(u);
  }

  /// Current state estimate (the prediction of the state at the next step, observer form).
  const StateVector& x_hat() const noexcept { return st_.x_hat; }
  /// Last applied (clamped) input; clamp(0, u_min, u_max) before the first good step.
  const Input& u() const noexcept { return st_.u; }
  /// Good steps since reset() (saturating at kStepMax).
  Step k() const noexcept { return st_.k; }
  /// True when the last step faulted (u held).
  bool fault() const noexcept { return st_.fault; }
  /// Faulted steps since reset() (saturates).
  std::uint32_t fault_count() const noexcept { return st_.fault_count; }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }
  /// The configuration in force (Config{} before the first successful configure()).
  const Config& config() const noexcept { return cfg_; }

 private:
  struct Run {
    StateVector x_hat = StateVector::Zero();
    Input u = Input::Zero();
    Step k = 0;
    std::uint32_t fault_count = 0;
    bool fault = false;
  };

  // Every entry finite (NotFinite), then every |entry| <= b (OutOfRange). One pass (StorableGuard): a
  // NaN/Inf shows in finite(), and once every entry is finite, max |entry| is exact (two loops,
  // check_finite() then within(), made validate() 364 bytes larger on the Cortex-M4F).
  template <class M>
  static Result entries_within(const M& m, Scalar b, std::uint8_t f) noexcept {
    StorableGuard<Scalar> g;
    for (int i = 0; i < m.size(); ++i) g.add(m.data()[i]);
    if (!(g.bad == g.bad)) return reject(Status::NotFinite, f);
    return g.big <= b ? Result{} : reject(Status::OutOfRange, f);
  }
  template <class M>
  static Scalar dot_row(const M& m, int i, const StateVector& v) noexcept {
    Scalar s = Scalar(0);
    for (int j = 0; j < NX; ++j) s += m(i, j) * v(j);
    return s;
  }
  static void inputs(StorableGuard<Scalar>& g, const StateVector& x_ref, const Input& u_ff) noexcept {
    for (int i = 0; i < NX; ++i) g.add(x_ref(i));
    for (int i = 0; i < NU; ++i) g.add(u_ff(i));
  }
  // u = clamp(u_ff - K (x - x_ref)): d first, then the index-order sum.
  void control(const StateVector& x, const StateVector& x_ref, const Input& u_ff, Input& u) const noexcept {
    StateVector d;
    for (int j = 0; j < NX; ++j) d(j) = x(j) - x_ref(j);
    for (int i = 0; i < NU; ++i) u(i) = clamp(u_ff(i) - dot_row(cfg_.K, i, d), cfg_.u_min, cfg_.u_max);
  }
  void start(const StateVector& x0) noexcept {
    st_ = Run{};
    st_.x_hat = x0;
    if (configured_) st_.u.setConstant(clamp(Scalar(0), cfg_.u_min, cfg_.u_max));
  }
  const Input& accept(const Input& u) noexcept {
    st_.u = u;
    advance(st_.k);
    st_.fault = false;
    return st_.u;
  }
  const Input& hold() noexcept { return flexctl::hold(st_.u, st_.fault, st_.fault_count); }

  Config cfg_{};
  Scalar bound_ = bound();
  Run st_{};
  bool configured_ = false;
};

}  // namespace flexctl

// flexctl/smcpe.hpp - sliding mode control with perturbation estimation
// (seed 000 sec. 3; Elmali & Olgac 1992; ALGORITHMS.md section 1).
//
// Plant: M coordinates of order N,  x^(N) = f(X) + B(X) u + Psi.
// Surface (Hurwitz, C_{j,N-1} = 1):  s_j = sum_{k=0}^{N-1} C_{j,k} e_j^(k),  e = x - x_d.
// Control (eq. 12 with the estimate of eq. 9/15 substituted, f cancels):
//   Psi_hat(t) = xhat^(N)(t) - B u(t - dt),  xhat^(N) = [x^(N-1)(t) - x^(N-1)(t - dt)] / dt
//   u(t) = sat_u( B^-1 [ -P s - k sat(s / eps) - Psi_hat + x_d^(N) - xi ] ),  xi_j = sum_{k=0}^{N-2} C_{j,k} e_j^(k+1)
// u(t - dt) is the value actually applied (after the actuator clamp).
// First step after reset(): no previous sample, Psi_hat = 0 (the full law with f = 0).
// After a faulted step the estimate is not refreshed on the next step (no valid previous
// sample): the last finite Psi_hat is reused once, then the backward difference resumes.
// A step faults when an input is not finite or the law overflows: the bracket of the
// increment form above (with Psi_hat for xhat^(N) when there is no previous sample) or the
// clamped u is not finite; the last output is then held.
// Estimator-loop stability: u_k = (I - B_true B^-1) u_{k-1} + ..., so every eigenvalue of
// B_true B^-1 must lie in (0, 2).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// True when the monic polynomial lambda^D + c[D-1] lambda^(D-1) + ... + c[0] is
/// strictly Hurwitz (Routh: every first-column entry > 0; a zero rejects). D = 0
/// (the surface s = e of a first-order coordinate) is trivially Hurwitz.
template <typename Scalar, int D>
bool monic_hurwitz(const std::array<Scalar, (D > 0 ? D : 1)>& c) noexcept {
  if constexpr (D == 0) {
    (void)c;
    return true;
  } else {
    constexpr int W = D / 2 + 2;
    std::array<std::array<Scalar, W>, D + 1> r{};
    for (int i = 0; i <= D; ++i) {  // rows 0 and 1: a_0 = 1, a_2, ... and a_1, a_3, ... (a_i = c[D - i])
      const Scalar a = i == 0 ? Scalar(1) : c[D - i];
      if (!is_finite(a)) return false;
      r[i % 2][i / 2] = a;
    }
    for (int i = 2; i <= D; ++i) {
      const Scalar p = r[i - 1][0];
      if (!(p > Scalar(0))) return false;
      for (int j = 0; j + 1 < W; ++j) r[i][j] = (p * r[i - 2][j + 1] - r[i - 2][0] * r[i - 1][j + 1]) / p;
    }
    for (int i = 0; i <= D; ++i)
      if (!(r[i][0] > Scalar(0))) return false;
    return true;
  }
}

/// SMCPE for M coordinates of order N.
///
/// @tparam Scalar float or double
/// @tparam M      number of coordinates (inputs)
/// @tparam N      order of each coordinate (x^(N) is driven by u)
template <typename Scalar, int M, int N>
class Smcpe {
  static_assert(M >= 1 && M <= 4 && N >= 1, "Smcpe needs 1 <= M <= 4 and N >= 1");

 public:
  using Vector = Eigen::Matrix<Scalar, M, 1>;            ///< one value per coordinate
  using Matrix = Eigen::Matrix<Scalar, M, M>;            ///< input matrix
  using Surface = Eigen::Matrix<Scalar, M, N - 1>;       ///< C_{j,0..N-2} (C_{j,N-1} = 1 implied)
  using Measured = Eigen::Matrix<Scalar, M, N>;          ///< x: column i is the i-th derivative
  using Desired = Eigen::Matrix<Scalar, M, N + 1>;       ///< x_d: derivatives 0..N

  /// Controller parameters (per-axis vectors; B is the nominal input matrix).
  struct Config {
    Scalar dt = Scalar(0);                       ///< sample period tau, s
    Surface C = Surface::Zero();                 ///< surface coefficients, each row a Hurwitz polynomial
    Vector P = Vector::Zero();                   ///< linear reaching gain (s' = -P s - ...), >= 0
    Vector k = Vector::Zero();                   ///< switching gain, >= 0
    Vector eps = Vector::Ones();                 ///< boundary-layer width, > 0
    Matrix B = Matrix::Identity();               ///< nominal input matrix, invertible
    Vector u_min = Vector::Constant(Scalar(-1)); ///< actuator lower limit
    Vector u_max = Vector::Constant(Scalar(1));  ///< actuator upper limit
  };

  /// Run-time state.
  struct State {
    Vector u = Vector::Zero();         ///< last applied (clamped) input u(t - dt)
    Vector u_before = Vector::Zero();  ///< the input before that, u(t - 2 dt)
    Vector s = Vector::Zero();         ///< last sliding variable
    Vector xhat = Vector::Zero();      ///< last xhat^(N); Psi_hat itself when !psi_from_difference
    Vector x_last = Vector::Zero();    ///< x^(N-1) at the previous step
    bool psi_from_difference = false;  ///< Psi_hat = xhat - B u_before (else Psi_hat = xhat)
    bool primed = false;               ///< x_last holds a valid previous sample
    bool fault = false;                ///< the last step had a non-finite input (or overflowed)
    std::uint32_t fault_count = 0;     ///< faulted steps since reset (saturates)
  };

  /// Check a configuration without touching the instance.
  static Status validate(const Config& c) noexcept {
    Matrix inv;
    return check(c, inv);
  }

  /// Accept a configuration (B^-1 computed here, once); on failure nothing changes.
  /// A successful configure() is followed by reset().
  Status configure(const Config& c) noexcept {
    Matrix inv;
    const Status s = check(c, inv);
    if (s != Status::Ok) return s;
    cfg_ = c;
    b_inv_ = inv;
    inv_dt_ = Scalar(1) / c.dt;
    inv_eps_ = c.eps.cwiseInverse();
    configured_ = true;
    reset();
    return Status::Ok;
  }

  /// Replace the nominal input matrix (state-dependent B(X)); keeps the state.
  Status set_input_matrix(const Matrix& b) noexcept {
    Matrix inv;
    const Status s = invert(b, inv);
    if (s != Status::Ok) return s;
    if (st_.psi_from_difference) {  // freeze the last estimate as formed with the old B
      st_.xhat = perturbation();
      st_.psi_from_difference = false;
    }
    cfg_.B = b;
    b_inv_ = inv;
    return Status::Ok;
  }

  /// Forget the past: u(t - dt) = 0, no previous sample, Psi_hat = 0.
  void reset() noexcept { st_ = State{}; }

  /// One control step. x: measured derivatives 0..N-1, xd: desired derivatives 0..N.
  /// Returns the clamped input; a non-finite input (or an overflow) holds the last one and sets fault().
  const Vector& step(const Measured& x, const Desired& xd) noexcept {
    if (!configured_) return hold();
    // w = -P s - k sat(s / eps) + x_d^(N) - xi: eq. 12 without the estimate.
    Vector s, w;
    for (int j = 0; j < M; ++j) {
      Scalar e[N];
      for (int i = 0; i < N; ++i) e[i] = x(j, i) - xd(j, i);
      Scalar sj = e[N - 1], xij = Scalar(0);
      for (int i = 0; i < N - 1; ++i) {
        sj += cfg_.C(j, i) * e[i];
        xij += cfg_.C(j, i) * e[i + 1];
      }
      s(j) = sj;
      w(j) = -cfg_.P(j) * sj - cfg_.k(j) * sat(sj * inv_eps_(j)) + xd(j, N) - xij;
    }
    Vector d, u, xhat;
    if (st_.primed) {
      // Psi_hat = xhat^(N) - B u(t - dt) substituted: u = u(t - dt) + B^-1 (w - xhat^(N)).
      xhat = (x.col(N - 1) - st_.x_last) * inv_dt_;
      d = w - xhat;
      u = st_.u + b_inv_ * d;
    } else {
      // No previous sample: the stored estimate (0 after reset, the last one after a fault).
      xhat = perturbation();
      d = w - xhat;
      u = b_inv_ * d;
    }
    for (int j = 0; j < M; ++j) u(j) = clamp(u(j), cfg_.u_min(j), cfg_.u_max(j));
    // One test covers every input: each x(j, i), xd(j, i) enters d_j through s_j (whose
    // Hurwitz coefficients are all > 0, so a NaN/Inf there makes -P s non-finite whatever
    // P >= 0 is) or directly (xd^(N)); u is tested too because Inf - Inf from an
    // overflow of huge finite values can appear in B^-1 d. d + u is non-finite when
    // either is (u is clamped, so the sum cannot overflow unless d already nearly has).
    if (!all_finite(Vector(d + u))) return hold();
    st_.psi_from_difference = st_.primed;
    st_.xhat = xhat;  // xhat^(N), or Psi_hat itself when not primed
    st_.u_before = st_.u;
    st_.u = u;
    st_.s = s;
    st_.x_last = x.col(N - 1);
    st_.primed = true;
    st_.fault = false;
    return st_.u;
  }

  /// Last applied input.
  const Vector& u() const noexcept { return st_.u; }
  /// Last sliding variable s.
  const Vector& s() const noexcept { return st_.s; }
  /// Last perturbation estimate Psi_hat = xhat^(N) - B u(t - dt) (eq. 9/15 without f),
  /// formed on demand so that step() needs no B u product.
  Vector perturbation() const noexcept {
    return st_.psi_from_difference ? Vector(st_.xhat - cfg_.B * st_.u_before) : st_.xhat;
  }
  /// True when the last step() saw a non-finite input or its law overflowed (output held).
  bool fault() const noexcept { return st_.fault; }
  /// Faulted steps since the last reset().
  std::uint32_t fault_count() const noexcept { return st_.fault_count; }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }
  /// The accepted configuration.
  const Config& config() const noexcept { return cfg_; }
  /// Read-only view of the run-time state.
  const State& state() const noexcept { return st_; }

 private:
  const Vector& hold() noexcept {
    st_.fault = true;
    st_.primed = false;
    if (st_.fault_count < std::numeric_limits<std::uint32_t>::max()) ++st_.fault_count;
    return st_.u;
  }

  // Closed-form inverse (M <= 4); singular when |det| is below a relative
  // threshold of the matrix scale, so near-singular B are rejected too.
  static Status invert(const Matrix& b, Matrix& inv) noexcept {
    if (!b.allFinite()) return Status::SingularInputMatrix;
    Scalar scale = b.cwiseAbs().maxCoeff();
    if (!(scale > Scalar(0))) return Status::SingularInputMatrix;
    Scalar tiny = Scalar(1);
    for (int j = 0; j < M; ++j) tiny *= scale;
    tiny *= Scalar(16) * std::numeric_limits<Scalar>::epsilon();
    Scalar det = Scalar(0);
    bool ok = false;
    b.computeInverseAndDetWithCheck(inv, det, ok, tiny);
    if (!ok || !inv.allFinite()) return Status::SingularInputMatrix;
    return Status::Ok;
  }

  static Status check(const Config& c, Matrix& inv) noexcept {
    if (!is_finite(c.dt) || !(c.dt > Scalar(0))) return Status::InvalidDt;
    for (int j = 0; j < M; ++j) {
      std::array<Scalar, (N > 1 ? N - 1 : 1)> poly{};
      for (int i = 0; i < N - 1; ++i) poly[i] = c.C(j, i);
      if (!monic_hurwitz<Scalar, N - 1>(poly)) return Status::InvalidSurface;
      if (!is_finite(c.P(j)) || c.P(j) < Scalar(0)) return Status::InvalidGainP;
      if (!is_finite(c.k(j)) || c.k(j) < Scalar(0)) return Status::InvalidGain;
      if (!is_finite(c.eps(j)) || !(c.eps(j) > Scalar(0))) return Status::InvalidBoundaryLayer;
      if (!is_finite(c.u_min(j)) || !is_finite(c.u_max(j)) || !(c.u_min(j) < c.u_max(j)))
        return Status::InvalidLimits;
    }
    return invert(c.B, inv);
  }

  Config cfg_{};
  Matrix b_inv_ = Matrix::Identity();
  Scalar inv_dt_ = Scalar(0);
  Vector inv_eps_ = Vector::Ones();
  State st_{};
  bool configured_ = false;
};

}  // namespace flexctl

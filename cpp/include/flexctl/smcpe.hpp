// flexctl/smcpe.hpp - sliding mode control with perturbation estimation (SMCPE):
// Jalili & Olgac (1998), "Time-optimal/sliding mode control implementation for robust
// tracking of uncertain flexible structures", Mechatronics 8, sec. 3, eq. 8-15, after
// Elmali & Olgac (1992).
//
// Plant: M coordinates of order N,  x^(N) = f(X) + B(X) u + Psi              (eq. 8-9)
// Surface (Hurwitz, C_{j,N-1} = 1):  s_j = sum_{k=0}^{N-1} C_{j,k} e_j^(k), e = x - x_d   (eq. 10)
// Target s' = -P s - k sat(s / eps) (eq. 11, 14). Control (eq. 12) with the estimate of
// eq. 9/15 substituted:
//   Psi_hat(t) = xhat^(N)(t) - B u(t - dt) - f,  xhat^(N) = [x^(N-1)(t) - x^(N-1)(t - dt)] / dt
//   u(t) = u(t - dt) + B^-1 [ w - xhat^(N) ],  w = -P s - k sat(s / eps) + x_d^(N) - xi,
//   xi_j = sum_{k=0}^{N-2} C_{j,k} e_j^(k+1)                                   (eq. 13)
// f cancels, so only the nominal B is needed; u(t - dt) is the value actually applied
// (after the actuator clamp), hence the increment form needs no B u product.
//
// Without a valid previous sample (after reset(), after a fault) the last estimate
// Psi_e = xhat_e - B u_e is reused: u = B^-1 (w - Psi_e) = u_e + B^-1 (w - xhat_e), again
// in increment form (0 after reset: the full law with f = 0).
//
// Faults: a step faults when the bracket d (or B^-1 d) is not finite - every input
// reaches d through s (all C > 0 by the Hurwitz test, so -P s with P >= 0 and xi carry a
// NaN/Inf) or through x_d^(N) - or when an x^(N-1) is not storable: |x^(N-1)| > Lx with
// Lx = 2^floor(log2(max / (8 (1/dt) max(1, |B^-1|_inf)))). With both samples of a backward
// difference below Lx, |B^-1 xhat| <= max / 4, so no moderate input after a huge accepted
// one can overflow, and a clamped sum u + B^-1 d that overflows to +-inf clamps to its
// limit (finite). A fault holds u, stores nothing and drops the previous sample.
//
// Estimator-loop stability: u_k = (I - B_true B^-1) u_{k-1} + ..., so every eigenvalue of
// B_true B^-1 must lie in (0, 2).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// True when the monic polynomial lambda^D + c[D-1] lambda^(D-1) + ... + c[0] is
/// strictly Hurwitz (Routh: every first-column entry > 0; a zero rejects; no product of two
/// coefficients is formed, so coefficients up to the largest float are judged correctly). D = 0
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
      // r_i = r_{i-2}[1:] - (r_{i-2}[0] / p) r_{i-1}[1:]: the textbook (p a - b c) / p without
      // its product, which overflows for coefficients near the largest float.
      const Scalar q = r[i - 2][0] / p;
      for (int j = 0; j + 1 < W; ++j) r[i][j] = r[i - 2][j + 1] - q * r[i - 1][j + 1];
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

  /// Config fields, in the order validate() checks them (index = Field).
  static constexpr std::array<FieldInfo, 8> kFields{{
      {"dt", "finite, > 0, with 1/dt finite"},
      {"surface", "each row lambda^(N-1) + C_{N-2} lambda^(N-2) + ... + C_0 finite and strictly Hurwitz"},
      {"P", "finite, >= 0"},
      {"k", "finite, >= 0"},
      {"eps", "finite, > 0, with 1/eps finite"},
      {"B", "finite, invertible: |det(B / max|B_ij|)| > 16 machine eps, B^-1 finite"},
      {"u_min", "finite, u_min < u_max on every axis"},
      {"u_max", "finite"},
  }};
  /// Index of each Config field in kFields (Result::field).
  enum Field : std::uint8_t { kDt = 0, kSurface, kP, kK, kEps, kB, kUMin, kUMax };

  /// Controller parameters (per-axis vectors; B is the nominal input matrix).
  struct Config {
    Scalar dt = Scalar(0);                       ///< sample period tau, s
    Surface surface = Surface::Zero();           ///< C_{j,0..N-2} of eq. 10, each row a Hurwitz polynomial
    Vector P = Vector::Zero();                   ///< linear reaching gain (s' = -P s - ..., eq. 11), >= 0
    Vector k = Vector::Zero();                   ///< switching gain (eq. 11), >= 0
    Vector eps = Vector::Ones();                 ///< boundary-layer width (eq. 14), > 0
    Matrix B = Matrix::Identity();               ///< nominal input matrix (eq. 8), invertible
    Vector u_min = Vector::Constant(Scalar(-1)); ///< actuator lower limit
    Vector u_max = Vector::Constant(Scalar(1));  ///< actuator upper limit
  };

  /// Run-time state.
  struct State {
    Vector u = Vector::Zero();         ///< last output (applied, clamped) u(t - dt); rest: clamp(0)
    Vector u_e = Vector::Zero();       ///< estimator pair: Psi_hat = xhat_e - B u_e (0 after reset)
    Vector xhat_e = Vector::Zero();    ///< xhat^(N) of the last estimate
    Vector s = Vector::Zero();         ///< last sliding variable
    Vector x_last = Vector::Zero();    ///< x^(N-1) at the previous step
    bool primed = false;               ///< x_last holds a valid previous sample
    bool fault = false;                ///< the last step faulted (output held)
    std::uint32_t fault_count = 0;     ///< faulted steps since reset (saturates)
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    Matrix inv;
    return check(c, inv);
  }

  /// Accept a configuration (B^-1, 1/dt, 1/eps and the storable bound computed here,
  /// once); on failure nothing changes. A successful configure() is followed by reset().
  Result configure(const Config& c) noexcept {
    Matrix inv;
    const Result r = check(c, inv);
    if (!r.ok()) return r;
    cfg_ = c;
    adopt(inv);
    inv_eps_ = c.eps.cwiseInverse();
    configured_ = true;
    reset();
    return r;
  }

  /// Replace the nominal input matrix (state-dependent B(X)); keeps the state and the
  /// estimate Psi_hat (re-expressed with the new B so that it is unchanged).
  Result set_input_matrix(const Matrix& b) noexcept {
    Matrix inv;
    const Result r = invert(b, inv);
    if (!r.ok()) return r;
    // Psi_hat = xhat_e - B_old u_e must survive: with u_e' = 0 it is xhat_e' = Psi_hat.
    st_.xhat_e = perturbation();
    st_.u_e.setZero();
    cfg_.B = b;
    adopt(inv);
    return r;
  }

  /// Forget the past: u(t - dt) = clamp(0, u_min, u_max), no previous sample, Psi_hat = 0.
  void reset() noexcept {
    st_ = State{};
    if (configured_)
      for (int j = 0; j < M; ++j) st_.u(j) = clamp(Scalar(0), cfg_.u_min(j), cfg_.u_max(j));
  }

  /// One control step. x: measured derivatives 0..N-1, xd: desired derivatives 0..N.
  /// Returns the clamped input; a faulted step holds the last one and sets fault().
  const Vector& step(const Measured& x, const Desired& xd) noexcept {
    if (!configured_) return hold();
    Vector s, w;
    for (int j = 0; j < M; ++j) {
      Scalar e[N];
      for (int i = 0; i < N; ++i) e[i] = x(j, i) - xd(j, i);
      Scalar sj = e[N - 1], xij = Scalar(0);
      for (int i = 0; i < N - 1; ++i) {
        sj += cfg_.surface(j, i) * e[i];   // eq. 10
        xij += cfg_.surface(j, i) * e[i + 1];  // eq. 13
      }
      s(j) = sj;
      // k sat(z) as clamp(k z, -k, k) (equal for k >= 0: rounding is monotonic): with the
      // constants +-1 folded into k, compilers emit data-dependent branches for k sat(z).
      const Scalar kj = cfg_.k(j);
      w(j) = -cfg_.P(j) * sj - clamp(kj * (sj * inv_eps_(j)), -kj, kj) + xd(j, N) - xij;
    }
    const bool primed = st_.primed;
    // The increment form, from u(t - dt) with a fresh backward difference, or from the
    // stored estimator pair without one (selects, not branches: the cost does not vary).
    const Vector xhat = (x.col(N - 1) - st_.x_last) * inv_dt_;
    const Vector d = w - (primed ? xhat : st_.xhat_e);
    const Vector du = b_inv_ * d;
    const Vector& base = primed ? st_.u : st_.u_e;
    Vector u;
    for (int j = 0; j < M; ++j) u(j) = clamp(base(j) + du(j), cfg_.u_min(j), cfg_.u_max(j));
    // d * 0 and du * 0 are 0 when finite and NaN otherwise: one sum decides, and cannot
    // overflow. NaN fails the storable comparison too.
    const bool finite = all_finite(Vector(d * Scalar(0) + du * Scalar(0)));
    const bool storable = (x.col(N - 1).cwiseAbs().array() <= x_bound_).all();  // within() per entry
    if (!(finite && storable)) return hold();
    if (primed) {
      st_.xhat_e = xhat;
      st_.u_e = st_.u;
    }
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
  Vector perturbation() const noexcept { return st_.xhat_e - cfg_.B * st_.u_e; }
  /// Largest |x^(N-1)| a step accepts (Lx above); larger values fault when they arrive.
  Scalar input_bound() const noexcept { return x_bound_; }
  /// True when the last step() faulted (output held).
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
    st_.primed = false;
    return flexctl::hold(st_.u, st_.fault, st_.fault_count);
  }

  // B^-1 and the bound Lx that depends on it.
  void adopt(const Matrix& inv) noexcept {
    b_inv_ = inv;
    inv_dt_ = Scalar(1) / cfg_.dt;
    const Scalar norm = inv.cwiseAbs().rowwise().sum().maxCoeff();
    const Scalar gain = Scalar(8) * inv_dt_ * (norm > Scalar(1) ? norm : Scalar(1));
    x_bound_ = pow2_floor(std::numeric_limits<Scalar>::max() / gain);
  }

  // Scale-free singularity test on B / max|B_ij| (closed-form inverse, M <= 4), so that
  // nothing can overflow or underflow in the test itself.
  static Result invert(const Matrix& b, Matrix& inv) noexcept {
    const Result f = check_finite(b, kB);
    if (!f.ok()) return f;
    const Scalar scale = b.cwiseAbs().maxCoeff();
    if (!(scale > Scalar(0))) return reject(Status::Singular, kB);
    const Matrix bn = b / scale;
    Scalar det = Scalar(0);
    bool ok = false;
    Matrix inv_n = Matrix::Zero();  // set only when invertible: zero keeps -Wmaybe-uninitialized quiet at -O1
    bn.computeInverseAndDetWithCheck(inv_n, det, ok, Scalar(16) * std::numeric_limits<Scalar>::epsilon());
    if (!ok) return reject(Status::Singular, kB);
    inv = inv_n / scale;
    if (!inv.allFinite()) return reject(Status::NotFinite, kB);
    return Result{};
  }

  static Result check(const Config& c, Matrix& inv) noexcept {
    Result r = check_dt(c.dt, kDt);
    if (r.ok()) r = check_finite(c.surface, kSurface);
    if (!r.ok()) return r;
    for (int j = 0; j < M; ++j) {
      std::array<Scalar, (N > 1 ? N - 1 : 1)> poly{};
      for (int i = 0; i < N - 1; ++i) poly[i] = c.surface(j, i);
      if (!monic_hurwitz<Scalar, N - 1>(poly)) return reject(Status::NotHurwitz, kSurface);
    }
    r = check_non_negative(c.P, kP);
    if (r.ok()) r = check_non_negative(c.k, kK);
    if (r.ok()) r = check_dt(c.eps, kEps);  // finite, > 0, 1/eps finite
    if (r.ok()) r = invert(c.B, inv);
    if (r.ok()) r = check_limits(c.u_min, c.u_max, kUMin, kUMax);
    return r;
  }

  Config cfg_{};
  Matrix b_inv_ = Matrix::Identity();
  Scalar inv_dt_ = Scalar(0);
  Scalar x_bound_ = Scalar(0);
  Vector inv_eps_ = Vector::Ones();
  State st_{};
  bool configured_ = false;
};

}  // namespace flexctl

// flexctl/repetitive_learning_smc.hpp - sliding-mode based repetitive learning control with
// integral (kernel) transforms of a three-axis direct-drive robot: "A Repetitive Learning Method
// Based on Sliding Mode for Robot Control", ASME J. Dynamic Systems, Measurement, and Control
// 122(1), p. 40 (March 2000), sec. 2.2 and the discretised law of eq. 40-46.
//
// Per axis (axes independent), e = q - q_d, period T = P dt, step counter k, phase i = k mod P:
//   s(k) = e' + Lambda e + Gamma sum e dt                                          (eq. 46)
//   u    = w_hat(t) - Q s / (|s| + delta) - K s, clamped to [u_min, u_max]         (eq. 36)
//   w_hat(t) = int_0^T K(t, tau) I_hat(tau) dtau, by the trapezoid rule on the learning grid
//        tau_j = j h, h = alpha dt, j = 0..L-1, L = P / alpha; periodic, so every weight is h  (eq. 43)
//   K(t, tau) = max(0, 1 - m |tau - t|_T), the periodic triangle of span 2/m           (eq. 40-42)
//   I_hat(tau) = sum_n C_n Phi_n(tau), N periodic hats with nodes n T / N               (eq. 44)
//   every alpha steps: C_n <- C_n - K_L K(t, t) Phi_n(t) s alpha dt, K(t, t) = 1, on the two
//        hats active at t (s of this step; u used the old C)                             (eq. 45)
// Sign: with e = q - q_d the minus sign of eq. 45 learns (flipped, the error grows).
//
// Every time is an integer index: |tau_j - t| is d = |i - j alpha| mod P, min(d, P - d) steps,
// K_j = max(0, 1 - m (d dt)); the hat coordinate of tau_j is x = (j alpha N) / P formed in floating
// point from the integers (n0 = floor(x), f = x - n0). The phase is kept as its own wrapping
// counter next to k (a Step, numeric.hpp: saturates at 2^63 - 1), so it stays exact for ever (no
// float time, no k mod P of a float), also once k has saturated.
//
// Cost: I_hat is cached on the learning grid (I_j = (1 - f_j) C[n0_j] + f_j C[n0_j + 1], the same
// expression as a fresh evaluation, so the cache is bit-identical to it); a learning step changes
// two coefficients and re-forms only the grid points of the three hat intervals that use them. The
// trapezoid sum visits only the grid points inside the kernel's support (K_j > 0: exact), the
// kernel weight shared by every axis.
//
// Faults and the storable bound: per axis A = 1 + |Lambda| + |Gamma|,
//   S = A (1 + Q + K + K_L alpha) + T + 1,  X = storable_bound(S) (largest power of two, 2 S X <= max).
// A step faults (all axes hold u, nothing stored, fault_count + 1) when some |e| or |e'| is not <= its
// X (NaN/Inf included); k and the phase still advance, so the learning stays locked to the periodic
// reference. The state saturates at the bound: |z| <= min(integral_limit, X) and |C_n| <= X, so
// |s| <= A X, |w_hat| <= T X, |K s|, |Q s| and |K_L s alpha| <= S X <= max / 2: every accepted step is
// finite, and no moderate input can fault after a huge one. Only an absurd Q can push u to +-inf
// before the clamp, which then gives a finite limit.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// Sliding-mode repetitive learning control with a trapezoidal kernel transform (eq. 36, 40-46).
///
/// @tparam Scalar    float or double
/// @tparam Axes      number of independent axes
/// @tparam MaxShapes capacity for the number N of hat shape functions (n_shapes)
/// @tparam MaxGrid   capacity for the number L = P / alpha of learning-grid points per period
template <typename Scalar, int Axes, int MaxShapes, int MaxGrid>
class RepetitiveLearningSmc {
  static_assert(Axes >= 1 && Axes <= 8, "RepetitiveLearningSmc needs 1 <= Axes <= 8");
  static_assert(MaxShapes >= 2 && MaxShapes <= 65535, "MaxShapes must be in 2..65535");
  static_assert(MaxGrid >= 1, "MaxGrid must be >= 1");

 public:
  using Vector = Eigen::Matrix<Scalar, Axes, 1>;  ///< one value per axis

  /// Config fields, in the order validate() checks them (index = Field).
  static constexpr std::array<FieldInfo, 14> kFields{{
      {"dt", "finite, > 0"},
      {"period", "finite, > 0, a whole number P of steps (|T/dt - P| <= 1e-9 T/dt; 8 eps for float), P <= 2^digits"},
      {"n_shapes", ">= 2, <= MaxShapes"},
      {"alpha", ">= 1, dividing P; L = P / alpha <= MaxGrid"},
      {"kernel_slope", "finite, > 0, span 2 / kernel_slope <= period"},
      {"Lambda", "finite, >= 0"},
      {"Gamma", "finite, >= 0"},
      {"Q", "finite, >= 0"},
      {"K", "finite, >= 0"},
      {"K_L", "finite, >= 0"},
      {"delta", "finite, > 0"},
      {"u_min", "finite, u_min < u_max on every axis"},
      {"u_max", "finite"},
      {"integral_limit", "finite, > 0 (the largest Scalar: no anti-windup bound)"},
  }};
  /// Index of each Config field in kFields (Result::field).
  enum Field : std::uint8_t {
    kDt = 0, kPeriod, kNShapes, kAlpha, kKernelSlope, kLambda, kGamma, kQ, kK, kKL, kDelta, kUMin, kUMax,
    kIntegralLimit
  };

  /// Controller parameters; the scalars are shared by all axes, the vectors are per axis.
  struct Config {
    Scalar dt = Scalar(0);                      ///< sample period, s
    Scalar period = Scalar(0);                  ///< period T of the reference, s (a whole number of steps)
    std::int64_t n_shapes = 2;                  ///< N, hat shape functions over one period (eq. 44)
    std::int64_t alpha = 1;                     ///< learning every alpha steps; grid spacing alpha dt (eq. 43, 45)
    Scalar kernel_slope = Scalar(1);            ///< m of the triangular kernel, span 2 / m (eq. 40-42)
    Vector Lambda = Vector::Zero();             ///< proportional weight of e in s (eq. 46)
    Vector Gamma = Vector::Zero();              ///< weight of the integral of e in s (eq. 46)
    Vector Q = Vector::Zero();                  ///< smoothed switching gain (eq. 36)
    Vector K = Vector::Zero();                  ///< linear feedback gain (eq. 36)
    Vector K_L = Vector::Zero();                ///< learning gain (eq. 45)
    Vector delta = Vector::Ones();              ///< smoothing of sgn(s) as s / (|s| + delta) (eq. 36)
    Vector u_min = Vector::Constant(Scalar(-1));  ///< actuator lower limit
    Vector u_max = Vector::Constant(Scalar(1));   ///< actuator upper limit
    Vector integral_limit = Vector::Constant(std::numeric_limits<Scalar>::max());  ///< anti-windup |z| bound (default: none)
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    std::uint64_t p = 0;
    return check(c, p);
  }

  /// Accept a configuration (grid tables, support and storable bounds formed here, once);
  /// on failure nothing changes. A successful configure() is followed by reset() (learning forgotten).
  Result configure(const Config& c) noexcept {
    std::uint64_t p = 0;
    const Result r = check(c, p);
    if (!r.ok()) return r;
    cfg_ = c;
    p_ = p;
    alpha_ = static_cast<std::uint64_t>(c.alpha);
    n_ = static_cast<int>(c.n_shapes);
    l_ = static_cast<int>(p / alpha_);
    h_ = Scalar(c.alpha) * c.dt;
    tables();
    configured_ = true;
    reset(false);
    return r;
  }

  /// k = 0, z = 0, s = 0, w_hat = 0, u = clamp(0, u_min, u_max), fault cleared; the coefficients C
  /// (the learned feedforward) are zeroed unless keep_learning.
  void reset(bool keep_learning = false) noexcept {
    k_ = 0;
    phase_ = 0;
    jg_ = 0;
    r_ = 0;
    z_.setZero();
    s_.setZero();
    w_.setZero();
    fault_ = false;
    fault_count_ = 0;
    for (int a = 0; a < Axes; ++a) u_(a) = configured_ ? clamp(Scalar(0), cfg_.u_min(a), cfg_.u_max(a)) : Scalar(0);
    if (!keep_learning) {
      for (auto& row : c_) row.fill(Scalar(0));
      for (auto& row : i_hat_) row.fill(Scalar(0));
    }
  }

  /// One control step with the position error e = q - q_d and its rate e_dot (per axis).
  /// Returns the clamped input; a faulted step holds the last one, sets fault() and still advances k.
  const Vector& step(const Vector& e, const Vector& e_dot) noexcept {
    if (!configured_) return hold();
    bool ok = true;
    for (int a = 0; a < Axes; ++a) ok &= within(e(a), x_(a)) & within(e_dot(a), x_(a));
    if (!ok) {
      advance();
      return hold();
    }
    Vector s;
    for (int a = 0; a < Axes; ++a) {
      z_(a) = clamp(z_(a) + e(a) * cfg_.dt, -z_max_(a), z_max_(a));     // integral of eq. 46
      s(a) = e_dot(a) + cfg_.Lambda(a) * e(a) + cfg_.Gamma(a) * z_(a);  // eq. 46
    }
    const Vector w = window(jg_, r_);                                    // eq. 43
    for (int a = 0; a < Axes; ++a) {
      const Scalar sa = s(a);
      const Scalar v = w(a) - cfg_.Q(a) * sa / ((sa < Scalar(0) ? -sa : sa) + cfg_.delta(a)) - cfg_.K(a) * sa;
      u_(a) = clamp(v, cfg_.u_min(a), cfg_.u_max(a));                  // eq. 36
    }
    if (r_ == 0) learn(phase_, s);                                      // eq. 45, after u used the old C
    s_ = s;
    w_ = w;
    fault_ = false;
    advance();
    return u_;
  }

  /// The trapezoid feedforward w_hat (eq. 43) at phase index i mod P from the current
  /// coefficients, without stepping: h sum over the support of K_j I_hat(tau_j).
  Vector feedforward_at(std::uint64_t i) const noexcept {
    if (!configured_) return Vector::Zero();
    const std::uint64_t phase = i % p_;
    return window(phase / alpha_, phase % alpha_);
  }

  /// Last applied input.
  const Vector& u() const noexcept { return u_; }
  /// Last sliding variable s (eq. 46).
  const Vector& s() const noexcept { return s_; }
  /// Last feedforward w_hat (eq. 43).
  const Vector& feedforward() const noexcept { return w_; }
  /// Integral state z = sum e dt (anti-windup clamped).
  const Vector& integral() const noexcept { return z_; }
  /// Coefficient C_n of axis a (eq. 44), 0 <= n < n_shapes.
  Scalar coefficient(int a, int n) const noexcept {
    return c_[static_cast<std::size_t>(n)][static_cast<std::size_t>(a)];
  }
  /// Cached I_hat(tau_j) of axis a at learning-grid point j, 0 <= j < grid_points() (eq. 44).
  Scalar influence(int a, int j) const noexcept {
    return i_hat_[static_cast<std::size_t>(j)][static_cast<std::size_t>(a)];
  }
  /// Set coefficient C_n of axis a (e.g. a feedforward learned offline), clamped to the storable
  /// bound; the cached I_hat follows. Out-of-range indices or a NaN are ignored.
  void set_coefficient(int a, int n, Scalar v) noexcept {
    if (!configured_ || a < 0 || a >= Axes || n < 0 || n >= n_ || v != v) return;
    c_[static_cast<std::size_t>(n)][static_cast<std::size_t>(a)] = clamp(v, -x_(a), x_(a));
    refresh(n);
  }
  /// Steps since reset() (saturating at kStepMax; the phase goes on).
  Step k() const noexcept { return k_; }
  /// Phase index i = k mod P of the next step.
  std::uint64_t phase() const noexcept { return phase_; }
  /// Continue from step counter k (phase k mod P) keeping the state, e.g. to resume a
  /// controller after a restart at a known point of the period. k() is then min(k, kStepMax).
  void seek(std::uint64_t k) noexcept {
    k_ = k < kStepMax ? k : kStepMax;
    phase_ = p_ ? k % p_ : 0;
    jg_ = phase_ / alpha_;
    r_ = phase_ % alpha_;
  }
  /// Steps per period P = T / dt.
  std::uint64_t period_steps() const noexcept { return p_; }
  /// Learning-grid points per period L = P / alpha.
  int grid_points() const noexcept { return l_; }
  /// Number of grid points with K_j > 0 around a learning point (the trapezoid's support size).
  std::uint64_t support_points() const noexcept { return static_cast<std::uint64_t>(q_lo_ + q_hi_ + 1); }
  /// Largest |e| and |e_dot| a step accepts, per axis (X above).
  const Vector& input_bound() const noexcept { return x_; }
  /// True when the last step() faulted (output held).
  bool fault() const noexcept { return fault_; }
  /// Faulted steps since the last reset() (saturates).
  std::uint32_t fault_count() const noexcept { return fault_count_; }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }
  /// The accepted configuration.
  const Config& config() const noexcept { return cfg_; }

 private:
  const Vector& hold() noexcept { return flexctl::hold(u_, fault_, fault_count_); }

  // k, the phase i and its split i = jg alpha + r, all as wrapping integer counters (no division).
  void advance() noexcept {
    flexctl::advance(k_);
    if (++phase_ == p_) phase_ = 0;
    if (++r_ == alpha_) {
      r_ = 0;
      if (++jg_ == static_cast<std::uint64_t>(l_)) jg_ = 0;
    }
  }

  // h sum K_j I_j over the grid points in the window [i - sup_lo_, i + sup_hi_] (distinct mod P,
  // all with K_j > 0), for i = jg alpha + r, without a division: with sup = q alpha + rem, the
  // window's first grid point is jg - q_lo + [r > rem_lo] and it holds
  // q_lo + q_hi + 1 + [r + rem_hi >= alpha] - [r > rem_lo] points.
  Vector window(std::uint64_t jg, std::uint64_t r) const noexcept {
    const std::int64_t L = l_;
    const std::int64_t past = r > rem_lo_ ? 1 : 0;
    const std::int64_t count = q_lo_ + q_hi_ + 1 + (r + rem_hi_ >= alpha_ ? 1 : 0) - past;
    std::int64_t j = static_cast<std::int64_t>(jg) - q_lo_ + past;
    // offset of that point from i, exact as a Scalar (|offset| <= P / 2 < 2^digits)
    Scalar o = Scalar((past - q_lo_) * static_cast<std::int64_t>(alpha_) - static_cast<std::int64_t>(r));
    const Scalar step_o = Scalar(static_cast<std::int64_t>(alpha_));
    if (j < 0) j += L;
    const Scalar m = cfg_.kernel_slope, dt = cfg_.dt;
    std::array<Scalar, Axes> acc{};
    std::int64_t left = count;
    while (left > 0) {  // at most two contiguous runs of the grid (one wrap at j = L)
      const std::int64_t run = left < L - j ? left : L - j;
      const std::array<Scalar, Axes>* ij = &i_hat_[static_cast<std::size_t>(j)];
      for (std::int64_t t = 0; t < run; ++t, o += step_o) {
        const Scalar d = std::fabs(o);  // one mask (o < 0 ? -o : o keeps -0.0 and costs a blend)
        const Scalar kj = Scalar(1) - m * (d * dt);  // eq. 40-42, > 0 on the window
        for (int a = 0; a < Axes; ++a) acc[static_cast<std::size_t>(a)] += kj * ij[t][static_cast<std::size_t>(a)];
      }
      left -= run;
      j = 0;
    }
    Vector w;
    for (int a = 0; a < Axes; ++a) w(a) = h_ * acc[static_cast<std::size_t>(a)];
    return w;
  }

  // eq. 45 at phase i (a multiple of alpha): the two hats active at t = i dt, then their grid points.
  void learn(std::uint64_t i, const Vector& s) noexcept {
    const Scalar x = Scalar(i * static_cast<std::uint64_t>(n_)) / Scalar(p_);
    int n0 = static_cast<int>(std::floor(x));
    if (n0 >= n_) n0 = n_ - 1;
    const Scalar f = x - Scalar(n0);
    const int n1 = n0 + 1 == n_ ? 0 : n0 + 1;
    for (int a = 0; a < Axes; ++a) {
      // K_L s alpha dt; the clamp keeps (1 - f) g and f g finite (no 0 * inf) for any dt.
      const Scalar g = clamp(cfg_.K_L(a) * s(a) * h_, -std::numeric_limits<Scalar>::max(),
                             std::numeric_limits<Scalar>::max());
      std::array<Scalar, Axes>& c0 = c_[static_cast<std::size_t>(n0)];
      std::array<Scalar, Axes>& c1 = c_[static_cast<std::size_t>(n1)];
      c0[a] = clamp(c0[a] - (Scalar(1) - f) * g, -x_(a), x_(a));
      c1[a] = clamp(c1[a] - f * g, -x_(a), x_(a));
    }
    refresh(n0);
    if (n1 != n0) refresh(n1);
  }

  // Re-form I_hat on the grid points that use C[n]: the intervals n - 1 and n (C[n] as their right
  // or left node). Called for n0 then n1 = n0 + 1, so interval n0 is formed twice at most (cheap).
  void refresh(int n) noexcept {
    const int prev = n == 0 ? n_ - 1 : n - 1;
    form(prev);
    if (n != prev) form(n);
  }

  // I_j = (1 - f_j) C[n0_j] + f_j C[n0_j + 1] (eq. 44) for the grid points of hat interval q.
  void form(int q) noexcept {
    const int q1 = q + 1 == n_ ? 0 : q + 1;
    const std::array<Scalar, Axes>& c0 = c_[static_cast<std::size_t>(q)];
    const std::array<Scalar, Axes>& c1 = c_[static_cast<std::size_t>(q1)];
    for (int j = first_[static_cast<std::size_t>(q)]; j < first_[static_cast<std::size_t>(q) + 1]; ++j) {
      const Scalar f = frac_[static_cast<std::size_t>(j)];
      for (int a = 0; a < Axes; ++a) i_hat_[static_cast<std::size_t>(j)][a] = (Scalar(1) - f) * c0[a] + f * c1[a];
    }
  }

  // Grid tables (hat interval and fraction of every tau_j), the kernel's support in steps and the
  // storable bounds.
  void tables() noexcept {
    int q = 0;
    first_[0] = 0;
    for (int j = 0; j < l_; ++j) {
      const std::uint64_t num = static_cast<std::uint64_t>(j) * alpha_ * static_cast<std::uint64_t>(n_);
      const Scalar x = Scalar(num) / Scalar(p_);
      int n0 = static_cast<int>(std::floor(x));
      if (n0 >= n_) n0 = n_ - 1;
      frac_[static_cast<std::size_t>(j)] = x - Scalar(n0);
      while (q < n0) first_[static_cast<std::size_t>(++q)] = j;  // n0 is non-decreasing in j
    }
    while (q < n_) first_[static_cast<std::size_t>(++q)] = l_;
    // Largest d with 1 - m (d dt) > 0 (the same test as the weight itself: the support is exact);
    // m (d dt) is non-decreasing in d, so a search from the real-valued estimate settles it.
    const Scalar m = cfg_.kernel_slope, dt = cfg_.dt;
    const auto positive = [m, dt](std::uint64_t d) { return Scalar(1) - m * (Scalar(d) * dt) > Scalar(0); };
    const std::uint64_t half = p_ / 2;
    Scalar est = Scalar(1) / (m * dt);
    std::uint64_t d = est >= Scalar(half) ? half : static_cast<std::uint64_t>(est);
    while (d > 0 && !positive(d)) --d;
    while (d < half && positive(d + 1)) ++d;
    // Offsets -sup_lo_..sup_hi_ around i: distinct points mod P, |offset| <= d and <= P / 2.
    sup_lo_ = d;
    sup_hi_ = d < p_ - 1 - half ? d : p_ - 1 - half;
    q_lo_ = static_cast<std::int64_t>(sup_lo_ / alpha_);
    q_hi_ = static_cast<std::int64_t>(sup_hi_ / alpha_);
    rem_lo_ = sup_lo_ % alpha_;
    rem_hi_ = sup_hi_ % alpha_;
    for (int a = 0; a < Axes; ++a) {
      const Scalar A = Scalar(1) + cfg_.Lambda(a) + cfg_.Gamma(a);
      const Scalar S = A * (Scalar(1) + cfg_.Q(a) + cfg_.K(a) + cfg_.K_L(a) * Scalar(cfg_.alpha)) + cfg_.period + Scalar(1);
      x_(a) = storable_bound(S);
      z_max_(a) = cfg_.integral_limit(a) < x_(a) ? cfg_.integral_limit(a) : x_(a);
    }
  }

  static Result check(const Config& c, std::uint64_t& p) noexcept {
    Result res = check_positive(c.dt, kDt);
    if (res.ok()) res = check_positive(c.period, kPeriod);
    if (!res.ok()) return res;
    Scalar top = Scalar(1);
    for (int b = 0; b < std::numeric_limits<Scalar>::digits; ++b) top *= Scalar(2);
    const Scalar r = c.period / c.dt;
    if (!(r <= top)) return reject(Status::OutOfRange, kPeriod);  // also NaN/Inf
    const Scalar rp = std::floor(r + Scalar(0.5));
    const Scalar gap = r - rp;
    // 1e-9 relative (double); a float quotient is only good to a few ulps, so 8 eps there.
    constexpr Scalar kEps8 = Scalar(8) * std::numeric_limits<Scalar>::epsilon();
    const Scalar rel = kEps8 > Scalar(1e-9) ? kEps8 : Scalar(1e-9);
    if (!(rp >= Scalar(1)) || !((gap < Scalar(0) ? -gap : gap) <= rel * r))
      return reject(Status::OutOfRange, kPeriod);
    p = static_cast<std::uint64_t>(rp);
    if (c.n_shapes < 2) return reject(Status::OutOfRange, kNShapes);
    if (c.n_shapes > MaxShapes) return reject(Status::TooLong, kNShapes);
    if (c.alpha < 1 || p % static_cast<std::uint64_t>(c.alpha) != 0) return reject(Status::OutOfRange, kAlpha);
    if (p / static_cast<std::uint64_t>(c.alpha) > static_cast<std::uint64_t>(MaxGrid))
      return reject(Status::TooLong, kAlpha);
    res = check_positive(c.kernel_slope, kKernelSlope);
    if (!res.ok()) return res;
    if (!(Scalar(2) / c.kernel_slope <= c.period)) return reject(Status::OutOfRange, kKernelSlope);
    const Vector* gains[] = {&c.Lambda, &c.Gamma, &c.Q, &c.K, &c.K_L};
    for (int g = 0; g < 5 && res.ok(); ++g) res = check_non_negative(*gains[g], static_cast<std::uint8_t>(kLambda + g));
    if (res.ok()) res = check_positive(c.delta, kDelta);
    if (res.ok()) res = check_limits(c.u_min, c.u_max, kUMin, kUMax);
    if (res.ok()) res = check_positive(c.integral_limit, kIntegralLimit);
    return res;
  }

  Config cfg_{};
  std::uint64_t p_ = 0, alpha_ = 1;
  Step k_ = 0;
  std::uint64_t phase_ = 0;
  std::uint64_t jg_ = 0, r_ = 0;                 // phase = jg_ alpha + r_
  std::uint64_t sup_lo_ = 0, sup_hi_ = 0, rem_lo_ = 0, rem_hi_ = 0;
  std::int64_t q_lo_ = 0, q_hi_ = 0;
  int n_ = 0, l_ = 0;
  Scalar h_ = Scalar(0);
  Vector x_ = Vector::Zero(), z_max_ = Vector::Zero();
  Vector z_ = Vector::Zero(), s_ = Vector::Zero(), w_ = Vector::Zero(), u_ = Vector::Zero();
  bool fault_ = false, configured_ = false;
  std::uint32_t fault_count_ = 0;
  std::array<std::array<Scalar, Axes>, MaxShapes> c_{};      // C[n][axis] (eq. 44)
  std::array<std::array<Scalar, Axes>, MaxGrid> i_hat_{};    // I_hat(tau_j)[axis], cached
  std::array<Scalar, MaxGrid> frac_{};                       // f_j of tau_j
  std::array<int, MaxShapes + 1> first_{};                   // first grid point of hat interval q
};

}  // namespace flexctl

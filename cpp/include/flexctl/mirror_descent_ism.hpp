// flexctl/mirror_descent_ism.hpp - mirror-descent (average subgradient) integral sliding mode control:
// Nazin, Alazki & Poznyak (2023), "Robust tracking as constrained optimization by uncertain dynamic
// plant: mirror descent method and ASG-version of integral sliding mode control", Mathematics 11(19),
// 4112, sec. 3-4, eq. 8-24.
//
// Plant (eq. 3-4): x1' = x2, x2' = f(t, x1, x2) + u, ||f|| <= c0 + c1 ||x1|| + c2 ||x2||, unknown f.
// Errors d1 = x1 - x1_ref, d2 = x2 - x2_ref (eq. 5). Convex loss F(d1) with subgradient a(d1), eq. 8:
//   l1:  F = sum |d1_i|,                       a_i = sign(d1_i)                  (sign(0) = 0)
//   eps: F = sum (d1_i)_eps = max(|d1_i| - eps, 0),  a_i = sign(d1_i) if |d1_i| > eps, else 0
// Admissible set: the Euclidean ball ||d1|| <= r. With U(z) = ||z||^2 / 2 on the ball (eq. 9-10), the
// conjugate's gradient is the projection and its Hessian (eq. 20, 23) is
//   P(w) = grad U*(w) = w (||w|| <= r),  (r / ||w||) w otherwise
//   H(w) = Hess U*(w) = I (||w|| <= r),  (r / ||w||) (I - w w' / ||w||^2) otherwise.
// The signs of eq. 11, 14 and 17 are not legible in the paper; the consistent reading (the one whose s starts at 0 and whose
// d1 descends the loss) is, with zeta' = a(d1), zeta(0) = 0 (eq. 11) and w = eta - zeta:
//   s = (t + theta) d2 + d1 - P(w)                                                      (sec. 4.1)
//   u = -2 d2 / (t + theta) + x2_ref' - H(w) a / (t + theta) - k_t Sign(s)               (eq. 17)
//   k_t = c0 + c1 ||x1|| + c2 ||x2|| + rho                                               (sec. 4.2)
//   eta = theta d2(0) + d1(0), required inside the ball: ||eta|| <= r                    (eq. 18-19)
//
// Why s = 0 is invariant. d/dt P(w) = H(w) w' = -H(w) a, and d2' = f + u - x2_ref', so
//   s' = d2 + (t + theta) d2' + d2 + H(w) a = 2 d2 + (t + theta)(f + u - x2_ref') + H(w) a.
// Substituting u, the terms 2 d2, x2_ref' and H(w) a cancel exactly:
//   s' = (t + theta) (f - k_t Sign(s)).
// Per component, d/dt (s_i^2 / 2) = (t + theta)(s_i f_i - k_t |s_i|) <= -(t + theta) rho |s_i| because
// |f_i| <= ||f|| <= k_t - rho: every s_i is driven to 0 and, once there, stays there (Filippov). At t = 0,
// s(0) = theta d2(0) + d1(0) - P(eta) = eta - P(eta), which is 0 exactly when ||eta|| <= r (eq. 19): there
// is no reaching phase. On s = 0 the error obeys (t + theta) d1' + d1 = P(eta - zeta) (eq. 11), a running
// average of points of the ball, so d1 stays in the ball (Remark 1) and F(d1(t)) obeys Theorem 2 (eq. 24).
// In discrete time s leaves 0 by at most about dt (t + theta)(k_t + |f|) per step (the Euler error of s').
//
// Discretisation (step k = 0, 1, ..., a Step saturating at 2^63 - 1; t = step_time(k, dt), numeric.hpp:
// no 64-bit integer conversion in software per step on a 32-bit core): errors; on the first step eta and
// the status initial_result() (OutOfRange on `radius` when ||eta|| > r - the controller still runs, with
// s(0) = eta - P(eta) != 0 and a reaching phase); a; w; P, H a; s; Sign; k_t; u, clamped to
// [u_min, u_max]; then zeta += dt a (explicit Euler, eq. 11). Sign is exact (sign(0) = 0) or, with
// boundary > 0, the boundary-layer clamp(s_i / boundary, -1, 1); both are one multiply-and-clamp (see
// gains()), and u is summed as (x2_ref' - k_t Sign) - (2 d2 + H a) / (t + theta) with 1/(t + theta) formed
// once: the written order to a rounding or two (the reference agrees to 1e-12). eta and s(0) use the same
// products, so s(0) is exactly 0 inside the ball. Branch-free apart from the first-step test: about 330
// instructions per step at N = 3 on x86-64 SSE2 (bench/run.py, callgrind), no data-dependent branch.
//
// Storable inputs (fault semantics). With MAX the largest Scalar and P2(q) the largest power of two <= q,
//   input_bound = min(P2(sqrt(MAX) / ((4 N)(1 + theta))), P2(MAX / (2 ((4 / theta + 1) + N (c1 + c2))))).
// The first term keeps every sum of squares finite (||x1||^2, ||x2||^2 and ||w||^2 with
// |eta_i| <= 2 (1 + theta) input_bound); the second keeps |u| (4 |d2| / theta + |x2_ref'| + (c1 + c2)
// sqrt(N) input_bound) below MAX / 2. A step faults when any of the 5N input components is NaN or larger than
// input_bound in magnitude, or when s or u before the clamp has a non-finite component (reachable only with
// extreme configurations, e.g. k dt + theta overflowing): the last output is held, k, zeta, eta and s do not
// advance, fault() is set and fault_count() counts it; the next good step resumes. Before the first good step
// the held output is clamp(0, u_min, u_max). The same definition is in flexctl.reference.MirrorDescentIsm.
//
// The loss is a compile-time policy (LossL1, LossEps) or chosen at run time from Config::loss (LossRuntime,
// the default, used by the binding); both lower to one threshold (0 for l1, eps for eps), so the step has
// no loss-dependent branch.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// Loss of MirrorDescentIsm (Nazin, Alazki & Poznyak 2023, eq. 8).
enum class Loss : std::uint8_t {
  L1 = 0,   ///< F = sum |d1_i|
  Eps = 1,  ///< F = sum max(|d1_i| - eps, 0), the eps-insensitive loss
};

/// Compile-time loss policy: F = sum |d1_i| (Config::loss must be Loss::L1).
struct LossL1 {
  static constexpr bool kRuntime = false;  ///< fixed at compile time
  static constexpr Loss kLoss = Loss::L1;  ///< the loss it implements
};
/// Compile-time loss policy: the eps-insensitive loss (Config::loss must be Loss::Eps).
struct LossEps {
  static constexpr bool kRuntime = false;   ///< fixed at compile time
  static constexpr Loss kLoss = Loss::Eps;  ///< the loss it implements
};
/// Run-time loss policy: Config::loss chooses (what the Python binding uses).
struct LossRuntime {
  static constexpr bool kRuntime = true;   ///< chosen by Config::loss
  static constexpr Loss kLoss = Loss::L1;  ///< unused
};

/// Parameters of MirrorDescentIsm<Scalar, N, LossPolicy> (member names are the Python keywords).
template <typename Scalar>
struct MirrorDescentIsmConfig {
  Scalar dt = Scalar(0);        ///< sample period, s
  Scalar radius = Scalar(1);    ///< r of the admissible ball ||d1|| <= r (eq. 19-20)
  Scalar theta = Scalar(1);     ///< regulariser theta > 0 (eq. 11, 15)
  Scalar c0 = Scalar(0);        ///< ||f|| <= c0 + c1 ||x1|| + c2 ||x2|| (eq. 4)
  Scalar c1 = Scalar(0);        ///< see c0
  Scalar c2 = Scalar(0);        ///< see c0
  Scalar rho = Scalar(0);       ///< gain margin: k_t = c0 + c1 ||x1|| + c2 ||x2|| + rho (sec. 4.2)
  Loss loss = Loss::L1;         ///< loss of eq. 8
  Scalar eps = Scalar(0);       ///< eps of the eps-insensitive loss (ignored by Loss::L1)
  Scalar boundary = Scalar(0);  ///< boundary-layer width of Sign (0: exact Sign)
  Scalar u_min = std::numeric_limits<Scalar>::lowest();  ///< lower actuator limit (every axis)
  Scalar u_max = std::numeric_limits<Scalar>::max();     ///< upper actuator limit (every axis)
};

/// Mirror-descent integral sliding mode controller for N second-order coordinates.
///
/// @tparam Scalar     float or double
/// @tparam N          number of coordinates (x1, x2, u have N components), 1 <= N <= 16
/// @tparam LossPolicy LossL1, LossEps or LossRuntime (Config::loss decides)
template <typename Scalar, int N, class LossPolicy = LossRuntime>
class MirrorDescentIsm {
  static_assert(N >= 1 && N <= 16, "MirrorDescentIsm needs 1 <= N <= 16");

 public:
  using Vector = Eigen::Matrix<Scalar, N, 1>;  ///< one value per coordinate

  /// Config fields, in the order validate() checks them (index = Field).
  static constexpr std::array<FieldInfo, 12> kFields{{
      {"dt", "finite, > 0, with 1/dt finite"},
      {"radius", "finite, > 0 (radius r of the admissible ball; ||eta|| <= r for s(0) = 0)"},
      {"theta", "finite, > 0"},
      {"c0", "finite, >= 0"},
      {"c1", "finite, >= 0"},
      {"c2", "finite, >= 0"},
      {"rho", "finite, >= 0"},
      {"loss", "'l1' or 'eps' (Loss::L1, Loss::Eps; the compile-time policy's loss)"},
      {"eps", "finite, >= 0"},
      {"boundary", "finite, >= 0 (0: exact Sign)"},
      {"u_min", "finite, u_min < u_max"},
      {"u_max", "finite"},
  }};
  /// Index of each Config field in kFields (Result::field).
  enum Field : std::uint8_t { kDt = 0, kRadius, kTheta, kC0, kC1, kC2, kRho, kLoss, kEps, kBoundary, kUMin, kUMax };

  /// Controller parameters (one type for every N and loss policy; member names are the Python keywords).
  using Config = MirrorDescentIsmConfig<Scalar>;

  /// Run-time state.
  struct State {
    Vector u = Vector::Zero();     ///< last output (clamped); clamp(0, u_min, u_max) after reset()
    Vector s = Vector::Zero();     ///< last sliding variable (sec. 4.1)
    Vector zeta = Vector::Zero();  ///< integral of the loss subgradient (eq. 11), explicit Euler
    Vector eta = Vector::Zero();   ///< theta d2(0) + d1(0), fixed by the first good step (eq. 18)
    Step k = 0;                    ///< good steps since reset() (saturating): t = step_time(k, dt)
    Result initial{};              ///< OutOfRange on radius when ||eta|| > r (eq. 19)
    bool fault = false;            ///< the last step faulted (output held)
    std::uint32_t fault_count = 0; ///< faulted steps since reset (saturates)
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    Result r = check_dt(c.dt, kDt);
    if (r.ok()) r = check_positive(c.radius, kRadius);
    if (r.ok()) r = check_positive(c.theta, kTheta);
    const Scalar* gains[4] = {&c.c0, &c.c1, &c.c2, &c.rho};
    for (int i = 0; i < 4 && r.ok(); ++i) r = check_non_negative(*gains[i], static_cast<std::uint8_t>(kC0 + i));
    if (!r.ok()) return r;
    if (c.loss != Loss::L1 && c.loss != Loss::Eps) return reject(Status::OutOfRange, kLoss);
    if (!LossPolicy::kRuntime && c.loss != LossPolicy::kLoss) return reject(Status::OutOfRange, kLoss);
    r = check_non_negative(c.eps, kEps);
    if (r.ok()) r = check_non_negative(c.boundary, kBoundary);
    if (r.ok()) r = check_limits(c.u_min, c.u_max, kUMin, kUMax);
    return r;
  }

  /// Accept a configuration (the storable bound and the loss threshold computed here, once);
  /// on failure nothing changes. A successful configure() is followed by reset().
  Result configure(const Config& c) noexcept {
    const Result r = validate(c);
    if (!r.ok()) return r;
    cfg_ = c;
    threshold_ = c.loss == Loss::Eps ? c.eps : Scalar(0);
    x_bound_ = bound_of(c);
    gains(c.boundary);
    configured_ = true;
    reset();
    return r;
  }

  /// Forget the past: k = 0 (the next good step fixes eta), zeta = 0, s = 0, u = clamp(0, u_min, u_max).
  void reset() noexcept {
    st_ = State{};
    if (configured_) st_.u.setConstant(clamp(Scalar(0), cfg_.u_min, cfg_.u_max));
  }

  /// One control step (sec. 4.1-4.2, eq. 17, then zeta += dt a): positions x1, velocities x2, the reference x1_ref,
  /// x2_ref and its derivative x2_ref_dot. Returns the clamped u; a faulted step holds the last one.
  const Vector& step(const Vector& x1, const Vector& x2, const Vector& x1_ref, const Vector& x2_ref,
                     const Vector& x2_ref_dot) noexcept {
    if (!configured_) return hold();
    const Scalar thr = threshold();
    Scalar d1[N], d2[N], a[N], w[N], eta[N];
    Scalar n1 = Scalar(0), n2 = Scalar(0), nw2 = Scalar(0), wa = Scalar(0);
    StorableGuard<Scalar> guard;  // |inputs| by magnitude(); s and u by finite()
    for (int i = 0; i < N; ++i) {
      // and + max per input, no branch; a NaN is dropped by the max, but it reaches s or u (tested below)
      guard.magnitude(x1(i));
      guard.magnitude(x2(i));
      guard.magnitude(x1_ref(i));
      guard.magnitude(x2_ref(i));
      guard.magnitude(x2_ref_dot(i));
      d1[i] = x1(i) - x1_ref(i);
      d2[i] = x2(i) - x2_ref(i);
      n1 += x1(i) * x1(i);
      n2 += x2(i) * x2(i);
      eta[i] = st_.eta(i);
    }
    const bool first = st_.k == 0;
    if (first)
      for (int i = 0; i < N; ++i) eta[i] = cfg_.theta * d2[i] + d1[i];  // eq. 18
    for (int i = 0; i < N; ++i) {
      a[i] = sign_beyond(d1[i], thr);  // subgradient of eq. 8
      w[i] = eta[i] - st_.zeta(i);
      nw2 += w[i] * w[i];
      wa += w[i] * a[i];
    }
    const Scalar nw = Eigen::numext::sqrt(nw2);
    const bool inside = nw <= cfg_.radius;
    // eq. 20, 23: P(w) = scale w and H(w) a = scale (a - w q); inside the ball scale = 1 and q = 0 exactly
    // (selects, not branches: at w = 0, r / 0 and 0 / 0 are formed and dropped).
    const Scalar r_over = cfg_.radius / nw;
    const Scalar q_out = wa / nw2;
    const Scalar scale = inside ? Scalar(1) : r_over;
    const Scalar q = inside ? Scalar(0) : q_out;
    const Scalar tau = step_time(st_.k, cfg_.dt) + cfg_.theta;
    const Scalar inv_tau = Scalar(1) / tau;
    const Scalar kt = ((cfg_.c0 + cfg_.c1 * Eigen::numext::sqrt(n1)) + cfg_.c2 * Eigen::numext::sqrt(n2)) + cfg_.rho;
    Vector s, u;
    for (int i = 0; i < N; ++i) {
      s(i) = (tau * d2[i] + d1[i]) - scale * w[i];  // sec. 4.1
      const Scalar ha = scale * (a[i] - w[i] * q);
      // Sign(s) = clamp(s g1 g2, -1, 1): g1 g2 = 1 / boundary, or 2^(>= 1080) for the exact sign (see gains())
      // (limits read from members: with the constants +-1 folded in, compilers emit data-dependent branches)
      const Scalar sg = clamp((s(i) * g1_) * g2_, -unit_, unit_);
      const Scalar v = (x2_ref_dot(i) - kt * sg) - (Scalar(2) * d2[i] + ha) * inv_tau;  // eq. 17
      guard.finite(s(i), v);  // adds 0 when both are finite, NaN otherwise
      u(i) = clamp(v, cfg_.u_min, cfg_.u_max);
    }
    if (!guard.ok(x_bound_)) return hold();
    if (first) {
      for (int i = 0; i < N; ++i) st_.eta(i) = eta[i];
      st_.initial = inside ? Result{} : reject(Status::OutOfRange, kRadius);  // eq. 19
    }
    for (int i = 0; i < N; ++i) st_.zeta(i) += cfg_.dt * a[i];  // eq. 11, after u
    st_.u = u;
    st_.s = s;
    advance(st_.k);
    st_.fault = false;
    return st_.u;
  }

  /// Last applied (clamped) input.
  const Vector& u() const noexcept { return st_.u; }
  /// Last sliding variable s (sec. 4.1); 0 before the first good step.
  const Vector& s() const noexcept { return st_.s; }
  /// Integral of the loss subgradient zeta (eq. 11).
  const Vector& zeta() const noexcept { return st_.zeta; }
  /// eta = theta d2(0) + d1(0) of the first good step after reset() (0 before it).
  const Vector& eta() const noexcept { return st_.eta; }
  /// Good steps since reset() (the next step runs at t = k dt; saturates at kStepMax).
  Step k() const noexcept { return st_.k; }
  /// Time of the next step, step_time(k, dt) = k dt.
  Scalar t() const noexcept { return step_time(st_.k, cfg_.dt); }
  /// Ok, or OutOfRange on `radius` when the first good step found ||eta|| > r (eq. 19: s(0) != 0).
  Result initial_result() const noexcept { return st_.initial; }
  /// The loss in force (Config::loss).
  Loss loss() const noexcept { return cfg_.loss; }
  /// Largest |input| a step accepts (see the header comment); larger values fault when they arrive.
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
  Scalar threshold() const noexcept {
    if constexpr (LossPolicy::kRuntime) return threshold_;
    else if constexpr (LossPolicy::kLoss == Loss::Eps) return cfg_.eps;
    else return Scalar(0);
  }

  // The two factors of Sign(s) = clamp(s g1 g2, -1, 1), one multiply-and-clamp whatever the mode:
  //  - exact Sign (boundary = 0): g1 = g2 = G = 2^ceil((digits - min_exponent + 6) / 2), so g1 g2 >= 2^1080
  //    (double; 2^154 float): every nonzero finite s, down to the smallest subnormal, lands beyond +-1 (or at
  //    +-inf, which clamps), and 0 stays 0 - exactly sign(s) with sign(0) = 0;
  //  - boundary layer: g1 = 1 / boundary (g2 = 1), or G and 1 / (boundary G) when 1 / boundary overflows,
  //    so that s g1 g2 is s / boundary to a rounding or two.
  void gains(Scalar boundary) noexcept {
    unit_ = Scalar(1);
    constexpr int kHalf = (std::numeric_limits<Scalar>::digits - std::numeric_limits<Scalar>::min_exponent + 7) / 2;
    Scalar g = Scalar(1);
    for (int i = 0; i < kHalf; ++i) g *= Scalar(2);
    const Scalar inv = Scalar(1) / boundary;
    if (!(boundary > Scalar(0))) {
      g1_ = g2_ = g;
    } else if (is_finite(inv)) {
      g1_ = inv, g2_ = Scalar(1);
    } else {
      g1_ = g, g2_ = Scalar(1) / (boundary * g);
    }
  }
  // sign(v) if |v| > thr, else 0 (thr >= 0): the subgradient of eq. 8 and, with thr = 0, the exact Sign with
  // sign(0) = 0. copysign and a masked select: no data-dependent branch.
  static Scalar sign_beyond(Scalar v, Scalar thr) noexcept {
    const Scalar one = std::copysign(Scalar(1), v);
    return std::fabs(v) > thr ? one : Scalar(0);
  }

  const Vector& hold() noexcept { return flexctl::hold(st_.u, st_.fault, st_.fault_count); }

  // The storable input bound of the header comment, in exactly that order of operations.
  static Scalar bound_of(const Config& c) noexcept {
    constexpr Scalar kMax = std::numeric_limits<Scalar>::max();
    const Scalar quad = pow2_floor(std::sqrt(kMax) / (Scalar(4 * N) * (Scalar(1) + c.theta)));
    const Scalar lin = pow2_floor(kMax / (Scalar(2) * ((Scalar(4) / c.theta + Scalar(1)) + Scalar(N) * (c.c1 + c.c2))));
    return quad < lin ? quad : lin;
  }


  Config cfg_{};
  Scalar threshold_ = Scalar(0);
  Scalar x_bound_ = Scalar(0);
  Scalar g1_ = Scalar(1), g2_ = Scalar(1);  // Sign(s) = clamp(s g1 g2, -1, 1)
  Scalar unit_ = Scalar(1);                  // the 1 of that clamp
  State st_{};
  bool configured_ = false;
};

}  // namespace flexctl

// flexctl/time_optimal_trajectory.hpp - time-optimal rest-to-rest profile of the
// rigidised plant (Jalili & Olgac 1998, "Time-optimal/sliding mode control
// implementation for robust tracking of uncertain flexible structures",
// Mechatronics 8, sec. 2.1, eq. 23-25), with an optional jerk limit. The modified
// trajectory x_dm that feeds SMCPE (TO-SMCPE).
//
// Bang-bang (eq. 23-25): theta'' = u / (gamma I), |u| <= u_max. Full acceleration
// a = u_max / (gamma I) until t_s / 2, full deceleration after; each half covers
// D / 2 = a (t_s / 2)^2 / 2, hence
//   t_s = 2 sqrt(gamma I |D| / u_max),
//   x = a t^2 / 2 (t < t_s / 2),  D - a (t_s - t)^2 / 2 (t < t_s),  D after.
// gamma = 0 is the raw step (duration 0).
//
// Jerk-limited (|x''| <= a, |x'''| <= J, no velocity limit): the time-optimal profile
// is the symmetric double S without cruise, jerk +J for Tj, 0 for Ta, -J for 2 Tj, 0
// for Ta, +J for Tj. The acceleration half ends at v_peak = a_p (Tj + Ta) and covers
// v_peak (2 Tj + Ta) / 2 (its velocity is point-symmetric about its midpoint), so
//   |D| = a_p (Tj + Ta)(2 Tj + Ta),  duration = 4 Tj + 2 Ta.
// |D|/a >= 2 Tj^2 with Tj = a / J (i.e. |D| >= 2 a^3 / J^2): a_p = a and Ta is the
//   positive root of Ta^2 + 3 Tj Ta + 2 Tj^2 - |D|/a = 0, taken in the cancellation-free
//   form Ta = 2 (|D|/a - 2 Tj^2) / (3 Tj + sqrt(Tj^2 + 4 |D|/a)).
// otherwise: Ta = 0, a_p = J Tj < a, |D| = 2 J Tj^3, Tj = cbrt(|D| / (2 J)).
// J -> inf gives Tj -> 0, Ta -> t_s / 2: the bang-bang limit. gamma = 0 with a jerk
// limit has no acceleration limit: the pure-jerk (second) case, not the raw step.
//
// Which plans are rejected (Result field in brackets):
//  * a = u_max / (gamma I) (gamma > 0) must be a normal finite number: infinite
//    (including gamma I underflowing to 0) -> [u_max] NotFinite; below the smallest
//    normal number -> [u_max] OutOfRange.
//  * any plan time or phase state (Ta's root, t_s / 2, the duration, the velocity
//    and position at the start of the last acceleration phase) not finite ->
//    [distance] NotFinite.
//  * the plan must reproduce the move: the position at the end of the acceleration
//    half (the closing expression of phase C below at tau = Tj) must equal |D| / 2
//    within max(1e-9, 256 eps) relative, else [distance] NotFinite. This catches the
//    plans whose intermediate quantities underflowed (e.g. |D|/a flushed to 0 while
//    Tj is not), which would otherwise produce positions far outside [0, |D|].
//  With that check, every sampled position lies in [0, |D|]: the acceleration half is
//  built from non-negative terms and ends at |D|/2 (1 + 1e-9), the deceleration half
//  is |D| minus such a value.
//
// Sampling: t_k = step_time(k, dt) = k dt from the integer counter (never accumulated; a Step, numeric.hpp,
// stopping at 2^63 - 1). Right-continuous
// at phase boundaries (the phase starting there is used). Impulses are not
// representable: the bang-bang jerk and every snap are 0. The second half is evaluated
// in the time to go r = T - t through x(T - r) = D - x(r), which is eq. 23's form.
// step() keeps the index of the current phase and only moves it forward (t_k is
// monotone in k); sample(k) and at(t) search it. The sign of D is folded into the
// per-phase coefficients at configure: negation is exact, so every output is bitwise
// sign(D) times the unsigned profile, evaluated with these expressions (tau measured
// from the phase start, r = (T - t) - start in the mirrored phases; ((a b) c) order):
//   A: x = J tau tau tau / 6, v = (J/2) tau tau, a = J tau, j = J
//   B: x = p1 + v1 tau + (a_p/2) tau tau, v = v1 + a_p tau, a = a_p, j = 0
//   C: x = p2 + v2 tau + (a_p/2) tau tau - J tau tau tau / 6, v = v2 + a_p tau - (J/2) tau tau,
//      a = a_p - J tau, j = -J
//   mirrored: x = |D| - x(r), v = v(r), a = -a(r), j = j(r)
// with v1 = (J/2) Tj Tj, p1 = J Tj Tj Tj / 6, v2 = v1 + a_p Ta, p2 = p1 + v1 Ta + (a_p/2) Ta Ta.
// The Python reference flexctl.trajectory.TimeOptimal uses the same phase times and
// the same expressions (same operation order), so the two agree to rounding (the
// cube root of numpy and of the C library may differ in the last bit).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// Time-optimal (optionally jerk-limited) rest-to-rest trajectory, sampled at t = k dt.
///
/// @tparam Scalar float or double. With float, t = Scalar(k) dt is exact only for k < 2^24.
template <typename Scalar>
class TimeOptimalTrajectory {
 public:
  /// Derivatives 0..4 of the profile at one instant: position, velocity, acceleration, jerk, snap.
  using Derivatives = Eigen::Matrix<Scalar, 5, 1>;

  /// The Config fields, in the order of Field; names are the members' (and Python's keywords).
  static constexpr std::array<FieldInfo, 6> kFields{{
      {"distance", "finite; the plan must reproduce it (positions in [0, |D|])"},
      {"inertia", "finite, > 0"},
      {"u_max", "finite, > 0; u_max / (gamma inertia) a normal finite number"},
      {"gamma", "finite, >= 0"},
      {"jerk_max", "finite, >= 0 (0: no jerk limit)"},
      {"dt", "finite, > 0"},
  }};
  /// Indices into kFields.
  enum Field : std::uint8_t { kDistance = 0, kInertia, kUMax, kGamma, kJerkMax, kDt };

  /// Profile parameters.
  struct Config {
    Scalar distance = Scalar(0);  ///< D, finite; negative moves backwards
    Scalar inertia = Scalar(0);   ///< rigid-body inertia I (mass for a translating plant), > 0
    Scalar u_max = Scalar(0);     ///< actuator bound M, > 0
    Scalar gamma = Scalar(1);     ///< inertia scaling of eq. 24, >= 0 (0: raw step / pure-jerk profile)
    Scalar jerk_max = Scalar(0);  ///< jerk bound J, > 0; 0 = no jerk limit (bang-bang)
    Scalar dt = Scalar(1e-3);     ///< sample period, s, > 0 (1 ms unless given)
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    Plan p;
    return plan(c, p);
  }

  /// Accept a configuration and precompute the phases; on failure the previous one
  /// stays in force. A successful configure() is followed by reset().
  Result configure(const Config& c) noexcept {
    Plan p;
    const Result r = plan(c, p);
    if (!r.ok()) return r;
    plan_ = p;
    config_ = c;
    dt_ = c.dt;
    configured_ = true;
    k_limit_ = kStepMax;
    reset();
    return r;
  }

  /// The configuration in force (Config{} before the first successful configure()).
  const Config& config() const noexcept { return config_; }

  /// Rewind to the start of the profile (k = 0).
  void reset() noexcept {
    k_ = 0;
    phase_ = 0;
  }

  /// Derivatives at t = k dt, then ++k (k stops at kStepMax = 2^63 - 1). Before a successful
  /// configure(): the rest state (zeros) and the counter does not move.
  Derivatives step() noexcept {
    // No early return for the unconfigured case: its zeros and the evaluated phase then
    // meet in one stack temporary that is copied out again (GCC, x86-64: 6 of the 58
    // instructions a step took). The default plan (dt 0, every phase end 0 but the NaN of
    // kEnd, every coefficient +0) walks t = 0 to the rest phase, whose outputs are +0, and
    // k_limit_ = 0 holds the counter. The expressions evaluated are unchanged, so are the
    // outputs, bit for bit (including where a compiler contracts them to FMAs).
    const Scalar t = step_time(k_, dt_);
    int ph = phase_;
    while (t >= plan_.end[ph]) ++ph;  // end[kEnd] is NaN: the comparison is false there
    phase_ = ph;
    k_ += k_ < k_limit_ ? 1u : 0u;  // saturating, branch-free (cmp + adc)
    Derivatives d;
    eval(ph, t, d);
    return d;
  }

  /// Derivatives at t = k dt (does not move the counter; k beyond kStepMax is read as kStepMax, where
  /// step() stops). Zeros before configure().
  Derivatives sample(std::uint64_t k) const noexcept {
    if (!configured_) return Derivatives::Zero();
    return at(step_time(k < kStepMax ? k : kStepMax, dt_));
  }

  /// Derivatives at time t (s); t < 0 gives zeros, t >= duration() gives (D, 0, 0, 0, 0).
  /// A NaN t gives zeros.
  Derivatives at(Scalar t) const noexcept {
    if (!(t >= Scalar(0))) return Derivatives::Zero();
    int ph = 0;
    while (t >= plan_.end[ph]) ++ph;
    Derivatives d;
    eval(ph, t, d);
    return d;
  }

  /// Time to reach D and rest, s (t_s of eq. 25 for the bang-bang profile; 0 before configure()).
  Scalar duration() const noexcept { return plan_.T; }
  /// Largest |x''|: u_max / (gamma I) for bang-bang (inf for the raw step), J Tj when the limit is not reached.
  Scalar peak_acceleration() const noexcept { return plan_.ap; }
  /// Length Tj of each jerk ramp (0 for bang-bang).
  Scalar jerk_time() const noexcept { return plan_.t1; }
  /// Length Ta of each constant-acceleration phase (t_s / 2 for bang-bang).
  Scalar constant_acceleration_time() const noexcept { return plan_.t2 - plan_.t1; }
  /// Index k of the next step().
  Step index() const noexcept { return k_; }
  /// Sample period in force.
  Scalar dt() const noexcept { return dt_; }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }

 private:
  // Phases: A [0, t1) jerk +J, B [t1, t2) jerk 0, C [t2, h) jerk -J, their mirrors
  // C' [h, b4), B' [b4, b5), A' [b5, T), then the rest at D.
  enum Phase : int { kA = 0, kB, kC, kCm, kBm, kAm, kEnd };

  struct Plan {
    Scalar dist = Scalar(0);  // |D|
    Scalar ap = Scalar(0);    // peak acceleration a_p (unsigned)
    Scalar t1 = Scalar(0), t2 = Scalar(0), h = Scalar(0), T = Scalar(0);
    // end[p]: the time phase p ends (b4, b5 in kCm, kBm); end[kEnd] = NaN (never left).
    std::array<Scalar, kEnd + 1> end{
        {Scalar(0), Scalar(0), Scalar(0), Scalar(0), Scalar(0), Scalar(0), std::numeric_limits<Scalar>::quiet_NaN()}};
    // sign(D) folded in: sj = s J, shj = s (J/2), sap = s a_p, shap = s (a_p/2), ...
    Scalar sj = Scalar(0), shj = Scalar(0), sap = Scalar(0), shap = Scalar(0);
    Scalar sv1 = Scalar(0), sp1 = Scalar(0), sv2 = Scalar(0), sp2 = Scalar(0);
    Scalar sdist = Scalar(0);  // s |D| = D
    Scalar szero = Scalar(0);  // s 0: the sign the zero jerk of B / snap carry inside the move
  };

  // Derivatives of phase ph at t (t inside it).
  void eval(int ph, Scalar t, Derivatives& d) const noexcept {
    const Plan& p = plan_;
    const Scalar six = Scalar(6);
    Scalar tau;
    switch (ph) {
      case kA:
        tau = t;
        d(0) = p.sj * tau * tau * tau / six;
        d(1) = p.shj * tau * tau;
        d(2) = p.sj * tau;
        d(3) = p.sj;
        d(4) = p.szero;
        return;
      case kB:
        tau = t - p.t1;
        d(0) = p.sp1 + p.sv1 * tau + p.shap * tau * tau;
        d(1) = p.sv1 + p.sap * tau;
        d(2) = p.sap;
        d(3) = p.szero;
        d(4) = p.szero;
        return;
      case kC:
        tau = t - p.t2;
        d(0) = p.sp2 + p.sv2 * tau + p.shap * tau * tau - p.sj * tau * tau * tau / six;
        d(1) = p.sv2 + p.sap * tau - p.shj * tau * tau;
        d(2) = p.sap - p.sj * tau;
        d(3) = -p.sj;
        d(4) = p.szero;
        return;
      case kCm:
        tau = (p.T - t) - p.t2;
        d(0) = p.sdist - (p.sp2 + p.sv2 * tau + p.shap * tau * tau - p.sj * tau * tau * tau / six);
        d(1) = p.sv2 + p.sap * tau - p.shj * tau * tau;
        d(2) = -(p.sap - p.sj * tau);
        d(3) = -p.sj;
        d(4) = p.szero;
        return;
      case kBm:
        tau = (p.T - t) - p.t1;
        d(0) = p.sdist - (p.sp1 + p.sv1 * tau + p.shap * tau * tau);
        d(1) = p.sv1 + p.sap * tau;
        d(2) = -p.sap;
        d(3) = p.szero;
        d(4) = p.szero;
        return;
      case kAm:
        tau = p.T - t;
        d(0) = p.sdist - p.sj * tau * tau * tau / six;
        d(1) = p.shj * tau * tau;
        d(2) = -(p.sj * tau);
        d(3) = p.sj;
        d(4) = p.szero;
        return;
      default:
        d(0) = p.sdist;
        d(1) = Scalar(0);
        d(2) = Scalar(0);
        d(3) = Scalar(0);
        d(4) = Scalar(0);
        return;
    }
  }

  static Result plan(const Config& c, Plan& p) noexcept {
    if (!is_finite(c.distance)) return reject(Status::NotFinite, kDistance);
    if (!is_finite(c.inertia)) return reject(Status::NotFinite, kInertia);
    if (!(c.inertia > Scalar(0))) return reject(Status::OutOfRange, kInertia);
    if (!is_finite(c.u_max)) return reject(Status::NotFinite, kUMax);
    if (!(c.u_max > Scalar(0))) return reject(Status::OutOfRange, kUMax);
    if (!is_finite(c.gamma)) return reject(Status::NotFinite, kGamma);
    if (!(c.gamma >= Scalar(0))) return reject(Status::OutOfRange, kGamma);
    if (!is_finite(c.jerk_max)) return reject(Status::NotFinite, kJerkMax);
    if (!(c.jerk_max >= Scalar(0))) return reject(Status::OutOfRange, kJerkMax);
    if (!is_finite(c.dt)) return reject(Status::NotFinite, kDt);
    if (!(c.dt > Scalar(0))) return reject(Status::OutOfRange, kDt);

    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    p = Plan{};
    const Scalar sign = c.distance < Scalar(0) ? Scalar(-1) : Scalar(1);
    const Scalar dist = std::fabs(c.distance);
    p.dist = dist;
    const bool raw = c.gamma == Scalar(0);  // no inertia: no acceleration limit
    const Scalar gi = c.gamma * c.inertia;
    // eq. 24; gamma I underflowing to 0 with gamma > 0 is rejected just below (no division by 0).
    const Scalar a = gi == Scalar(0) ? inf : c.u_max / gi;
    if (!raw && !(a < inf)) return reject(Status::NotFinite, kUMax);
    if (!raw && !(a >= std::numeric_limits<Scalar>::min())) return reject(Status::OutOfRange, kUMax);

    Scalar j = Scalar(0), tj = Scalar(0), ta = Scalar(0), h = Scalar(0);
    if (c.jerk_max == Scalar(0)) {
      if (raw) {
        p.ap = inf;  // the raw step: an acceleration impulse, duration 0
      } else {
        h = std::sqrt(gi * dist / c.u_max);  // t_s / 2, eq. 25
        p.ap = a;
        ta = h;
      }
    } else {
      const Scalar J = c.jerk_max;
      j = J;
      const Scalar tj_full = raw ? inf : a / J;
      const Scalar d_over_a = raw ? Scalar(0) : dist / a;
      if (!raw && d_over_a >= Scalar(2) * tj_full * tj_full) {  // |D| >= 2 a^3 / J^2: a is reached
        tj = tj_full;
        const Scalar root = std::sqrt(tj * tj + Scalar(4) * d_over_a);
        if (!is_finite(root)) return reject(Status::NotFinite, kDistance);
        ta = Scalar(2) * (d_over_a - Scalar(2) * tj * tj) / (Scalar(3) * tj + root);
        p.ap = a;
      } else {  // a is never reached: |D| = 2 J Tj^3
        tj = std::cbrt(dist / (Scalar(2) * J));
        ta = Scalar(0);
        p.ap = J * tj;
      }
      h = tj + ta + tj;
    }
    p.t1 = tj;
    p.t2 = tj + ta;  // bang-bang: 0 + h == h exactly, so A, C and their mirrors are empty
    p.h = h;
    p.T = Scalar(2) * h;
    const Scalar half_j = Scalar(0.5) * j, half_ap = Scalar(0.5) * p.ap;
    Scalar v1 = Scalar(0), p1 = Scalar(0), v2 = Scalar(0), p2 = Scalar(0);
    if (p.ap < inf) {
      v1 = half_j * tj * tj;
      p1 = j * tj * tj * tj / Scalar(6);
      v2 = v1 + p.ap * ta;
      p2 = p1 + v1 * ta + half_ap * ta * ta;
    }
    if (!is_finite(p.h) || !is_finite(p.T) || !is_finite(v2) || !is_finite(p2))
      return reject(Status::NotFinite, kDistance);
    if (p.ap < inf && p.T > Scalar(0)) {
      // The move is reproduced: phase C's position at its end (tau = h - t2) is |D| / 2.
      const Scalar tc = p.h - p.t2;
      const Scalar x_mid = p2 + v2 * tc + half_ap * tc * tc - j * tc * tc * tc / Scalar(6);
      const Scalar half = Scalar(0.5) * dist;
      constexpr Scalar rel = Scalar(256) * std::numeric_limits<Scalar>::epsilon() > Scalar(1e-9)
                                 ? Scalar(256) * std::numeric_limits<Scalar>::epsilon()
                                 : Scalar(1e-9);
      if (!(std::fabs(x_mid - half) <= rel * half)) return reject(Status::OutOfRange, kDistance);  // underflow
    }
    p.end = {p.t1, p.t2, p.h, p.T - p.t2, p.T - p.t1, p.T, std::numeric_limits<Scalar>::quiet_NaN()};
    p.sj = sign * j;
    p.shj = sign * half_j;
    p.sap = sign * p.ap;
    p.shap = sign * half_ap;
    p.sv1 = sign * v1;
    p.sp1 = sign * p1;
    p.sv2 = sign * v2;
    p.sp2 = sign * p2;
    p.sdist = sign * dist;
    p.szero = sign * Scalar(0);
    return Result{};
  }

  Plan plan_{};
  Config config_{};
  Scalar dt_ = Scalar(0);
  // step() stops k_ at k_limit_: 0 before configure() (the counter does not move), then kStepMax
  // (numeric.hpp: advance()'s limit, in the range of step_time()). advance() with a limit that is 0
  // until configure(): step() needs no test of configured_.
  Step k_ = 0;
  Step k_limit_ = 0;
  int phase_ = 0;
  bool configured_ = false;
};

}  // namespace flexctl

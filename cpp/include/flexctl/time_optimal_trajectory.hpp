// flexctl/time_optimal_trajectory.hpp - time-optimal rest-to-rest profile of the
// rigidised plant (seed 000 sec. 2.1, eq. 23-25; ALGORITHMS.md section 2), with an
// optional jerk limit. The modified trajectory x_dm that feeds SMCPE (TO-SMCPE).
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
// Sampling: t_k = k dt from the integer counter (never accumulated). Right-continuous
// at phase boundaries (the phase starting there is used). Impulses are not
// representable: the bang-bang jerk and every snap are 0. The second half is evaluated
// in the time to go r = T - t through x(T - r) = D - x(r), which is eq. 23's form.
// The Python reference flexctl.trajectory.TimeOptimal uses the same phase times and
// the same expressions (same operation order), so the two agree to rounding (the
// cube root of numpy and of the C library may differ in the last bit).
#pragma once

#include <Eigen/Core>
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

  /// Profile parameters.
  struct Config {
    Scalar distance = Scalar(0);  ///< D, finite; negative moves backwards
    Scalar inertia = Scalar(0);   ///< rigid-body inertia I (mass for a translating plant), > 0
    Scalar u_max = Scalar(0);     ///< actuator bound M, > 0
    Scalar gamma = Scalar(1);     ///< inertia scaling of eq. 24, >= 0 (0: raw step / pure-jerk profile)
    Scalar jerk_max = Scalar(0);  ///< jerk bound J, > 0; 0 = no jerk limit (bang-bang)
    Scalar dt = Scalar(0);        ///< sample period, s, > 0
  };

  /// Check a configuration without touching the instance.
  static Status validate(const Config& c) noexcept {
    Plan p;
    return plan(c, p);
  }

  /// Accept a configuration and precompute the phase times; on failure the previous
  /// one stays in force. A successful configure() is followed by reset().
  Status configure(const Config& c) noexcept {
    Plan p;
    const Status s = plan(c, p);
    if (s != Status::Ok) return s;
    plan_ = p;
    dt_ = c.dt;
    configured_ = true;
    reset();
    return Status::Ok;
  }

  /// Rewind to the start of the profile (k = 0).
  void reset() noexcept { k_ = 0; }

  /// Derivatives at t = k dt, then ++k. Before a successful configure(): the rest
  /// state (zeros) and the counter does not move.
  Derivatives step() noexcept {
    if (!configured_) return Derivatives::Zero();
    const Derivatives d = sample(k_);
    if (k_ != std::numeric_limits<std::uint64_t>::max()) ++k_;
    return d;
  }

  /// Derivatives at t = k dt (does not move the counter). Zeros before configure().
  Derivatives sample(std::uint64_t k) const noexcept {
    if (!configured_) return Derivatives::Zero();
    // Convert through 32 bits while the counter fits (49 days at 1 kHz): a 64-bit integer
    // to float conversion is a software routine on 32-bit cores (__aeabi_ul2f on Cortex-M).
    // Both conversions round the same integer to the nearest Scalar, so the result is equal.
    const Scalar ks = k <= std::numeric_limits<std::uint32_t>::max()
                          ? static_cast<Scalar>(static_cast<std::uint32_t>(k))
                          : static_cast<Scalar>(k);
    return at(ks * dt_);
  }

  /// Derivatives at time t (s); t < 0 gives zeros, t >= duration() gives (D, 0, 0, 0, 0).
  /// A NaN t gives zeros.
  Derivatives at(Scalar t) const noexcept {
    Derivatives d = Derivatives::Zero();
    const Plan& p = plan_;
    if (!(t >= Scalar(0))) return d;
    if (t >= p.T) {
      d(0) = p.sign * p.dist;
      return d;
    }
    // Acceleration half in t, deceleration half in the time to go r = T - t (mirror).
    if (t < p.t1) {
      first_half(t, 0, d);
    } else if (t < p.t2) {
      first_half(t - p.t1, 1, d);
    } else if (t < p.h) {
      first_half(t - p.t2, 2, d);
    } else {
      if (t < p.b4) {
        first_half((p.T - t) - p.t2, 2, d);
      } else if (t < p.b5) {
        first_half((p.T - t) - p.t1, 1, d);
      } else {
        first_half((p.T - t) - Scalar(0), 0, d);
      }
      d(0) = p.dist - d(0);  // x(T - r) = D - x(r)
      d(2) = -d(2);          // x''(T - r) = -x''(r); x' and x''' are even about T/2
    }
    d *= p.sign;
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
  std::uint64_t index() const noexcept { return k_; }
  /// Sample period in force.
  Scalar dt() const noexcept { return dt_; }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }

 private:
  // Phase times and the states at the starts of phases B and C; the phases are
  // A [0, t1) jerk +J, B [t1, t2) jerk 0, C [t2, h) jerk -J, then their mirrors
  // C' [h, b4), B' [b4, b5), A' [b5, T).
  struct Plan {
    Scalar sign = Scalar(1);
    Scalar dist = Scalar(0);  // |D|
    Scalar j = Scalar(0);     // jerk magnitude used (0 for bang-bang)
    Scalar ap = Scalar(0);    // peak acceleration a_p
    Scalar t1 = Scalar(0), t2 = Scalar(0), h = Scalar(0), T = Scalar(0), b4 = Scalar(0), b5 = Scalar(0);
    Scalar v1 = Scalar(0), p1 = Scalar(0), v2 = Scalar(0), p2 = Scalar(0);
  };

  // (pos, vel, acc, jerk) of the acceleration half at tau from the start of phase A/B/C.
  void first_half(Scalar tau, int phase, Derivatives& d) const noexcept {
    const Plan& p = plan_;
    if (phase == 0) {  // jerk +J from rest
      d(0) = p.j * tau * tau * tau / Scalar(6);
      d(1) = Scalar(0.5) * p.j * tau * tau;
      d(2) = p.j * tau;
      d(3) = p.j;
    } else if (phase == 1) {  // constant acceleration a_p
      d(0) = p.p1 + p.v1 * tau + Scalar(0.5) * p.ap * tau * tau;
      d(1) = p.v1 + p.ap * tau;
      d(2) = p.ap;
      d(3) = Scalar(0);
    } else {  // jerk -J towards the velocity peak at T / 2
      d(0) = p.p2 + p.v2 * tau + Scalar(0.5) * p.ap * tau * tau - p.j * tau * tau * tau / Scalar(6);
      d(1) = p.v2 + p.ap * tau - Scalar(0.5) * p.j * tau * tau;
      d(2) = p.ap - p.j * tau;
      d(3) = -p.j;
    }
    d(4) = Scalar(0);  // snap: impulses only
  }

  static Status plan(const Config& c, Plan& p) noexcept {
    if (!is_finite(c.distance)) return Status::InvalidDistance;
    if (!is_finite(c.inertia) || !(c.inertia > Scalar(0))) return Status::InvalidInertia;
    if (!is_finite(c.u_max) || !(c.u_max > Scalar(0))) return Status::InvalidInputBound;
    if (!is_finite(c.gamma) || !(c.gamma >= Scalar(0))) return Status::InvalidGamma;
    if (!is_finite(c.jerk_max) || !(c.jerk_max >= Scalar(0))) return Status::InvalidJerk;
    if (!is_finite(c.dt) || !(c.dt > Scalar(0))) return Status::InvalidDt;

    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    p = Plan{};
    p.sign = c.distance < Scalar(0) ? Scalar(-1) : Scalar(1);
    const Scalar dist = std::fabs(c.distance);
    p.dist = dist;
    const bool raw = c.gamma == Scalar(0);  // no inertia: no acceleration limit
    const Scalar gi = c.gamma * c.inertia;
    // eq. 24; gamma I underflowing to 0 with gamma > 0 is rejected just below (no division by 0).
    const Scalar a = gi == Scalar(0) ? inf : c.u_max / gi;
    if (!raw && !(a >= std::numeric_limits<Scalar>::min() && a < inf)) return Status::InvalidTrajectory;

    Scalar tj = Scalar(0), ta = Scalar(0), h = Scalar(0);
    if (c.jerk_max == Scalar(0)) {
      p.j = Scalar(0);
      if (raw) {
        p.ap = inf;  // the raw step: an acceleration impulse, duration 0
      } else {
        h = std::sqrt(gi * dist / c.u_max);  // t_s / 2, eq. 25
        p.ap = a;
        ta = h;
      }
    } else {
      const Scalar J = c.jerk_max;
      p.j = J;
      const Scalar tj_full = raw ? inf : a / J;
      const Scalar d_over_a = raw ? Scalar(0) : dist / a;
      if (!raw && d_over_a >= Scalar(2) * tj_full * tj_full) {  // |D| >= 2 a^3 / J^2: a is reached
        tj = tj_full;
        const Scalar root = std::sqrt(tj * tj + Scalar(4) * d_over_a);
        if (!is_finite(root)) return Status::InvalidTrajectory;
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
    p.b4 = p.T - p.t2;
    p.b5 = p.T - p.t1;
    if (p.ap < inf) {
      p.v1 = Scalar(0.5) * p.j * tj * tj;
      p.p1 = p.j * tj * tj * tj / Scalar(6);
      p.v2 = p.v1 + p.ap * ta;
      p.p2 = p.p1 + p.v1 * ta + Scalar(0.5) * p.ap * ta * ta;
    }
    if (!is_finite(p.h) || !is_finite(p.T) || !is_finite(p.v2) || !is_finite(p.p2)) return Status::InvalidTrajectory;
    return Status::Ok;
  }

  Plan plan_{};
  Scalar dt_ = Scalar(0);
  std::uint64_t k_ = 0;
  bool configured_ = false;
};

}  // namespace flexctl

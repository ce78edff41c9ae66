// flexctl/cnia.hpp - continuous numerical inversion (CNIA) of a Preisach operator.
//
// Xu & Meckl's continuous numerical inversion algorithm (as used in their robust time-optimal command
// shaping of piezoactuators, eq. 2): instead of an inverse operator, search for the input
//
//   u in [u_min, u_max]  with  |Gamma(u, xi) - f_d| <= eps,
//
// Gamma the identified Preisach operator with its input history xi, f_d the desired output. From the
// current state every candidate u lies on one ascending (u > u0) or descending (u < u0) reversal curve,
// and each is monotone (non-decreasing) in u, so the root is bracketed by [u0, u_max] (f_d above the
// output) or [u_min, u0] (below). The search here is the Illinois variant of regula falsi (the
// retained end's residual halved when the same end is kept twice), with a bisection whenever the secant
// point leaves the open bracket, and a hard cap on the number of evaluations. Then u is committed to
// the model.
//
//   tol = eps if eps > 0, else rel_eps * 2 E_T (a fraction of the output span; Xu & Meckl use 0.2 %).
//   |y0 - f_d| <= tol:  u = u0 (no evaluation).
//   f_d > y0:  [a, b] = [u0, u_max]; fb = trial(u_max) - f_d <= tol: u = u_max, saturated if fb < -tol.
//   f_d < y0:  [a, b] = [u_min, u0]; fa = trial(u_min) - f_d >= -tol: u = u_min, saturated if fa > tol.
//   a reversal that merges: the probe next to u0 below, then (if needed) Illinois from it;
//   otherwise Illinois until |trial(c) - f_d| <= tol or max_iterations evaluations; u = the last c
//   (with max_iterations = 1 that is the end just evaluated, u_max or u_min, not converged).
//
// A full memory merges its innermost loop at the next reversal (see Preisach), so the reversal
// branch starts with a jump at u0: every v on the far side of u0 sees the merged memory, u0 itself
// the old one. A search bracketed by [u0, end] would then be drawn to the jump, and whether its last
// point is u0 or the next double decides a third of the span on rounding noise. So the merge is
// decided first, exactly: when model.would_merge(end) (a comparison of inputs, taken alike by every
// implementation), the branch is probed at u1, the double adjacent to u0 towards the end (an exact
// value), and
//   |f(u1)| <= tol:             u = u1 (converged);
//   f(u1) past f_d by > tol:    no input reaches f_d (the merge jumps over it): u = u1 if
//                               |f(u1)| < |y0 - f_d| else u0 (the nearer output; u0 on a tie),
//                               converged() false, saturated() false;
//   otherwise:                  Illinois on [u1, end], where the branch is continuous and monotone.
// The probe counts as an evaluation (after the end's); with max_iterations = 1 there is none.
// Every decision of the search then compares residuals that differ by a finite amount from the
// threshold they are compared with, except on ties within rounding: none is attracted to a point of
// discontinuity. The arithmetic is that of the reference (flexctl.reference.Cnia), in the same order,
// so with a bit-equal model the two commit the same u (IEEE binary64, no contraction).
// Out-of-range f_d saturates at the range ends and raises saturated(); a non-finite f_d commits nothing,
// returns the model's input and raises fault().
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "flexctl/numeric.hpp"
#include "flexctl/status.hpp"

namespace flexctl {

/// CNIA: the input that makes a Preisach model's output f_d, committed to that model.
///
/// The model is passed to every step() (no pointer is stored); it needs input(), output(), span(),
/// u_min(), u_max(), configured(), trial(v), would_merge(v) and apply(v), as Preisach has.
///
/// @tparam Scalar float or double
template <typename Scalar>
class Cnia {
 public:
  /// The Config fields, in the order of Field; names are the members' (and Python's keywords).
  static constexpr std::array<FieldInfo, 3> kFields{{
      {"eps", "finite, >= 0; eps and rel_eps not both 0"},
      {"rel_eps", "finite, >= 0 (fraction of the output span 2 E_T, used when eps is 0)"},
      {"max_iterations", "1..200"},
  }};
  /// Indices into kFields.
  enum Field : std::uint8_t { kEps = 0, kRelEps, kMaxIterations };

  /// Largest accepted iteration cap.
  static constexpr int kMaxIterationsCap = 200;

  /// Stopping threshold and iteration cap.
  struct Config {
    Scalar eps = Scalar(0);         ///< absolute tolerance in output units (0: use rel_eps)
    Scalar rel_eps = Scalar(0.002);  ///< tolerance as a fraction of the output span 2 E_T
    int max_iterations = 60;        ///< cap on model evaluations per step, 1..200
  };

  /// Check a configuration without touching the instance.
  static Result validate(const Config& c) noexcept {
    Result r = check_non_negative(c.eps, kEps);
    if (r.ok()) r = check_non_negative(c.rel_eps, kRelEps);
    if (!r.ok()) return r;
    if (c.eps == Scalar(0) && c.rel_eps == Scalar(0)) return reject(Status::OutOfRange, kEps);
    if (c.max_iterations < 1 || c.max_iterations > kMaxIterationsCap) return reject(Status::OutOfRange, kMaxIterations);
    return Result{};
  }

  /// Accept a configuration; on failure the previous one stays in force. Then reset().
  Result configure(const Config& c) noexcept {
    const Result r = validate(c);
    if (!r.ok()) return r;
    config_ = c;
    configured_ = true;
    reset();
    return r;
  }

  /// The configuration in force (Config{} before the first successful configure()).
  const Config& config() const noexcept {
    static constexpr Config kDefault{};
    return configured_ ? config_ : kDefault;
  }
  /// True once configure() succeeded.
  bool configured() const noexcept { return configured_; }

  /// Clears the per-step report and the fault counter (the model is the caller's to reset).
  void reset() noexcept {
    iterations_ = 0;
    saturated_ = false;
    converged_ = false;  // nothing inverted yet
    fault_ = false;
    fault_count_ = 0;
  }

  /// The tolerance for this model: eps, or rel_eps * 2 * model.span() when eps is 0.
  template <class Model>
  Scalar tolerance(const Model& model) const noexcept {
    return config_.eps > Scalar(0) ? config_.eps : config_.rel_eps * Scalar(2) * model.span();
  }

  /// One inversion: find u with |model.trial(u) - f_d| <= tolerance(), commit model.apply(u), return
  /// u (always in [u_min, u_max]). A non-finite f_d (or an unconfigured model or inverse) commits
  /// nothing and returns model.input() with fault() set; iterations() is then 0 and saturated() /
  /// converged() keep their values.
  template <class Model>
  Scalar step(Model& model, Scalar f_d) noexcept {
    if (!configured_ || !model.configured() || !is_finite(f_d)) {
      iterations_ = 0;
      const Scalar held = model.input();
      return hold(held, fault_, fault_count_);
    }
    fault_ = false;
    const Scalar tol = tolerance(model);
    const Scalar u = search(model, f_d, tol);
    (void)model.apply(u);
    return u;
  }

  /// n inversions: out[i] is what the i-th of n step(model, in[i]) calls returns. out may alias in.
  template <class Model>
  void run(Model& model, const Scalar* in, Scalar* out, int n) noexcept {
    for (int i = 0; i < n; ++i) out[i] = step(model, in[i]);
  }

  /// Model evaluations (trial()) of the last step, <= max_iterations.
  int iterations() const noexcept { return iterations_; }
  /// True when the last step's f_d lay beyond the output reachable in [u_min, u_max].
  bool saturated() const noexcept { return saturated_; }
  /// True when the last step met the tolerance.
  bool converged() const noexcept { return converged_; }
  /// True when the last step's f_d was not finite (nothing committed).
  bool fault() const noexcept { return fault_; }
  /// Faulted steps since the last reset().
  std::uint32_t fault_count() const noexcept { return fault_count_; }

 private:
  template <class Model>
  Scalar search(const Model& model, Scalar f_d, Scalar tol) noexcept {
    const Scalar y0 = model.output();
    const Scalar u0 = model.input();
    saturated_ = false;
    converged_ = true;
    iterations_ = 0;
    const Scalar d0 = y0 - f_d;
    if ((d0 < Scalar(0) ? -d0 : d0) <= tol) return u0;
    Scalar a, fa, b, fb, c, fc;
    iterations_ = 1;
    const int cap = config_.max_iterations;
    if (f_d > y0) {
      a = u0, fa = d0;
      b = model.u_max(), fb = model.trial(b) - f_d;
      if (fb <= tol) {  // the target is at or beyond the top of the ascending branch
        saturated_ = fb < -tol;
        converged_ = !saturated_;
        return b;
      }
      c = b, fc = fb;
      if (model.would_merge(b) && iterations_ < cap) {  // the merged branch, probed next to u0
        const Scalar u1 = adjacent(u0, true);
        const Scalar f1 = model.trial(u1) - f_d;
        ++iterations_;
        c = u1, fc = f1;
        if (f1 >= -tol) {  // the jump reaches the target, or passes it
          if (f1 <= tol) return u1;
          converged_ = false;
          return f1 < -d0 ? u1 : u0;
        }
        a = u1, fa = f1;
      }
    } else {
      a = model.u_min(), fa = model.trial(a) - f_d;
      b = u0, fb = d0;
      if (fa >= -tol) {  // at or below the bottom of the descending branch
        saturated_ = fa > tol;
        converged_ = !saturated_;
        return a;
      }
      c = a, fc = fa;
      if (model.would_merge(a) && iterations_ < cap) {  // the mirror image
        const Scalar u1 = adjacent(u0, false);
        const Scalar f1 = model.trial(u1) - f_d;
        ++iterations_;
        c = u1, fc = f1;
        if (f1 <= tol) {
          if (f1 >= -tol) return u1;
          converged_ = false;
          return -f1 < d0 ? u1 : u0;
        }
        b = u1, fb = f1;
      }
    }
    // Illinois: fa < 0 < fb, a < b. side: which end was replaced last (-1: a, +1: b).
    int side = 0;
    while (iterations_ < cap) {
      c = (a * fb - b * fa) / (fb - fa);
      if (!(a < c && c < b)) c = a + (b - a) / Scalar(2);
      fc = model.trial(c) - f_d;
      ++iterations_;
      if ((fc < Scalar(0) ? -fc : fc) <= tol) break;
      if (fc < Scalar(0)) {
        a = c, fa = fc;
        if (side == -1) fb /= Scalar(2);
        side = -1;
      } else {
        b = c, fb = fc;
        if (side == +1) fa /= Scalar(2);
        side = +1;
      }
    }
    converged_ = (fc < Scalar(0) ? -fc : fc) <= tol;
    return c;
  }

  // The double (float) adjacent to a finite x towards +inf (up) or -inf, as C99 nextafter(x, +-inf)
  // gives it (+-0 steps to +-denorm_min), from the bits (no libm).
  static Scalar adjacent(Scalar x, bool up) noexcept {
    static_assert(std::numeric_limits<Scalar>::is_iec559, "IEEE 754 floating point");
    using Bits = std::conditional_t<sizeof(Scalar) == 8, std::uint64_t, std::uint32_t>;
    static_assert(sizeof(Bits) == sizeof(Scalar), "a 32- or 64-bit Scalar");
    if (x == Scalar(0)) return up ? std::numeric_limits<Scalar>::denorm_min() : -std::numeric_limits<Scalar>::denorm_min();
    Bits bits;
    std::memcpy(&bits, &x, sizeof bits);
    if ((x > Scalar(0)) == up) {
      ++bits;  // away from zero
    } else {
      --bits;  // towards zero
    }
    std::memcpy(&x, &bits, sizeof bits);
    return x;
  }

  // All-zero members until configure(): a static instance lands in .bss, not in .data.
  Config config_{Scalar(0), Scalar(0), 0};
  int iterations_ = 0;
  std::uint32_t fault_count_ = 0;
  bool saturated_ = false;
  bool converged_ = false;
  bool fault_ = false;
  bool configured_ = false;
};

}  // namespace flexctl

// 08_state_feedback: observer-based regulation of a 2-state plant with a saturating actuator (mirrored by
// 08_state_feedback.py). A unit mass sampled at 10 ms (zero-order hold, position measured only) is released from
// x = 1 m at rest while the observer starts from x_hat = 0. K and L are placed by Ackermann's formula (Franklin,
// Powell & Workman, "Digital Control of Dynamic Systems"): K = [0 1] [B, AB]^-1 phi(A), L by duality. The input is
// clamped to +-20 N; the observer is fed the clamped u, so its error still decays as (A - L C)^k.
#include <cmath>
#include <cstdio>

#include "flexctl/state_feedback.hpp"

namespace {

using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;

// phi(A) = A^2 - (p1 + p2) A + p1 p2 I
Mat2 char_poly(const Mat2& a, double p1, double p2) { return a * a - (p1 + p2) * a + p1 * p2 * Mat2::Identity(); }

double det(const Mat2& m) { return m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0); }

}  // namespace

int main() {
  using Feedback = flexctl::StateFeedback<double, 2, 1, 1>;
  const double h = 0.01;
  Mat2 A;
  A << 1.0, h, 0.0, 1.0;
  const Vec2 B(0.5 * h * h, h);
  const Eigen::RowVector2d C(1.0, 0.0);

  Mat2 wc, wo;  // [B, AB] and [C; CA]
  wc << B, A * B;
  wo << C, C * A;
  // the second row of wc^-1 and the second column of wo^-1 (2 x 2 inverses in closed form)
  const Eigen::RowVector2d wc_row = Eigen::RowVector2d(-wc(1, 0), wc(0, 0)) / det(wc);
  const Vec2 wo_col = Vec2(-wo(0, 1), wo(0, 0)) / det(wo);
  const Eigen::RowVector2d K = wc_row * char_poly(A, 0.9, 0.85);
  const Vec2 L = char_poly(A, 0.6, 0.5) * wo_col;

  Feedback::Config c;
  c.A = A;
  c.B = B;
  c.C = C;
  c.K = K;
  c.L = L;
  c.u_min = -20.0;
  c.u_max = 20.0;
  static Feedback fb;
  if (!fb.configure(c).ok()) return 2;
  std::printf("K0=%.12g K1=%.12g L0=%.12g L1=%.12g\n", K(0), K(1), L(0), L(1));

  Vec2 x(1.0, 0.0);
  const Feedback::StateVector zero_x = Feedback::StateVector::Zero();
  const Feedback::Input zero_u = Feedback::Input::Zero();
  Feedback::Output y;
  double peak_u = 0.0;
  for (int k = 0; k <= 300; ++k) {
    const double err = (fb.x_hat() - x).cwiseAbs().maxCoeff();
    y << C * x;
    const double u = fb.step(y, zero_x, zero_u)(0);  // x_ref = 0, u_ff = 0: regulation
    peak_u = std::fabs(u) > peak_u ? std::fabs(u) : peak_u;
    if (k % 25 == 0) std::printf("k=%d x=%.12g v=%.12g estimate_error=%.12g u=%.12g\n", k, x(0), x(1), err, u);
    x = A * x + B * u;
  }
  std::printf("final_x=%.12g final_estimate_error=%.12g peak_u=%.12g\n", x(0),
              (fb.x_hat() - x).cwiseAbs().maxCoeff(), peak_u);
  return 0;
}

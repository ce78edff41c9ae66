// 05_repetitive_learning_smc: sliding-mode repetitive learning control (ASME J. Dyn. Syst. Meas. Control 122, 2000,
// eq. 36, 40-46) of a 1 kg mass with viscous friction, following a 2 s periodic reference; the learned feedforward
// takes over the periodic force, so the tracking error falls period after period (mirrored by
// 05_repetitive_learning_smc.py). Semi-implicit Euler at 1 ms.
#include <cmath>
#include <cstdio>

#include "flexctl/repetitive_learning_smc.hpp"

int main() {
  using Learner = flexctl::RepetitiveLearningSmc<double, 1, 64, 512>;
  Learner::Config c;
  c.dt = 1e-3;
  c.period = 2.0;
  c.n_shapes = 40;
  c.alpha = 5;
  c.kernel_slope = 8.0;
  c.Lambda << 20.0;
  c.Gamma << 0.0;
  c.Q << 0.2;
  c.K << 20.0;
  c.K_L << 1600.0;
  c.delta << 0.05;
  c.u_min << -20.0;
  c.u_max << 20.0;
  static Learner rl;
  if (!rl.configure(c).ok()) return 2;
  const double dt = 1e-3, pi = 3.14159265358979323846;
  double q = 0.0, v = 0.0;
  for (int period = 0; period < 6; ++period) {
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {
      const double t = (period * 2000 + i) * dt;
      const double r = std::sin(pi * t), rd = pi * std::cos(pi * t);
      Learner::Vector e, ed;
      e << q - r;
      ed << v - rd;
      const double u = rl.step(e, ed)[0];
      worst = std::fabs(q - r) > worst ? std::fabs(q - r) : worst;
      v = v + dt * (u - 2.0 * v);
      q = q + dt * v;
    }
    std::printf("period=%d max_error=%.12g\n", period, worst);
  }
  return 0;
}

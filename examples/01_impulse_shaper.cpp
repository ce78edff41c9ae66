// 01_impulse_shaper: a ZVD impulse shaper for a 1 Hz mode with 5 % damping, a unit step through it (mirrored by 01_impulse_shaper.py).
// ZVD (Singer & Seering 1990): K = exp(-zeta pi / sqrt(1 - zeta^2)), impulses [1, 2K, K^2] / (1 + K)^2 at 0, T/2, T
// with T = 2 pi / wd the damped period.
#include <cmath>
#include <cstdio>

#include "flexctl/impulse_shaper.hpp"

int main() {
  using Shaper = flexctl::ImpulseShaper<double, 3, 2048>;
  const double pi = 3.14159265358979323846, wn = 2.0 * pi, zeta = 0.05;
  const double root = std::sqrt(1.0 - zeta * zeta), K = std::exp(-zeta * pi / root), half = pi / (wn * root);
  const double q = (1.0 + K) * (1.0 + K);
  Shaper::Config c;
  c.count = 3;
  const double a[3] = {1.0 / q, 2.0 * K / q, K * K / q};
  for (int i = 0; i < 3; ++i) {
    c.amplitudes[i] = a[i];
    c.times[i] = i * half;
  }
  c.dt = 1e-3;
  static Shaper shaper;
  if (!shaper.configure(c).ok()) return 2;
  std::printf("taps=%d delay_samples=%d\n", shaper.tap_count(), shaper.delay_samples());
  for (int i = 0; i < 3; ++i) std::printf("impulse=%d amplitude=%.12g time=%.12g\n", i, a[i], i * half);
  for (int k = 0; k <= 1500; ++k) {
    const double y = shaper.step(1.0);
    if (k % 250 == 0) std::printf("k=%d y=%.12g\n", k, y);
  }
  return 0;
}

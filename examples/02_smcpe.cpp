// 02_smcpe: sliding mode control with perturbation estimation (Jalili & Olgac 1998, eq. 10-14) holding a mass whose
// true value (1.25 kg) the controller does not know (nominal B = 1 / 1 kg) on a unit step (mirrored by 02_smcpe.py).
// Plant m x'' = u, integrated exactly over each 1 ms sample (zero-order hold).
#include <cstdio>

#include "flexctl/smcpe.hpp"

int main() {
  using Tracker = flexctl::Smcpe<double, 1, 2>;  // one coordinate; u reaches x''
  Tracker::Config c;
  c.dt = 1e-3;
  c.surface << 4.0;  // s = e' + 4 e
  c.P << 2.0;
  c.k << 0.5;
  c.eps << 0.1;
  c.B << 1.0;
  c.u_min << -3.0;
  c.u_max << 3.0;
  static Tracker smc;
  if (!smc.configure(c).ok()) return 2;
  const double m = 1.25, dt = 1e-3;
  double x = 0.0, v = 0.0, peak_u = 0.0;
  Tracker::Measured meas;
  Tracker::Desired ref;
  ref << 1.0, 0.0, 0.0;
  for (int k = 0; k <= 4000; ++k) {
    meas << x, v;
    const double u = smc.step(meas, ref)[0];
    peak_u = u > peak_u ? u : (-u > peak_u ? -u : peak_u);
    if (k % 500 == 0) std::printf("k=%d x=%.12g v=%.12g u=%.12g\n", k, x, v, u);
    const double acc = u / m;
    x = x + dt * v + 0.5 * dt * dt * acc;
    v = v + dt * acc;
  }
  std::printf("final_error=%.12g peak_u=%.12g\n", x - 1.0, peak_u);
  return 0;
}

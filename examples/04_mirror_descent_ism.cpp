// 04_mirror_descent_ism: mirror-descent integral sliding mode control (Nazin, Alazki & Poznyak 2023, eq. 17) of two
// joints x'' = -2 x - 0.1 x' + u + d with an unknown constant load d = (0.3, -0.2), tracking a step to (0.5, -0.5)
// (mirrored by 04_mirror_descent_ism.py). Semi-implicit Euler at 1 ms.
#include <cstdio>

#include "flexctl/mirror_descent_ism.hpp"

int main() {
  using Md = flexctl::MirrorDescentIsm<double, 2>;
  Md::Config c;
  c.dt = 1e-3;
  c.radius = 0.5;
  c.theta = 1.0;
  c.c0 = 2.5;  // |f| <= c0 + c1 |x1| + c2 |x2| bounds -2 x - 0.1 x' + d here
  c.c1 = 2.0;
  c.c2 = 0.1;
  c.rho = 0.2;
  c.loss = flexctl::Loss::Eps;
  c.eps = 2e-3;
  c.boundary = 0.1;
  c.u_min = -6.0;
  c.u_max = 6.0;
  static Md md;
  if (!md.configure(c).ok()) return 2;
  const double dt = 1e-3, d[2] = {0.3, -0.2};
  Md::Vector x, v, r, zero = Md::Vector::Zero();
  x << 0.5, -0.5;  // starts on the reference (s(0) = 0)
  v.setZero();
  r << 0.5, -0.5;
  for (int k = 0; k <= 5000; ++k) {
    const Md::Vector u = md.step(x, v, r, zero, zero);
    if (k % 1000 == 0) std::printf("k=%d x0=%.12g x1=%.12g u0=%.12g u1=%.12g\n", k, x[0], x[1], u[0], u[1]);
    for (int j = 0; j < 2; ++j) {
      v[j] = v[j] + dt * (-2.0 * x[j] - 0.1 * v[j] + u[j] + d[j]);
      x[j] = x[j] + dt * v[j];
    }
  }
  std::printf("final_error0=%.12g final_error1=%.12g\n", x[0] - r[0], x[1] - r[1]);
  return 0;
}

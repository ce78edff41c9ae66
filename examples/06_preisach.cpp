// 06_preisach: the classical Preisach operator (Xu & Meckl, eq. 2) with a uniform density, Everett function
// E(a, b) = (a - b)^2 / 2 on a 17 x 17 grid over [0, 1], driven by a decaying triangle: the output traces nested
// hysteresis loops (mirrored by 06_preisach.py).
#include <cstdio>

#include "flexctl/preisach.hpp"

int main() {
  constexpr int G = 17;
  using Model = flexctl::Preisach<double, G, 32>;
  static Model::Config c;  // static: the table is the largest object here
  c.grid = G;
  c.u_min = 0.0;
  c.u_max = 1.0;
  for (int i = 0; i < G; ++i)
    for (int j = 0; j <= i; ++j) {
      const double a = i / double(G - 1), b = j / double(G - 1);
      c.everett[i * G + j] = 0.5 * (a - b) * (a - b);
    }
  static Model model;
  if (!model.configure(c).ok()) return 2;
  const double peaks[] = {1.0, 0.2, 0.8, 0.4, 0.6, 0.0};
  double u = 0.0;
  for (double p : peaks) {
    for (int n = 0; n < 50; ++n) {
      u = u + (p - u) / double(50 - n);
      model.step(u);
    }
    std::printf("u=%.12g y=%.12g memory=%d\n", u, model.output(), model.memory_length());
  }
  return 0;
}

// 07_cnia: hysteresis compensation by continuous numerical inversion (CNIA, Xu & Meckl): for a desired output f_d,
// find the input u whose Preisach output is f_d, and commit it; the model of 06_preisach, a desired triangle
// between 0.05 and 0.4 (mirrored by 07_cnia.py).
#include <cmath>
#include <cstdio>

#include "flexctl/cnia.hpp"
#include "flexctl/preisach.hpp"

int main() {
  constexpr int G = 17;
  using Model = flexctl::Preisach<double, G, 32>;
  static Model::Config mc;
  mc.grid = G;
  mc.u_min = 0.0;
  mc.u_max = 1.0;
  for (int i = 0; i < G; ++i)
    for (int j = 0; j <= i; ++j) {
      const double a = i / double(G - 1), b = j / double(G - 1);
      mc.everett[i * G + j] = 0.5 * (a - b) * (a - b);
    }
  static Model model;
  static flexctl::Cnia<double> cnia;
  flexctl::Cnia<double>::Config c;  // rel_eps 0.002 of the output span, at most 60 evaluations
  if (!model.configure(mc).ok() || !cnia.configure(c).ok()) return 2;
  double worst = 0.0;
  for (int k = 0; k <= 400; ++k) {
    const double phase = (k % 200) / 100.0;  // 0..2
    const double f_d = 0.05 + 0.35 * (phase < 1.0 ? phase : 2.0 - phase);
    const double u = cnia.step(model, f_d);
    const double err = std::fabs(model.output() - f_d);
    worst = err > worst ? err : worst;
    if (k % 50 == 0) std::printf("k=%d f_d=%.12g u=%.12g y=%.12g iterations=%d\n", k, f_d, u, model.output(),
                                 cnia.iterations());
  }
  std::printf("max_error=%.12g tolerance=%.12g\n", worst, cnia.tolerance(model));
  return 0;
}

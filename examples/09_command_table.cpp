// 09_command_table: an offline-designed command replayed one row per sample (mirrored by 09_command_table.py).
// A rest-to-rest move (a cosine position profile of 1 m in 1 s and its velocity, the nominal state x_ref a
// StateFeedback tracks in Xu & Meckl's Fig. 8 loop) is played with End::Hold: after its 11 rows the last row stays
// (done()). A triangular scan line of 8 rows is played with End::Repeat: row k mod 8, forever.
#include <cmath>
#include <cstdio>

#include "flexctl/command_table.hpp"

int main() {
  constexpr int T = 11;
  using Move = flexctl::CommandTable<double, T, 2>;  // columns: x_ref, v_ref
  const double dt = 0.1, pi = 3.14159265358979323846;
  static Move::Config mc;
  for (int k = 0; k < T; ++k) {
    const double s = k / double(T - 1);  // normalised time of the row
    mc.table[k][0] = 0.5 * (1.0 - std::cos(pi * s));
    mc.table[k][1] = 0.5 * pi * std::sin(pi * s) / ((T - 1) * dt);
  }
  mc.rows = T;
  mc.end = flexctl::End::Hold;
  mc.dt = dt;
  static Move table;
  if (!table.configure(mc).ok()) return 2;
  std::printf("rows=%u width=%d duration=%.12g\n", static_cast<unsigned>(table.rows()), Move::width(),
              table.rows() * table.config().dt);
  for (int k = 0; k < 14; ++k) {
    const double t = table.t();
    const unsigned index = table.index();
    const auto row = table.step();
    std::printf("k=%d index=%u t=%.12g x=%.12g v=%.12g done=%d\n", k, index, t, row(0), row(1), table.done() ? 1 : 0);
  }

  using Scan = flexctl::CommandTable<double, 8, 1>;
  static Scan::Config sc;
  for (int j = 0; j < 8; ++j) sc.table[j][0] = j <= 4 ? j / 4.0 : (8 - j) / 4.0;
  sc.rows = 8;
  sc.end = flexctl::End::Repeat;
  sc.dt = 1e-3;
  static Scan scan;
  if (!scan.configure(sc).ok()) return 2;
  for (int k = 0; k < 20; ++k) {
    const unsigned index = scan.index();
    std::printf("k=%d index=%u y=%.12g\n", k, index, scan.step()(0));
  }
  return 0;
}

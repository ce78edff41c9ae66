// size_probe.cpp - one controller per ELF, for the size table (sizes.py).
//
// FLEXCTL_PROBE: 0 baseline (startup + empty main), 1 ImpulseShaper<float,8,2048>,
// 2 Smcpe<float,1,4>, 3 Smcpe<float,3,2>, 4 TimeOptimalTrajectory<float>,
// 5 Preisach<float,16,16> inverted by Cnia<float> (g_probe is the model),
// 6 MirrorDescentIsm<float,3>, 7 RepetitiveLearningSmc<float,3,32,256>,
// 8 StateFeedback<float,4,1,1>, 9 CommandTable<float,256,5>.
// Each probe configures from volatile values (so nothing constant-folds away),
// resets and steps; what the linker keeps (--gc-sections) beyond the baseline
// is the controller's code and data plus the libm/libgcc routines it calls.
// Never run: built only to be measured.
#include <cstdint>

#include "flexctl/status.hpp"

#ifndef FLEXCTL_PROBE
#define FLEXCTL_PROBE 0
#endif

namespace {
volatile float g_in = 0.5f;
volatile float g_out = 0.0f;
volatile int g_steps = 3;
[[maybe_unused]] bool ok(flexctl::Result r) { return r.ok(); }
}  // namespace

#if FLEXCTL_PROBE == 0
int main() {
  g_out = g_in;  // the probes' volatile inputs and outputs cancel out of the differences
  return g_steps == 3 ? 0 : 1;
}

#elif FLEXCTL_PROBE == 1
#include "flexctl/impulse_shaper.hpp"
using Probe = flexctl::ImpulseShaper<float, 8, 2048>;
Probe g_probe;
int main() {
  Probe::Config c;
  c.count = 2;
  c.amplitudes[0] = g_in;
  c.amplitudes[1] = g_in;
  c.times[1] = g_in;
  c.dt = 1e-3f;
  if (!ok(g_probe.configure(c))) return 1;
  g_probe.reset(g_in);
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.step(g_in);
  return 0;
}

#elif FLEXCTL_PROBE == 2 || FLEXCTL_PROBE == 3
#include "flexctl/smcpe.hpp"
#if FLEXCTL_PROBE == 2
using Probe = flexctl::Smcpe<float, 1, 4>;
#else
using Probe = flexctl::Smcpe<float, 3, 2>;
#endif
Probe g_probe;
int main() {
  const float v = g_in;  // Eigen takes const Scalar&, not volatile
  Probe::Config c;
  c.dt = 1e-3f;
  c.surface.setConstant(6.0f * v);  // lambda^3 + 3 lambda^2 + 3 lambda + 3 (1x4) or lambda + 3 (3x2): Hurwitz
  c.P.setConstant(v);
  c.k.setConstant(v);
  c.eps.setConstant(v);
  c.B.diagonal().setConstant(v);
  if (!ok(g_probe.configure(c))) return 1;
  g_probe.reset();
  const Probe::Measured x = Probe::Measured::Constant(v);
  const Probe::Desired xd = Probe::Desired::Constant(v);
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.step(x, xd)(0);
  return 0;
}

#elif FLEXCTL_PROBE == 4
#include "flexctl/time_optimal_trajectory.hpp"
using Probe = flexctl::TimeOptimalTrajectory<float>;
Probe g_probe;
int main() {
  Probe::Config c;
  c.distance = g_in;
  c.inertia = g_in;
  c.u_max = g_in;
  c.dt = 1e-3f;
  if (!ok(g_probe.configure(c))) return 1;
  g_probe.reset();
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.step()(0);
  return 0;
}

#elif FLEXCTL_PROBE == 5
#include "flexctl/cnia.hpp"
#include "flexctl/preisach.hpp"
using Probe = flexctl::Preisach<float, 16, 16>;
Probe g_probe;
flexctl::Cnia<float> g_inverse;
int main() {
  Probe::Config c;  // the 1 KiB table, filled at run time (as from a calibration)
  c.grid = 16;
  c.u_max = 1.0f;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < i; ++j) c.everett[i * 16 + j] = g_in * float((i - j) * (i - j));
  if (!ok(g_probe.configure(c))) return 1;
  if (!ok(g_inverse.configure(flexctl::Cnia<float>::Config{}))) return 1;
  g_probe.reset(g_in);
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.apply(g_in) + g_inverse.step(g_probe, g_in);
  return 0;
}

#elif FLEXCTL_PROBE == 6
#include "flexctl/mirror_descent_ism.hpp"
using Probe = flexctl::MirrorDescentIsm<float, 3>;  // runtime loss: both losses and both Signs are kept
Probe g_probe;
int main() {
  const float v = g_in;
  Probe::Config c;
  c.dt = 1e-3f;
  c.radius = v;
  c.theta = v;
  c.c0 = v;
  c.rho = v;
  c.loss = g_steps > 2 ? flexctl::Loss::Eps : flexctl::Loss::L1;
  c.eps = v;
  c.boundary = v;
  if (!ok(g_probe.configure(c))) return 1;
  g_probe.reset();
  const Probe::Vector x = Probe::Vector::Constant(v);
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.step(x, x, x, x, x)(0);
  return 0;
}

#elif FLEXCTL_PROBE == 7
#include "flexctl/repetitive_learning_smc.hpp"
using Probe = flexctl::RepetitiveLearningSmc<float, 3, 32, 256>;
Probe g_probe;
int main() {
  const float v = g_in;
  Probe::Config c;
  c.dt = 1e-3f;
  c.period = 2.0f * v;  // 1 s: 1000 steps, 200 grid points at alpha = 5
  c.n_shapes = 20;
  c.alpha = 5;
  c.kernel_slope = 8.0f * v;
  c.Lambda.setConstant(v);
  c.Gamma.setConstant(v);
  c.Q.setConstant(v);
  c.K.setConstant(v);
  c.K_L.setConstant(v);
  c.delta.setConstant(v);
  if (!ok(g_probe.configure(c))) return 1;
  g_probe.reset(g_steps == 3);
  const Probe::Vector e = Probe::Vector::Constant(v);
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.step(e, e)(0);
  return 0;
}
#elif FLEXCTL_PROBE == 8
#include "flexctl/state_feedback.hpp"
using Probe = flexctl::StateFeedback<float, 4, 1, 1>;  // observer form (the bench shape)
Probe g_probe;
int main() {
  const float v = g_in;
  Probe::Config c;
  c.A = Probe::MatA::Identity() * v;
  c.B.setConstant(v);
  c.C.setConstant(v);
  c.K.setConstant(v);
  c.L.setConstant(v);
  c.u_min = -v;
  c.u_max = v;
  if (!ok(g_probe.configure(c))) return 1;
  g_probe.reset();
  const Probe::Output y = Probe::Output::Constant(v);
  const Probe::StateVector xr = Probe::StateVector::Constant(v);
  const Probe::Input uff = Probe::Input::Constant(v);
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.step(y, xr, uff)(0);
  return 0;
}

#elif FLEXCTL_PROBE == 9
#include "flexctl/command_table.hpp"
using Probe = flexctl::CommandTable<float, 256, 5>;  // 5 kB table in the instance (.bss)
Probe g_probe;
int main() {
  static Probe::Config c;  // the table, filled at run time (as from a design download)
  for (int i = 0; i < 256; ++i)
    for (int j = 0; j < 5; ++j) c.table[i][j] = g_in * float(i + j);
  c.rows = 256;
  c.end = g_steps > 2 ? flexctl::End::Repeat : flexctl::End::Hold;
  c.dt = 2e-4f;
  if (!ok(g_probe.configure(c))) return 1;
  g_probe.reset();
  for (int i = 0; i < g_steps; ++i) g_out = g_probe.step()(4);
  return 0;
}
#endif

// The smallest flexctl firmware: one trajectory configured and sampled (no Eigen matrix math beyond the header).
#include <cstdio>

#include "flexctl/time_optimal_trajectory.hpp"

int main() {
  static flexctl::TimeOptimalTrajectory<float> traj;
  flexctl::TimeOptimalTrajectory<float>::Config c;
  c.distance = 1.0f;
  c.inertia = 2.0f;
  c.u_max = 1.0f;
  c.dt = 1e-3f;
  if (!traj.configure(c).ok()) return 2;
  std::printf("flexctl=%s duration=%.6e\n", FLEXCTL_FOUND_VERSION, static_cast<double>(traj.duration()));
  return 0;
}

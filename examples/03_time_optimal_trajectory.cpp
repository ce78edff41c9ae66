// 03_time_optimal_trajectory: a time-optimal rest-to-rest move of 1 m for a 2 kg body with |u| <= 1 N, its inertia-scaled
// smooth profile (gamma = 20, Jalili & Olgac 1998, eq. 23-25), sampled every 1.5 s (mirrored by 03_time_optimal_trajectory.py).
#include <cstdio>

#include "flexctl/time_optimal_trajectory.hpp"

int main() {
  using Trajectory = flexctl::TimeOptimalTrajectory<double>;
  Trajectory::Config c;
  c.distance = 1.0;
  c.inertia = 2.0;
  c.u_max = 1.0;
  c.gamma = 20.0;
  c.dt = 1e-3;
  static Trajectory traj;
  if (!traj.configure(c).ok()) return 2;
  std::printf("duration=%.12g peak_acceleration=%.12g\n", traj.duration(), traj.peak_acceleration());
  for (unsigned k = 0; k <= 12000; k += 1500) {
    const Trajectory::Derivatives d = traj.sample(k);
    std::printf("k=%u x=%.12g v=%.12g a=%.12g\n", k, d[0], d[1], d[2]);
  }
  return 0;
}

"""03_time_optimal_trajectory: a time-optimal rest-to-rest move of 1 m for a 2 kg body with |u| <= 1 N, its inertia-scaled
smooth profile (gamma = 20, Jalili & Olgac 1998, eq. 23-25), sampled every 1.5 s (mirrored by 03_time_optimal_trajectory.cpp)."""

from flexctl import TimeOptimalTrajectory

traj = TimeOptimalTrajectory(distance=1.0, inertia=2.0, u_max=1.0, gamma=20.0, dt=1e-3)
print(f"duration={traj.duration:.12g} peak_acceleration={traj.peak_acceleration:.12g}")
for k in range(0, 12001, 1500):
    x, v, a = traj.sample(k)[0][:3]
    print(f"k={k} x={x:.12g} v={v:.12g} a={a:.12g}")

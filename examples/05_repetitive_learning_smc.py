"""05_repetitive_learning_smc: sliding-mode repetitive learning control (ASME J. Dyn. Syst. Meas. Control 122, 2000,
eq. 36, 40-46) of a 1 kg mass with viscous friction, following a 2 s periodic reference; the learned feedforward
takes over the periodic force, so the tracking error falls period after period (mirrored by
05_repetitive_learning_smc.cpp). Semi-implicit Euler at 1 ms."""

import math

from flexctl import RepetitiveLearningSmc

rl = RepetitiveLearningSmc(dt=1e-3, period=2.0, n_shapes=40, alpha=5, kernel_slope=8.0, Lambda=[20.0], Gamma=[0.0],
                           Q=[0.2], K=[20.0], K_L=[1600.0], delta=[0.05], u_min=[-20.0], u_max=[20.0])
dt, pi = 1e-3, 3.14159265358979323846
q = v = 0.0
for period in range(6):
    worst = 0.0
    for i in range(2000):
        t = (period * 2000 + i) * dt
        r, rd = math.sin(pi * t), pi * math.cos(pi * t)
        u = float(rl.step(q - r, v - rd)[0])
        worst = max(worst, abs(q - r))
        v = v + dt * (u - 2.0 * v)
        q = q + dt * v
    print(f"period={period} max_error={worst:.12g}")

"""04_mirror_descent_ism: mirror-descent integral sliding mode control (Nazin, Alazki & Poznyak 2023, eq. 17) of two
joints x'' = -2 x - 0.1 x' + u + d with an unknown constant load d = (0.3, -0.2), tracking a step to (0.5, -0.5)
(mirrored by 04_mirror_descent_ism.cpp). Semi-implicit Euler at 1 ms."""

import numpy as np

from flexctl import MirrorDescentIsm

md = MirrorDescentIsm(dt=1e-3, radius=0.5, theta=1.0, c0=2.5, c1=2.0, c2=0.1, rho=0.2, loss="eps", eps=2e-3,
                      boundary=0.1, u_min=-6.0, u_max=6.0, n=2)
dt, d = 1e-3, [0.3, -0.2]
x, v, r, zero = [0.5, -0.5], [0.0, 0.0], np.array([0.5, -0.5]), np.zeros(2)
for k in range(5001):
    u = md.step(np.array(x), np.array(v), r, zero, zero)
    if k % 1000 == 0:
        print(f"k={k} x0={x[0]:.12g} x1={x[1]:.12g} u0={u[0]:.12g} u1={u[1]:.12g}")
    for j in range(2):
        v[j] = v[j] + dt * (-2.0 * x[j] - 0.1 * v[j] + u[j] + d[j])
        x[j] = x[j] + dt * v[j]
print(f"final_error0={x[0] - r[0]:.12g} final_error1={x[1] - r[1]:.12g}")

"""02_smcpe: sliding mode control with perturbation estimation (Jalili & Olgac 1998, eq. 10-14) holding a mass whose
true value (1.25 kg) the controller does not know (nominal B = 1 / 1 kg) on a unit step (mirrored by 02_smcpe.cpp).
Plant m x'' = u, integrated exactly over each 1 ms sample (zero-order hold)."""

import numpy as np

from flexctl import Smcpe

smc = Smcpe(dt=1e-3, surface=[[4.0]], P=[2.0], k=[0.5], eps=[0.1], B=[[1.0]], u_min=[-3.0], u_max=[3.0])
m, dt = 1.25, 1e-3
x = v = peak_u = 0.0
ref = np.array([[1.0, 0.0, 0.0]])
for k in range(4001):
    u = float(smc.step(np.array([[x, v]]), ref)[0])
    peak_u = max(peak_u, abs(u))
    if k % 500 == 0:
        print(f"k={k} x={x:.12g} v={v:.12g} u={u:.12g}")
    acc = u / m
    x = x + dt * v + 0.5 * dt * dt * acc
    v = v + dt * acc
print(f"final_error={x - 1.0:.12g} peak_u={peak_u:.12g}")

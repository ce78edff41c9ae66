"""08_state_feedback: observer-based regulation of a 2-state plant with a saturating actuator (mirrored by
08_state_feedback.cpp).

The plant is a unit mass sampled at 10 ms (zero-order hold: x(k+1) = A x(k) + B u(k), position measured only),
released from x = 1 m at rest while the observer starts from x_hat = 0. The regulator gain K and the prediction
observer gain L are placed by Ackermann's formula (Franklin, Powell & Workman, "Digital Control of Dynamic
Systems": K = [0 1] [B, AB]^-1 phi(A), and L by duality), the same closed form the C++ twin writes out.
The input is clamped to +-20 N: the observer is fed the clamped u, so the estimate error still decays as
(A - L C)^k (separation principle) while the actuator saturates.
"""

import numpy as np

from flexctl import StateFeedback

h = 0.01
A = np.array([[1.0, h], [0.0, 1.0]])
B = np.array([0.5 * h * h, h])
C = np.array([1.0, 0.0])


def char_poly(a, p1, p2):
    """phi(A) = (A - p1 I)(A - p2 I) = A^2 - (p1 + p2) A + p1 p2 I."""
    return a @ a - (p1 + p2) * a + p1 * p2 * np.eye(2)


# K = [0 1] [B, AB]^-1 phi(A); L = phi(A) [C; CA]^-1 [0 1]'
K = np.linalg.solve(np.column_stack([B, A @ B]).T, [0.0, 1.0]) @ char_poly(A, 0.9, 0.85)
L = char_poly(A, 0.6, 0.5) @ np.linalg.solve(np.vstack([C, C @ A]), [0.0, 1.0])
fb = StateFeedback(A, B, C, K, L, u_min=-20.0, u_max=20.0)
print(f"K0={K[0]:.12g} K1={K[1]:.12g} L0={L[0]:.12g} L1={L[1]:.12g}")

x = np.array([1.0, 0.0])
zero_x, zero_u = np.zeros(2), np.zeros(1)
peak_u = 0.0
for k in range(301):
    err = float(np.max(np.abs(fb.x_hat - x)))
    u = float(fb.step(np.array([C @ x]), zero_x, zero_u)[0])  # y = C x; x_ref = 0, u_ff = 0: regulation
    peak_u = max(peak_u, abs(u))
    if k % 25 == 0:
        print(f"k={k} x={x[0]:.12g} v={x[1]:.12g} estimate_error={err:.12g} u={u:.12g}")
    x = A @ x + B * u
print(f"final_x={x[0]:.12g} final_estimate_error={float(np.max(np.abs(fb.x_hat - x))):.12g} peak_u={peak_u:.12g}")

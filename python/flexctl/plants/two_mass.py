"""Two-mass-spring system (seed 000 eq. 27; Wie & Liu's benchmark).

    m1 x1'' + k (x1 - x2) = u,     m2 x2'' - k (x1 - x2) = 0

The force ``u`` acts on body 1; the output is the position of body 2. State ``[x1, x2, v1, v2]``.
Seed values m1 = m2 = 1, nominal k = 1, so wn = sqrt(k (m1 + m2) / (m1 m2)) = sqrt(2) rad/s.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as v
from ._lti import zoh


class TwoMass:
    """Undamped two-mass-spring plant with exact ZOH discretisation.

    Parameters
    ----------
    m1, m2 : float
        Masses in kg (> 0). Seed 000: 1 and 1.
    k : float
        True spring stiffness in N/m (> 0). Seed 000 nominal: 1.
    """

    def __init__(self, m1: float = 1.0, m2: float = 1.0, k: float = 1.0):
        self.m1 = v.positive(m1, "m1")
        self.m2 = v.positive(m2, "m2")
        self.k = v.positive(k, "k")

    @property
    def wn(self) -> float:
        """Flexible-mode natural frequency sqrt(k (m1 + m2) / (m1 m2)), rad/s."""
        return math.sqrt(self.k * (self.m1 + self.m2) / (self.m1 * self.m2))

    @property
    def a(self) -> np.ndarray:
        """Continuous state matrix for state [x1, x2, v1, v2]."""
        k, m1, m2 = self.k, self.m1, self.m2
        return np.array(
            [
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [-k / m1, k / m1, 0.0, 0.0],
                [k / m2, -k / m2, 0.0, 0.0],
            ]
        )

    @property
    def b(self) -> np.ndarray:
        """Continuous input matrix (force on body 1)."""
        return np.array([[0.0], [0.0], [1.0 / self.m1], [0.0]])

    def discretize(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH (Ad, Bd) at sample period dt."""
        return zoh(self.a, self.b, v.positive(dt, "dt"))

    @staticmethod
    def deflection(states: np.ndarray) -> np.ndarray:
        """Spring deflection x1 - x2 for states of shape (..., 4)."""
        return states[..., 0] - states[..., 1]

    @staticmethod
    def output(states: np.ndarray) -> np.ndarray:
        """Measured output x2."""
        return states[..., 1]

"""Two-mass-spring system (Jalili & Olgac (1998) eq. 27; Wie & Liu's benchmark).

    m1 x1'' + k (x1 - x2) = u,     m2 x2'' - k (x1 - x2) = 0

The force ``u`` acts on body 1; the output is the position of body 2. State ``[x1, x2, v1, v2]``.
The paper's values m1 = m2 = 1, nominal k = 1, so wn = sqrt(k (m1 + m2) / (m1 m2)) = sqrt(2) rad/s.

Measurement model for SMCPE (Jalili & Olgac (1998) eq. 28-30)
------------------------------------------------
Eliminating x1 gives the output's fourth-order equation (eq. 28)

    x2'''' = -k (m1 + m2)/(m1 m2) x2'' + k/(m1 m2) u.

The controller cannot measure x2'' and x2''' directly; eq. 30 reconstructs them from the measured
states with the *nominal* stiffness, ``x2'' ~ k_nom (x1 - x2)/m2`` and ``x2''' ~ k_nom (v1 - v2)/m2``
(``measure``), while the plant runs with the true ``k``. The signal SMCPE's estimator differentiates,
``d/dt [k_nom (v1 - v2)/m2] = k_nom/(m1 m2) u - k_nom k (m1 + m2)/(m1 m2^2) (x1 - x2)``, then has the
input gain ``k_nom/(m1 m2)`` *whatever the true k* (``nominal_input_gain``): the estimator loop
(stable when the eigenvalue of B_true B^-1 lies in (0, 2), see :class:`flexctl.reference.Smcpe`) is exactly
nominal, and the stiffness error reaches the controller only as a perturbation that it estimates. The price is that
the reconstructed ``x2''`` is ``k_nom/k`` times the true one.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _validate as v
from ...interop import state_space
from ._lti import zoh


class TwoMass:
    """Undamped two-mass-spring plant with exact ZOH discretisation.

    Parameters
    ----------
    m1, m2 : float
        Masses in kg (> 0). Jalili & Olgac (1998): 1 and 1.
    k : float
        True spring stiffness in N/m (> 0). Jalili & Olgac (1998) nominal: 1.
    """

    def __init__(self, m1: float = 1.0, m2: float = 1.0, k: float = 1.0):
        self.m1 = v.positive(m1, "m1")
        self.m2 = v.positive(m2, "m2")
        self.k = v.positive(k, "k")
        # The model's derived quantities must be finite and non-zero (k/m1, k/m2, 1/m1 and wn^2 can overflow or
        # underflow for extreme values): name the parameter farthest from the usual value 1.
        with np.errstate(all="ignore"):
            derived = (self.k / self.m1, self.k / self.m2, 1.0 / self.m1,
                       self.k * (self.m1 + self.m2) / (self.m1 * self.m2))
        if not all(math.isfinite(q) and q > 0.0 for q in derived):
            name = v.blame({"m1": self.m1, "m2": self.m2, "k": self.k}, {"m1": 1.0, "m2": 1.0, "k": 1.0})
            raise ValueError(f"{name}: the plant's derived quantities (k/m1, k/m2, 1/m1, wn^2) are not finite "
                             f"and non-zero for m1 = {self.m1!r}, m2 = {self.m2!r}, k = {self.k!r}")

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

    def linear(self):
        """The plant as a continuous ``control.StateSpace``: input the force ``u``, output ``x2``.

        ``G(s) = k / (m1 m2 s^2 (s^2 + wn^2))``: a rigid-body double pole and the undamped pair at :attr:`wn`.
        Needs python-control (ImportError naming the extra ``flexctl[control]`` otherwise).
        """
        return state_space(self.a, self.b, [[0.0, 1.0, 0.0, 0.0]], states=["x1", "x2", "v1", "v2"], inputs=["u"],
                           outputs=["x2"], what="TwoMass.linear()")

    def discretize(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH (Ad, Bd) at sample period dt (ValueError naming ``dt`` when they are not finite)."""
        return zoh(self.a, self.b, dt)

    @staticmethod
    def deflection(states: np.ndarray) -> np.ndarray:
        """Spring deflection x1 - x2 for states of shape (..., 4)."""
        return states[..., 0] - states[..., 1]

    @staticmethod
    def output(states: np.ndarray) -> np.ndarray:
        """Measured output x2."""
        return states[..., 1]

    def measure(self, states, k_nominal: float = 1.0) -> np.ndarray:
        """The controller's derivatives of x2, reconstructed with the nominal stiffness (Jalili & Olgac 1998, eq. 30).

        Parameters
        ----------
        states : array_like, shape (..., 4)
            Plant states ``[x1, x2, v1, v2]`` (simulated with the true ``k``).
        k_nominal : float
            Stiffness the controller believes in, N/m (> 0). Paper: 1.

        Returns
        -------
        numpy.ndarray, shape (..., 4)
            ``[x2, x2', k_nom (x1 - x2)/m2, k_nom (v1 - v2)/m2]``: the measured position and velocity,
            then ``x2''`` and ``x2'''`` as the nominal model computes them from the spring's deflection
            and its rate. They equal the true derivatives only when ``k_nominal == k``: the true
            stiffness ``self.k`` is deliberately not used (the controller does not know it).
        """
        x = np.asarray(states, dtype=np.float64)
        if x.ndim < 1 or x.shape[-1] != 4:
            raise ValueError(f"states: last axis must have length 4, got shape {x.shape}")
        g = v.positive(k_nominal, "k_nominal") / self.m2
        out = np.empty(x.shape)
        out[..., 0] = x[..., 1]
        out[..., 1] = x[..., 3]
        out[..., 2] = g * (x[..., 0] - x[..., 1])
        out[..., 3] = g * (x[..., 2] - x[..., 3])
        return out

    def nominal_input_gain(self, k_nominal: float = 1.0) -> float:
        """``B = k_nom/(m1 m2)``, the gain from u to x2'''' of the nominal model (eq. 28).

        The nominal ``B`` for SMCPE with M = 1, N = 4. With ``measure``'s reconstruction it is also the
        gain the estimator actually sees, for any true ``k`` (see the module docstring).
        """
        return v.positive(k_nominal, "k_nominal") / (self.m1 * self.m2)

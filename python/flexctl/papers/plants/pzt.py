"""PZT scanner actuator: Preisach hysteresis followed by fourth-order linear dynamics (Xu & Meckl, Fig. 1,
eq. 1, Table I; the STM scanner paper).

The paper models the actuator as a hysteresis ``H`` (a classical Preisach operator) whose output ``u_c``
drives a linear part ``G`` (its Fig. 1). Eq. 1 is not legible in full in the paper: what survives is a numerator
``K (s^2 - 2 zeta w s + w^2)`` and two mode factors, with Table I giving an "NMP zero" (zeta 0.70, 1643 Hz), a
first mode (0.008, 242 Hz), a second mode (0.39, 777 Hz) and K = 97000. The form used here is the only one
consistent with all of that (a non-minimum-phase zero *pair*, two lightly/moderately damped pole pairs, one
gain)::

                  s^2 - 2 zeta_z w_z s + w_z^2
    G(s) = K ------------------------------------------------------,   w = 2 pi f  (rad/s)
             (s^2 + 2 zeta_1 w_1 s + w_1^2)(s^2 + 2 zeta_2 w_2 s + w_2^2)

Units: ``s`` and ``w`` in rad/s, the hysteresis output ``u_c`` in V (equivalent drive voltage) and the
displacement ``y`` in um; then the DC gain ``K w_z^2 / (w_1^2 w_2^2) = 0.1876 um/V``, which with the +-50 V
drive range of the default hysteresis gives a stroke of about +-9.4 um, the scale of the paper's Figs. 5-7.
The zeros are at ``w_z (zeta_z +- j sqrt(1 - zeta_z^2))`` (right half-plane), the poles at
``w_i (-zeta_i +- j sqrt(1 - zeta_i^2))``.

Realisation (well scaled for the matrix exponential, unlike the companion form whose coefficients reach
5.5e13): two unit-DC-gain second-order sections in series, ``H_i(s) = w_i^2 / (s^2 + 2 zeta_i w_i s + w_i^2)``
with states ``(xi_i, xi_i' / w_i)``, and the zero pair applied to the second section's output as
``g_dc (xi_2''/w_z^2 - 2 zeta_z xi_2'/w_z + xi_2)``; state ``[xi_1, eta_1, xi_2, eta_2]``. The ZOH
discretisation (``flexctl.papers.plants._lti.zoh``) is exact for a held input; the paper samples at 0.2 ms.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _validate as v
from ... import sim
from ...hysteresis import preisach_model, pzt_everett
from ...interop import state_space
from ._lti import zoh

#: The paper's sample period, s.
DT = 2e-4

_DEFAULTS = dict(K=97000.0, f_z=1643.0, f_1=242.0, f_2=777.0)


class PZT:
    """Preisach hysteresis followed by the linear dynamics of Table I (see the module docstring).

    Parameters
    ----------
    K : float
        Gain of eq. 1 (Table I: 97000), um/V times (rad/s)^2, > 0.
    zeta_z, f_z : float
        Damping (in [0, 1)) and frequency (Hz, > 0) of the non-minimum-phase zero pair (0.70, 1643).
    zeta_1, f_1, zeta_2, f_2 : float
        The two modes (0.008, 242 Hz) and (0.39, 777 Hz).
    hysteresis : Preisach model, optional
        Anything with ``reset()`` and ``run(u)`` mapping the drive voltage to ``u_c`` (a
        ``flexctl._core.Preisach`` or ``flexctl.reference.Preisach``); default: the table of
        :func:`flexctl.hysteresis.pzt_everett` over [-50, 50] V (compiled when available).

    Raises
    ------
    ValueError
        Naming the parameter when it is out of range, or when the model's derived quantities (``w = 2 pi f``,
        the DC gain, the realisation) are not finite.
    """

    def __init__(self, K: float = 97000.0, zeta_z: float = 0.70, f_z: float = 1643.0, zeta_1: float = 0.008,
                 f_1: float = 242.0, zeta_2: float = 0.39, f_2: float = 777.0, hysteresis=None):
        self.K = v.positive(K, "K")
        self.zeta_z = v.damping(zeta_z, "zeta_z")
        self.f_z = v.positive(f_z, "f_z")
        self.zeta_1 = v.damping(zeta_1, "zeta_1")
        self.f_1 = v.positive(f_1, "f_1")
        self.zeta_2 = v.damping(zeta_2, "zeta_2")
        self.f_2 = v.positive(f_2, "f_2")
        values = {"K": self.K, "f_z": self.f_z, "f_1": self.f_1, "f_2": self.f_2}
        with np.errstate(all="ignore"):
            a, b, c = self._realisation()
            derived = [self.dc_gain, self.w_z, self.w_1, self.w_2]
        if not (all(math.isfinite(q) and q > 0.0 for q in derived) and v.all_finite(a, b, c)):
            name = v.blame(values, _DEFAULTS)
            raise ValueError(f"{name}: the plant's derived quantities (2 pi f, the DC gain, the realisation) are "
                             f"not finite and non-zero for {', '.join(f'{k} = {x!r}' for k, x in values.items())}")
        self._a, self._b, self._c = a, b, c
        if hysteresis is None:
            hysteresis = preisach_model(*pzt_everett())
        self.hysteresis = hysteresis

    # -- the linear part ------------------------------------------------------------------------------
    @property
    def w_z(self) -> float:
        return 2.0 * math.pi * self.f_z

    @property
    def w_1(self) -> float:
        return 2.0 * math.pi * self.f_1

    @property
    def w_2(self) -> float:
        return 2.0 * math.pi * self.f_2

    @property
    def dc_gain(self) -> float:
        """``G(0) = K w_z^2 / (w_1^2 w_2^2)``, um/V (0.1876 for Table I)."""
        return self.K * (self.w_z / self.w_1) ** 2 / self.w_2**2

    def _realisation(self):
        w1, w2, wz = self.w_1, self.w_2, self.w_z
        z1, z2, zz = self.zeta_1, self.zeta_2, self.zeta_z
        a = np.array([
            [0.0, w1, 0.0, 0.0],
            [-w1, -2.0 * z1 * w1, 0.0, 0.0],
            [0.0, 0.0, 0.0, w2],
            [w2, 0.0, -w2, -2.0 * z2 * w2],
        ])
        b = np.array([[0.0], [w1], [0.0], [0.0]])
        r = w2 / wz
        g = self.dc_gain
        # xi_2'' = w_2^2 (xi_1 - xi_2 - 2 zeta_2 eta_2), xi_2' = w_2 eta_2
        c = g * np.array([[r * r, 0.0, 1.0 - r * r, -2.0 * z2 * r * r - 2.0 * zz * r]])
        return a, b, c

    @property
    def a(self) -> np.ndarray:
        """Continuous state matrix, state ``[xi_1, eta_1, xi_2, eta_2]``."""
        return self._a.copy()

    @property
    def b(self) -> np.ndarray:
        """Continuous input matrix (input ``u_c`` in V)."""
        return self._b.copy()

    @property
    def c(self) -> np.ndarray:
        """Output matrix: displacement in um (no direct feedthrough: the relative degree is 2)."""
        return self._c.copy()

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` of eq. 1 in descending powers of ``s`` (rad/s)."""
        num = self.K * np.array([1.0, -2.0 * self.zeta_z * self.w_z, self.w_z**2])
        d1 = np.array([1.0, 2.0 * self.zeta_1 * self.w_1, self.w_1**2])
        d2 = np.array([1.0, 2.0 * self.zeta_2 * self.w_2, self.w_2**2])
        return num, np.polymul(d1, d2)

    def poles(self) -> np.ndarray:
        """``w_i (-zeta_i +- j sqrt(1 - zeta_i^2))``, rad/s."""
        out = []
        for z, w in ((self.zeta_1, self.w_1), (self.zeta_2, self.w_2)):
            d = w * math.sqrt(1.0 - z * z)
            out += [complex(-z * w, d), complex(-z * w, -d)]
        return np.array(out)

    def zeros(self) -> np.ndarray:
        """``w_z (zeta_z +- j sqrt(1 - zeta_z^2))``: the non-minimum-phase pair, rad/s."""
        d = self.w_z * math.sqrt(1.0 - self.zeta_z**2)
        return np.array([complex(self.zeta_z * self.w_z, d), complex(self.zeta_z * self.w_z, -d)])

    def linear(self):
        """The linear part ``G`` of eq. 1 as a continuous ``control.StateSpace`` (the hysteresis is not linear and
        is left out): input ``u_c`` (V), output the displacement ``y`` (um).

        Needs python-control (ImportError naming the extra ``flexctl[control]`` otherwise).
        """
        return state_space(self._a, self._b, self._c, states=["xi_1", "eta_1", "xi_2", "eta_2"], inputs=["u_c"],
                           outputs=["y"], what="PZT.linear()")

    def discretize(self, dt: float = DT) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH ``(Ad, Bd)`` of the linear part (ValueError naming ``dt`` when they are not finite)."""
        return zoh(self._a, self._b, dt)

    def output(self, states) -> np.ndarray:
        """Displacement (um) for states of shape (..., 4)."""
        x = np.asarray(states, dtype=np.float64)
        return x @ self._c[0]

    # -- the whole actuator -------------------------------------------------------------------------------
    def simulate(self, u, dt: float = DT, reset: bool = True):
        """Drive voltages ``u`` (held over each step) through the hysteresis and the linear part.

        Returns ``(u_c, y)``: the hysteresis outputs (n,) and the displacements (n + 1,) at ``t_0 .. t_n``
        from rest (``x = 0``). With ``reset`` the hysteresis starts in negative saturation, as a new model does.
        """
        uu = v.real_array(u, "u")
        if uu.ndim != 1:
            raise ValueError(f"u: expected a 1-D array, got shape {uu.shape}")
        if reset:
            self.hysteresis.reset()
        uc = np.asarray(self.hysteresis.run(uu), dtype=np.float64)
        states = sim.run_linear(self, uc, dt)
        return uc, self.output(states)

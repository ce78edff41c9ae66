r"""Reference mirror-descent (average subgradient) integral sliding mode controller, plain Python/numpy.

Written from Nazin, Alazki & Poznyak (2023), "Robust Tracking as Constrained Optimization by Uncertain Dynamic
Plant: Mirror Descent Method and ASG-Version of Integral Sliding Mode Control", Mathematics 11(19), 4112,
sec. 3-4 (eq. 9-24), independently of the C++ core: agreement between the two is the test that matters.

Plant and aim (Nazin et al. 2023, eq. 3-8)
------------------------------------------
``x1' = x2``, ``x2' = f(t, x1, x2) + u`` with ``f`` unknown but ``||f|| <= c0 + c1 ||x1|| + c2 ||x2||`` (eq. 4).
Tracking errors ``d1 = x1 - x1_ref``, ``d2 = x2 - x2_ref`` (eq. 5). The control minimises a convex loss
``F(d1)`` (eq. 8: ``sum |d1_i|`` or the eps-insensitive ``sum (|d1_i| - eps)_+``) over the admissible ball
``D = {||d1|| <= r}`` (Example 1), using only a subgradient ``a(d1)`` of ``F``.

Mirror map of the ball (eq. 9, 10, 20, 23)
-------------------------------------------
With ``U(z) = ||z||^2 / 2`` restricted to ``D``, the Legendre-Fenchel conjugate ``U*(w) = max_{z in D} (w.z - U(z))``
has the gradient ``grad U*(w) = P(w)``, the projection of ``w`` onto the ball (eq. 20), and the Hessian (eq. 23)::

    P(w)      = w                          if ||w|| <= r,   (r / ||w||) w                          otherwise
    H(w) a    = a                          if ||w|| <= r,   (r / ||w||) (a - w (w.a) / ||w||^2)     otherwise

Signs
-----
The minus signs of eq. 11, 14 and 17 are not legible in the paper. The consistent reading, used here, is
``zeta' = a(d1)``, ``zeta(0) = 0``, ``w = eta - zeta`` and the desired regime ``(t + theta) d1' + d1 = P(eta - zeta)``:
mirror *descent* (``w`` moves against the subgradient) and, by Remark 1, ``d1`` a convex combination of points of
``D``. Taking ``P(zeta - eta)`` literally gives ``s(0) = 2 eta`` and ascends the loss.

Sliding variable and control (eq. 14, 17, 18)
---------------------------------------------
::

    s   = (t + theta) d2 + d1 - P(w)
    k_t = c0 + c1 ||x1|| + c2 ||x2|| + rho                                                  (eq. 16)
    u   = -2 d2 / (t + theta) + x2_ref' - H(w) a(d1) / (t + theta) - k_t Sign(s)            (eq. 17)

Why ``s = 0`` is invariant (the derivation of eq. 15). With ``d1' = d2``, ``d2' = f + u - x2_ref'`` and
``d/dt P(w) = H(w) w' = -H(w) a`` (chain rule, ``w' = -zeta' = -a``)::

    s' = d2 + d2 + (t + theta) d2' + H(w) a
       = 2 d2 + (t + theta) (f + u - x2_ref') + H(w) a
       = 2 d2 + (t + theta) f - 2 d2 - H(w) a - (t + theta) k_t Sign(s) + H(w) a          (u substituted)
       = (t + theta) (f - k_t Sign(s)).

Hence ``s . s' = (t + theta) (s . f - k_t ||s||_1) <= (t + theta) ||s|| (||f|| - k_t) <= -(t + theta) rho ||s||``
(``||s||_1 >= ||s||``): ``s`` stays at 0 once there, and (Remark 2) it *starts* there when the free parameter is
``eta = theta d2(0) + d1(0)`` with ``||eta|| <= r`` (eq. 19), since then ``s(0) = eta - P(eta) = 0``. On ``s = 0``
Theorem 2 (eq. 24) gives ``F(d1(t)) <= F(P(eta)) + theta / (t + theta) (F(d1(0)) - F(P(eta)))``, and ``d1`` never
leaves ``D``. (Per component, the exact Sign only needs ``k_t > max_i |f_i|``.) In discrete time (sample and hold at
``dt``) ``s`` chatters in a band of width about ``(t + theta) (k_t + |f|) dt`` per component instead of being 0.

Discrete step (the order the compiled core follows too)
-------------------------------------------------------
Per step ``k = 0, 1, ...`` with ``t = k dt`` from the integer counter: ``d1``, ``d2``; on the first step
``eta = theta d2 + d1`` and the check ``||eta|| <= r`` (else :attr:`initial_status` is ``"OutOfRange"`` for the
field ``radius``; the controller still runs); ``a``; ``w = eta - zeta``; ``P(w)``, ``H(w) a``; ``s``; ``Sign(s)``;
``k_t``; ``u``, clamped to ``[u_min, u_max]``; then ``zeta += dt a`` (explicit Euler of ``zeta' = a``). Norms are
``sqrt`` of the sum of squares taken in index order.

Faults: a step whose inputs are not all finite, or exceed :attr:`input_bound` in magnitude (or, with extreme
configurations only, whose ``s`` or unclamped ``u`` is not finite), holds the last output
(``clamp(0, u_min, u_max)`` before the first good step), sets :attr:`fault` and increments :attr:`fault_count`
(saturating at 2^32 - 1); ``k``, ``zeta``, ``eta`` and ``s`` do not change. The next good input resumes.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as v
from .._contract import COUNT_MAX, Faults, largest_power_of_two_at_most, reject

_DBL_MAX = float(np.finfo(np.float64).max)

#: Config field names, in the order the checks are made (the first failure is reported; a non-finite limit is
#: NotFinite naming it, then ``u_min < u_max`` is one check, NotOrdered reported for ``u_min``).
FIELDS = ("dt", "radius", "theta", "c0", "c1", "c2", "rho", "loss", "eps", "boundary", "u_min", "u_max")

#: The losses of Nazin et al. (2023), eq. 8.
LOSSES = ("l1", "eps")

_RULES = {
    "dt": "finite, > 0, and 1/dt finite",
    "radius": "finite, > 0",
    "theta": "finite, > 0",
    "c0": "finite, >= 0",
    "c1": "finite, >= 0",
    "c2": "finite, >= 0",
    "rho": "finite, >= 0",
    "loss": "one of " + ", ".join(repr(x) for x in LOSSES),
    "eps": "finite, >= 0",
    "boundary": "finite, >= 0",
    "u_min": "finite, u_min < u_max",
    "u_max": "finite",
}

#: Statuses of :attr:`MirrorDescentIsm.initial_status` (names of the core's ``Status``).
OK, OUT_OF_RANGE = "Ok", "OutOfRange"


_scalar = v.scalar


def _norm(z) -> float:
    """Euclidean norm as ``sqrt`` of the sum of squares in index order (the core's order)."""
    acc = 0.0
    for zi in z:
        acc += zi * zi
    return math.sqrt(acc)


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def project(w, radius: float) -> np.ndarray:
    """``grad U*(w) = P(w)``: the projection of ``w`` onto the ball ``||z|| <= radius`` (Nazin et al. 2023, eq. 20)."""
    w = [float(x) for x in w]
    nw = _norm(w)
    if nw <= radius:
        return np.array(w)
    q = radius / nw
    return np.array([q * wi for wi in w])


def hessian_times(w, a, radius: float) -> np.ndarray:
    """``H(w) a`` with ``H = Hess U*`` (Nazin et al. 2023, eq. 23): ``a`` inside the ball, else
    ``(r / ||w||) (a - w (w.a) / ||w||^2)``, the tangential part of ``a`` scaled by ``r / ||w||``."""
    w = [float(x) for x in w]
    a = [float(x) for x in a]
    nw = _norm(w)
    if nw <= radius:
        return np.array(a)
    scale = radius / nw
    wa = 0.0
    nw2 = 0.0
    for wi, ai in zip(w, a):
        wa += wi * ai
        nw2 += wi * wi
    q = wa / nw2  # (w.a) / ||w||^2, the squared norm as the sum of squares
    return np.array([scale * (ai - wi * q) for wi, ai in zip(w, a)])


class MirrorDescentIsm(Faults):
    r"""Mirror-descent / average-subgradient integral sliding mode control (Nazin, Alazki & Poznyak 2023, eq. 17).

    See the module docstring for the law, the signs chosen where the paper's are not legible and the derivation that
    ``s = 0`` is invariant.

    Parameters
    ----------
    dt : float
        Sample period, s; finite, > 0, ``1/dt`` finite.
    radius : float
        ``r``, radius of the admissible ball ``D`` of the tracking error ``d1`` (Example 1); finite, > 0.
    theta : float
        Regularising parameter ``theta`` of eq. 11/14; finite, > 0. Small theta tightens Theorem 2's bound but makes
        the first control samples large (``|u| ~ 1/theta``).
    c0, c1, c2 : float
        Growth bound of the unknown ``f`` (eq. 4); finite, >= 0.
    rho : float
        Margin of the gain ``k_t = c0 + c1 ||x1|| + c2 ||x2|| + rho`` (eq. 16; the paper asks rho > 0); finite, >= 0.
    loss : {"l1", "eps"}
        ``F = sum |d1_i|`` (subgradient ``sign(d1_i)``, ``sign(0) = 0``) or the eps-insensitive
        ``sum max(|d1_i| - eps, 0)`` (subgradient ``sign(d1_i)`` where ``|d1_i| > eps``, else 0), eq. 8.
    eps : float
        Width of the insensitive zone (used by ``loss="eps"``); finite, >= 0.
    boundary : float
        0 (default): the exact ``Sign(s)`` of eq. 15; > 0: the boundary layer ``clamp(s_i / boundary, -1, 1)``.
        Finite, >= 0.
    u_min, u_max : float
        Scalar limits applied to every component of ``u``; both finite (a NaN or an infinity is ``NotFinite``
        naming its side) and ``u_min < u_max`` (else ``NotOrdered``, reported for ``u_min``). Default
        ``-sys.float_info.max``, ``sys.float_info.max``: no limit.
    n : int
        Dimension ``N`` of ``x1`` (1..3, as the compiled core's size dispatch).

    The values are checked in the order dt, radius, theta, c0, c1, c2, rho, loss, eps, boundary, u_min, u_max,
    then ``u_min < u_max``; the first failure is reported.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name and ``':'`` (a
        :class:`flexctl._contract.ConfigError` with ``.field`` and ``.status``).
    TypeError
        A parameter of the wrong type.
    """

    def __init__(self, dt, radius, theta, c0, c1, c2, rho, loss="l1", eps=0.0, boundary=0.0,
                 u_min=-np.finfo(float).max, u_max=np.finfo(float).max, n=3):
        n = v.integer(n, "n", 1)
        if n > 3:
            raise ValueError(f"n: expected 1, 2 or 3, got {n}")
        vals = {name: _scalar(val, name) for name, val in (
            ("dt", dt), ("radius", radius), ("theta", theta), ("c0", c0), ("c1", c1), ("c2", c2), ("rho", rho))}
        if not isinstance(loss, str):
            raise TypeError(f"loss: expected a string, got {type(loss).__name__}")
        loss = str.__str__(loss)  # the string's own value: a subclass's __str__ or __eq__ decides nothing
        eps = _scalar(eps, "eps")
        boundary = _scalar(boundary, "boundary")
        u_min = _scalar(u_min, "u_min")
        u_max = _scalar(u_max, "u_max")

        dt = vals["dt"]
        if not math.isfinite(dt):
            raise reject("dt", "NotFinite", _RULES["dt"])
        if not dt > 0.0:
            raise reject("dt", "OutOfRange", _RULES["dt"], f"got {dt!r}")
        if not math.isfinite(1.0 / dt):
            raise reject("dt", "NotFinite", _RULES["dt"], f"1/dt overflows for dt = {dt!r}")
        for name in ("radius", "theta"):
            x = vals[name]
            if not math.isfinite(x):
                raise reject(name, "NotFinite", _RULES[name])
            if not x > 0.0:
                raise reject(name, "OutOfRange", _RULES[name], f"got {x!r}")
        for name in ("c0", "c1", "c2", "rho"):
            x = vals[name]
            if not math.isfinite(x):
                raise reject(name, "NotFinite", _RULES[name])
            if not x >= 0.0:
                raise reject(name, "OutOfRange", _RULES[name], f"got {x!r}")
        if loss not in LOSSES:
            raise reject("loss", "OutOfRange", _RULES["loss"], f"got {loss!r}")
        for name, x in (("eps", eps), ("boundary", boundary)):
            if not math.isfinite(x):
                raise reject(name, "NotFinite", _RULES[name])
            if not x >= 0.0:
                raise reject(name, "OutOfRange", _RULES[name], f"got {x!r}")
        for name, x in (("u_min", u_min), ("u_max", u_max)):
            if not math.isfinite(x):
                raise reject(name, "NotFinite", _RULES[name])
        if not u_min < u_max:
            raise reject("u_min", "NotOrdered", _RULES["u_min"], f"u_min = {u_min!r}, u_max = {u_max!r}")

        self.dt = dt
        self._n = n
        self._radius, self._theta = vals["radius"], vals["theta"]
        self._c0, self._c1, self._c2, self._rho = vals["c0"], vals["c1"], vals["c2"], vals["rho"]
        self._loss, self._eps, self._boundary = loss, eps, boundary
        self._u_min, self._u_max = u_min, u_max
        self._bound = self._input_bound()
        self.reset()

    # -- the storable-input bound ---------------------------------------------------------------------------
    def _input_bound(self) -> float:
        """``input_bound = min(A, B)``, both powers of two (the compiled core's definition)::

            A = P2( sqrt(DBL_MAX) / ((4 N) (1 + theta)) )             squares in the norms of x1, x2, eta, w stay finite
            B = P2( DBL_MAX / (2 ((4 / theta + 1) + N (c1 + c2))) )     the terms of u linear in the inputs stay finite

        ``P2(q)`` is the largest power of two ``<= q`` (0 for ``q <= 0``).
        """
        n = float(self._n)
        theta = self._theta
        a = largest_power_of_two_at_most(math.sqrt(_DBL_MAX) / ((4.0 * n) * (1.0 + theta)))
        b = largest_power_of_two_at_most(_DBL_MAX / (2.0 * ((4.0 / theta + 1.0) + n * (self._c1 + self._c2))))
        return min(a, b)

    # -- state ---------------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the state before the first step: ``k = 0``, ``zeta = 0``, ``eta`` unset (0),
        ``s = 0``, output ``clamp(0, u_min, u_max)``, :attr:`initial_status` ``"Ok"``, no fault, count 0."""
        n = self._n
        self._k = 0
        self._zeta = [0.0] * n
        self._eta = [0.0] * n
        self._s = [0.0] * n
        self._u = [min(max(0.0, self._u_min), self._u_max)] * n
        self._initial = OK
        self._fault = False
        self._fault_count = 0

    def _vector(self, value, name: str) -> list:
        a = v.real_array(value, name)
        n = self._n
        if a.ndim == 0 and n == 1:
            a = a.reshape(1)
        if a.shape != (n,):
            raise ValueError(f"{name}: expected shape ({n},), got shape {a.shape}")
        return [float(x) for x in a]

    def _hold(self) -> np.ndarray:
        self._fault = True
        self._fault_count = min(self._fault_count + 1, COUNT_MAX)
        return np.array(self._u)

    def _subgradient(self, d1: list) -> list:
        """``a(d1)`` of the loss (Nazin et al. 2023, eq. 8 and 34), componentwise."""
        if self._loss == "l1":
            return [_sign(x) for x in d1]
        e = self._eps
        return [_sign(x) if abs(x) > e else 0.0 for x in d1]

    def step(self, x1, x2, x1_ref, x2_ref, x2_ref_dot) -> np.ndarray:
        """One sample of eq. 17 (see the module docstring for the order of operations).

        Parameters
        ----------
        x1, x2 : array_like, shape (N,)
            Measured position and velocity.
        x1_ref, x2_ref, x2_ref_dot : array_like, shape (N,)
            Reference position, velocity and acceleration.

        Returns
        -------
        ndarray, shape (N,)
            The clamped control ``u`` (the held previous one on a fault).
        """
        args = [self._vector(a, name) for a, name in ((x1, "x1"), (x2, "x2"), (x1_ref, "x1_ref"),
                                                      (x2_ref, "x2_ref"), (x2_ref_dot, "x2_ref_dot"))]
        bound = self._bound
        for arr in args:
            for xi in arr:
                if not abs(xi) <= bound:  # also false for NaN
                    return self._hold()
        x1, x2, r1, r2, r2d = args
        n, theta, r = self._n, self._theta, self._radius
        t = self._k * self.dt
        d1 = [x1[i] - r1[i] for i in range(n)]
        d2 = [x2[i] - r2[i] for i in range(n)]
        eta = self._eta
        if self._k == 0:
            eta = [theta * d2[i] + d1[i] for i in range(n)]  # eq. 19
        a = self._subgradient(d1)
        w = [eta[i] - self._zeta[i] for i in range(n)]
        pw = project(w, r)
        ha = hessian_times(w, a, r)
        tt = t + theta
        s = [tt * d2[i] + d1[i] - pw[i] for i in range(n)]  # eq. 14
        if self._boundary > 0.0:
            b = self._boundary
            sg = [min(max(si / b, -1.0), 1.0) for si in s]
        else:
            sg = [_sign(si) for si in s]
        kt = self._c0 + self._c1 * _norm(x1) + self._c2 * _norm(x2) + self._rho  # eq. 16
        u = [-2.0 * d2[i] / tt + r2d[i] - ha[i] / tt - kt * sg[i] for i in range(n)]  # eq. 17
        if not all(math.isfinite(z) for z in s + u):  # only reachable with extreme configurations
            return self._hold()
        u = [min(max(ui, self._u_min), self._u_max) for ui in u]
        # commit
        if self._k == 0:
            self._eta = eta
            self._initial = OK if _norm(eta) <= r else OUT_OF_RANGE
        dt = self.dt
        self._zeta = [self._zeta[i] + dt * a[i] for i in range(n)]
        self._s = s
        self._u = u
        self._k += 1
        self._fault = False
        return np.array(u)

    def run(self, X1, X2, X1R, X2R, X2RD) -> np.ndarray:
        """Repeated :meth:`step` over records of shape (T, N) each; returns (T, N). The state carries over."""
        names = ("X1", "X2", "X1R", "X2R", "X2RD")
        arrs = [v.real_array(a, nm) for a, nm in zip((X1, X2, X1R, X2R, X2RD), names)]
        n = self._n
        for a, nm in zip(arrs, names):
            if a.ndim != 2 or a.shape[1] != n:
                raise ValueError(f"{nm}: expected shape (T, {n}), got shape {a.shape}")
            if a.shape[0] != arrs[0].shape[0]:
                raise ValueError(f"{nm}: expected {arrs[0].shape[0]} samples like X1, got {a.shape[0]}")
        out = np.empty((arrs[0].shape[0], n))
        for i in range(out.shape[0]):
            out[i] = self.step(*(a[i] for a in arrs))
        return out

    # -- read-only views ---------------------------------------------------------------------------------
    @property
    def config(self) -> dict:
        """The configuration in force, keyed by the Config field names."""
        return {"dt": self.dt, "radius": self._radius, "theta": self._theta, "c0": self._c0, "c1": self._c1,
                "c2": self._c2, "rho": self._rho, "loss": self._loss, "eps": self._eps, "boundary": self._boundary,
                "u_min": self._u_min, "u_max": self._u_max}

    @property
    def N(self) -> int:
        """Dimension of ``x1`` (and of ``u``)."""
        return self._n

    @property
    def input_bound(self) -> float:
        """Largest input magnitude accepted (a larger or non-finite input component is a fault)."""
        return self._bound

    @property
    def s(self) -> np.ndarray:
        """Sliding variable of the last committed step (0 after reset)."""
        return np.array(self._s)

    @property
    def zeta(self) -> np.ndarray:
        """``zeta``, the integral of the subgradient, after the last committed step (0 after reset)."""
        return np.array(self._zeta)

    @property
    def eta(self) -> np.ndarray:
        """``eta = theta d2(0) + d1(0)``, fixed by the first good step (0 before it)."""
        return np.array(self._eta)

    @property
    def initial_status(self) -> str:
        """``"Ok"``, or ``"OutOfRange"`` (field ``radius``) when the first step's ``||eta|| > r`` violates eq. 19."""
        return self._initial

    @property
    def loss(self) -> str:
        return self._loss

    @property
    def k(self) -> int:
        """Committed steps since the last reset()."""
        return self._k

    @property
    def t(self) -> float:
        """``k dt``: the time of the next step."""
        return self._k * self.dt

    @property
    def u(self) -> np.ndarray:
        """Last output (held through faults; ``clamp(0, u_min, u_max)`` after reset)."""
        return np.array(self._u)


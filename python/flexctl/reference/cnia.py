"""Reference continuous numerical inversion (CNIA) of a Preisach model, plain numpy.

Written from Xu & Meckl, the STM piezo-scanner paper (the CNIA is from the same authors' earlier paper, their
ref. [15]): find ``u`` with ``|Gamma[u, xi] - f_d| < eps`` (their **eq. 2**) by a search on the monotone branch
of the model :class:`flexctl.reference.Preisach`. Written independently of the C++ core (``flexctl._core.Cnia``);
agreement between the two is the test that matters.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as v
from .._contract import COUNT_MAX, Faults, reject

#: Config field names of the CNIA, in the order the checks are made.
FIELDS = ("eps", "rel_eps", "max_iterations")

_RULES = {
    "eps": "finite, >= 0; eps > 0 or rel_eps > 0",
    "rel_eps": "finite, >= 0",
    "max_iterations": "1 <= max_iterations <= 200",
}


class Cnia(Faults):
    """Continuous numerical inversion (CNIA) of a Preisach model: the input that gives a desired output.

    Xu & Meckl (the STM scanner paper, **eq. 2**, after their ref. [15]): find ``u in [u_min, u_max]`` with
    ``|Gamma[u, xi] - f_d| <= eps`` for the model's current history ``xi``. Each reversal branch is monotone
    (non-decreasing while ascending, non-increasing while descending) and, with the model's interpolation,
    continuous, so a bracketing search converges. This one is the Illinois variant of regula falsi (a secant
    step inside the bracket, halving the stale end's residual when the same end is kept twice, bisection when
    the secant point leaves the open bracket), cut at ``max_iterations`` trial evaluations.

    One step (``f_d``; ``y0``, ``u0`` the model's output and input; ``tol`` = :attr:`tolerance`):

    * ``f_d`` not finite: a fault, nothing committed, ``u0`` returned, 0 iterations (:attr:`saturated` and
      :attr:`converged` keep the values of the last good step).
    * ``|y0 - f_d| <= tol``: ``u = u0``, 0 iterations.
    * ``f_d > y0``: bracket ``[u0, u_max]``, one trial at ``u_max``; if ``trial(u_max) - f_d <= tol`` the target
      is at or beyond the top: ``u = u_max``, :attr:`saturated` when it is short by more than ``tol``.
      ``f_d < y0``: the mirror image with ``[u_min, u0]``.
    * Otherwise Illinois iterations until ``|trial(c) - f_d| <= tol`` or the cap; ``u`` is the last trial
      point (with ``max_iterations = 1`` that is the end point tried). :attr:`converged` tells which.

    * A reversal with a full memory (``model.would_merge(end)``): every ``v`` past ``u0`` sees the merged memory,
      ``u0`` the old one, so the branch jumps at ``u0``. After the end's trial the branch is probed at ``u1``,
      the double adjacent to ``u0`` towards the end (``math.nextafter``, an exact value): ``|f(u1)| <= tol``
      gives ``u = u1``; ``f(u1)`` past ``f_d`` by more than ``tol`` means no input reaches ``f_d`` (the jump
      passes over it): ``u = u1`` if ``|f(u1)| < |y0 - f_d|`` else ``u0`` (the nearer output; ``u0`` on a tie),
      ``converged = saturated = False``; otherwise Illinois runs on ``[u1, end]``, where the branch is
      continuous and monotone. The probe counts as an iteration (there is none with ``max_iterations = 1``).

    ``u`` is then committed with ``model.apply(u)``; the returned ``u`` gives ``model.output`` =
    ``Gamma(Gamma^-1(f_d))``.

    Why the probe: a search bracketed by ``[u0, end]`` across the jump is drawn to it, and whether its last point
    is ``u0`` or the next double (rounding noise) decides a third of the span. With the merge decided exactly
    first, no decision of the search is attracted to a discontinuity: each compares a residual with a threshold
    it differs from by a finite amount, except on ties within rounding. The arithmetic is the core's
    (``flexctl._core.Cnia``) in the same order, so with bit-equal models the two commit the same ``u``.

    Parameters
    ----------
    model : Preisach
        The model inverted and committed into (kept by reference; it must provide ``trial``).
    eps : float, optional
        Absolute tolerance, in output units (> 0).
    rel_eps : float, optional
        Tolerance as a fraction of the output span ``2 E_T`` (> 0); the default when neither is given is
        0.002 (the paper's 0.2 %). Give one of ``eps`` and ``rel_eps``, not both.
    max_iterations : int
        Cap on the trial evaluations per step, ``1 .. 200`` (default 60).
    """

    def __init__(self, model, eps=None, rel_eps=None, max_iterations=60):
        if eps is not None and rel_eps is not None:
            raise ValueError("eps: give eps or rel_eps, not both")
        for name in ("output", "input", "trial", "would_merge", "apply", "span", "u_min", "u_max"):
            if not hasattr(model, name):
                raise TypeError(f"model: expected a Preisach model (with .{name}), got {type(model).__name__}")
        if eps is None and rel_eps is None:
            rel_eps = 0.002
        e = 0.0 if eps is None else v.real_number(eps, "eps")
        r = 0.0 if rel_eps is None else v.real_number(rel_eps, "rel_eps")
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)):
            raise TypeError(f"max_iterations: expected an integer, got {type(max_iterations).__name__}")
        it = int(max_iterations)
        if not math.isfinite(e):
            raise reject("eps", "NotFinite", _RULES["eps"])
        if not e >= 0.0:
            raise reject("eps", "OutOfRange", _RULES["eps"], f"got {e!r}")
        if not math.isfinite(r):
            raise reject("rel_eps", "NotFinite", _RULES["rel_eps"])
        if not r >= 0.0:
            raise reject("rel_eps", "OutOfRange", _RULES["rel_eps"], f"got {r!r}")
        if e == 0.0 and r == 0.0:
            raise reject("eps", "OutOfRange", _RULES["eps"], "eps and rel_eps are both 0")
        if not 1 <= it <= 200:
            raise reject("max_iterations", "OutOfRange", _RULES["max_iterations"], f"got {it}")
        self.model = model
        self.eps, self.rel_eps, self.max_iterations = e, r, it
        self._iterations = 0
        self._saturated = False
        self._converged = True
        self._fault = False
        self._fault_count = 0

    @property
    def tolerance(self) -> float:
        """``eps`` if ``eps > 0``, else ``rel_eps * 2 * E_T`` (output units)."""
        return self.eps if self.eps > 0.0 else self.rel_eps * 2.0 * float(self.model.span)

    def _search(self, f_d: float) -> tuple[float, int, bool, bool]:
        """(u, iterations, saturated, converged) for the target ``f_d`` (finite), nothing committed."""
        m = self.model
        tol = self.tolerance
        y0, u0 = float(m.output), float(m.input)
        if abs(y0 - f_d) <= tol:
            return u0, 0, False, True
        if f_d > y0:
            a, fa = u0, y0 - f_d
            b = float(m.u_max)
            fb = m.trial(b) - f_d
            if fb <= tol:
                return b, 1, fb < -tol, abs(fb) <= tol
            c, fc = b, fb
            iterations = 1
            if m.would_merge(b) and iterations < self.max_iterations:  # the merged branch, next to u0
                u1 = math.nextafter(u0, math.inf)
                f1 = m.trial(u1) - f_d
                iterations += 1
                c, fc = u1, f1
                if f1 >= -tol:  # the jump reaches the target, or passes it
                    if f1 <= tol:
                        return u1, iterations, False, True
                    return (u1 if f1 < -(y0 - f_d) else u0), iterations, False, False
                a, fa = u1, f1
        else:
            a = float(m.u_min)
            fa = m.trial(a) - f_d
            b, fb = u0, y0 - f_d
            if fa >= -tol:
                return a, 1, fa > tol, abs(fa) <= tol
            c, fc = a, fa
            iterations = 1
            if m.would_merge(a) and iterations < self.max_iterations:  # the mirror image
                u1 = math.nextafter(u0, -math.inf)
                f1 = m.trial(u1) - f_d
                iterations += 1
                c, fc = u1, f1
                if f1 <= tol:
                    if f1 >= -tol:
                        return u1, iterations, False, True
                    return (u1 if -f1 < y0 - f_d else u0), iterations, False, False
                b, fb = u1, f1
        side = 0
        while iterations < self.max_iterations:
            den = fb - fa
            c = (a * fb - b * fa) / den if den != 0.0 else math.nan
            if not a < c < b:
                c = a + (b - a) / 2.0
            fc = m.trial(c) - f_d
            iterations += 1
            if abs(fc) <= tol:
                break
            if fc < 0.0:
                a, fa = c, fc
                if side == -1:
                    fb = fb / 2.0
                side = -1
            else:
                b, fb = c, fc
                if side == 1:
                    fa = fa / 2.0
                side = 1
        return c, iterations, False, abs(fc) <= tol

    def step(self, f_d) -> float:
        """The input for the desired output ``f_d``, committed to the model; returns it."""
        f = v.real_number(f_d, "f_d")
        if not math.isfinite(f):
            self._fault = True
            self._fault_count = min(self._fault_count + 1, COUNT_MAX)
            self._iterations = 0  # saturated and converged keep the last good step's values
            return float(self.model.input)
        self._fault = False
        u, self._iterations, self._saturated, self._converged = self._search(f)
        self.model.apply(u)
        return u

    def run(self, f_d) -> np.ndarray:
        """Repeated :meth:`step` over a 1-D record of desired outputs; returns the inputs."""
        fs = v.real_array(f_d, "f_d")
        if fs.ndim != 1:
            raise ValueError(f"f_d: expected a 1-D array, got shape {fs.shape}")
        return np.array([self.step(float(x)) for x in fs])

    def reset(self) -> None:
        """Clear the flags and counters (the model's state is the model's)."""
        self._iterations = 0
        self._saturated = False
        self._converged = True
        self._fault = False
        self._fault_count = 0

    @property
    def iterations(self) -> int:
        """Trial evaluations of the last step (0 when the current input already met the target)."""
        return self._iterations

    @property
    def saturated(self) -> bool:
        """The last target lay beyond the model's range by more than the tolerance (``u`` at a limit)."""
        return self._saturated

    @property
    def converged(self) -> bool:
        """The last step met the tolerance."""
        return self._converged

"""Parameter sweeps of the reproduction demos: the two-mass plant's stable stiffness range.

Seed 000 (sec. 4.2.4, Fig. 9) compares SMCPE with Wie & Liu's H-infinity design, which is stable only for
0.44 < k < 3.27 with the nominal k = 1. :func:`stiffness_sweep` measures the corresponding range for the
two SMCPE schemes of :mod:`flexctl.demos.two_mass` (same plant, controller, gains and 40 s horizon).

What "stable" means here
------------------------
A run with true stiffness ``k`` is *stable* when, over the whole run (40 s at 1 ms by default),

1. the controller never faulted and every plant state stayed finite with ``|x1|, |x2| <= BOUND`` (10 m,
   ten times the commanded move): the response is bounded; and
2. ``max |x2 - 1| <= TOLERANCE`` (1e-2) over the last ``TAIL`` seconds (2 s) of the run: the output has
   converged to the target and stays there. Testing a final window rather than the last sample keeps a
   sustained oscillation that happens to pass through 1 at t = 40 s from counting as converged.

This is a practical, finite-horizon test: a run that is asymptotically stable but too slow to settle
within 40 s counts as not stable (it is what limits the range at low k, see the two-mass demo), and so does
a bounded limit cycle at the actuator limits (what limits it at high k).

The *stable range* is the largest interval of consecutive stable grid points that contains the nominal
k = 1. Each of its ends is refined by bisection in log k between the last stable and the first unstable
grid point, to a relative width ``rtol``; this assumes one transition inside that grid cell, and the
reported end is the stable side of the final bracket (a value verified stable). An end that reaches the
grid's edge is reported as that edge with ``open_low``/``open_high`` set: the range extends at least that far.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from . import _validate as v

__all__ = ["BOUND", "TAIL", "TOLERANCE", "is_stable", "tail_error", "stiffness_sweep", "K_GRID"]

#: Largest |x1|, |x2| (m) a stable run may reach.
BOUND = 10.0
#: Length of the final window (s) that must lie within TOLERANCE of the target.
TAIL = 2.0
#: Allowed |x2 - 1| over the final window.
TOLERANCE = 1e-2
#: Default grid: 21 points, geometric over [0.1, 10] (ratio 10^0.1 ~ 1.26; contains 0.1, 1 and 10).
K_GRID = tuple(float(k) for k in np.geomspace(0.1, 10.0, 21))


def tail_error(x2, dt: float, target: float = 1.0, tail: float = TAIL) -> float:
    """``max |x2 - target|`` over the last ``tail`` seconds of the samples ``x2`` (inf if not finite)."""
    y = np.asarray(x2, dtype=np.float64)
    m = max(1, int(round(v.positive(tail, "tail") / v.positive(dt, "dt"))))
    w = y[-m:]
    return float(np.max(np.abs(w - target))) if np.all(np.isfinite(w)) else math.inf


def is_stable(states, dt: float, faulted: bool = False, target: float = 1.0) -> bool:
    """The module's stability test for a two-mass run: bounded (1.) and converged over the tail (2.).

    Parameters
    ----------
    states : array_like, shape (n + 1, 4)
        ``[x1, x2, v1, v2]`` at every sample.
    dt : float
        Sample period, s.
    faulted : bool
        Whether the controller reported a fault during the run.
    target : float
        The commanded final position of x2.
    """
    x = np.asarray(states, dtype=np.float64)
    if faulted or not np.all(np.isfinite(x)):
        return False
    if np.max(np.abs(x[:, :2])) > BOUND:
        return False
    return tail_error(x[:, 1], dt, target) <= TOLERANCE


class _Progress:
    """A one-line progress bar on stderr (never stdout: ``--json`` output must stay one JSON object)."""

    def __init__(self, total: int, label: str, enabled: bool):
        self.total, self.label, self.enabled, self.done = max(total, 1), label, enabled, 0

    def update(self, note: str = "") -> None:
        self.done += 1
        if not self.enabled:
            return
        width = 30
        fill = min(width, int(width * self.done / self.total))
        sys.stderr.write(f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} {note:<12s}")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            # The bisection count was an estimate (an open end needs none): finish the bar at 100 %.
            self.total, self.done = max(self.done, 1), self.done - 1
            self.update("done")
            sys.stderr.write("\n")
            sys.stderr.flush()


def stiffness_sweep(method: str, k_values=None, *, profile: str | None = None, refine: bool = True,
                    rtol: float = 0.01, progress: bool | None = None, **simulate_kwargs) -> dict:
    """Stable stiffness range of one two-mass SMCPE scheme (see the module docstring for the definitions).

    Parameters
    ----------
    method : {"TO-SMCPE", "SI-SMCPE"}
        The scheme of :mod:`flexctl.demos.two_mass`.
    k_values : array_like, optional
        Ascending true stiffnesses to try, N/m (> 0); must bracket the nominal 1. Default :data:`K_GRID`.
    profile : str, optional
        The scheme's reference profile (``"jerk-limited"`` or ``"bang-bang"`` for TO-SMCPE, ``"zv^4"`` for
        SI-SMCPE); default the demo's.
    refine : bool
        Bisect each end of the stable range (in log k) to relative width ``rtol``.
    rtol : float
        Relative precision of the refined ends (> 0).
    progress : bool, optional
        Progress bar on stderr. Default: only when the sweep is long (10 runs or more, i.e. more than
        about a second) and stderr is a terminal.
    **simulate_kwargs
        Passed to :func:`flexctl.demos.two_mass.simulate` (``t_end``, ``dt``).

    Returns
    -------
    dict
        ``method``, ``profile``, ``k`` (the grid), ``stable`` (per grid point), ``tail_error`` (per grid
        point, m; ``None`` where not finite), ``stable_range`` ``[low, high]``, ``open_low``/``open_high``
        (the range reaches the grid's edge), ``brackets`` (``{"low": [unstable, stable], "high": [stable,
        unstable]}``, or ``None`` for an open end), ``runs`` (simulations made) and ``definition`` (text).

    Raises
    ------
    ValueError
        Unknown method/profile, a non-positive or unsorted ``k_values``, or no stable grid point around
        the nominal stiffness.
    """
    from .demos import two_mass as tm  # the demo imports this module: import it lazily

    ks = np.asarray(K_GRID if k_values is None else k_values, dtype=np.float64)
    if ks.ndim != 1 or ks.size < 2 or not np.all(np.isfinite(ks)) or np.any(ks <= 0) or np.any(np.diff(ks) <= 0):
        raise ValueError("k_values: expected at least two ascending positive stiffnesses")
    rtol = v.positive(rtol, "rtol")
    profile = tm.default_profile(method) if profile is None else profile
    tm.reference(method, profile, 1)  # validates method/profile before any long run

    dt = simulate_kwargs.get("dt", tm.DT)

    def stable_at(k: float) -> tuple[bool, float]:
        _, states, _, faulted = tm.simulate(method, float(k), profile=profile, **simulate_kwargs)
        return is_stable(states, dt, faulted), tail_error(states[:, 1], dt)

    # Expected bisection steps per end: log2(cell ratio / (1 + rtol)) + 1.
    cell = float(np.max(np.diff(np.log(ks))))
    n_bisect = (2 * max(1, math.ceil(math.log2(max(cell / math.log1p(rtol), 1.0))))) if refine else 0
    total = ks.size + n_bisect
    bar = _Progress(total, f"stiffness sweep {method}", (total >= 10 and sys.stderr.isatty()) if progress is None
                    else bool(progress))
    stable, errors = [], []
    try:
        for k in ks:
            ok, err = stable_at(k)
            stable.append(ok)
            errors.append(err)
            bar.update(f"k={k:.3g}")

        i_nom = int(np.argmin(np.abs(np.log(ks / tm.K_NOMINAL))))
        if not stable[i_nom]:
            raise ValueError(f"k_values: the grid point nearest the nominal stiffness ({ks[i_nom]:.3g}) is not stable")
        lo = i_nom
        while lo > 0 and stable[lo - 1]:
            lo -= 1
        hi = i_nom
        while hi < ks.size - 1 and stable[hi + 1]:
            hi += 1

        def bisect(good: float, bad: float) -> tuple[float, float]:
            # Geometric bisection: the edge's position matters in ratio, not in N/m.
            while abs(math.log(bad / good)) > math.log1p(rtol):
                mid = math.sqrt(good * bad)
                ok, _ = stable_at(mid)
                bar.update(f"k={mid:.3g}")
                good, bad = (mid, bad) if ok else (good, mid)
            return good, bad

        brackets = {"low": None, "high": None}
        low, high = float(ks[lo]), float(ks[hi])
        runs = ks.size
        if lo > 0:
            if refine:
                before = bar.done
                low, bad = bisect(low, float(ks[lo - 1]))
                runs += bar.done - before
            else:
                bad = float(ks[lo - 1])
            brackets["low"] = [bad, low]
        if hi < ks.size - 1:
            if refine:
                before = bar.done
                high, bad = bisect(high, float(ks[hi + 1]))
                runs += bar.done - before
            else:
                bad = float(ks[hi + 1])
            brackets["high"] = [high, bad]
    finally:
        bar.close()

    return {
        "method": method,
        "profile": profile,
        "k": [float(k) for k in ks],
        "stable": stable,
        "tail_error": [e if math.isfinite(e) else None for e in errors],
        "stable_range": [low, high],
        "open_low": lo == 0,
        "open_high": hi == ks.size - 1,
        "brackets": brackets,
        "runs": runs,
        "definition": (f"bounded (no fault, finite, |x1|,|x2| <= {BOUND:g} m) and max|x2 - 1| <= {TOLERANCE:g} "
                       f"over the last {TAIL:g} s of the run; range = consecutive stable grid points around k = "
                       f"{tm.K_NOMINAL:g}, ends bisected in log k to {rtol:g}"),
    }

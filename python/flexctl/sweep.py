"""Generic parameter sweeps: a simulate callable over a parameter grid, and the search for a stable range.

Nothing here knows about a particular plant or controller (the two-mass demo's stiffness sweep,
:func:`flexctl.demos.two_mass.stiffness_sweep`, is built on :func:`stable_range`).

* :func:`grid` runs ``simulate(**point)`` at every point of the Cartesian product of a parameter grid and
  returns the results table: one row (a dict) per point, holding the point's parameters and the result.
* :func:`stable_range` finds the largest interval of consecutive stable grid values around a nominal value,
  for a user-supplied stability test, and refines each end by bisection (in log scale for positive values,
  linearly otherwise) between the last stable and the first unstable value, to a relative width ``rtol``.
  This assumes one transition inside that grid cell; the reported end is the stable side of the final
  bracket (a value verified stable). An end that reaches the grid's edge is reported as that edge with
  ``open_low``/``open_high`` set: the range extends at least that far.

Progress bars go to stderr only (never stdout: a ``--json`` output must stay one JSON object).
"""

from __future__ import annotations

import itertools
import math
import sys
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import _validate as v

__all__ = ["grid", "stable_range", "Progress"]


class Progress:
    """A one-line progress bar on stderr.

    ``enabled=None`` shows it only when the job is long (``total >= 10``) and stderr is a terminal.
    """

    def __init__(self, total: int, label: str, enabled: bool | None = None):
        self.total, self.label, self.done = max(int(total), 1), label, 0
        self.enabled = (self.total >= 10 and sys.stderr.isatty()) if enabled is None else bool(enabled)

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
            # The total may have been an estimate (bisection): finish the bar at 100 %.
            self.total, self.done = max(self.done, 1), self.done - 1
            self.update("done")
            sys.stderr.write("\n")
            sys.stderr.flush()


def grid(simulate: Callable[..., Any], parameters: Mapping[str, Sequence], *, progress: bool | None = None,
         label: str = "sweep") -> list[dict]:
    """Run ``simulate(**point)`` at every point of the grid; return the results table.

    Parameters
    ----------
    simulate : callable
        Called with one keyword argument per grid parameter. If it returns a mapping, its items become
        columns of the row; otherwise the value is stored under ``"result"``.
    parameters : mapping of name -> sequence
        The values of each parameter; the grid is their Cartesian product, in the mapping's order (the last
        parameter varies fastest).
    progress : bool, optional
        Progress bar on stderr (default: only for 10 points or more on a terminal).
    label : str
        The progress bar's label.

    Returns
    -------
    list of dict
        One row per grid point: the parameters, then the result's columns.
    """
    if not callable(simulate):
        raise TypeError(f"simulate: expected a callable, got {type(simulate).__name__}")
    if not isinstance(parameters, Mapping) or not parameters:
        raise ValueError("parameters: expected a non-empty mapping of name -> values")
    names = list(parameters)
    values = []
    for name in names:
        vals = list(parameters[name])
        if not vals:
            raise ValueError(f"parameters: {name!r} has no values")
        values.append(vals)
    total = math.prod(len(vals) for vals in values)
    bar = Progress(total, label, progress)
    rows = []
    try:
        for combo in itertools.product(*values):
            point = dict(zip(names, combo))
            result = simulate(**point)
            row = dict(point)
            if isinstance(result, Mapping):
                row.update(result)
            else:
                row["result"] = result
            rows.append(row)
            bar.update(", ".join(f"{k}={_short(x)}" for k, x in point.items()))
    finally:
        bar.close()
    return rows


def _short(x) -> str:
    return f"{x:.3g}" if isinstance(x, (float, np.floating)) else str(x)


def _check(stable: Callable, x: float) -> tuple[bool, Any]:
    out = stable(x)
    if isinstance(out, tuple):
        return bool(out[0]), (out[1] if len(out) > 1 else None)
    return bool(out), None


def stable_range(stable: Callable[[float], Any], values, nominal: float, *, refine: bool = True,
                 rtol: float = 0.01, progress: bool | None = None, label: str = "stability sweep",
                 name: str = "values") -> dict:
    """Largest interval of consecutive stable grid values around ``nominal``, ends refined by bisection.

    Parameters
    ----------
    stable : callable
        ``stable(x) -> bool`` or ``-> (bool, extra)``; ``extra`` (any JSON-ready value, e.g. an error measure)
        is recorded per grid point.
    values : array_like
        At least two ascending finite values; must bracket ``nominal`` (the grid value nearest it must be
        stable).
    nominal : float
        The value the range is centred on.
    refine : bool
        Bisect each end of the range to relative width ``rtol`` (geometric bisection when the bracket is
        positive, arithmetic otherwise).
    rtol : float
        Relative precision of the refined ends (> 0).
    progress : bool, optional
        Progress bar on stderr (default: only for 10 runs or more on a terminal).
    label : str
        The progress bar's label.
    name : str
        The parameter name used in error messages.

    Returns
    -------
    dict
        ``values`` (the grid), ``stable`` and ``extra`` (per grid point), ``stable_range`` ``[low, high]``,
        ``open_low``/``open_high`` (the range reaches the grid's edge), ``brackets`` (``{"low": [unstable,
        stable], "high": [stable, unstable]}``, ``None`` for an open end) and ``runs`` (calls of ``stable``).

    Raises
    ------
    ValueError
        ``values`` not ascending/finite (naming ``name``), or the grid value nearest ``nominal`` not stable.
    """
    if not callable(stable):
        raise TypeError(f"stable: expected a callable, got {type(stable).__name__}")
    xs = v.real_array(values, name)
    if xs.ndim != 1 or xs.size < 2 or not np.all(np.isfinite(xs)) or np.any(np.diff(xs) <= 0):
        raise ValueError(f"{name}: expected at least two ascending finite values")
    nominal = v.real(nominal, "nominal")
    rtol = v.positive(rtol, "rtol")
    geometric = bool(xs[0] > 0.0)

    def width(a: float, b: float) -> float:
        return abs(math.log(b / a)) if geometric else abs(b - a) / max(abs(a), abs(b))

    def middle(a: float, b: float) -> float:
        return math.sqrt(a * b) if geometric else 0.5 * (a + b)

    cells = [width(float(a), float(b)) for a, b in zip(xs[:-1], xs[1:])]
    tol = math.log1p(rtol) if geometric else rtol
    n_bisect = (2 * max(1, math.ceil(math.log2(max(max(cells) / tol, 1.0))))) if refine else 0
    bar = Progress(xs.size + n_bisect, label, progress)
    flags, extras = [], []
    runs = 0
    try:
        for x in xs:
            ok, extra = _check(stable, float(x))
            runs += 1
            flags.append(ok)
            extras.append(extra)
            bar.update(f"{name}={x:.3g}")
        i_nom = int(np.argmin(np.abs(np.log(xs / nominal)))) if geometric and nominal > 0 else \
            int(np.argmin(np.abs(xs - nominal)))
        if not flags[i_nom]:
            raise ValueError(f"{name}: the grid value nearest the nominal {nominal:.3g} ({xs[i_nom]:.3g}) "
                             "is not stable")
        lo = i_nom
        while lo > 0 and flags[lo - 1]:
            lo -= 1
        hi = i_nom
        while hi < xs.size - 1 and flags[hi + 1]:
            hi += 1

        def bisect(good: float, bad: float) -> tuple[float, float]:
            nonlocal runs
            while width(good, bad) > tol:
                mid = middle(good, bad)
                ok, _ = _check(stable, mid)
                runs += 1
                bar.update(f"{name}={mid:.3g}")
                good, bad = (mid, bad) if ok else (good, mid)
            return good, bad

        brackets: dict = {"low": None, "high": None}
        low, high = float(xs[lo]), float(xs[hi])
        if lo > 0:
            low, bad = bisect(low, float(xs[lo - 1])) if refine else (low, float(xs[lo - 1]))
            brackets["low"] = [bad, low]
        if hi < xs.size - 1:
            high, bad = bisect(high, float(xs[hi + 1])) if refine else (high, float(xs[hi + 1]))
            brackets["high"] = [high, bad]
    finally:
        bar.close()
    return {
        "values": [float(x) for x in xs],
        "stable": flags,
        "extra": extras,
        "stable_range": [low, high],
        "open_low": lo == 0,
        "open_high": hi == xs.size - 1,
        "brackets": brackets,
        "runs": runs,
    }

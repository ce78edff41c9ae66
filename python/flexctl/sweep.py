"""Generic parameter sweeps: a simulate callable over a parameter grid, and the search for a stable range.

Nothing here knows about a particular plant or controller (the two-mass demo's stiffness sweep,
:func:`flexctl.papers.demos.two_mass.stiffness_sweep`, is built on :func:`stable_range`).

* :func:`grid` runs ``simulate(**point)`` at every point of the Cartesian product of a parameter grid and
  returns the results table: one row (a dict) per point, holding the point's parameters and the result.
* :func:`stable_range` finds the largest interval of consecutive stable grid values around a nominal value,
  for a user-supplied stability test, and refines each end by bisection (in log scale for positive values,
  linearly otherwise) between the last stable and the first unstable value, to a relative width ``rtol``.
  This assumes one transition inside that grid cell; the reported end is the stable side of the final
  bracket (a value verified stable). An end that reaches the grid's edge is reported as that edge with
  ``open_low``/``open_high`` set: the range extends at least that far.

* :func:`evaluate` maps a function over a list of points and :func:`monte_carlo` over points drawn from
  parameter distributions (robustness over parameter spreads), with the same options.

Every sweep takes ``n_jobs`` (that many threads: ``_core``'s batch runs release the GIL) or ``executor``: any
:class:`concurrent.futures.Executor` (a ``ProcessPoolExecutor`` for pure-Python work, or dask.distributed's
``Client.get_executor()``, extra ``flexctl[distributed]``, to run the same call on a cluster), or the strings
``"threads"``/``"processes"`` with ``n_jobs`` workers. The results are the serial run's, in the serial order:
points are generated (and random ones drawn) in the caller, only the evaluations are distributed.

Progress bars go to stderr only (never stdout: a ``--json`` output must stay one JSON object); tqdm draws them
when it is installed, :class:`Progress` otherwise.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import math
import os
import sys
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import _testing
from . import _validate as v

__all__ = ["grid", "evaluate", "monte_carlo", "stable_range", "Progress", "progress_bar"]


class Progress:
    """A one-line progress bar on stderr.

    ``enabled=None`` shows it only when the job is long (``total >= 10``) and stderr is a terminal.
    """

    def __init__(self, total: int, label: str, enabled: bool | None = None):
        self.total, self.label, self.done = max(int(total), 1), label, 0
        self.enabled = (self.total >= 10 and sys.stderr.isatty()) if enabled is None else bool(enabled)

    def update(self, note: str = "", n: int = 1) -> None:
        self.done += n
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


class _Tqdm:
    """:class:`Progress`'s interface on a tqdm bar."""

    def __init__(self, tqdm, total: int, label: str, enabled: bool):
        self._bar = tqdm(total=max(int(total), 1), desc=label, file=sys.stderr, disable=not enabled, leave=True)

    def update(self, note: str = "", n: int = 1) -> None:
        if note:
            self._bar.set_postfix_str(note, refresh=False)
        self._bar.update(n)

    def close(self) -> None:
        bar = self._bar
        if not bar.disable and bar.n != bar.total:  # the total was an estimate (bisection)
            bar.total = max(bar.n, 1)
            bar.refresh()
        bar.close()


def progress_bar(total: int, label: str, enabled: bool | None = None):
    """A progress bar on stderr with ``update(note="", n=1)`` and ``close()``: tqdm's when tqdm is installed,
    :class:`Progress` otherwise. ``enabled=None``: only for 10 steps or more with stderr a terminal.

    Parameters
    ----------
    total : int
        Number of steps expected.
    label : str
        Text shown before the bar.
    enabled : bool, optional
        Whether to draw the bar; None decides as above. A disabled bar still accepts ``update`` and ``close``.

    Returns
    -------
    Progress or tqdm wrapper
        An object with ``update(note="", n=1)`` and ``close()``.
    """
    on = (int(total) >= 10 and sys.stderr.isatty()) if enabled is None else bool(enabled)
    try:
        from tqdm import tqdm
    except ImportError:
        return Progress(total, label, on)
    return _Tqdm(tqdm, total, label, on)


# -- the evaluation engine: serial, threads, processes, any Executor -------------------------------------------------

def _call_chunk(func: Callable, items: list, as_kwargs: bool) -> list:
    """Evaluate a chunk of points (module level, so that process pools and dask can pickle it)."""
    return [func(**item) if as_kwargs else func(item) for item in items]


def _pool(n_jobs, executor):
    """``(executor or None, owned)`` from the sweep options."""
    if n_jobs is not None:
        if isinstance(n_jobs, (bool, np.bool_)) or not isinstance(n_jobs, (int, np.integer)):
            raise TypeError(f"n_jobs: expected an integer (-1: one per CPU), got {type(n_jobs).__name__}")
        n_jobs = int(n_jobs)
        if n_jobs == -1:
            n_jobs = os.cpu_count() or 1
        if n_jobs < 1:
            raise ValueError(f"n_jobs: expected >= 1 or -1 (one per CPU), got {n_jobs}")
    if executor is None or isinstance(executor, str):
        kind = executor or "threads"
        if kind not in ("threads", "processes"):
            raise ValueError(f"executor: expected 'threads', 'processes' or a concurrent.futures.Executor, "
                             f"got {kind!r}")
        if n_jobs is None or (n_jobs == 1 and executor is None):
            return None, False
        cls = cf.ThreadPoolExecutor if kind == "threads" else cf.ProcessPoolExecutor
        return cls(max_workers=n_jobs), True
    if n_jobs is not None:
        raise ValueError("n_jobs: give n_jobs or an executor object, not both (the executor has its own workers)")
    if not callable(getattr(executor, "submit", None)):
        raise TypeError(f"executor: expected a concurrent.futures.Executor (with submit()), "
                        f"got {type(executor).__name__}")
    return executor, False


def _run(func: Callable, items: list, as_kwargs: bool, bar, note: Callable[[Any], str], n_jobs, executor,
         chunksize) -> list:
    """``[func(item) for item in items]`` (or ``func(**item)``), in order, serially or on the pool; the first error
    (in completion order) cancels what has not started and is raised."""
    chunksize = v.integer(chunksize, "chunksize", 1)
    pool, owned = _pool(n_jobs, executor)
    if pool is None:
        out = []
        for item in items:
            out.append(func(**item) if as_kwargs else func(item))
            bar.update(note(item))
        return out
    chunks = [items[i : i + chunksize] for i in range(0, len(items), chunksize)]
    futures: list = []
    try:
        futures = [pool.submit(_call_chunk, func, chunk, as_kwargs) for chunk in chunks]
        where = {f: i for i, f in enumerate(futures)}
        for fut in cf.as_completed(futures):
            fut.result()  # raises the point's error
            chunk = chunks[where[fut]]
            bar.update(note(chunk[-1]), len(chunk))
        return [r for fut in futures for r in fut.result()]
    finally:
        for fut in futures:
            fut.cancel()
        if owned:
            pool.shutdown(wait=True)


def _row(point: Mapping, result) -> dict:
    row = dict(point)
    if isinstance(result, Mapping):
        row.update(result)
    else:
        row["result"] = result
    return row


def _point_note(point: Mapping) -> str:
    return ", ".join(f"{k}={_short(x)}" for k, x in point.items())


def evaluate(func: Callable[[Any], Any], points: Sequence, *, n_jobs: int | None = None, executor=None,
             chunksize: int = 1, progress: bool | None = None, label: str = "sweep") -> list:
    """``[func(p) for p in points]``, serially or in parallel, with a progress bar.

    Parameters
    ----------
    func : callable
        Called with one point; with processes or dask it (and the points) must pickle, e.g. a module-level
        function or a :func:`functools.partial` of one.
    points : sequence
        The points, in the order of the results.
    n_jobs : int, optional
        Workers: ``None`` or 1 runs serially here; ``k`` runs on ``k`` threads (``executor="processes"``: ``k``
        processes); -1 one per CPU.
    executor : concurrent.futures.Executor or "threads" or "processes", optional
        Run on this executor (not shut down here), e.g. ``ProcessPoolExecutor()`` or dask.distributed's
        ``Client.get_executor()``.
    chunksize : int
        Points per submitted task (more amortise a cluster's per-task cost).
    progress : bool, optional
        Progress bar on stderr (default: only for 10 points or more on a terminal).
    label : str
        The progress bar's label.

    Returns
    -------
    list
        The results in the order of ``points``: the same as the serial run's.
    """
    if not callable(func):
        raise TypeError(f"func: expected a callable, got {type(func).__name__}")
    items = list(points)
    bar = progress_bar(len(items), label, progress)
    try:
        return _run(func, items, False, bar, lambda p: _short(p)[:24], n_jobs, executor, chunksize)
    finally:
        bar.close()


def monte_carlo(simulate: Callable[..., Any], distributions: Mapping[str, Any], n: int, *, seed: int = _testing.SEED,
                n_jobs: int | None = None, executor=None, chunksize: int = 1, progress: bool | None = None,
                label: str = "monte carlo") -> list[dict]:
    """``simulate(**point)`` at ``n`` points drawn from parameter distributions; the results table.

    Parameters
    ----------
    simulate : callable
        As for :func:`grid`.
    distributions : mapping of name -> distribution
        A frozen ``scipy.stats`` distribution (anything with ``rvs(size=, random_state=)``), a callable
        ``f(generator, n) -> n values``, or a constant.
    n : int
        Number of points (>= 1).
    seed : int
        Seed of the numpy Generator (:func:`flexctl._testing.rng`). The points are drawn here, parameter by
        parameter in the mapping's order, before any run: the table does not depend on ``n_jobs``/``executor``.
    n_jobs, executor, chunksize, progress, label
        As for :func:`evaluate`.

    Returns
    -------
    list of dict
        One row per sample: ``"sample"`` (its index), the parameters (Python floats), then the result's columns.
    """
    if not callable(simulate):
        raise TypeError(f"simulate: expected a callable, got {type(simulate).__name__}")
    if not isinstance(distributions, Mapping) or not distributions:
        raise ValueError("distributions: expected a non-empty mapping of name -> distribution")
    n = v.integer(n, "n", 1)
    gen = _testing.rng(seed)
    columns = {}
    for name, dist in distributions.items():
        if hasattr(dist, "rvs"):
            vals = dist.rvs(size=n, random_state=gen)
        elif callable(dist):
            vals = dist(gen, n)
        else:
            vals = np.full(n, v.real(dist, name))
        vals = np.asarray(vals)
        if vals.shape != (n,):
            raise ValueError(f"distributions: {name!r} gave shape {vals.shape}, expected ({n},)")
        columns[name] = vals.tolist()
    points = [{k: col[i] for k, col in columns.items()} for i in range(n)]
    bar = progress_bar(n, label, progress)
    try:
        results = _run(simulate, points, True, bar, _point_note, n_jobs, executor, chunksize)
    finally:
        bar.close()
    return [_row({"sample": i, **p}, r) for i, (p, r) in enumerate(zip(points, results))]


def grid(simulate: Callable[..., Any], parameters: Mapping[str, Sequence], *, progress: bool | None = None,
         label: str = "sweep", n_jobs: int | None = None, executor=None, chunksize: int = 1) -> list[dict]:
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
    n_jobs, executor, chunksize
        Parallel evaluation, as for :func:`evaluate` (the table is the serial one).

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
    points = [dict(zip(names, combo)) for combo in itertools.product(*values)]
    bar = progress_bar(len(points), label, progress)
    try:
        results = _run(simulate, points, True, bar, _point_note, n_jobs, executor, chunksize)
    finally:
        bar.close()
    return [_row(p, r) for p, r in zip(points, results)]


def _short(x) -> str:
    return f"{x:.3g}" if isinstance(x, (float, np.floating)) else str(x)


def _verdict(out) -> tuple[bool, Any]:
    if isinstance(out, tuple):
        return bool(out[0]), (out[1] if len(out) > 1 else None)
    return bool(out), None


def _check(stable: Callable, x: float) -> tuple[bool, Any]:
    return _verdict(stable(x))


def stable_range(stable: Callable[[float], Any], values, nominal: float, *, refine: bool = True,
                 rtol: float = 0.01, progress: bool | None = None, label: str = "stability sweep",
                 name: str = "values", n_jobs: int | None = None, executor=None) -> dict:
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
    n_jobs, executor
        Evaluate the grid in parallel, as for :func:`evaluate` (the bisection that follows is sequential); the
        result is the serial one.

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
    bar = progress_bar(xs.size + n_bisect, label, progress)
    try:
        verdicts = _run(stable, [float(x) for x in xs], False, bar, lambda x: f"{name}={x:.3g}", n_jobs, executor, 1)
        flags = [_verdict(out)[0] for out in verdicts]
        extras = [_verdict(out)[1] for out in verdicts]
        runs = len(verdicts)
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

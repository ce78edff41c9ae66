"""Plots a control engineer would rather look at than read: time responses, residual vibration of shapers with
their insensitivity band, hysteresis (Preisach) loops and learning error per period (extra ``flexctl[plot]``).

Each domain function draws into ``ax`` (a matplotlib ``Axes``) when given, else into a new figure, saves the
figure to ``path`` (str or os.PathLike) when given, draws a legend of the labelled artists unless
``legend=False``, and returns the ``Axes``, so panels compose::

    fig, (a, b) = flexctl.plot.figure(2, 1)
    flexctl.plot.responses(t, {"x2": x2}, ax=a, target=1.0)
    flexctl.plot.residual_vibration({"zv": zv, "zvd": zvd}, wn, ax=b)
    flexctl.plot.save(fig, "out.png")

matplotlib is imported on first use, through its object-oriented API on the Agg canvas (no pyplot, no global
backend switch, no figure left open). Bad arguments raise ValueError/TypeError whose message starts with the
argument's name.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from . import _validate as v
from . import _shapers

__all__ = [
    "INSTALL_HINT",
    "matplotlib",
    "figure",
    "style",
    "save",
    "responses",
    "residual_vibration",
    "hysteresis_loop",
    "learning_error",
    "spectrum",
    "mode_list",
    "shade_modes",
]

#: How to get matplotlib, as the command line says it.
INSTALL_HINT = "pip install 'flexctl[plot]'"

#: Shading of bands (limits, insensitivity): light enough to read the curves through.
_BAND_ALPHA = 0.12


def matplotlib():
    """The ``matplotlib`` module, imported on first use.

    Raises
    ------
    ImportError
        matplotlib is not installed; the message says ``pip install 'flexctl[plot]'``.
    """
    try:
        import matplotlib as mpl
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401  (the canvas save() uses)
        from matplotlib.figure import Figure  # noqa: F401
    except ImportError:
        raise ImportError(f"flexctl.plot needs matplotlib: {INSTALL_HINT}") from None
    return mpl


def figure(rows: int = 1, cols: int = 1, *, size=None, sharex: bool = False, title: str | None = None):
    """A new figure with a ``rows`` x ``cols`` grid of axes.

    Parameters
    ----------
    rows, cols : int, optional
        Grid shape, >= 1.
    size : (float, float), optional
        Width and height in inches; default 5.5 per column by 3.5 per row.
    sharex : bool, optional
        Share the x axis within each column.
    title : str, optional
        The figure's title (``suptitle``).

    Returns
    -------
    (matplotlib.figure.Figure, Axes or numpy.ndarray of Axes)
        The axes squeezed as ``pyplot.subplots`` does: one ``Axes`` for 1 x 1, a 1-D array for one row or
        column, else a 2-D array.
    """
    rows = v.integer(rows, "rows", 1)
    cols = v.integer(cols, "cols", 1)
    if size is None:
        size = (5.5 * cols, 3.5 * rows)
    size = v.vector(size, "size", 2)
    if np.any(size <= 0.0):
        raise ValueError("size: width and height must be > 0")
    matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=tuple(size))
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=True)
    if title is not None:
        fig.suptitle(_text(title, "title"))
    return fig, axes


def style(axes, *, legend: bool = True, fontsize: float = 8, which: str = "major", **labels):
    """Grid, legend (of the labelled artists only) and ``Axes.set(**labels)`` on one ``Axes`` or many.

    Parameters
    ----------
    axes : Axes or iterable of Axes
    legend : bool, optional
        Draw a legend where some artist carries a label.
    fontsize : float, optional
        Legend font size.
    which : {"major", "minor", "both"}, optional
        Grid lines (``"both"`` for log axes).
    **labels
        Passed to ``Axes.set`` (``xlabel``, ``ylabel``, ``title``, ``ylim``, ...).
    """
    if which not in ("major", "minor", "both"):
        raise ValueError(f"which: expected 'major', 'minor' or 'both', got {which!r}")
    for ax in _axes_list(axes):
        if which != "minor":
            ax.grid(True, which="major")
        if which != "major":
            ax.grid(True, which="minor", lw=0.4, alpha=0.5)
        if labels:
            ax.set(**labels)
        if legend and any(not h.startswith("_") for h in ax.get_legend_handles_labels()[1]):
            ax.legend(fontsize=fontsize)


def save(fig, path, *, dpi: float = 100) -> Path:
    """Lay ``fig`` out tightly and write it to ``path`` (format from the extension; matplotlib's default,
    ``.png``, when there is none). Returns the path given.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to write.
    path : str or os.PathLike
        File name, not empty.
    dpi : float, optional
        Resolution, dots per inch, > 0.

    Returns
    -------
    pathlib.Path
        ``path`` as a Path.

    Raises
    ------
    TypeError
        ``fig`` is not a matplotlib Figure, or ``path`` not a str / os.PathLike.
    ValueError
        ``path`` is empty or ``dpi`` not > 0.
    """
    mpl = matplotlib()
    if not isinstance(fig, mpl.figure.Figure):
        raise TypeError(f"fig: expected a matplotlib Figure, got {type(fig).__name__}")
    target = _path(path)
    dpi = v.positive(dpi, "dpi")
    fig.tight_layout()
    fig.savefig(target, dpi=dpi)
    return target


def responses(t, traces, *, labels=None, styles=None, limits=None, target=None, step: bool = False,
              logy: bool = False, xlabel: str | None = "t [s]", ylabel: str | None = None,
              title: str | None = None, legend: bool = True, lw: float = 1.0, ax=None, path=None):
    """Time responses: several traces over time, optionally with a limits band and a target line.

    Parameters
    ----------
    t : array_like or None
        Sample times (1-D, finite) shared by the traces; ``None`` when every trace carries its own.
    traces : array_like, sequence or mapping
        A 1-D array (one trace), a 2-D array (one trace per column), a sequence of traces or a mapping
        ``label -> trace``. A trace is a 1-D array over ``t`` (an input of one sample fewer, held over each
        step, is drawn over ``t[:-1]``) or a pair ``(t_i, y_i)`` with its own times.
    labels : sequence of str, optional
        Legend labels when ``traces`` is not a mapping.
    styles : mapping, optional
        ``label -> dict`` of matplotlib line keywords for that trace (``color``, ``ls``, ``lw``, ...).
    limits : (float, float), optional
        ``(low, high)``: the admissible band, shaded and edged by dashed lines (actuator or position limits).
    target : float, optional
        A dotted horizontal line (the set point).
    step : bool, optional
        Draw zero-order-hold staircases (inputs) instead of lines.
    logy : bool, optional
        Logarithmic y axis.
    xlabel, ylabel, title : str, optional
    lw : float, optional
        Default line width.
    legend, ax, path : optional
        As in the module docstring.

    Returns
    -------
    matplotlib.axes.Axes
        The axes, one line per trace.
    """
    shared = None if t is None else v.vector(t, "t")
    drawn = _traces(traces, labels, "traces")
    styles = _styles(styles)
    lw = v.positive(lw, "lw")
    band = None if limits is None else _interval(limits, "limits")
    level = None if target is None else v.real(target, "target")
    fig, ax = _axes(ax)
    for label, trace in drawn:
        if isinstance(trace, tuple):
            ti, y = trace
        elif shared is None:
            raise ValueError(f"t: required when trace {label!r} has no times of its own")
        else:
            y = trace
            if y.size == shared.size - 1:
                ti = shared[:-1]
            elif y.size == shared.size:
                ti = shared
            else:
                raise ValueError(f"traces: {label!r} has {y.size} samples, t has {shared.size}")
        kw = {"lw": lw, **styles.get(label, {})}
        if label is not None:
            kw.setdefault("label", label)
        if step:
            ax.step(ti, y, where="post", **kw)
        else:
            ax.plot(ti, y, **kw)
    if band is not None:
        ax.axhspan(*band, color="0.5", alpha=_BAND_ALPHA, lw=0, label=f"limits [{band[0]:g}, {band[1]:g}]")
        for edge in band:
            ax.axhline(edge, color="0.4", ls="--", lw=0.7)
    if level is not None:
        ax.axhline(level, color="k", ls=":", lw=0.7)
    if logy:
        ax.set_yscale("log")
    _finish(ax, legend, "both" if logy else "major", xlabel=xlabel, ylabel=ylabel, title=title)
    return _done(fig, ax, path)


def residual_vibration(shapers, wn, zeta: float = 0.0, *, level: float = 0.05, span=(0.5, 1.5),
                       points: int = 501, band: bool = True, title: str | None = None, legend: bool = True,
                       ax=None, path=None):
    """Residual vibration of shapers against the frequency ratio ``w / wn``, each shaper's insensitivity band
    shaded.

    The curves are :func:`flexctl.shaping.residual_vibration` on ``r * wn``; the band of each shaper is
    :func:`flexctl.shaping.insensitivity` at ``level`` (the contiguous ratios around 1 where the vibration stays
    ``<= level``; Singhose, Seering & Singer 1994), drawn in the shaper's colour between its edges (clipped to
    ``span`` for drawing), its width in the legend. A dotted line marks ``level``.

    Parameters
    ----------
    shapers : Shaper, sequence of Shaper or mapping
        The shapers; a mapping ``label -> Shaper`` names them, else their ``.name`` does.
    wn : float
        The design (nominal) frequency, rad/s, > 0.
    zeta : float, optional
        Damping ratio of the mode, 0 <= zeta < 1.
    level : float, optional
        Tolerated residual vibration defining the band, in (0, 1).
    span : (float, float), optional
        The ratios ``w / wn`` drawn, 0 < low < high.
    points : int, optional
        Samples of each curve, >= 2.
    band : bool, optional
        Shade the insensitivity bands.
    title : str, optional
    legend, ax, path : optional
        As in the module docstring.

    Returns
    -------
    matplotlib.axes.Axes
        The band of the shaper labelled ``L`` is the patch with ``gid == "insensitivity:L"``.
    """
    named = _named_shapers(shapers, _shapers.Shaper)
    wn = v.positive(wn, "wn")
    zeta = v.damping(zeta)
    level = v.open_unit(level, "level")
    low, high = _interval(span, "span")
    if low <= 0.0:
        raise ValueError(f"span: must be > 0, got {low}")
    points = v.integer(points, "points", 2)
    r = np.linspace(low, high, points)
    fig, ax = _axes(ax)
    for label, s in named:
        line, = ax.plot(r, _shapers.residual_vibration(s, r * wn, zeta), lw=1.2)
        lo, hi = _shapers.insensitivity(s, wn, zeta, level)
        if np.isfinite(lo):
            line.set_label(f"{label} (I{100 * level:g}% = {hi - lo:.3g})")
            if band:
                ax.axvspan(max(lo, low), min(hi, high), color=line.get_color(), alpha=_BAND_ALPHA, lw=0,
                           gid=f"insensitivity:{label}")
        else:
            line.set_label(f"{label} (> {100 * level:g}% at wn)")
    ax.axhline(level, color="k", ls=":", lw=0.7)
    ax.axvline(1.0, color="k", lw=0.5)
    ax.set_xlim(low, high)
    ax.set_ylim(0.0, 1.05)
    _finish(ax, legend, "major", xlabel="w / wn", ylabel="residual vibration", title=title)
    return _done(fig, ax, path)


def hysteresis_loop(u, outputs, *, labels=None, xlabel: str | None = "input u",
                    ylabel: str | None = "output y", title: str | None = None, diagonal: bool = False,
                    legend: bool = True, lw: float = 0.8, ax=None, path=None):
    """Input-output loops of a hysteresis (a Preisach model, a compensated loop), output against input.

    Parameters
    ----------
    u : array_like
        The input sequence, 1-D, finite.
    outputs : array_like, sequence, mapping or model
        The outputs over ``u`` (same length), as for ``traces`` of :func:`responses`; or a model with
        ``run(u) -> y`` (``flexctl.Preisach``, the reference, :func:`flexctl.hysteresis.preisach_model`), which
        is reset (when it has ``reset()``) and run on ``u``, left in the state the run ends in.
    labels : sequence of str, optional
    xlabel, ylabel, title : str, optional
    diagonal : bool, optional
        Draw ``y = u``, the loop of a perfectly linearised actuator.
    lw : float, optional
    legend, ax, path : optional
        As in the module docstring.

    Returns
    -------
    matplotlib.axes.Axes
        The axes, one loop per output, its first sample dotted.
    """
    x = v.vector(u, "u")
    if hasattr(outputs, "run") and callable(outputs.run):
        if hasattr(outputs, "reset"):
            outputs.reset()
        outputs = np.asarray(outputs.run(x), dtype=np.float64)
    drawn = _traces(outputs, labels, "outputs")
    lw = v.positive(lw, "lw")
    fig, ax = _axes(ax)
    for label, y in drawn:
        if isinstance(y, tuple) or y.size != x.size:
            raise ValueError(f"outputs: {label!r} must have the {x.size} samples of u")
        line, = ax.plot(x, y, lw=lw, label=label)
        ax.plot(x[:1], y[:1], "o", ms=4, color=line.get_color())  # where the history starts
    if diagonal:
        ax.plot(x[[np.argmin(x), np.argmax(x)]], x[[np.argmin(x), np.argmax(x)]], color="k", ls=":", lw=0.7,
                label="y = u")
    _finish(ax, legend, "major", xlabel=xlabel, ylabel=ylabel, title=title)
    return _done(fig, ax, path)


def learning_error(errors, *, periods=None, labels=None, styles=None, kind: str = "line", reduce: str = "rms",
                   logy: bool = True, xlabel: str | None = "period", ylabel: str | None = "error",
                   title: str | None = None, legend: bool = True, ax=None, path=None):
    """Learning (repetitive/iterative) control: one error figure per period, as lines or grouped bars.

    Parameters
    ----------
    errors : array_like, sequence or mapping
        Per series (a mapping ``label -> series`` names them): a 1-D array, one value per period, or a 2-D
        array ``(periods, samples)`` of the error signal cut into periods, reduced per row by ``reduce``.
    periods : array_like, optional
        The period numbers (x axis); default 1, 2, ... All series have that many periods.
    labels : sequence of str, optional
    styles : mapping, optional
        ``label -> dict`` of matplotlib keywords (``fmt`` for lines, e.g. ``"o--"``; ``color``, ...).
    kind : {"line", "bar"}, optional
    reduce : {"rms", "max"}, optional
        How a period's samples become one number (``max`` of absolute values).
    logy : bool, optional
        Logarithmic y axis (errors that converge geometrically are straight lines).
    xlabel, ylabel, title : str, optional
    legend, ax, path : optional
        As in the module docstring.

    Returns
    -------
    matplotlib.axes.Axes
        The axes, one line (or group of bars) per series.
    """
    if kind not in ("line", "bar"):
        raise ValueError(f"kind: expected 'line' or 'bar', got {kind!r}")
    if reduce not in ("rms", "max"):
        raise ValueError(f"reduce: expected 'rms' or 'max', got {reduce!r}")
    series = []
    for label, e in _items(errors, labels, "errors"):
        a = v.real_array(e, "errors")
        if a.ndim == 2:
            a = np.sqrt(np.mean(a * a, axis=1)) if reduce == "rms" else np.max(np.abs(a), axis=1)
        a = v.vector(a, "errors")
        series.append((label, a))
    n = series[0][1].size
    if any(a.size != n for _, a in series):
        raise ValueError(f"errors: every series needs the same number of periods ({n})")
    k = np.arange(1.0, n + 1.0) if periods is None else v.vector(periods, "periods", n)
    styles = _styles(styles)
    fig, ax = _axes(ax)
    width = 0.8 / len(series)
    for i, (label, a) in enumerate(series):
        kw = dict(styles.get(label, {}))
        if label is not None:
            kw.setdefault("label", label)
        if kind == "bar":
            kw.pop("fmt", None)
            ax.bar(k + (i - (len(series) - 1) / 2) * width * _spacing(k), a, width * _spacing(k), **kw)
        else:
            ax.plot(k, a, kw.pop("fmt", "o-"), **kw)
    if logy:
        ax.set_yscale("log")
    _finish(ax, legend, "both" if logy else "major", xlabel=xlabel, ylabel=ylabel, title=title)
    return _done(fig, ax, path)


def spectrum(f_hz, psd, *, modes=None, band: float | None = None, label: str | None = "measured",
             xlabel: str | None = "f [Hz]", title: str | None = None, legend: bool = True, ax=None, path=None):
    """A measured spectrum (log scale) with lightly damped modes marked and, optionally, each mode's
    frequency-uncertainty band shaded.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz, 1-D, finite; the bin at 0 Hz is left out of the log plot.
    psd : array_like
        The spectrum at ``f_hz`` (same length), >= 0.
    modes : sequence, optional
        Modes to mark: objects with ``.wn`` and ``.zeta`` (:func:`flexctl.identify.modes`) or ``(wn, zeta)``
        pairs, wn in rad/s.
    band : float, optional
        Shade ``wn (1 -+ band)`` around each mode, 0 < band < 1 (the uncertainty a shaper must cover).
    label, xlabel, title : str, optional
    legend, ax, path : optional
        As in the module docstring.

    Returns
    -------
    matplotlib.axes.Axes
        The axes, each mode a dashed red line.
    """
    f = v.vector(f_hz, "f_hz")
    p = v.vector(psd, "psd", f.size)
    if np.any(p < 0.0):
        raise ValueError("psd: must be >= 0")
    found = mode_list(modes)
    band = None if band is None else v.open_unit(band, "band")
    fig, ax = _axes(ax)
    ax.semilogy(f[f > 0], p[f > 0], color="k", lw=1, label=label)
    shade_modes(ax, found, band, label=None)
    for i, (wn, zeta) in enumerate(found):
        ax.axvline(wn / (2 * np.pi), color="r", ls="--", lw=1,
                   label=f"mode {i + 1}: {wn / (2 * np.pi):.3g} Hz, zeta {zeta:.3g}")
    _finish(ax, legend, "major", xlabel=xlabel, ylabel="PSD", title=title)
    return _done(fig, ax, path)


def mode_list(modes) -> list[tuple[float, float]]:
    """``[(wn, zeta)]`` of objects with ``.wn``/``.zeta`` or of pairs (``None``: none).

    Parameters
    ----------
    modes : iterable or None
        Objects with ``.wn`` and ``.zeta`` (e.g. :class:`flexctl.identify.Modes` entries) or ``(wn, zeta)``
        pairs; None for no modes.

    Returns
    -------
    list of tuple of float
        ``(wn, zeta)`` per mode, wn in rad/s.

    Raises
    ------
    TypeError
        A value is not a real number; the message starts with ``modes``.
    ValueError
        A ``wn`` not > 0 or a ``zeta`` outside [0, 1); the message starts with ``modes``.
    """
    out = []
    for m in [] if modes is None else modes:
        wn, zeta = (m.wn, m.zeta) if hasattr(m, "wn") else m
        out.append((v.positive(wn, "modes"), v.damping(zeta, "modes")))
    return out


def shade_modes(ax, modes, band: float | None, label: str | None = None) -> None:
    """Shade ``wn (1 -+ band)`` (in Hz) around each ``(wn, zeta)`` of ``modes`` on ``ax``; ``label`` on the
    first band only.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes, frequency in Hz on x.
    modes : iterable of (float, float)
        ``(wn, zeta)`` pairs, wn in rad/s (e.g. from :func:`mode_list`).
    band : float or None
        Relative half-width of each band; None shades nothing.
    label : str, optional
        Legend label for the first band.

    Returns
    -------
    None
    """
    if band is None:
        return
    for i, (wn, _) in enumerate(modes):
        ax.axvspan(wn * (1 - band) / (2 * np.pi), wn * (1 + band) / (2 * np.pi), color="C0",
                   alpha=_BAND_ALPHA, lw=0, label=label if i == 0 else None)


# ---------------------------------------------------------------------------------------------------- helpers

def _path(path) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a file name (str or os.PathLike), got {type(path).__name__}")
    if not str(os.fspath(path)).strip():
        raise ValueError("path: expected a file name, got an empty string")
    return Path(path)


def _text(value, name: str) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name}: expected a str, got {type(value).__name__}")
    return value


def _axes(ax):
    """(figure to save, Axes): ``ax`` itself, or the single axes of a new figure."""
    mpl = matplotlib()
    if ax is None:
        return figure(1, 1, size=(8, 5))
    if not isinstance(ax, mpl.axes.Axes):
        raise TypeError(f"ax: expected a matplotlib Axes, got {type(ax).__name__}")
    return ax.figure, ax


def _done(fig, ax, path):
    if path is not None:
        save(fig, path)
    return ax


def _finish(ax, legend: bool, which: str, **labels) -> None:
    style(ax, legend=legend, which=which, **{k: _text(t, k) for k, t in labels.items() if t is not None})


def _axes_list(axes) -> list:
    mpl = matplotlib()
    if isinstance(axes, mpl.axes.Axes):
        return [axes]
    out = list(np.ravel(np.asarray(axes, dtype=object)))
    for ax in out:
        if not isinstance(ax, mpl.axes.Axes):
            raise TypeError(f"axes: expected matplotlib Axes, got {type(ax).__name__}")
    return out


def _items(values, labels, name: str) -> list:
    """``[(label or None, value)]`` of a mapping, a sequence, a 2-D array (columns) or one 1-D array."""
    if isinstance(values, Mapping):
        if labels is not None:
            raise ValueError("labels: give labels only when the values are not a mapping")
        items = [(str(k), x) for k, x in values.items()]
    elif isinstance(values, np.ndarray) or np.isscalar(values):
        a = v.real_array(values, name)
        if a.ndim == 1:
            items = [(None, a)]
        elif a.ndim == 2 and name != "errors":
            items = [(None, col) for col in a.T]
        elif a.ndim == 2:
            items = [(None, a)]
        else:
            raise ValueError(f"{name}: expected a 1-D or 2-D array, got shape {a.shape}")
    elif isinstance(values, (list, tuple)):
        if values and all(np.isscalar(x) for x in values):
            items = [(None, values)]
        else:
            items = [(None, x) for x in values]
    else:
        raise TypeError(f"{name}: expected an array, a sequence or a mapping, got {type(values).__name__}")
    if not items:
        raise ValueError(f"{name}: nothing to draw")
    if labels is not None:
        if isinstance(labels, str) or len(labels) != len(items):
            raise ValueError(f"labels: expected {len(items)} labels, one per trace")
        items = [(str(lab), x) for lab, (_, x) in zip(labels, items)]
    return items


def _traces(values, labels, name: str) -> list:
    """As _items, each trace a finite 1-D array or a ``(t_i, y_i)`` pair of equal length."""
    out = []
    for label, x in _items(values, labels, name):
        if isinstance(x, tuple) and len(x) == 2:
            ti, y = v.vector(x[0], name), v.vector(x[1], name)
            if ti.size != y.size:
                raise ValueError(f"{name}: {label!r} has {ti.size} times and {y.size} samples")
            out.append((label, (ti, y)))
        else:
            out.append((label, v.vector(x, name)))
    return out


def _styles(styles) -> dict:
    if styles is None:
        return {}
    if not isinstance(styles, Mapping) or not all(isinstance(s, Mapping) for s in styles.values()):
        raise TypeError("styles: expected a mapping label -> dict of line keywords")
    return {str(k): dict(s) for k, s in styles.items()}


def _interval(value, name: str) -> tuple[float, float]:
    a = v.vector(value, name, 2)
    if not a[0] < a[1]:
        raise ValueError(f"{name}: expected (low, high) with low < high, got ({a[0]}, {a[1]})")
    return float(a[0]), float(a[1])


def _named_shapers(shapers, kind) -> list:
    if isinstance(shapers, kind):
        items = [(shapers.name, shapers)]
    elif isinstance(shapers, Mapping):
        items = [(str(k), s) for k, s in shapers.items()]
    elif isinstance(shapers, (list, tuple)):
        items = [(getattr(s, "name", "?"), s) for s in shapers]
    else:
        raise TypeError(f"shapers: expected a Shaper, a sequence or a mapping of them, got {type(shapers).__name__}")
    if not items:
        raise ValueError("shapers: nothing to draw")
    for label, s in items:
        if not isinstance(s, kind):
            raise TypeError(f"shapers: {label!r} is a {type(s).__name__}, expected a Shaper")
    return items


def _spacing(k: np.ndarray) -> float:
    return float(np.min(np.diff(k))) if k.size > 1 else 1.0

"""Preisach hysteresis identification: synthetic densities, FORC experiments, constrained fits, errors.

The PZT actuator of Xu & Meckl (the STM scanner paper, Fig. 1) is a hysteresis ``H`` followed by linear
dynamics; ``H`` is a classical Preisach operator identified from data. This module provides what that needs,
in the table convention of :class:`flexctl.reference.Preisach` (``everett[i, j] = E(u_i, u_j)``, the density's
mass over the triangle ``u_j <= beta <= alpha <= u_i``, +-1 relays):

* ground truth: a bivariate Gaussian density ``mu(alpha, beta) >= 0`` (:class:`GaussianDensity`) and its
  Everett table by Gauss-Legendre quadrature on every grid cell (:func:`everett_table`);
* first-order reversal curves (:func:`forc_experiment`): from negative saturation up to ``alpha``, then down
  through ``beta <= alpha``; the identity ``y(alpha) - y(alpha, beta) = 2 E(alpha, beta)`` holds exactly;
* the fit (:func:`fit_everett`, :func:`fit_forc`): the model's output is linear in the cell masses for a fixed
  input history (:func:`table_gradient`), so the table is a non-negative least
  squares problem in the masses (``scipy.optimize.nnls``, i.e. bounds ``m >= 0``): non-negative masses
  are exactly the constraint that makes the table a valid Preisach model (a non-negative density, hence a
  monotone Everett function);
* the identification error: relative RMS of the fitted model against the truth on held-out input histories
  (:func:`identification_error`, :func:`random_histories`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from . import _core
from . import _validate as v

#: The PZT model's drive range (V) and output half-span E_T (V equivalent): the hysteresis maps
#: [-50, 50] V onto [-50, 50] V-equivalent, the input of the linear dynamics (see flexctl.papers.plants.PZT).
PZT_U_MIN, PZT_U_MAX, PZT_SPAN = -50.0, 50.0, 50.0


# -- Everett tables ------------------------------------------------------------------------------------------
def _square_table(everett) -> np.ndarray:
    e = v.real_array(everett, "everett")
    if e.ndim != 2 or e.shape[0] != e.shape[1]:
        raise ValueError(f"everett: expected a square (G, G) array, got shape {e.shape}")
    return e


def cell_masses(everett) -> np.ndarray:
    """Masses of the grid cells of an Everett table, indexed by the cell's corner node pair ``(p, q)``, ``p > q``.

    ``m[q+1, q] = E(q+1, q)`` is the diagonal half-cell ``u_q <= beta <= alpha <= u_(q+1)``; for ``p >= q + 2``,
    ``m[p, q] = E(p, q) - E(p-1, q) - E(p, q+1) + E(p-1, q+1)`` is the square ``u_(p-1) <= alpha <= u_p``,
    ``u_q <= beta <= u_(q+1)`` (inclusion-exclusion of the four triangles; ``E(i, i) = 0``). Entries on and
    above the diagonal are 0. A Preisach density ``mu >= 0`` makes every mass >= 0, and the converse holds for
    the interpolated model of :class:`Preisach`.
    """
    e = _square_table(everett)
    g = e.shape[0]
    low = np.tril(e, -1)  # the diagonal is taken as 0 and the upper triangle is never read
    m = np.zeros((g, g))
    if g < 2:
        return m
    # E(p, q) - E(p-1, q) - E(p, q+1) + E(p-1, q+1), with the shifted tables 0 where they leave the triangle
    up = np.zeros_like(low)
    up[1:, :] = low[:-1, :]  # E(p-1, q)
    right = np.zeros_like(low)
    right[:, :-1] = low[:, 1:]  # E(p, q+1)
    diag = np.zeros_like(low)
    diag[1:, :-1] = low[:-1, 1:]  # E(p-1, q+1)
    with np.errstate(all="ignore"):
        m = low - up - right + diag
    m = np.tril(m, -1)
    k = np.arange(g - 1)
    m[k + 1, k] = low[k + 1, k]  # diagonal half-cells (the formula above gives the same, kept explicit)
    return m


def everett_from_masses(masses) -> np.ndarray:
    """The Everett table ``E(i, j) = sum of m[p, q] over j <= q < p <= i`` (the inverse of :func:`cell_masses`)."""
    m = np.tril(_square_table(masses), -1)
    # sum over p <= i (cumulative down the rows) and q >= j (cumulative right to left along the columns)
    e = np.cumsum(np.cumsum(m, axis=0)[:, ::-1], axis=1)[:, ::-1]
    return np.tril(e, -1)

# -- the Preisach model's Everett series (shared with flexctl.reference.Preisach) ---------------------------
def everett_series(s: list, u: float) -> list[tuple[float, float, float]]:
    """The output's Everett series as (sign, alpha, beta) terms: ``P = sum sign E(alpha, beta)``.

    ``s = [u_min, M_1, m_1, ...]`` is the staircase of alternating dominant extrema and ``u`` the current input
    (Mayergoyz's expansion of the relay integral, stated in :class:`flexctl.reference.Preisach`).
    """
    terms = []
    last = len(s) - 1
    for k in range(1, last, 2):  # completed pairs: odd k with k + 1 <= L - 1
        terms.append((1.0, s[k], s[k - 1]))
        terms.append((-1.0, s[k], s[k + 1]))
    if last % 2 == 0:  # ascending: the last stored extremum is a minimum
        terms.append((1.0, u, s[last]))
    else:
        terms.append((1.0, s[last], s[last - 1]))
        terms.append((-1.0, s[last], u))
    return terms


def interpolation_weights(a: float, b: float, u_min: float, h: float, grid: int) -> list[tuple[int, int, float]]:
    """``E(a, b)`` as ``sum w E[r, c]``: the interpolation's table entries and weights, in the core's order.

    On the grid ``u_i = u_min + i h``: bilinear on a square cell, linear on a diagonal half-cell (the
    interpolation of :class:`flexctl.reference.Preisach`).
    """
    def cell(w: float) -> tuple[int, float]:
        x = (w - u_min) / h
        i = min(int(math.floor(x)), grid - 2)
        return i, x - i

    i, fa = cell(a)
    j, fb = cell(b)
    if i > j:
        return [(i, j, (1.0 - fa) * (1.0 - fb)), (i + 1, j, fa * (1.0 - fb)),
                (i, j + 1, (1.0 - fa) * fb), (i + 1, j + 1, fa * fb)]
    return [(i + 1, i, max(fa - fb, 0.0))]


def table_gradient(s: list, u: float, u_min: float, h: float, grid: int) -> np.ndarray:
    """``d output / d everett[i, j]`` of a model in the state ``(s, u)`` (see :func:`everett_series`), shape
    (G, G), zero on and above the diagonal.

    The output is linear in the table for a fixed input history (the staircase depends only on the inputs), so
    ``output == sum(table_gradient(...) * everett)`` up to rounding (and the clamp): :func:`fit_everett` fits
    tables by least squares on these rows.
    """
    grad = np.zeros((grid, grid))
    for sign, a, b in everett_series(s, u):
        for r, c, w in interpolation_weights(a, b, u_min, h, grid):
            grad[r, c] += 2.0 * sign * w
    grad[grid - 1, 0] -= 1.0
    return grad


@dataclass(frozen=True)
class GaussianDensity:
    """A bivariate Gaussian Preisach density ``mu(alpha, beta) = mass N((alpha, beta); mean, cov)`` (>= 0).

    Only its part on the half-plane ``alpha >= beta`` inside the input box counts (the Preisach triangle).
    :meth:`interaction_coercivity` builds it from the interaction field ``(alpha + beta)/2`` and the coercive
    field ``(alpha - beta)/2`` (independent Gaussians), the usual description of a ferroelectric.
    """

    mean_alpha: float
    mean_beta: float
    cov_aa: float
    cov_ab: float
    cov_bb: float
    mass: float = 1.0

    @classmethod
    def interaction_coercivity(cls, center: float, sigma_interaction: float, coercivity: float,
                               sigma_coercivity: float, mass: float = 1.0) -> "GaussianDensity":
        """``alpha = g + k``, ``beta = g - k`` with ``g ~ N(center, s_g^2)``, ``k ~ N(coercivity, s_k^2)``."""
        sg2 = v.positive(sigma_interaction, "sigma_interaction") ** 2
        sk2 = v.positive(sigma_coercivity, "sigma_coercivity") ** 2
        c, k = v.real(center, "center"), v.real(coercivity, "coercivity")
        return cls(c + k, c - k, sg2 + sk2, sg2 - sk2, sg2 + sk2, v.positive(mass, "mass"))

    def __call__(self, alpha, beta) -> np.ndarray:
        det = self.cov_aa * self.cov_bb - self.cov_ab**2
        if not det > 0.0:
            raise ValueError("cov_ab: the covariance must be positive definite")
        da = np.asarray(alpha, dtype=np.float64) - self.mean_alpha
        db = np.asarray(beta, dtype=np.float64) - self.mean_beta
        q = (self.cov_bb * da * da - 2.0 * self.cov_ab * da * db + self.cov_aa * db * db) / det
        return self.mass * np.exp(-0.5 * q) / (2.0 * math.pi * math.sqrt(det))


def everett_table(density, u_min: float, u_max: float, grid: int, order: int = 8) -> np.ndarray:
    """The Everett table of ``density`` on the uniform grid, by Gauss-Legendre quadrature per cell.

    Each square cell ``[u_(p-1), u_p] x [u_q, u_(q+1)]`` gets an ``order x order`` tensor rule; each diagonal
    half-cell (a triangle) the same rule through the Duffy map ``alpha = u_k + h s``, ``beta = u_k + h s t``
    (Jacobian ``h^2 s``), exact for polynomials of degree ``2 order - 2`` in the cell. The cell masses are then
    summed into the table (:func:`everett_from_masses`).

    Parameters
    ----------
    density : callable
        ``mu(alpha, beta)``, vectorised, >= 0.
    u_min, u_max : float
        The input range, ``u_min < u_max``.
    grid : int
        Number of nodes ``G >= 2``.
    order : int
        Gauss-Legendre points per direction and cell.
    """
    lo, hi = v.real(u_min, "u_min"), v.real(u_max, "u_max")
    if not lo < hi:
        raise ValueError(f"u_max: must be > u_min, got u_min = {lo!r}, u_max = {hi!r}")
    g = v.integer(grid, "grid", 2)
    n = v.integer(order, "order", 1)
    h = (hi - lo) / (g - 1)
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1.0), 0.5 * w  # on [0, 1]
    m = np.zeros((g, g))
    # squares: alpha in [u_(p-1), u_p], beta in [u_q, u_(q+1)], p >= q + 2
    p, q = np.nonzero(np.tril(np.ones((g, g), dtype=bool), -2))
    if p.size:
        a = lo + (p[:, None, None] - 1 + x[None, :, None]) * h
        b = lo + (q[:, None, None] + x[None, None, :]) * h
        vals = np.asarray(density(a, b), dtype=np.float64)
        m[p, q] = h * h * np.einsum("kij,i,j->k", vals, w, w)
    # diagonal half-cells by the Duffy map
    k = np.arange(g - 1)
    a = lo + (k[:, None, None] + x[None, :, None] + 0.0 * x[None, None, :]) * h
    b = lo + (k[:, None, None] + x[None, :, None] * x[None, None, :]) * h
    vals = np.asarray(density(a, b), dtype=np.float64)
    m[k + 1, k] = h * h * np.einsum("kij,i,i,j->k", vals, x, w, w)
    if not np.all(np.isfinite(m)) or np.any(m < 0.0):
        raise ValueError("density: must be finite and >= 0 on the Preisach triangle")
    return everett_from_masses(m)


def pzt_everett(grid: int = 64) -> tuple[np.ndarray, float, float]:
    """The PZT model's ground-truth hysteresis: ``(everett, u_min, u_max)`` over [-50, 50] V, ``E_T = 50``.

    The paper gives no hysteresis data (its Fig. 2 only shows a loop), so this is a stated choice: a Gaussian
    density with the interaction field centred at 0 V (sigma 30 V) and the coercive field at 4 V (sigma 4 V),
    scaled so that the output spans the drive range (a major loop about 15 % of the span wide, typical of a
    PZT stack).

    Parameters
    ----------
    grid : int, optional
        Table size G (>= 2): the Everett function on G x G points of the input range.

    Returns
    -------
    (numpy.ndarray, float, float)
        The G x G Everett table (``E[i, j]`` at ``u_i >= u_j``), ``u_min``, ``u_max`` in V.
    """
    mu = GaussianDensity.interaction_coercivity(0.0, 30.0, 4.0, 4.0)
    e = everett_table(mu, PZT_U_MIN, PZT_U_MAX, grid)
    return e * (PZT_SPAN / e[-1, 0]), PZT_U_MIN, PZT_U_MAX


def preisach_model(everett, u_min: float, u_max: float, max_memory=None):
    """A Preisach model: the compiled ``flexctl._core.Preisach``.

    Parameters
    ----------
    everett : array_like
        G x G Everett table over the uniform grid of ``[u_min, u_max]``.
    u_min, u_max : float
        The input range.
    max_memory : int or None, optional
        Stored extrema before the oldest pair merges (None: the class's capacity).

    Returns
    -------
    flexctl._core.Preisach
    """
    return _core.Preisach(everett, u_min, u_max, max_memory)


def cnia(model, **kw):
    """A CNIA inverse for ``model``: ``flexctl._core.Cnia``.

    Parameters
    ----------
    model : flexctl._core.Preisach
        The model to invert.
    **kw
        ``eps``, ``rel_eps``, ``max_iterations`` (the Cnia Config fields).

    Returns
    -------
    flexctl._core.Cnia
    """
    return _core.Cnia(model, **kw)


# -- experiments --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Forc:
    """First-order reversal curve data: measurement ``k`` is ``y[k] = y(alpha[k], beta[k])``, on the descending
    curve that left the ascending major branch at ``alpha[k]``, where the output was ``y_alpha[k]``."""

    alpha: np.ndarray
    beta: np.ndarray
    y_alpha: np.ndarray
    y: np.ndarray
    u_min: float
    u_max: float


def forc_experiment(model, alphas, u_min: float, u_max: float, n_beta: int = 16) -> Forc:
    """Run FORCs through ``model`` (anything with ``reset()``/``apply(u)``, core or reference) over its input
    range ``[u_min, u_max]``.

    For each ``alpha``: negative saturation (``reset()``), up to ``alpha`` (the output ``y(alpha)``), then
    down through ``beta_k = alpha - k (alpha - u_min)/n_beta``, ``k = 1..n_beta`` (so the last is ``u_min``).

    Parameters
    ----------
    model : Preisach
        The model measured.
    alphas : array_like
        Reversal points, in ``[u_min, u_max]``.
    u_min, u_max : float
        The input range.
    n_beta : int, optional
        Points on each descending curve, >= 1.

    Returns
    -------
    Forc
    """
    alphas = v.vector(alphas, "alphas")
    nb = v.integer(n_beta, "n_beta", 1)
    lo, hi = v.real(u_min, "u_min"), v.real(u_max, "u_max")
    out_a, out_b, out_ya, out_y = [], [], [], []
    for a in np.clip(alphas, lo, hi):
        model.reset()
        ya = model.apply(float(a))
        for k in range(1, nb + 1):
            b = a - k * (a - lo) / nb
            out_a.append(a)
            out_b.append(b)
            out_ya.append(ya)
            out_y.append(model.apply(float(b)))
    return Forc(np.array(out_a), np.array(out_b), np.array(out_ya), np.array(out_y), lo, hi)


def _mass_rows(table_rows: np.ndarray) -> np.ndarray:
    """Rows over the table entries (N, G, G) -> rows over the cell masses (N, G(G-1)/2).

    ``E(i, j) = sum_{j <= q < p <= i} m[p, q]``, so ``dy/dm[p, q] = sum_{i >= p, j <= q} dy/dE[i, j]``.
    """
    g = table_rows.shape[-1]
    s = np.cumsum(table_rows[:, ::-1, :], axis=1)[:, ::-1, :]  # sum over i >= p
    s = np.cumsum(s, axis=2)  # sum over j <= q
    p, q = np.tril_indices(g, -1)
    return s[:, p, q]


def design_rows(histories, u_min: float, u_max: float, grid: int) -> np.ndarray:
    """Least-squares rows for the outputs of every sample of every history (each from negative saturation).

    Row ``r`` satisfies ``y_r = rows[r] @ masses`` for any table of this grid with those cell masses (in
    ``np.tril_indices(grid, -1)`` order).

    Parameters
    ----------
    histories : sequence of array_like
        Input histories, each applied from negative saturation.
    u_min, u_max : float
        The input range.
    grid : int
        Table size G, >= 2.

    Returns
    -------
    numpy.ndarray
        Shape (total samples, G (G - 1) / 2).
    """
    g = v.integer(grid, "grid", 2)
    probe = _core.Preisach(everett_from_masses(np.tril(np.ones((g, g)), -1)), u_min, u_max)
    lo = probe.u_min
    h = (probe.u_max - lo) / (g - 1)  # the grid step, as the model computes it
    rows = []
    for hist in histories:
        probe.reset()
        for u in np.asarray(hist, dtype=np.float64):
            probe.apply(float(u))
            rows.append(table_gradient([lo, *probe.memory.tolist()], probe.input, lo, h, g))
    return _mass_rows(np.array(rows).reshape(-1, g, g))


def fit_everett(histories, outputs, u_min: float, u_max: float, grid: int, ridge: float = 0.0) -> np.ndarray:
    """The Everett table (grid x grid) whose model best reproduces ``outputs`` for ``histories``.

    Minimises ``sum (y_model - y)^2 + ridge sum m^2`` over the cell masses ``m >= 0`` (bounded linear least
    squares, the active-set method of Lawson & Hanson, ``scipy.optimize.nnls``); each history starts from negative saturation. The result is a
    valid table (non-negative masses, so monotone), accepted by :class:`flexctl.reference.Preisach`.

    Parameters
    ----------
    histories : sequence of array_like
        Input histories.
    outputs : sequence of array_like
        The measured output of each history, sample for sample.
    u_min, u_max : float
        The input range.
    grid : int
        Table size G of the fit, >= 2.
    ridge : float, optional
        Weight of the mass regulariser, >= 0.

    Returns
    -------
    numpy.ndarray
        The G x G Everett table.
    """
    a = design_rows(histories, u_min, u_max, grid)
    y = np.concatenate([np.asarray(o, dtype=np.float64).ravel() for o in outputs])
    if y.shape[0] != a.shape[0]:
        raise ValueError(f"outputs: expected {a.shape[0]} samples like the histories, got {y.shape[0]}")
    if not np.all(np.isfinite(y)):
        raise ValueError("outputs: must be finite")
    r = v.real(ridge, "ridge")
    if r < 0.0:
        raise ValueError(f"ridge: must be >= 0, got {r}")
    if r > 0.0:
        a = np.vstack([a, math.sqrt(r) * np.eye(a.shape[1])])
        y = np.concatenate([y, np.zeros(a.shape[1])])
    x, _ = nnls(a, y, maxiter=50 * a.shape[1])
    g = v.integer(grid, "grid", 2)
    m = np.zeros((g, g))
    m[np.tril_indices(g, -1)] = x
    return everett_from_masses(m)


def fit_forc(forc: Forc, grid: int, ridge: float = 0.0) -> np.ndarray:
    """:func:`fit_everett` on FORC data: both ``y(alpha)`` and every ``y(alpha, beta)`` are fitted.

    Parameters
    ----------
    forc : Forc
        The measured reversal curves.
    grid : int
        Table size G of the fit, >= 2.
    ridge : float, optional
        Weight of the mass regulariser, >= 0.

    Returns
    -------
    numpy.ndarray
        The G x G Everett table.
    """
    hists, outs = [], []
    for a in np.unique(forc.alpha):
        sel = forc.alpha == a
        hists.append(np.concatenate([[a], forc.beta[sel]]))
        outs.append(np.concatenate([[forc.y_alpha[sel][0]], forc.y[sel]]))
    return fit_everett(hists, outs, forc.u_min, forc.u_max, grid, ridge)


# -- inputs and errors ---------------------------------------------------------------------------------------
def random_histories(gen: np.random.Generator, count: int, u_min: float, u_max: float, reversals: int = 12,
                     samples: int = 8) -> list[np.ndarray]:
    """Held-out inputs: ``count`` piecewise-linear paths through ``reversals`` random extrema (uniform in the
    range, alternating up and down), ``samples`` points per segment, each starting at ``u_min``.

    Parameters
    ----------
    gen : numpy.random.Generator
        Source of the extrema.
    count : int
        Number of histories, >= 1.
    u_min, u_max : float
        The input range.
    reversals : int, optional
        Extrema per history.
    samples : int, optional
        Points per segment.

    Returns
    -------
    list of numpy.ndarray
    """
    out = []
    for _ in range(v.integer(count, "count", 1)):
        pts = [u_min]
        for k in range(reversals):
            cur = pts[-1]
            pts.append(gen.uniform(cur, u_max) if k % 2 == 0 else gen.uniform(u_min, cur))
        path = [np.linspace(pts[k], pts[k + 1], samples + 1)[1:] for k in range(len(pts) - 1)]
        out.append(np.concatenate(path))
    return out


def identification_error(truth, fitted, histories) -> float:
    """Relative RMS ``rms(y_fitted - y_truth) / rms(y_truth)`` over the histories (each from negative
    saturation); ``truth`` and ``fitted`` are Preisach models (core or reference).

    Parameters
    ----------
    truth, fitted : Preisach
        The reference model and the identified one.
    histories : sequence of array_like
        Input histories.

    Returns
    -------
    float
    """
    yt, yf = [], []
    for hist in histories:
        truth.reset()
        fitted.reset()
        yt.append(truth.run(hist))
        yf.append(fitted.run(hist))
    yt, yf = np.concatenate(yt), np.concatenate(yf)
    return float(np.sqrt(np.mean((yf - yt) ** 2)) / np.sqrt(np.mean(yt**2)))


def decaying_triangle(amplitude: float, periods: int, samples_per_period: int, decay: float = 0.8,
                      center: float = 0.0) -> np.ndarray:
    """A triangle wave about ``center`` whose amplitude shrinks by ``decay`` each period (starts at its minimum):
    the kind of input of the paper's Fig. 2.

    Parameters
    ----------
    amplitude : float
        Half the first period's peak-to-peak swing.
    periods : int
        Number of periods, >= 1.
    samples_per_period : int
        Samples per period, >= 4.
    decay : float, optional
        Amplitude ratio of consecutive periods.
    center : float, optional
        The value the triangle swings about.

    Returns
    -------
    numpy.ndarray
    """
    n = v.integer(samples_per_period, "samples_per_period", 4)
    out = []
    for k in range(v.integer(periods, "periods", 1)):
        a = amplitude * decay**k
        ph = np.arange(n) / n
        tri = np.where(ph < 0.5, -1.0 + 4.0 * ph, 3.0 - 4.0 * ph)
        out.append(center + a * tri)
    out.append([center - amplitude * decay ** (periods - 1)])
    return np.concatenate(out)


def loop_width(x, y, points: int = 400) -> float:
    """The widest vertical gap between an ascending and the following descending branch of ``y`` against ``x``.

    ``x`` is split into monotone runs; for each ascending run and the descending run after it, both are
    interpolated on their common ``x`` range and the largest ``|y_up - y_down|`` is kept.

    Parameters
    ----------
    x, y : array_like
        Input and output samples of equal length.
    points : int, optional
        Interpolation points per branch pair.

    Returns
    -------
    float
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    d = np.sign(np.diff(x))
    runs, start = [], 0
    for k in range(1, d.size):
        if d[k] != d[k - 1]:
            runs.append((start, k + 1, d[k - 1]))
            start = k
    runs.append((start, d.size + 1, d[-1]))
    best = 0.0
    for (s0, e0, d0), (s1, e1, d1) in zip(runs, runs[1:]):
        if d0 <= 0 or d1 >= 0:
            continue
        xa, ya = x[s0:e0], y[s0:e0]
        xd, yd = x[s1:e1][::-1], y[s1:e1][::-1]
        lo, hi = max(xa[0], xd[0]), min(xa[-1], xd[-1])
        if not hi > lo:
            continue
        grid = np.linspace(lo, hi, points)
        best = max(best, float(np.max(np.abs(np.interp(grid, xa, ya) - np.interp(grid, xd, yd)))))
    return best

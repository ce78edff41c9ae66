"""Reference classical Preisach operator and its continuous numerical inversion (CNIA), plain numpy.

Written from Xu & Meckl, the STM piezo-scanner paper (robust time-optimal command shaping with hysteresis
compensation; the CNIA is from the same authors' earlier paper, their ref. [15]): the PZT actuator is a
hysteresis ``H`` (the classical Preisach operator ``Gamma``) followed by linear dynamics (their Fig. 1), and
the CNIA finds ``u`` with ``|Gamma[u, xi] - f_d| < eps`` (their **eq. 2**) by a search on the monotone
branch. The operator is the classical Preisach model the paper adopts (its refs. [9]-[11]), evaluated in
Mayergoyz's Everett-function form:

    y(t) = integral over alpha >= beta of mu(alpha, beta) R_{alpha,beta}[u](t) d alpha d beta,

``R`` a +-1 relay that switches up at ``alpha`` and down at ``beta``, ``mu >= 0``. It is evaluated through the
Everett function ``E(alpha, beta)`` (the mass of ``mu`` over the triangle ``beta <= beta' <= alpha' <= alpha``)
and the staircase of alternating dominant extrema kept by the wiping-out rule.

Written independently of the C++ core (agreement between the two is the test that matters): this version
keeps the staircase in a Python list and re-sums the whole Everett series on every evaluation, and
:class:`RelayGrid` is a third, literal implementation (one relay per pair of grid nodes).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from .. import _validate as v
from .._contract import COUNT_MAX, Faults, reject

_EPS = float(np.finfo(np.float64).eps)
#: Largest accepted ``E_T``: ``max (1 - 2**-20)`` (the header preisach.hpp's ``kTotalMax``): with the output
#: formed as ``P + (P - E_T)`` no intermediate of an accepted table can overflow (see :class:`Preisach`).
TOTAL_MAX = sys.float_info.max * (1.0 - 2.0**-20)

#: Capacities of the bound core (``_core.Preisach``): the largest grid and the longest memory.
MAX_GRID = 128
MAX_MEMORY = 64

#: Config field names of the Preisach model, in the order the checks are made.
FIELDS = ("everett", "u_min", "u_max", "max_memory")
#: Config field names of the CNIA.
CNIA_FIELDS = ("eps", "rel_eps", "max_iterations")

_RULES = {
    "everett": (f"G x G with 2 <= G <= {MAX_GRID}; every entry finite; zero diagonal; "
                "0 < E_T = everett[G-1, 0] <= max (1 - 2^-20); every cell mass >= -64 eps_machine E_T"),
    "u_min": "finite, u_min < u_max",
    "u_max": "finite, u_min < u_max, (u_max - u_min)/(G - 1) finite and > 0",
    "max_memory": f"2 <= max_memory <= {MAX_MEMORY}",
    "eps": "finite, >= 0; eps > 0 or rel_eps > 0",
    "rel_eps": "finite, >= 0",
    "max_iterations": "1 <= max_iterations <= 200",
}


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


def _validate_grid(e: np.ndarray) -> int:
    """The grid size check of the ``everett`` field (made before the range checks); returns ``G``."""
    g = e.shape[0]
    if g > MAX_GRID:
        raise reject("everett", "TooLong", _RULES["everett"], f"G = {g}")
    if g < 2:
        raise reject("everett", "OutOfRange", _RULES["everett"], f"G = {g}")
    return g


def _validate_table(e: np.ndarray) -> float:
    """The value checks of the ``everett`` field (made after the range checks); returns ``E_T``."""
    g = e.shape[0]
    if not np.all(np.isfinite(e)):  # above the diagonal too: never read, but read back and exported
        raise reject("everett", "NotFinite", _RULES["everett"])
    if np.any(np.diag(e) != 0.0):
        raise reject("everett", "OutOfRange", _RULES["everett"], "the diagonal must be exactly 0")
    e_t = float(e[g - 1, 0])
    if not (e_t > 0.0 and math.isfinite(e_t)):
        raise reject("everett", "OutOfRange", _RULES["everett"], f"E_T = everett[G-1, 0] = {e_t!r}")
    if e_t > TOTAL_MAX:
        raise reject("everett", "OutOfRange", _RULES["everett"],
                     f"E_T = {e_t!r} leaves no headroom for rounding below the largest double")
    tol = 64.0 * _EPS * e_t
    m = cell_masses(e)[np.tril_indices(g, -1)]
    bad = ~(m >= -tol)  # NaN from an overflowing difference is rejected too
    if np.any(bad):
        raise reject("everett", "OutOfRange", _RULES["everett"],
                     f"negative cell mass {float(np.min(np.where(np.isnan(m), -np.inf, m))):.3g} "
                     "(the table is not monotone)")
    return e_t


def _validate_range(u_min: float, u_max: float, g: int) -> float:
    if not math.isfinite(u_min):
        raise reject("u_min", "NotFinite", _RULES["u_min"])
    if not math.isfinite(u_max):
        raise reject("u_max", "NotFinite", _RULES["u_max"])
    if not u_min < u_max:
        raise reject("u_min", "NotOrdered", _RULES["u_min"], f"u_min = {u_min!r}, u_max = {u_max!r}")
    h = (u_max - u_min) / (g - 1)
    if not math.isfinite(h):
        raise reject("u_max", "NotFinite", _RULES["u_max"], "(u_max - u_min)/(G - 1) overflows")
    if not h > 0.0:
        raise reject("u_max", "OutOfRange", _RULES["u_max"], "(u_max - u_min)/(G - 1) underflows to 0")
    return h


class Preisach(Faults):
    r"""Classical Preisach operator from a tabulated Everett function, with bounded memory.

    The table and the memory follow the classical (Mayergoyz) formulation the paper uses (Xu & Meckl, Fig. 1
    and eq. 2): +-1 relays, so the output spans ``[-E_T, +E_T]`` with ``E_T = E(u_max, u_min)``.

    Everett table
    -------------
    On the uniform grid ``u_i = u_min + i h``, ``h = (u_max - u_min)/(G - 1)``, ``everett[i, j] = E(u_i, u_j)``
    (``i >= j``) is the mass of the density over the triangle ``u_j <= beta <= alpha <= u_i``; the diagonal is 0
    and the entries above it are never read (but must be finite, like every entry). Between the nodes ``E`` is interpolated, with
    ``x = (a - u_min)/h``, ``i = min(floor(x), G - 2)``, ``fa = x - i`` (the same for ``b``: ``j``, ``fb``):

    * ``i > j`` (a square cell): bilinear,
      ``E = (1-fa)(1-fb) E(i,j) + fa(1-fb) E(i+1,j) + (1-fa) fb E(i,j+1) + fa fb E(i+1,j+1)``;
    * ``i == j`` (the diagonal half-cell with vertices ``(i,i) = 0, (i+1,i), (i+1,i+1) = 0``): linear,
      ``E = E(i+1, i) max(fa - fb, 0)``.

    Why this interpolation: it is exact on the nodes and continuous, and it is itself a Preisach model with a
    non-negative density (uniform ``m / h^2`` on each square cell, a line density ``E(k+1,k)/h`` along the
    diagonal of each half-cell: bilinear means a constant mixed derivative). So wiping-out, return-point memory,
    congruency and monotone branches hold for *every* input, not only on the nodes, and the CNIA's bracketing
    search sees a continuous monotone branch.

    Memory and output
    -----------------
    A stack ``s = [u_min, M_1, m_1, M_2, ...]`` of alternating dominant extrema (maxima strictly decreasing,
    minima strictly increasing) and the current input ``u``; ascending when the last entry is a minimum. With
    ``L = len(s)`` (Mayergoyz's expansion of the relay integral over the staircase of the Preisach plane)::

        P = sum_{odd k, k+1 <= L-1} [E(s_k, s_(k-1)) - E(s_k, s_(k+1))]
            + E(u, s_(L-1))                                (ascending)
            + E(s_(L-1), s_(L-2)) - E(s_(L-1), u)          (descending)
        y = P + (P - E_T)                                  (clamped to [-E_T, E_T])

    ``y`` is ``2 P - E_T`` formed without overflow: ``P`` lies in ``[0, E_T]`` up to the negative mass the
    table check allows (below ``2**-32 E_T``) and rounding, so with ``E_T <= max (1 - 2**-20)`` (checked) no
    intermediate overflows, up to the largest tables.

    Decisions and arithmetic
    ------------------------
    Every discrete decision of :meth:`apply` (reversal, merge, wipe-out, the range ends) compares the input with
    the previous input and the stored extrema, i.e. inputs, never computed values: the core
    (``flexctl._core.Preisach``) takes the same decisions on the same inputs. The arithmetic is the core's, in
    its order: ``x = (a - u_min) / h``, the four weighted table entries summed left to right, the series summed
    in stack order from 0.0 (the core keeps these prefix sums per stack entry) and ``P + (P - E_T)``, so on
    IEEE binary64 without floating-point contraction the two outputs are equal to the bit. :meth:`would_merge`
    exposes the merge decision to :class:`Cnia`.

    :meth:`apply` clamps the input to ``[u_min, u_max]`` (not a fault), pushes the previous input as a new
    extremum on a reversal (or drops the last extremum if the input had not moved since it), and wipes out
    every extremum pair the new input passes (``>=`` a stored maximum while ascending, ``<=`` a stored minimum
    while descending). When ``max_memory`` extrema are stored and a reversal needs one more, the two innermost
    are merged away first (the smallest inner loop: its return point is forgotten), counted in :attr:`merges`.
    A non-finite input is a fault: state and output held, :attr:`fault` set, :attr:`fault_count` incremented;
    the next finite input clears the flag. A new model (and :meth:`reset`) starts in negative saturation.

    Parameters
    ----------
    everett : array_like, shape (G, G)
        The Everett table, ``2 <= G <= 128``.
    u_min, u_max : float
        The input range (the grid's ends), finite, ``u_min < u_max``.
    max_memory : int, optional
        Largest number of stored extrema, ``2 .. 64`` (default 64, the bound core's capacity).

    Raises
    ------
    ValueError
        A rejected field (a :class:`flexctl._contract.ConfigError` naming ``everett``, ``u_min``, ``u_max`` or
        ``max_memory``), or a table that is not a square 2-D array (naming ``everett``).
    TypeError
        A parameter that is not made of real numbers (or an integer, for ``max_memory``).
    """

    def __init__(self, everett, u_min, u_max, max_memory=None):
        e = _square_table(everett)
        lo = v.real_number(u_min, "u_min")
        hi = v.real_number(u_max, "u_max")
        if max_memory is None:
            max_memory = MAX_MEMORY
        if isinstance(max_memory, bool) or not isinstance(max_memory, (int, np.integer)):
            raise TypeError(f"max_memory: expected an integer, got {type(max_memory).__name__}")
        mm = int(max_memory)
        # the grid size, then the range, then the table's values, then max_memory (the core's order)
        g = _validate_grid(e)
        h = _validate_range(lo, hi, g)
        e_t = _validate_table(e)
        if not 2 <= mm <= MAX_MEMORY:
            raise reject("max_memory", "OutOfRange", _RULES["max_memory"], f"got {mm}")
        self._e = np.tril(e, -1)
        self._rows = self._e.tolist()  # the same doubles, read faster than numpy scalars
        self._g = g
        self._u_min, self._u_max, self._h = lo, hi, h
        self._e_t = e_t
        self._max_memory = mm
        self._fault = False
        self._fault_count = 0
        self._merges = 0
        self._s = [lo]
        self._u = lo
        self._y = -e_t

    # -- the Everett function ---------------------------------------------------------------------------
    def _cell(self, w: float) -> tuple[int, float]:
        x = (w - self._u_min) / self._h
        i = min(int(math.floor(x)), self._g - 2)
        return i, x - i

    def _weights(self, a: float, b: float) -> list[tuple[int, int, float]]:
        """``E(a, b)`` as ``sum w E[r, c]``: the interpolation's table entries and weights, in the SPEC order."""
        i, fa = self._cell(a)
        j, fb = self._cell(b)
        if i > j:
            return [(i, j, (1.0 - fa) * (1.0 - fb)), (i + 1, j, fa * (1.0 - fb)),
                    (i, j + 1, (1.0 - fa) * fb), (i + 1, j + 1, fa * fb)]
        return [(i + 1, i, max(fa - fb, 0.0))]

    def everett(self, a, b) -> float:
        """The interpolated Everett function ``E(a, b)`` for ``u_min <= b <= a <= u_max`` (exact on the nodes)."""
        a = min(max(v.real(a, "a"), self._u_min), self._u_max)
        b = min(max(v.real(b, "b"), self._u_min), self._u_max)
        if b > a:
            raise ValueError(f"b: must be <= a, got a = {a!r}, b = {b!r}")
        return self._eval(a, b)

    def _eval(self, a: float, b: float) -> float:
        # _weights written out (the same operations in the same order), on the table as lists of Python floats
        lo, h, top = self._u_min, self._h, self._g - 2
        x = (a - lo) / h
        i = min(math.floor(x), top)
        fa = x - i
        y = (b - lo) / h
        j = min(math.floor(y), top)
        fb = y - j
        rows = self._rows
        if i > j:
            r0, r1 = rows[i], rows[i + 1]
            return ((1.0 - fa) * (1.0 - fb) * r0[j] + fa * (1.0 - fb) * r1[j] + (1.0 - fa) * fb * r0[j + 1]
                    + fa * fb * r1[j + 1])
        return rows[i + 1][i] * max(fa - fb, 0.0)

    # -- the staircase ----------------------------------------------------------------------------------
    @staticmethod
    def _terms(s: list, u: float) -> list[tuple[float, float, float]]:
        """The output's Everett series as (sign, alpha, beta) terms: ``P = sum sign E(alpha, beta)``."""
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

    def _advance(self, s: list, u: float, w: float) -> tuple[list, float, int]:
        """The state after input ``w`` (finite, clamped): (stack, input, merges made)."""
        merged = 0
        if w == u:
            return s, u, 0
        s = list(s)
        ascending = (len(s) - 1) % 2 == 0
        if (ascending and w < u) or (not ascending and w > u):  # a reversal
            if u == s[-1]:
                s.pop()  # no movement since that extremum: it was not one
            else:
                if len(s) - 1 == self._max_memory:
                    del s[-2:]  # merge away the innermost loop
                    merged = 1
                s.append(u)
        ascending = (len(s) - 1) % 2 == 0
        if ascending:
            while len(s) >= 3 and w >= s[-2]:
                del s[-2:]
        else:
            while len(s) >= 2 and w <= s[-2]:
                del s[-2:]
            if not s:
                s = [self._u_min]
        return s, w, merged

    def _output(self, s: list, u: float) -> float:
        p = 0.0
        for sign, a, b in self._terms(s, u):
            p += sign * self._eval(a, b)
        y = p + (p - self._e_t)  # 2 P - E_T without overflow (the class docstring)
        return min(max(y, -self._e_t), self._e_t)

    def _clamp(self, w: float) -> float:
        return min(max(w, self._u_min), self._u_max)

    # -- public interface -------------------------------------------------------------------------------
    def apply(self, u) -> float:
        """Apply one input sample; returns the output (the held output on a non-finite input)."""
        w = v.real_number(u, "u")
        if not math.isfinite(w):
            self._fault = True
            self._fault_count = min(self._fault_count + 1, COUNT_MAX)
            return self._y
        self._fault = False
        s, uu, merged = self._advance(self._s, self._u, self._clamp(w))
        if s is not self._s or uu != self._u:
            self._s, self._u = s, uu
            self._merges += merged
            self._y = self._output(s, uu)
        return self._y

    step = apply

    def trial(self, u) -> float:
        """The output :meth:`apply` would give for ``u`` (finite), without changing the state."""
        w = u if type(u) is float and math.isfinite(u) else v.real(u, "u")
        s, uu, _ = self._advance(self._s, self._u, self._clamp(w))
        if s is self._s and uu == self._u:
            return self._y
        return self._output(s, uu)

    def would_merge(self, u) -> bool:
        """True when :meth:`apply` ``(u)`` would merge the innermost loop away.

        That is a reversal (``u``, clamped, on the other side of :attr:`input` than the last move went) with
        ``max_memory`` extrema stored, the input having moved since the last of them. Inputs are compared,
        nothing computed; it depends only on the side of :attr:`input` that ``u`` lies on. False for a
        non-finite ``u``.
        """
        w = v.real(u, "u")
        if not math.isfinite(w):
            return False
        w = self._clamp(w)
        s = self._s
        if w == self._u or self._u == s[-1] or len(s) - 1 != self._max_memory:
            return False
        ascending = (len(s) - 1) % 2 == 0
        return w < self._u if ascending else w > self._u

    def run(self, u) -> np.ndarray:
        """Repeated :meth:`apply` over a 1-D record; the state carries over."""
        us = v.real_array(u, "u")
        if us.ndim != 1:
            raise ValueError(f"u: expected a 1-D array, got shape {us.shape}")
        return np.array([self.apply(float(x)) for x in us])

    def reset(self, u0=None) -> None:
        """Negative saturation (the state after ``u_min``), then :meth:`apply` ``(u0)`` if given.

        ``fault_count`` and ``merges`` restart at 0; a non-finite ``u0`` leaves negative saturation with the
        fault flag set.
        """
        self._s = [self._u_min]
        self._u = self._u_min
        self._y = -self._e_t
        self._fault = False
        self._fault_count = 0
        self._merges = 0
        if u0 is not None:
            self.apply(u0)

    def table_gradient(self) -> np.ndarray:
        """``d output / d everett[i, j]``, shape (G, G), zero on and above the diagonal.

        The output is linear in the table for a fixed input history (the staircase depends only on the
        inputs), so ``output == sum(table_gradient() * everett)`` up to rounding (and the clamp):
        :mod:`flexctl.hysteresis` fits tables by least squares on these rows.
        """
        grad = np.zeros((self._g, self._g))
        for sign, a, b in self._terms(self._s, self._u):
            for r, c, w in self._weights(a, b):
                grad[r, c] += 2.0 * sign * w
        grad[self._g - 1, 0] -= 1.0
        return grad

    # -- read-only views --------------------------------------------------------------------------------
    @property
    def output(self) -> float:
        """Last output, in ``[-span, span]``."""
        return self._y

    @property
    def input(self) -> float:
        """Current (clamped) input ``u``."""
        return self._u

    @property
    def memory(self) -> np.ndarray:
        """The stored extrema ``s[1:]`` (alternating maxima and minima, outermost first), a copy."""
        return np.array(self._s[1:], dtype=np.float64)

    @property
    def merges(self) -> int:
        """How often a full memory merged away its innermost loop since the last reset."""
        return self._merges

    @property
    def span(self) -> float:
        """``E_T = everett[G-1, 0]``: the outputs lie in ``[-span, span]``."""
        return self._e_t

    @property
    def grid(self) -> int:
        return self._g

    @property
    def u_min(self) -> float:
        return self._u_min

    @property
    def u_max(self) -> float:
        return self._u_max

    @property
    def nodes(self) -> np.ndarray:
        """The grid nodes ``u_i = u_min + i h`` (the last one rounded to ``u_max`` when it lands past it)."""
        return np.minimum(self._u_min + np.arange(self._g) * self._h, self._u_max)

    @property
    def max_memory(self) -> int:
        return self._max_memory

    @property
    def everett_table(self) -> np.ndarray:
        """The table in force (zero on and above the diagonal), a copy."""
        return self._e.copy()



class RelayGrid:
    """The Preisach operator as an explicit grid of +-1 relays: one per node pair, weighted by the cell masses.

    A relay ``R_{alpha,beta}`` switches up when ``u >= alpha`` and down when ``u <= beta`` and otherwise keeps
    its state (the elementary hysteron of the classical model). For every cell of the table (see
    :func:`cell_masses`) one relay sits at its corner ``(alpha, beta) = (u_p, u_q)`` with weight ``m[p, q]``:
    for inputs on the nodes, every relay inside the cell switches exactly when that corner relay does, so the
    output ``y = sum m[p, q] R_pq`` equals the Everett formula of :class:`Preisach` on node inputs. It has no
    memory bound, no interpolation and no staircase, which makes it an independent check. Off the nodes it is a
    different (discrete) model.

    Parameters
    ----------
    everett : array_like, shape (G, G)
        Validated like :class:`Preisach`'s.
    u_min, u_max : float
        The input range.
    """

    def __init__(self, everett, u_min, u_max):
        e = _square_table(everett)
        lo, hi = v.real_number(u_min, "u_min"), v.real_number(u_max, "u_max")
        g = _validate_grid(e)
        h = _validate_range(lo, hi, g)
        e_t = _validate_table(e)
        # the top node may round past u_max, where a clamped input could never reach its relays
        nodes = np.minimum(lo + np.arange(g) * h, hi)
        p, q = np.tril_indices(g, -1)
        self.alpha = nodes[p]
        self.beta = nodes[q]
        self.weight = cell_masses(e)[p, q]
        self._u_min, self._u_max = lo, hi
        self.span = e_t
        self.nodes = nodes
        self.reset()

    def reset(self) -> None:
        """Negative saturation: every relay down."""
        self.state = -np.ones(self.alpha.size)

    def apply(self, u) -> float:
        w = min(max(v.real(u, "u"), self._u_min), self._u_max)
        self.state[w >= self.alpha] = 1.0
        self.state[w <= self.beta] = -1.0
        return float(np.dot(self.weight, self.state))

    def run(self, u) -> np.ndarray:
        return np.array([self.apply(float(x)) for x in np.asarray(u, dtype=np.float64)])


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


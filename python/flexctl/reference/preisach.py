"""Reference classical Preisach operator, plain numpy (its continuous numerical inversion: :mod:`.cnia`).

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
from ..hysteresis import _square_table, cell_masses, everett_series, table_gradient

_EPS = float(np.finfo(np.float64).eps)
#: Largest accepted ``E_T``: ``max (1 - 2**-20)`` (the header preisach.hpp's ``kTotalMax``): with the output
#: formed as ``P + (P - E_T)`` no intermediate of an accepted table can overflow (see :class:`Preisach`).
TOTAL_MAX = sys.float_info.max * (1.0 - 2.0**-20)

#: Capacities of the bound core (``_core.Preisach``): the largest grid and the longest memory.
MAX_GRID = 128
MAX_MEMORY = 64

#: Config field names of the Preisach model, in the order the checks are made.
FIELDS = ("everett", "u_min", "u_max", "max_memory")

_RULES = {
    "everett": (f"G x G with 2 <= G <= {MAX_GRID}; every entry finite; zero diagonal; "
                "0 < E_T = everett[G-1, 0] <= max (1 - 2^-20); every cell mass >= -64 eps_machine E_T"),
    "u_min": "finite, u_min < u_max",
    "u_max": "finite, u_min < u_max, (u_max - u_min)/(G - 1) finite and > 0",
    "max_memory": f"2 <= max_memory <= {MAX_MEMORY}",
}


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
        for sign, a, b in everett_series(s, u):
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
        return table_gradient(self._s, self._u, self._u_min, self._h, self._g)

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

r"""Reference fixed command table played one row per sample, plain Python/numpy.

In the closed loop of Xu & Meckl (the STM piezo-scanner paper, **Fig. 8**) the shaped time-optimal command
``u_ff`` (their eq. 6, made robust by eq. 14-17, or the time-energy optimum of eq. 19) and the nominal state
``x_ref`` / output ``y_d`` of the design model driven by it are designed offline; at run time they are only read
back, one sample per step. This class is that player: a table of ``T`` rows of width ``W`` and a step counter.

Written from that description, independently of the compiled core.

Step (the rule the compiled core follows too)
---------------------------------------------
The row output by a step is chosen from the integer step counter ``k`` alone (no accumulated time)::

    end = "hold":    index = min(k, T - 1)        (the last row is held once the table is exhausted)
    end = "repeat":  index = k mod T              (the table is a period: scans repeat)

then ``k`` is incremented (saturating at 2^64 - 1: it never wraps back to 0). The time of the next step is
``t = k dt``. There are no run-time inputs, so nothing can fault: :attr:`~CommandTable.fault` is always False and
:attr:`~CommandTable.fault_count` always 0 (kept for the controllers' common interface).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as v
from .._contract import reject

#: The values of ``end``.
ENDS = ("hold", "repeat")

#: The step counter ``k`` saturates here (a 64-bit counter in the core).
K_MAX = 2**64 - 1

#: Config field names, in the order the checks are made (the first failure is reported).
FIELDS = ("table", "end", "dt")

_RULES = {
    "table": "T x W with T >= 1, W >= 1, every entry finite",
    "end": "one of " + ", ".join(repr(x) for x in ENDS),
    "dt": "finite, > 0, and 1/dt finite",
}


class CommandTable:
    r"""A fixed table of command rows played one per sample (Xu & Meckl, Fig. 8: the shaped feedforward and the
    nominal state, designed offline).

    See the module docstring for the indexing rule.

    Parameters
    ----------
    table : array_like, shape (T, W) or (T,)
        The rows, ``T >= 1``; a 1-D table is one column (``W = 1``). Every entry finite. The compiled core's
        binding caps the size (at most 65536 samples, ``W <= 8``); the reference takes any size.
    dt : float
        Sample period, s (finite, > 0, ``1/dt`` finite); used only for the time :attr:`t` ``= k dt``.
    end : {"hold", "repeat"}
        After the last row: hold it, or start again from the first.

    The types and shapes are checked first (an empty table, a table that is not 1-D or 2-D, an unknown ``end``),
    then the values in the order table, dt.

    Raises
    ------
    ValueError
        A parameter of the wrong shape or out of range; the message starts with its name and ``':'`` (a
        :class:`flexctl._contract.ConfigError` with ``.field`` and ``.status`` for a rejected value).
    TypeError
        A parameter of the wrong type.
    """

    def __init__(self, table, dt, end="hold"):
        tab = v.real_array(table, "table")
        if tab.ndim == 1:
            tab = tab.reshape(-1, 1)
        if tab.ndim != 2:
            raise ValueError(f"table: expected a 1-D or 2-D array, got shape {tab.shape}")
        if tab.shape[0] < 1 or tab.shape[1] < 1:
            raise ValueError(f"table: expected at least one row and one column, got shape {tab.shape}")
        a = v.real_array(dt, "dt")
        if a.ndim != 0:
            raise TypeError(f"dt: expected a real number, got an array of shape {a.shape}")
        dt = float(a)
        if not isinstance(end, str):
            raise TypeError(f"end: expected a string, got {type(end).__name__}")
        end = str.__str__(end)  # the string's own value: a subclass's __str__ or __eq__ decides nothing
        if end not in ENDS:
            raise reject("end", "OutOfRange", _RULES["end"], f"got {end!r}")

        if not np.all(np.isfinite(tab)):
            raise reject("table", "NotFinite", _RULES["table"])
        if not math.isfinite(dt):
            raise reject("dt", "NotFinite", _RULES["dt"])
        if not dt > 0.0:
            raise reject("dt", "OutOfRange", _RULES["dt"], f"got {dt!r}")
        if not math.isfinite(1.0 / dt):
            raise reject("dt", "NotFinite", _RULES["dt"], f"1/dt overflows for dt = {dt!r}")

        self._table = tab
        self._rows = tab.shape[0]
        self._repeat = end == "repeat"
        self._end = end
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        """Back to the first row: ``k = 0``."""
        self._k = 0

    def _index(self) -> int:
        k, t = self._k, self._rows
        return k % t if self._repeat else min(k, t - 1)

    def step(self) -> np.ndarray:
        """The row for this sample (shape (W,)); then ``k += 1``."""
        row = self._table[self._index()].copy()
        self._k = min(self._k + 1, K_MAX)
        return row

    def run(self, n) -> np.ndarray:
        """The next ``n`` steps' rows, shape (n, W)."""
        n = v.integer(n, "n", 0)
        out = np.empty((n, self._table.shape[1]))
        for i in range(n):
            out[i] = self.step()
        return out

    # -- read-only views ---------------------------------------------------------------------------------
    @property
    def config(self) -> dict:
        """The configuration in force, keyed by the Config field names (``table`` as a 2-D copy)."""
        return {"table": self._table.copy(), "end": self._end, "dt": self.dt}

    @property
    def k(self) -> int:
        """Steps since the last reset() (saturating, never wrapping)."""
        return self._k

    @property
    def t(self) -> float:
        """``k dt``: the time of the next step."""
        return self._k * self.dt

    @property
    def duration(self) -> float:
        """``rows * dt``, s: one pass through the table."""
        return self._rows * self.dt

    @property
    def index(self) -> int:
        """The row the next :meth:`step` outputs."""
        return self._index()

    @property
    def done(self) -> bool:
        """True with ``end="hold"`` once every row has been output (``k >= T``); always False with ``"repeat"``."""
        return (not self._repeat) and self._k >= self._rows

    @property
    def end(self) -> str:
        return self._end

    @property
    def rows(self) -> int:
        """``T``."""
        return self._rows

    @property
    def width(self) -> int:
        """``W``."""
        return self._table.shape[1]

    @property
    def fault(self) -> bool:
        """Always False (no run-time input can fault)."""
        return False

    @property
    def fault_count(self) -> int:
        """Always 0."""
        return 0

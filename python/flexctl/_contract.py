"""The configuration-rejection contract shared by the pure-Python implementations.

A rejected configuration raises :class:`ConfigError` (a :class:`ValueError`) whose message starts with the
name of the offending field, then ``':'``: ``f"{field}: {reason} ({rule})"``, the same format and the same
field names as the compiled core (``flexctl._core``). The reason texts are those of the core's ``Status``
codes, so the two messages read alike. ``err.field`` and ``err.status`` give the two parts programmatically.
"""

from __future__ import annotations

import math

#: Reason text of each status name (the compiled core's ``to_string(Status)``).
STATUS_TEXT = {
    "Ok": "ok",
    "NotFinite": "must be finite (and so must the quantities derived from it)",
    "OutOfRange": "out of range",
    "NotOrdered": "must be ascending (min < max)",
    "NotHurwitz": "must be a strictly Hurwitz polynomial",
    "Singular": "must be invertible (not singular or ill-conditioned)",
    "TooLong": "exceeds the compile-time capacity",
}


class ConfigError(ValueError):
    """A configuration field rejected for a reason (``status``, one of :data:`STATUS_TEXT`'s keys)."""

    def __init__(self, field: str, status: str, rule: str, detail: str = ""):
        self.field = field
        self.status = status
        self.rule = rule
        msg = f"{field}: {STATUS_TEXT[status]} ({rule})"
        if detail:
            msg += f"; {detail}"
        super().__init__(msg)


def reject(field: str, status: str, rule: str, detail: str = "") -> ConfigError:
    """The error to raise for ``field`` (``raise reject(...)``)."""
    return ConfigError(field, status, rule, detail)


def largest_power_of_two_at_most(q: float) -> float:
    """``2**floor(log2(q))`` for ``q > 0`` (exact, also for subnormal ``q``); 0 for ``q <= 0``; inf for inf."""
    if not q > 0.0:
        return 0.0
    if q == math.inf:
        return math.inf
    _, e = math.frexp(q)  # q = m 2^e, 0.5 <= m < 1
    return math.ldexp(1.0, e - 1)


COUNT_MAX = 2**32 - 1  # fault_count saturates here (a 32-bit counter in the core)


class Faults:
    """The fault flag and fault counter every reference reports, as the core does (``fault()``,
    ``fault_count()``): the subclass sets ``_fault`` and counts into ``_fault_count``, saturating at
    :data:`COUNT_MAX`."""

    _fault = False
    _fault_count = 0

    @property
    def fault(self) -> bool:
        """True when the last step faulted (its output was held)."""
        return self._fault

    @property
    def fault_count(self) -> int:
        """Faulted steps since the last reset (saturating at 2^32 - 1)."""
        return self._fault_count


"""The contract registry and its shared helpers, read by the generic tests (test_contract.py, test_extreme_tables.py,
test_decision_boundaries.py, test_bindings.py, test_reentrant_conversion.py, test_export.py, _export_cases.py).

A row (:class:`Row`) names the core class, its reference, a good configuration, how to feed it inputs and read its
outputs, its output limits, and the invalid configurations (each with the Config field the error must name). Each
controller's rows stand beside its core tests, as ``ROWS`` of tests/test_<stem>_core.py; ``REGISTRY`` is every
stem's rows in the order of ``flexctl._core.CONTROLLERS``, read from those modules when first asked for (they import
this module, so it cannot import them while it loads). A new controller gets every contract test (invalid configs,
fault semantics, core == reference, determinism, configure keeps the old config, safe before ``__init__``, no heap)
by the rows of its core test file.
"""

from __future__ import annotations

import importlib
import math
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

from flexctl import _core
from flexctl import _testing as testing
from flexctl.reference import TimeOptimalTrajectory as TrajectoryTwin

NAN, INF = math.nan, math.inf
MAX = sys.float_info.max  # "no limit": every real Config field is finite (an infinity is NotFinite)
VALUE, SHAPE = "value", "shape"  # value: the core's own check (validate() names it too); shape: the binding's


@dataclass(frozen=True)
class Row:
    """One controller in the contract registry."""

    id: str
    core: type
    reference: Callable[..., Any]
    good: dict
    #: (field the ValueError must start with, overrides of ``good``, VALUE or SHAPE, "both" or "core")
    invalid: tuple
    #: output bounds (lo, hi) for the good configuration, broadcastable to one output row
    limits: Callable[[dict], tuple]
    #: T steps of moderate random inputs (None: the controller has no run-time input)
    inputs: Callable[[np.random.Generator, int], Any] | None = None
    #: input of step i, as the positional arguments of step()
    args: Callable[[Any, int], tuple] = lambda inp, i: (inp[i],)
    #: the whole input record as the arguments of the core's batch run()
    batch: Callable[[Any], tuple] = lambda inp: (inp,)
    #: set entry positions of step i to value v (poisoning); pick picks the entry with the generator
    poison: Callable[[np.random.Generator, Any, int, float], None] | None = None
    #: outputs of T steps of an instance without inputs (trajectory): core and reference
    run_plain: Callable[[Any, int], np.ndarray] | None = None
    run_plain_ref: Callable[[Any, int], np.ndarray] | None = None
    #: positional arguments of every public method, to call them on an object without __init__
    method_args: dict = field(default_factory=dict)
    #: factory(impl, kwargs) for a controller whose constructor needs more than its Config (None: the class)
    factory: Callable[[str, dict], Any] | None = None

    def make(self, impl: str, **over):
        kw = dict(self.good, **over)
        if self.factory is not None:
            return self.factory(impl, kw)
        return (self.core if impl == "core" else self.reference)(**kw)


def out(v) -> np.ndarray:
    return np.atleast_1d(np.asarray(v, dtype=float))


def rel_err(a, b) -> float:
    """max |a - b| / max(1, |b|): the registry's core == reference measure (1e-12)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b)))) if a.size else 0.0


def scalar_poison(gen, x, i, v):
    x[i] = v


# -- shared by rows of several controllers and by other test files -----------------------------------------------
# the trajectory's twin made with the core's signature (test_time_optimal_trajectory_core's rows; test_contract)
def traj_reference(dt, **kw):
    return TrajectoryTwin(**kw, dt=dt)


# Everett tables (test_preisach_core's and test_cnia_core's rows)
def everett_table(gen, g: int, span: float = 1.5) -> np.ndarray:
    """A valid Everett table: random non-negative masses on every grid cell, summed (E_T = span)."""
    e = np.zeros((g, g))
    for k in range(g - 1):
        e[k + 1, k] = gen.uniform(0.0, 1.0)
    for d in range(2, g):
        for j in range(g - d):
            i = j + d
            e[i, j] = e[i - 1, j] + e[i, j + 1] - e[i - 1, j + 1] + gen.uniform(0.0, 2.0)
    return e * (span / e[g - 1, 0])


# the Preisach model that test_cnia_core's row inverts (test_export and test_extreme_tables build on it too)
CNIA_TABLE = everett_table(testing.rng(802), 24, span=2.0)
CNIA_MODEL = dict(everett=CNIA_TABLE, u_min=-1.0, u_max=2.0)


# -- the registry ----------------------------------------------------------------------------------------------------
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def example_of(stem: str) -> str:
    """The name ``NN_<stem>`` of the stem's example pair in examples/ (exactly one)."""
    names = sorted(p.stem for p in EXAMPLES.glob(f"[0-9][0-9]_{stem}.py"))
    assert len(names) == 1, f"{stem}: expected one examples/NN_{stem}.py, found {names}"
    return names[0]


def example_values(stem: str) -> dict[str, list[float]]:
    """Run the stem's Python example; each ``key=value`` it prints, as key -> its values over the lines."""
    proc = subprocess.run([sys.executable, str(EXAMPLES / f"{example_of(stem)}.py")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    out: dict[str, list[float]] = {}
    for k, val in re.findall(r"(\w+)=([^\s]+)", proc.stdout):
        out.setdefault(k, []).append(float(val))
    return out


def rows_of(stem: str) -> tuple[Row, ...]:
    """The contract rows of controller ``stem``: ``ROWS`` of tests/test_<stem>_core.py."""
    module = importlib.import_module(f"test_{stem}_core")
    rows = getattr(module, "ROWS", None)
    if rows is None:
        raise ImportError(f"tests/test_{stem}_core.py defines no ROWS (or is importing contract.REGISTRY itself)")
    return tuple(rows)


def registry() -> list[Row]:
    """Every controller's rows, in the order of ``flexctl._core.CONTROLLERS`` (made once, on first use)."""
    if "REGISTRY" not in globals():
        rows = []
        for stem, cls in _core.CONTROLLERS:
            own = rows_of(stem)
            assert own and all(r.core is cls for r in own), f"test_{stem}_core.ROWS: rows of {cls.__name__}"
            rows += own
        ids = [r.id for r in rows]
        assert len(set(ids)) == len(ids), ids
        globals().update(REGISTRY=rows, WITH_INPUTS=[r for r in rows if r.inputs is not None],
                         WITHOUT_INPUTS=[r for r in rows if r.inputs is None])
    return globals()["REGISTRY"]


def __getattr__(name: str):
    """``REGISTRY``, ``WITH_INPUTS`` (its rows with a run-time input) and ``WITHOUT_INPUTS``, made on first use."""
    if name in ("REGISTRY", "WITH_INPUTS", "WITHOUT_INPUTS"):
        registry()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def long_run_params(rows) -> list:
    """``rows`` as pytest params (id: the row's id) for the long contract runs: the first row of each core class in
    the fast tier, the other shapes of that class marked ``slow``."""
    first: dict[type, Row] = {}
    return [pytest.param(r, id=r.id, marks=() if first.setdefault(r.core, r) is r else pytest.mark.slow)
            for r in rows]


def check_before_init(class_name: str) -> int:
    """Call every public method and read every property of ``_core.<class_name>`` on an object made by
    ``cls.__new__(cls)`` (no ``__init__``): each must raise TypeError mentioning ``__init__``. Returns the count."""
    cls = getattr(_core, class_name)
    args = {}
    for r in registry():
        if r.core is cls:
            args.update(r.method_args)
            args.setdefault("configure", (cls.Config(**r.good),))
    names = [n for n in dir(cls) if not n.startswith("_") and n not in ("Config", "validate")]
    for name in names:
        obj = cls.__new__(cls)
        member = getattr(cls, name)
        try:
            if isinstance(member, property):
                getattr(obj, name)
            else:
                getattr(obj, name)(*args.get(name, ()))
        except TypeError as exc:
            assert "__init__" in str(exc), (name, str(exc))
        else:
            raise AssertionError(f"{class_name}.{name} did not raise on an object without __init__")
    return len(names)

"""The contract registry: one row per controller, read by the generic tests of test_contract.py.

A row names the core class, its reference, a good configuration, how to feed it inputs and read its
outputs, its output limits, and the invalid configurations (each with the Config field the error must
name). A new controller gets every contract test (invalid configs, fault semantics, core == reference,
determinism, configure keeps the old config, safe before ``__init__``, no heap) by adding its row here.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from flexctl import _core, reference
from flexctl import _testing as testing
from flexctl._contract import largest_power_of_two_at_most
from flexctl.trajectory import TimeOptimalTrajectory as TrajectoryTwin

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


# -- ImpulseShaper ---------------------------------------------------------------------------------------------------
SHAPER_GOOD = dict(amplitudes=[0.25, 0.5, 0.25], times=[0.0, 0.2503, 0.5006], dt=1e-3, rounding="split",
                   y_min=-3.0, y_max=3.0)


def shaper_inputs(gen, t):
    return 2.0 * testing.random_signal(gen, t)


def shaper_poison(gen, x, i, v):
    x[i] = v


SHAPER_INVALID = (
    ("dt", dict(dt=0.0), VALUE, "both"),
    ("dt", dict(dt=-1e-3), VALUE, "both"),
    ("dt", dict(dt=NAN), VALUE, "both"),
    ("dt", dict(dt=INF), VALUE, "both"),
    ("times", dict(dt=5e-324), VALUE, "both"),  # t / dt overflows
    ("amplitudes", dict(amplitudes=[], times=[]), SHAPE, "both"),
    ("amplitudes", dict(amplitudes=np.ones(129), times=np.zeros(129)), SHAPE, "both"),  # > 128 impulses
    ("amplitudes", dict(amplitudes=[1.0, NAN, 1.0]), VALUE, "both"),
    ("amplitudes", dict(amplitudes=[INF, 1.0, 1.0]), VALUE, "both"),
    ("amplitudes", dict(amplitudes=[1.0, -2.0, 1.0]), VALUE, "both"),  # zero sum
    ("amplitudes", dict(amplitudes=[1e308, 1e308, 1.0]), VALUE, "both"),  # the sum overflows
    ("times", dict(times=[0.0, -0.1, 0.2]), VALUE, "both"),
    ("times", dict(times=[0.2, 0.1, 0.3]), VALUE, "both"),  # descending
    ("times", dict(times=[0.0, NAN, 0.2]), VALUE, "both"),
    ("times", dict(times=[0.0, 0.1, INF]), VALUE, "both"),
    ("times", dict(times=[0.0, 0.1]), SHAPE, "both"),  # length mismatch
    ("times", dict(times=[0.0, 0.1, 100.0]), VALUE, "both"),  # 1e5 samples > 65535
    ("y_min", dict(y_min=1.0, y_max=0.0), VALUE, "both"),
    ("y_min", dict(y_min=0.5, y_max=0.5), VALUE, "both"),
    ("y_min", dict(y_min=NAN), VALUE, "both"),
    ("y_max", dict(y_max=NAN), VALUE, "both"),
    ("rounding", dict(rounding="floor"), SHAPE, "both"),
)

SHAPER = Row(
    id="impulse_shaper",
    core=_core.ImpulseShaper,
    reference=reference.ImpulseShaper,
    good=SHAPER_GOOD,
    invalid=SHAPER_INVALID,
    limits=lambda cfg: (cfg["y_min"], cfg["y_max"]),
    inputs=shaper_inputs,
    poison=shaper_poison,
    method_args={"step": (1.0,), "run": (np.ones(4),), "reset": (0.0,)},
)

# -- Smcpe -----------------------------------------------------------------------------------------------------------


def smcpe_good(m: int, n: int) -> dict:
    gen = testing.rng(100 * m + n)
    rows = [np.atleast_1d(np.poly(-gen.uniform(0.5, 5.0, n - 1)))[::-1][:-1] for _ in range(m)]
    return dict(dt=1e-3, surface=np.array(rows, dtype=float).reshape(m, n - 1), P=gen.uniform(0.5, 5.0, m),
                k=gen.uniform(0.1, 2.0, m), eps=gen.uniform(0.01, 0.5, m), B=np.eye(m) + 0.2 * gen.normal(size=(m, m)),
                u_min=-gen.uniform(0.5, 3.0, m), u_max=gen.uniform(0.5, 3.0, m))


def smcpe_inputs(m: int, n: int):
    def gen_inputs(gen, t):
        X = np.cumsum(0.002 * gen.normal(size=(t, m, n)), axis=0) + 0.01 * gen.normal(size=(t, m, n))
        XD = np.cumsum(0.002 * gen.normal(size=(t, m, n + 1)), axis=0)
        return X, XD
    return gen_inputs


def smcpe_poison(gen, inp, i, v):
    arr = inp[0] if gen.random() < 0.5 else inp[1]
    arr[i, int(gen.integers(0, arr.shape[1])), int(gen.integers(0, arr.shape[2]))] = v


def smcpe_invalid(m: int, n: int) -> tuple:
    g = smcpe_good(m, n)
    row = np.array(g["surface"][0]) if n > 1 else np.zeros(0)
    cases = [
        ("dt", dict(dt=0.0), VALUE, "both"),
        ("dt", dict(dt=-1e-3), VALUE, "both"),
        ("dt", dict(dt=NAN), VALUE, "both"),
        ("dt", dict(dt=INF), VALUE, "both"),
        ("dt", dict(dt=5e-324), VALUE, "both"),  # 1/dt overflows
        ("P", dict(P=-1.0), VALUE, "both"),
        ("P", dict(P=INF), VALUE, "both"),
        ("P", dict(P=NAN), VALUE, "both"),
        ("P", dict(P=np.ones(m + 1)), SHAPE, "both"),
        ("k", dict(k=-0.1), VALUE, "both"),
        ("k", dict(k=NAN), VALUE, "both"),
        ("eps", dict(eps=0.0), VALUE, "both"),
        ("eps", dict(eps=-1.0), VALUE, "both"),
        ("eps", dict(eps=INF), VALUE, "both"),
        ("eps", dict(eps=NAN), VALUE, "both"),
        ("eps", dict(eps=5e-324), VALUE, "both"),  # 1/eps overflows
        ("B", dict(B=np.zeros((m, m))), VALUE, "both"),
        ("B", dict(B=np.full((m, m), NAN)), VALUE, "both"),
        ("B", dict(B=np.full((m, m), INF)), VALUE, "both"),
        ("B", dict(B=np.full((m, m), 1e-320) + np.eye(m) * 1e-320), VALUE, "both"),  # B^-1 overflows
        ("u_min", dict(u_min=g["u_max"]), VALUE, "both"),  # u_min == u_max
        ("u_min", dict(u_min=g["u_max"] + 1.0), VALUE, "both"),
        ("u_min", dict(u_min=-INF), VALUE, "both"),
        ("u_max", dict(u_max=NAN), VALUE, "both"),
        ("u_max", dict(u_max=INF), VALUE, "both"),
        ("surface", dict(surface=np.zeros((m + 1, max(n - 1, 1)))), SHAPE, "both"),
    ]
    if m >= 2:
        b = np.ones((m, m))  # rank one
        cases.append(("B", dict(B=b), VALUE, "both"))
        b = np.eye(m)
        b[1] = b[0] * (1.0 + 1e-15)
        b[1, 1] = 1e-16
        cases.append(("B", dict(B=b), VALUE, "both"))  # ill-conditioned
    if n >= 2:
        for bad in (-1.0, 0.0, NAN, INF):
            r = row.copy()
            r[0] = bad
            cases.append(("surface", dict(surface=np.tile(r, (m, 1))), VALUE, "both"))
    if n == 4:
        cases.append(("surface", dict(surface=[10.0, 1.0, 1.0]), VALUE, "both"))  # positive but not Hurwitz
        cases.append(("surface", dict(surface=[1.0, 4.0, 6.0, 4.0]), SHAPE, "core"))  # N = 5 > 4
    if m == 1:
        cases.append(("B", dict(B=np.eye(4)), SHAPE, "core"))  # M = 4 > 3
    return tuple(cases)


def smcpe_row(m: int, n: int) -> Row:
    good = smcpe_good(m, n)
    return Row(
        id=f"smcpe_{m}x{n}",
        core=_core.Smcpe,
        reference=reference.Smcpe,
        good=good,
        invalid=smcpe_invalid(m, n),
        limits=lambda cfg: (np.asarray(cfg["u_min"]), np.asarray(cfg["u_max"])),
        inputs=smcpe_inputs(m, n),
        args=lambda inp, i: (inp[0][i], inp[1][i]),
        batch=lambda inp: (inp[0], inp[1]),
        poison=smcpe_poison,
        method_args={"step": (np.zeros((m, n)), np.zeros((m, n + 1))),
                     "run": (np.zeros((2, m, n)), np.zeros((2, m, n + 1))),
                     "step_into": (np.zeros(m), np.zeros((m, n)), np.zeros((m, n + 1))),
                     "set_input_matrix": (np.eye(m),),
                     "run_linear_plant": (np.eye(2), np.ones((2, m)), np.ones((m * n, 2)), np.zeros((2, m, n + 1)))},
    )


# -- MirrorDescentIsm ------------------------------------------------------------------------------------------------
# Storable input bound (the header mirror_descent_ism.hpp and the reference use the same definition): with
# MAX = sys.float_info.max and P2 the largest power of two <= q,
#   input_bound = min(P2(sqrt(MAX) / ((4 n) (1 + theta))), P2(MAX / (2 ((4 / theta + 1) + n (c1 + c2)))));
# a step faults when an input component is NaN or above it in magnitude, or when s or the unclamped u is not finite.
def mdism_input_bound(cfg: dict) -> float:
    p2 = largest_power_of_two_at_most
    n, theta = cfg.get("n", 3), cfg["theta"]
    quad = p2(math.sqrt(sys.float_info.max) / ((4.0 * n) * (1.0 + theta)))
    lin = p2(sys.float_info.max / (2.0 * ((4.0 / theta + 1.0) + n * (cfg["c1"] + cfg["c2"]))))
    return min(quad, lin)


def mdism_good(n: int, **over) -> dict:
    return dict(dict(dt=0.01, radius=0.5, theta=0.2, c0=0.5, c1=0.2, c2=0.1, rho=0.1, loss="l1", eps=0.0,
                     boundary=0.0, u_min=-5.0, u_max=5.0, n=n), **over)


def mdism_inputs(n: int, start: float):
    """Reference random walks; errors d1 with a persistent bias per axis (so zeta drifts and w = eta - zeta
    leaves the ball of radius 0.5 within ~50 steps) and initial errors of size `start` (inside or outside)."""
    def gen_inputs(gen, t):
        walk = lambda s: np.cumsum(s * gen.normal(size=(t, n)), axis=0)
        x1r, x2r, x2rd = walk(0.01), walk(0.01), 0.3 * gen.normal(size=(t, n))
        d1 = start * gen.normal(size=n) + gen.uniform(-0.3, 0.3, n) * np.minimum(1.0, np.arange(t)[:, None] / 20) + walk(0.01)
        d2 = start * gen.normal(size=n) + walk(0.02)
        return [x1r + d1, x2r + d2, x1r, x2r, x2rd]
    return gen_inputs


def mdism_poison(gen, inp, i, v):
    inp[int(gen.integers(0, 5))][i, int(gen.integers(0, inp[0].shape[1]))] = v


def mdism_invalid(n: int) -> tuple:
    return (
        ("dt", dict(dt=0.0), VALUE, "both"),
        ("dt", dict(dt=-1e-3), VALUE, "both"),
        ("dt", dict(dt=NAN), VALUE, "both"),
        ("dt", dict(dt=INF), VALUE, "both"),
        ("dt", dict(dt=5e-324), VALUE, "both"),  # 1/dt overflows
        ("radius", dict(radius=0.0), VALUE, "both"),
        ("radius", dict(radius=-1.0), VALUE, "both"),
        ("radius", dict(radius=NAN), VALUE, "both"),
        ("radius", dict(radius=INF), VALUE, "both"),
        ("theta", dict(theta=0.0), VALUE, "both"),
        ("theta", dict(theta=NAN), VALUE, "both"),
        ("theta", dict(theta=INF), VALUE, "both"),
        ("c0", dict(c0=-1.0), VALUE, "both"),
        ("c0", dict(c0=NAN), VALUE, "both"),
        ("c1", dict(c1=INF), VALUE, "both"),
        ("c2", dict(c2=-1e-300), VALUE, "both"),
        ("rho", dict(rho=NAN), VALUE, "both"),
        ("rho", dict(rho=-0.5), VALUE, "both"),
        ("loss", dict(loss="l2"), SHAPE, "both"),
        ("eps", dict(eps=-0.1), VALUE, "both"),
        ("eps", dict(eps=INF), VALUE, "both"),
        ("boundary", dict(boundary=-1.0), VALUE, "both"),
        ("boundary", dict(boundary=NAN), VALUE, "both"),
        ("u_min", dict(u_min=1.0, u_max=1.0), VALUE, "both"),
        ("u_min", dict(u_min=2.0, u_max=-2.0), VALUE, "both"),
        ("u_min", dict(u_min=NAN), VALUE, "both"),
        ("u_max", dict(u_max=NAN), VALUE, "both"),
        ("u_min", dict(u_min=INF, u_max=INF), VALUE, "both"),
        ("n", dict(n=0), SHAPE, "core"),
        ("n", dict(n=4), SHAPE, "core"),  # the binding instantiates n = 1..3
    )


def mdism_row(id: str, n: int, start: float, **over) -> Row:
    good = mdism_good(n, **over)
    zeros = tuple(np.zeros(n) for _ in range(5))
    return Row(
        id=id,
        core=_core.MirrorDescentIsm,
        reference=reference.MirrorDescentIsm,
        good=good,
        invalid=mdism_invalid(n) if n == 3 else (),
        limits=lambda cfg: (cfg["u_min"], cfg["u_max"]),
        inputs=mdism_inputs(n, start),
        args=lambda inp, i: tuple(a[i] for a in inp),
        batch=lambda inp: tuple(inp),
        poison=mdism_poison,
        method_args={"step": zeros, "run": tuple(np.zeros((2, n)) for _ in range(5))},
    )


MDISM_ROWS = [
    mdism_row("mirror_descent_ism_3", 3, 0.02),  # l1, exact Sign, starts inside the ball
    mdism_row("mirror_descent_ism_2_eps", 2, 1.0, loss="eps", eps=0.05, boundary=0.1, u_min=-MAX, u_max=MAX),  # outside
    mdism_row("mirror_descent_ism_1", 1, 0.3, u_min=-2.0, u_max=3.0),
]

# -- TimeOptimalTrajectory -------------------------------------------------------------------------------------------
TRAJ_GOOD = dict(distance=1.3, inertia=2.0, u_max=1.0, gamma=20.0, dt=1e-3, jerk_max=None)


def traj_reference(dt, **kw):
    return TrajectoryTwin(**kw, dt=dt)


def traj_run(obj, t):
    return np.asarray(obj.run(t))


def traj_run_ref(twin, t):
    return np.asarray(twin.sample(np.arange(t) * twin.dt))


TRAJ_INVALID = (
    ("distance", dict(distance=NAN), VALUE, "both"),
    ("distance", dict(distance=INF), VALUE, "both"),
    ("distance", dict(distance=-INF), VALUE, "both"),
    ("inertia", dict(inertia=0.0), VALUE, "both"),
    ("inertia", dict(inertia=-2.0), VALUE, "both"),
    ("inertia", dict(inertia=INF), VALUE, "both"),
    ("inertia", dict(inertia=NAN), VALUE, "both"),
    ("u_max", dict(u_max=0.0), VALUE, "both"),
    ("u_max", dict(u_max=-1.0), VALUE, "both"),
    ("u_max", dict(u_max=NAN), VALUE, "both"),
    ("u_max", dict(u_max=INF), VALUE, "both"),
    ("gamma", dict(gamma=-0.1), VALUE, "both"),
    ("gamma", dict(gamma=INF), VALUE, "both"),
    ("gamma", dict(gamma=NAN), VALUE, "both"),
    ("jerk_max", dict(jerk_max=0.0), SHAPE, "both"),  # 0 is "no limit" in C++: from Python that is None
    ("jerk_max", dict(jerk_max=-3.0), VALUE, "both"),
    ("jerk_max", dict(jerk_max=NAN), VALUE, "both"),
    ("jerk_max", dict(jerk_max=INF), VALUE, "both"),
    ("dt", dict(dt=0.0), VALUE, "core"),
    ("dt", dict(dt=-1e-3), VALUE, "core"),
    ("dt", dict(dt=NAN), VALUE, "core"),
    ("dt", dict(dt=INF), VALUE, "core"),
    # u_max / (gamma inertia) not a normal finite number: underflow, gamma inertia underflowing, overflowing
    ("u_max", dict(u_max=1e-300, inertia=1e300), VALUE, "both"),
    ("u_max", dict(inertia=1e-200, gamma=1e-200), VALUE, "both"),
    ("u_max", dict(distance=1e300, inertia=1e300, gamma=1e10), VALUE, "both"),
    # the plan cannot reproduce the move at this scale (positions would leave [0, D] by 1e68 x D)
    ("distance", dict(distance=1e-300, inertia=3.79e145, u_max=2.77e152, gamma=2.9e-122, dt=2.18e-180,
                      jerk_max=1.797e308), VALUE, "both"),
)

TRAJECTORY = Row(
    id="time_optimal_trajectory",
    core=_core.TimeOptimalTrajectory,
    reference=traj_reference,
    good=TRAJ_GOOD,
    invalid=TRAJ_INVALID,
    limits=lambda cfg: (min(0.0, cfg["distance"]), max(0.0, cfg["distance"])),
    run_plain=traj_run,
    run_plain_ref=traj_run_ref,
    method_args={"sample": (3,), "run": (4,)},
)

TRAJECTORY_JERK = Row(
    id="time_optimal_trajectory_jerk",
    core=_core.TimeOptimalTrajectory,
    reference=traj_reference,
    good=dict(TRAJ_GOOD, jerk_max=0.7),
    invalid=(),
    limits=TRAJECTORY.limits,
    run_plain=traj_run,
    run_plain_ref=traj_run_ref,
)


# -- Preisach and Cnia -----------------------------------------------------------------------------------------------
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


PREISACH_TABLE = everett_table(testing.rng(801), 32)
PREISACH_GOOD = dict(everett=PREISACH_TABLE, u_min=-1.0, u_max=2.0, max_memory=8)


def with_entry(i, j, v, table=PREISACH_TABLE):
    t = table.copy()
    t[i, j] = v
    return t


def preisach_inputs(gen, t):
    """Nested loops of every size (the memory of 8 fills and merges), and excursions past both ends."""
    phase = np.cumsum(gen.normal(0.0, 0.15, t))
    return 0.5 + 1.7 * np.sin(phase) * (0.3 + 0.7 * np.abs(np.sin(0.01 * np.arange(t)))) + 0.05 * gen.normal(size=t)


def scalar_poison(gen, x, i, v):
    x[i] = v


PREISACH_INVALID = (
    ("everett", dict(everett=PREISACH_TABLE[:1, :1]), VALUE, "both"),  # G = 1
    ("everett", dict(everett=np.zeros((3, 4))), SHAPE, "both"),
    ("everett", dict(everett=np.zeros(5)), SHAPE, "both"),
    ("everett", dict(everett=np.subtract.outer(np.arange(129.0), np.arange(129.0)).clip(0.0) ** 2), SHAPE, "both"),
    ("everett", dict(everett=with_entry(7, 3, NAN)), VALUE, "both"),
    ("everett", dict(everett=with_entry(31, 0, INF)), VALUE, "both"),
    ("everett", dict(everett=with_entry(5, 5, 1e-9)), VALUE, "both"),  # diagonal not 0
    ("everett", dict(everett=-PREISACH_TABLE), VALUE, "both"),  # E_T < 0
    ("everett", dict(everett=with_entry(13, 12, -1e-3)), VALUE, "both"),  # negative diagonal half-cell
    ("everett", dict(everett=with_entry(20, 4, PREISACH_TABLE[20, 4] - 0.1)), VALUE, "both"),  # not monotone
    ("u_min", dict(u_min=NAN), VALUE, "both"),
    ("u_min", dict(u_min=-INF), VALUE, "both"),
    ("u_max", dict(u_max=INF), VALUE, "both"),
    ("u_max", dict(u_max=NAN), VALUE, "both"),
    ("u_min", dict(u_min=2.0), VALUE, "both"),  # u_min == u_max
    ("u_min", dict(u_min=3.0), VALUE, "both"),
    ("u_max", dict(u_min=-1.5e308, u_max=1.5e308), VALUE, "both"),  # the grid step overflows
    ("max_memory", dict(max_memory=1), VALUE, "both"),
    ("max_memory", dict(max_memory=65), VALUE, "both"),
)

PREISACH = Row(
    id="preisach",
    core=_core.Preisach,
    reference=reference.Preisach,
    good=PREISACH_GOOD,
    invalid=PREISACH_INVALID,
    limits=lambda cfg: (-cfg["everett"][-1, 0], cfg["everett"][-1, 0]),
    inputs=preisach_inputs,
    poison=scalar_poison,
    method_args={"apply": (0.5,), "step": (0.5,), "trial": (0.5,), "run": (np.zeros(4),), "reset": (0.0,)},
)

CNIA_TABLE = everett_table(testing.rng(802), 24, span=2.0)
CNIA_MODEL = dict(everett=CNIA_TABLE, u_min=-1.0, u_max=2.0)


def cnia_make(impl: str, kw: dict):
    model = (_core.Preisach if impl == "core" else reference.Preisach)(**CNIA_MODEL)
    return (_core.Cnia if impl == "core" else reference.Cnia)(model, **kw)


def cnia_inputs(gen, t):
    """Random desired outputs over the reachable range and a little past it (saturation)."""
    return 2.0 * gen.uniform(-1.05, 1.05, t)


CNIA_INVALID = (
    ("eps", dict(eps=-1e-3, rel_eps=None), VALUE, "both"),
    ("eps", dict(eps=NAN, rel_eps=None), VALUE, "both"),
    ("eps", dict(eps=INF, rel_eps=None), VALUE, "both"),
    ("eps", dict(eps=0.0, rel_eps=None), VALUE, "both"),  # eps <= 0 (and no rel_eps)
    ("rel_eps", dict(rel_eps=-0.1), VALUE, "both"),
    ("rel_eps", dict(rel_eps=NAN), VALUE, "both"),
    ("rel_eps", dict(rel_eps=INF), VALUE, "both"),
    ("eps", dict(rel_eps=0.0), VALUE, "both"),  # a zero tolerance
    ("max_iterations", dict(max_iterations=0), VALUE, "both"),
    ("max_iterations", dict(max_iterations=201), VALUE, "both"),
    ("eps", dict(eps=1e-3, rel_eps=0.01), SHAPE, "both"),  # both given
)

CNIA = Row(
    id="cnia",
    core=_core.Cnia,
    reference=reference.Cnia,
    good=dict(eps=None, rel_eps=0.002, max_iterations=60),
    invalid=CNIA_INVALID,
    limits=lambda cfg: (CNIA_MODEL["u_min"], CNIA_MODEL["u_max"]),
    inputs=cnia_inputs,
    poison=scalar_poison,
    method_args={"step": (0.0,), "run": (np.zeros(4),), "reset": (0.0,)},
    factory=cnia_make,
)


# -- RepetitiveLearningSmc -------------------------------------------------------------------------------------------
# A short period (P = 1000 steps: 3000 steps are 3 periods), 20 hats, a 40-point support, three different axes.
RLSMC_GOOD = dict(dt=1e-3, period=1.0, n_shapes=20, alpha=5, kernel_slope=10.0, Lambda=[30.0, 20.0, 10.0],
                  Gamma=[30.0, 5.0, 0.0], Q=[1.0, 0.5, 2.0], K=[100.0, 350.0, 380.0], K_L=[150.0, 850.0, 950.0],
                  delta=[0.01, 0.05, 0.1], u_min=[-50.0, -40.0, -30.0], u_max=[50.0, 60.0, 30.0],
                  integral_limit=[MAX, 0.05, 1.0])


def rlsmc_inputs(gen, t):
    return 0.01 * gen.normal(size=(t, 3)), 0.1 * gen.normal(size=(t, 3))


def rlsmc_poison(gen, inp, i, v):
    inp[int(gen.integers(0, 2))][i, int(gen.integers(0, 3))] = v


RLSMC_INVALID = (
    ("dt", dict(dt=0.0), VALUE, "both"),
    ("dt", dict(dt=-1e-3), VALUE, "both"),
    ("dt", dict(dt=NAN), VALUE, "both"),
    ("dt", dict(dt=INF), VALUE, "both"),
    ("period", dict(period=NAN), VALUE, "both"),
    ("period", dict(period=INF), VALUE, "both"),
    ("period", dict(period=0.0), VALUE, "both"),
    ("period", dict(period=1.0005), VALUE, "both"),  # 1000.5 steps
    ("period", dict(dt=5e-324), VALUE, "both"),  # T / dt overflows
    ("n_shapes", dict(n_shapes=1), VALUE, "both"),
    ("n_shapes", dict(n_shapes=-3), VALUE, "both"),
    ("n_shapes", dict(n_shapes=513), VALUE, "both"),  # > MaxShapes
    ("alpha", dict(alpha=0), VALUE, "both"),
    ("alpha", dict(alpha=3), VALUE, "both"),  # 1000 % 3 != 0
    ("alpha", dict(alpha=1, period=10.0), VALUE, "both"),  # L = 10000 > MaxGrid
    ("kernel_slope", dict(kernel_slope=0.0), VALUE, "both"),
    ("kernel_slope", dict(kernel_slope=NAN), VALUE, "both"),
    ("kernel_slope", dict(kernel_slope=1.5), VALUE, "both"),  # span 2/m > T
    ("Lambda", dict(Lambda=-1.0), VALUE, "both"),
    ("Lambda", dict(Lambda=[1.0, 2.0]), SHAPE, "both"),  # 2 entries, Axes = 3
    ("Gamma", dict(Gamma=[1.0, NAN, 1.0]), VALUE, "both"),
    ("Q", dict(Q=-0.5), VALUE, "both"),
    ("K", dict(K=INF), VALUE, "both"),
    ("K_L", dict(K_L=[1.0, -1.0, 1.0]), VALUE, "both"),
    ("delta", dict(delta=0.0), VALUE, "both"),
    ("delta", dict(delta=NAN), VALUE, "both"),
    ("u_min", dict(u_min=[50.0, -40.0, -30.0]), VALUE, "both"),  # u_min == u_max
    ("u_min", dict(u_min=NAN), VALUE, "both"),
    ("u_max", dict(u_max=INF), VALUE, "both"),
    ("integral_limit", dict(integral_limit=0.0), VALUE, "both"),
    ("integral_limit", dict(integral_limit=NAN), VALUE, "both"),
    ("K", dict(K=np.ones(4)), SHAPE, "core"),  # Axes = 4 > 3
)

RLSMC = Row(
    id="repetitive_learning_smc_3x20",
    core=_core.RepetitiveLearningSmc,
    reference=reference.RepetitiveLearningSmc,
    good=RLSMC_GOOD,
    invalid=RLSMC_INVALID,
    limits=lambda cfg: (np.asarray(cfg["u_min"]), np.asarray(cfg["u_max"])),
    inputs=rlsmc_inputs,
    args=lambda inp, i: (inp[0][i], inp[1][i]),
    batch=lambda inp: (inp[0], inp[1]),
    poison=rlsmc_poison,
    method_args={"step": (np.zeros(3), np.zeros(3)), "run": (np.zeros((2, 3)), np.zeros((2, 3))),
                 "reset": (False,), "seek": (5,)},
)


# -- StateFeedback ---------------------------------------------------------------------------------------------------
# A contracting innovation loop by construction: A = N + L C (+ B K with unbounded u), ||N||_inf <= 0.8, so that a
# huge-but-storable y (or x_ref) accepted on one step is forgotten geometrically and the next moderate step never
# pushes the estimate past the storable bound sqrt(max) / 64 (the fault rule of the header and of the reference).
def sf_good(nx: int, nu: int, ny: int, seed: int, limits: tuple) -> dict:
    gen = testing.rng(seed)
    n = gen.uniform(-1.0, 1.0, (nx, nx))
    n *= 0.8 / np.max(np.sum(np.abs(n), axis=1))
    B, C = gen.normal(size=(nx, nu)), gen.normal(size=(ny, nx))
    K, L = 0.5 * gen.normal(size=(nu, nx)), 0.3 * gen.normal(size=(nx, ny))
    A = n + L @ C + (B @ K if limits[1] == MAX else 0.0)
    squeeze = lambda m: m.ravel() if 1 in m.shape else m  # NU = 1 / NY = 1 passed as 1-D vectors
    return dict(A=A, B=squeeze(B) if nu == 1 else B, C=squeeze(C) if ny == 1 else C, K=squeeze(K) if nu == 1 else K,
                L=squeeze(L) if ny == 1 else L, u_min=limits[0], u_max=limits[1])


def sf_inputs(nx: int, nu: int, ny: int):
    def gen_inputs(gen, t):
        y = np.cumsum(0.05 * gen.normal(size=(t, ny)), axis=0) + 0.01 * gen.normal(size=(t, ny))
        xr = np.cumsum(0.02 * gen.normal(size=(t, nx)), axis=0)
        uff = 0.5 * gen.normal(size=(t, nu))
        return [y, xr, uff]
    return gen_inputs


def sf_poison(gen, inp, i, v):
    a = inp[int(gen.integers(0, 3))]
    a[i, int(gen.integers(0, a.shape[1]))] = v


def sf_invalid(good: dict) -> tuple:
    nx = good["A"].shape[0]
    def with_entry(name, v):
        m = np.array(good[name], dtype=float)
        m.flat[m.size // 2] = v
        return {name: m}
    return (
        ("A", with_entry("A", NAN), VALUE, "both"),
        ("A", with_entry("A", INF), VALUE, "both"),
        ("A", with_entry("A", -1e153), VALUE, "both"),  # above sqrt(max) / 64 = 2.09e152
        ("B", with_entry("B", NAN), VALUE, "both"),
        ("C", with_entry("C", -INF), VALUE, "both"),
        ("K", with_entry("K", 1e300), VALUE, "both"),
        ("L", with_entry("L", NAN), VALUE, "both"),
        ("u_min", dict(u_min=1.0, u_max=1.0), VALUE, "both"),
        ("u_min", dict(u_min=3.0, u_max=-3.0), VALUE, "both"),
        ("u_min", dict(u_min=NAN), VALUE, "both"),
        ("u_max", dict(u_max=NAN), VALUE, "both"),
        ("u_min", dict(u_min=INF, u_max=INF), VALUE, "both"),
        ("A", dict(A=np.ones((nx, nx - 1))), SHAPE, "both"),  # not square
        ("B", dict(B=np.ones(nx + 1)), SHAPE, "both"),
        ("C", dict(C=np.ones((1, nx + 1))), SHAPE, "both"),
        ("K", dict(K=np.ones((2, nx))), SHAPE, "both"),  # NU = 1 from B
        ("L", dict(L=np.ones((nx, 2))), SHAPE, "both"),  # NY = 1 from C
        ("A", dict(A=np.eye(9)), SHAPE, "core"),  # the binding's capacity: nx <= 8
        ("B", dict(B=np.ones((nx, 3))), SHAPE, "core"),  # nu <= 2
        ("C", dict(C=np.ones((3, nx))), SHAPE, "core"),  # ny <= 2
    )


def sf_row(id: str, nx: int, nu: int, ny: int, seed: int, limits: tuple) -> Row:
    good = sf_good(nx, nu, ny, seed, limits)
    return Row(
        id=id,
        core=_core.StateFeedback,
        reference=reference.StateFeedback,
        good=good,
        invalid=sf_invalid(good) if nu == 1 and ny == 1 else (),
        limits=lambda cfg: (cfg["u_min"], cfg["u_max"]),
        inputs=sf_inputs(nx, nu, ny),
        args=lambda inp, i: tuple(a[i] for a in inp),
        batch=lambda inp: tuple(inp),
        poison=sf_poison,
        method_args={"step": (np.zeros(ny), np.zeros(nx), np.zeros(nu)),
                     "step_state": (np.zeros(nx), np.zeros(nx), np.zeros(nu)),
                     "run": (np.zeros((2, ny)), np.zeros((2, nx)), np.zeros((2, nu))), "reset": (None,)},
    )


STATE_FEEDBACK = [
    sf_row("state_feedback_4", 4, 1, 1, 1101, (-2.0, 2.0)),  # the bench shape: nx = 4, nu = ny = 1, observer form
    sf_row("state_feedback_3x2x2", 3, 2, 2, 1102, (-MAX, MAX)),
]

# -- CommandTable ----------------------------------------------------------------------------------------------------
CT_TABLE = np.column_stack([np.sin(np.linspace(0.0, k + 1.0, 300)) * (k + 1) for k in range(5)])
CT_GOOD = dict(table=CT_TABLE, dt=2e-4, end="hold")


def ct_run(obj, t):
    return np.asarray(obj.run(t)).reshape(t, -1)


CT_INVALID = (
    ("table", dict(table=np.where(np.arange(15).reshape(3, 5) == 7, NAN, 1.0)), VALUE, "both"),
    ("table", dict(table=[[1.0, INF], [0.0, 0.0]]), VALUE, "both"),
    ("table", dict(table=[-INF]), VALUE, "both"),
    ("table", dict(table=np.zeros((0, 5))), SHAPE, "both"),  # empty
    ("table", dict(table=np.zeros(65537)), SHAPE, "core"),  # more rows than the binding's capacity, 65536
    ("table", dict(table=np.zeros((2, 2, 2))), SHAPE, "both"),
    ("table", dict(table=np.zeros((4, 9))), SHAPE, "core"),  # the binding's widths: 1..8
    ("end", dict(end="loop"), SHAPE, "both"),
    ("dt", dict(dt=0.0), VALUE, "both"),
    ("dt", dict(dt=-1e-3), VALUE, "both"),
    ("dt", dict(dt=NAN), VALUE, "both"),
    ("dt", dict(dt=INF), VALUE, "both"),
    ("dt", dict(dt=5e-324), VALUE, "both"),  # 1/dt overflows
)

COMMAND_TABLE = [
    Row(id="command_table_5", core=_core.CommandTable, reference=reference.CommandTable, good=CT_GOOD,
        invalid=CT_INVALID, limits=lambda cfg: (np.min(cfg["table"]), np.max(cfg["table"])), run_plain=ct_run,
        run_plain_ref=ct_run, method_args={"run": (4,)}),
    Row(id="command_table_1_repeat", core=_core.CommandTable, reference=reference.CommandTable,
        good=dict(table=np.cos(np.arange(37) * 0.3), dt=1e-3, end="repeat"), invalid=(),
        limits=lambda cfg: (np.min(cfg["table"]), np.max(cfg["table"])), run_plain=ct_run, run_plain_ref=ct_run),
]


REGISTRY: list[Row] = [SHAPER, smcpe_row(1, 1), smcpe_row(1, 4), smcpe_row(2, 3), smcpe_row(3, 2), *MDISM_ROWS,
                       TRAJECTORY, TRAJECTORY_JERK, PREISACH, CNIA, RLSMC]
REGISTRY += [*STATE_FEEDBACK, *COMMAND_TABLE]
WITH_INPUTS = [r for r in REGISTRY if r.inputs is not None]
WITHOUT_INPUTS = [r for r in REGISTRY if r.inputs is None]


def check_before_init(class_name: str) -> int:
    """Call every public method and read every property of ``_core.<class_name>`` on an object made by
    ``cls.__new__(cls)`` (no ``__init__``): each must raise TypeError mentioning ``__init__``. Returns the count."""
    cls = getattr(_core, class_name)
    args = {}
    for r in REGISTRY:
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

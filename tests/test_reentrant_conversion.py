"""Arguments whose conversion runs Python that calls back into the object (issue: nothing a caller does may crash it).

Converting an argument can run arbitrary Python: ``__array__``, a sequence's ``__getitem__``, an integer subclass's
``__index__``. That Python may reconfigure the very object whose method is converting it (to other sizes), reset it,
run it, re-run ``__init__``, drop every other reference to it, or resize an array the call already looked at. For
every row of the contract registry and every public method that takes arguments, each such call-back gives a clean
exception or a result computed wholly under one configuration; the object stays usable and its configuration is
the one it had. tests/test_sanitizers.py runs this module again on the ASan + UBSan build of ``_core``, where a
read of freed memory aborts.
"""

from __future__ import annotations

import gc

import numpy as np
import pytest
from contract import REGISTRY, Row

from flexctl import _core

ACTIONS = ("configure", "reset", "run", "init", "delete")
CARRIERS = ("array", "sequence", "index")


def _configs_of_other_size(row: Row) -> object:
    """A Config of row's class, of other sizes when the registry has such a row (else the same sizes)."""
    for other in REGISTRY:
        if other.core is row.core and other.id != row.id and other.factory is None and row.factory is None:
            return row.core.Config(**other.good)
    return row.core.Config(**row.good)


def _fresh(args: tuple) -> tuple:
    return tuple(np.array(a, copy=True) if isinstance(a, np.ndarray) else a for a in args)


def _methods(row: Row) -> list[tuple[str, tuple]]:
    """(name, arguments) of every public method of row.core that takes arguments (from row.method_args)."""
    cls = row.core
    out = []
    for name in sorted(dir(cls)):
        member = getattr(cls, name)
        if name.startswith("_") or name in ("Config", "validate") or isinstance(member, property):
            continue
        args = (_core_config(row),) if name == "configure" else row.method_args.get(name, ())
        if args:
            out.append((name, args))
    return out


def _core_config(row: Row):
    return row.core.Config(**row.good) if row.factory is None else row.make("core").config


#: one row per core class (its first: the call-backs reconfigure it to the sizes of another row of its class)
ROWS = list({row.core: row for row in reversed(REGISTRY)}.values())[::-1]
CASES = [(row, name, args, pos) for row in ROWS for name, args in _methods(row) for pos in range(len(args))
         if type(args[pos]).__name__ != "Config"]  # a Config argument converts nothing


def _case_id(case) -> str:
    row, name, _, pos = case
    return f"{row.id}-{name}-{pos}"


class CallBack:
    """Runs `action` once, from inside the conversion of `value` (carried by __array__, __getitem__ or __index__)."""

    def __init__(self, action, value):
        self.action, self.value, self.ran, self.raised = action, value, False, None

    def fire(self):
        if not self.ran:
            self.ran = True
            try:
                self.action()
            except Exception as exc:  # noqa: BLE001 - what the call-back met is recorded, the conversion goes on
                self.raised = exc


def carry(carrier: str, cb: CallBack):
    v = cb.value
    if carrier == "array":
        class ViaArray:
            def __array__(self, dtype=None, copy=None):
                cb.fire()
                return np.asarray(v, dtype=dtype)
        return ViaArray()
    if carrier == "sequence":
        a = np.asarray(v)

        class ViaSequence:
            def __len__(self):
                return len(a)

            def __getitem__(self, i):
                cb.fire()
                return a.tolist()[i]
        return ViaSequence() if a.ndim >= 1 else None
    if carrier == "index":
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
            return None

        class ViaIndex(np.int64):
            def __index__(self):
                cb.fire()
                return int(v)
        return ViaIndex(v)
    raise AssertionError(carrier)


def _action(row: Row, holder: list, action: str):
    if action == "configure":
        other = _configs_of_other_size(row)
        return lambda: holder[0].configure(other)
    if action == "reset":
        return lambda: holder[0].reset()
    if action == "run":
        run_args = row.method_args.get("run")
        return None if run_args is None else (lambda: holder[0].run(*_fresh(run_args)))
    if action == "init":
        return None if row.factory is not None else (lambda: holder[0].__init__(**row.good))
    if action == "delete":
        def drop():
            holder.clear()
            gc.collect()
        return drop
    raise AssertionError(action)


def _snapshot(obj) -> list:
    cfg = obj.config
    return [np.asarray(getattr(cfg, n), dtype=object) for n in dir(cfg) if not n.startswith("_")]


@pytest.mark.parametrize("carrier", CARRIERS)
@pytest.mark.parametrize("action", ACTIONS)
@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_a_conversion_that_calls_back_never_crashes(case, action, carrier):
    row, name, args, pos = case
    obj = row.make("core")
    holder = [obj]
    act = _action(row, holder, action)
    cb = CallBack(act or (lambda: None), args[pos])
    evil = carry(carrier, cb)
    if act is None or evil is None:
        return  # this carrier cannot hold this argument, or the class has no run(): nothing to call back
    plain = getattr(obj, name)(*_fresh(args)) if name != "configure" else None
    before = _snapshot(obj)
    call_args = list(_fresh(args))
    call_args[pos] = evil
    method = getattr(obj, name)
    del obj
    try:
        result = method(*call_args)
    except (RuntimeError, TypeError, ValueError) as exc:
        result = exc
    if not cb.ran:  # an argument taken only as it is (step_into's out): refused before anything ran
        assert isinstance(result, TypeError), result
        return
    if action in ("configure", "reset", "run"):
        # the object is held by the call: the call-back is refused with a clean error, and nothing changed
        assert isinstance(cb.raised, RuntimeError) and "in use" in str(cb.raised), cb.raised
    if holder:
        obj = holder[0]
        assert [a.tolist() for a in _snapshot(obj)] == [a.tolist() for a in before]
        again = getattr(obj, name)(*_fresh(args)) if name != "configure" else None  # still usable
        if plain is not None and not isinstance(result, Exception) and isinstance(plain, np.ndarray):
            assert np.shape(result) == np.shape(plain) == np.shape(again)  # computed under the one configuration
    del method
    gc.collect()


CASES_2 = [(row, name, args, pos) for row, name, args, pos in CASES
           if pos > 0 and any(isinstance(a, np.ndarray) and a.size for a in args[:pos])]


@pytest.mark.parametrize("how", ("resize", "reshape"))
@pytest.mark.parametrize("case", CASES_2, ids=[_case_id(c) for c in CASES_2])
def test_a_conversion_that_resizes_an_earlier_argument(case, how):
    """A later argument's conversion resizes (freeing its buffer) or reshapes (freeing numpy's copy of its shape)
    an array the call has already looked at: a clean ValueError naming that array, or a result from its old
    contents, never a read of freed memory."""
    row, name, args, pos = case
    obj = row.make("core")
    call_args = list(_fresh(args))
    first = next(i for i, a in enumerate(call_args[:pos]) if isinstance(a, np.ndarray) and a.size)
    victim = call_args[first]

    def attack():
        if how == "resize":
            victim.resize(victim.size * 64 + 4096, refcheck=False)
        else:
            victim.shape = victim.shape[::-1] if victim.ndim > 1 else (victim.size, 1)

    cb = CallBack(attack, args[pos])
    call_args[pos] = carry("array", cb)
    try:
        getattr(obj, name)(*call_args)
    except (RuntimeError, TypeError, ValueError) as exc:
        assert cb.raised is None, cb.raised
        assert isinstance(exc, (ValueError, TypeError)) and ":" in str(exc), exc
    assert cb.ran and cb.raised is None, cb.raised
    getattr(obj, name)(*_fresh(args))  # still usable


def test_the_issue_reproducer_is_refused():
    """The reproducer of the issue: step() of a 1 x 2 Smcpe whose x reconfigures it to 3 x 1."""
    smc = _core.Smcpe(dt=1e-3, surface=[[20.0, 5.0]], P=[10.0], k=[5.0], eps=[0.1], B=[[1.0]], u_min=[-10.0],
                      u_max=[10.0])
    other = _core.Smcpe.Config(1e-3, [[2.0]] * 3, [1.0] * 3, [1.0] * 3, [0.1] * 3, np.eye(3), [-1.0] * 3, [1.0] * 3)

    class Evil:
        def __array__(self, dtype=None, copy=None):
            smc.configure(other)
            return np.array([0.1, 0.2, 0.3])

    with pytest.raises(RuntimeError, match="^Smcpe: in use"):
        smc.step(Evil(), np.zeros(4))
    assert smc.M == 1 and smc.N == 3
    assert smc.step(np.zeros(3), np.zeros(4)).shape == (1,)


def test_state_feedback_run_whose_argument_grows_the_state():
    """The issue's segmentation fault: StateFeedback.run whose third argument's conversion reconfigures nx 1 -> 8
    while the first, a (T, 1) record, is already read."""
    small = next(r for r in REGISTRY if r.core is _core.StateFeedback)
    big = max((r for r in REGISTRY if r.core is _core.StateFeedback), key=lambda r: np.shape(r.good["A"])[0])
    sf = small.make("core")
    y, xr, uff = _fresh(small.method_args["run"])

    class Evil:
        def __array__(self, dtype=None, copy=None):
            sf.configure(_core.StateFeedback.Config(**big.good))
            return np.asarray(uff)

    with pytest.raises(RuntimeError, match="^StateFeedback: in use"):
        sf.run(y, xr, Evil())
    assert sf.config.A.shape == np.shape(small.good["A"])


def test_cnia_model_reconfigured_while_converting():
    """Cnia holds its Preisach model: a conversion of f_d may retune the model before the step (the step then runs
    wholly under the new table) but not reconfigure the Cnia itself; dropping every other reference to the model
    keeps it alive."""
    e = np.array([[0, 0, 0], [2, 0, 0], [6, 1, 0]], float)
    model = _core.Preisach(e, -1.0, 1.0)
    inv = _core.Cnia(model, rel_eps=1e-6)
    e2 = np.array([[0, 0, 0, 0], [3, 0, 0, 0], [8, 2, 0, 0], [14, 6, 1, 0]], float)

    class Retune:
        def __array__(self, dtype=None, copy=None):
            model.configure(_core.Preisach.Config(e2, -1.0, 1.0))
            return np.asarray(0.5)

    u = inv.step(Retune())
    assert inv.model.config.everett.shape == (4, 4)
    assert abs(inv.model.output - 0.5) <= inv.tolerance and np.isfinite(u)

    class Drop:
        def __array__(self, dtype=None, copy=None):
            nonlocal model
            model = None
            gc.collect()
            return np.asarray(-0.5)

    assert np.isfinite(inv.step(Drop()))
    assert abs(inv.model.output + 0.5) <= inv.tolerance

    class Run:
        def __array__(self, dtype=None, copy=None):
            inv.model.run(np.zeros(3))
            return np.array([0.25])

    with pytest.raises(RuntimeError, match="^Preisach: in use"):
        inv.run(Run())


def test_every_registry_class_has_call_back_cases():
    """A controller added to the registry is covered here through its first row's method_args: every core class
    has cases, and every public method of it that takes arguments has arguments to be called with."""
    assert {r.core for r in REGISTRY} == {row.core for row, *_ in CASES}
    for row in ROWS:
        for name in dir(row.core):
            member = getattr(row.core, name)
            if name.startswith("_") or name in ("Config", "validate", "configure") or isinstance(member, property):
                continue
            sig = member.__doc__.splitlines()[0]  # pybind11's "name(self: object, x: object, ...) -> ..."
            params = [p for p in sig[sig.index("(") + 1:sig.index(")")].split(",")[1:] if p.strip()]
            if params:
                assert row.method_args.get(name), (row.id, name, sig)


def test_cnia_configure_while_its_model_is_held_changes_nothing():
    """Cnia.configure takes its model first: refused (RuntimeError) while another call holds the model, with the
    Cnia's own configuration left as it was."""
    e = np.array([[0, 0, 0], [2, 0, 0], [6, 1, 0]], float)
    model = _core.Preisach(e, -1.0, 1.0)
    inv = _core.Cnia(model, rel_eps=1e-3)
    before = inv.config.eps, inv.config.rel_eps
    seen = []

    class Retune:
        def __array__(self, dtype=None, copy=None):
            try:
                inv.configure(_core.Cnia.Config(eps=0.0123))
            except RuntimeError as exc:
                seen.append(str(exc))
            return np.asarray(0.5)

    model.apply(Retune())
    assert seen and seen[0].startswith("Preisach: in use")
    assert (inv.config.eps, inv.config.rel_eps) == before

"""flexctl._core.CommandTable from Python: hold and repeat playback against index = min(k, T - 1) and k mod T for
every width the binding instantiates, t = k dt, done, step() == run(), reset, the width chosen at configure (the old
table kept on a rejection), argument errors naming the parameter, and core == reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from contract import INF, NAN, SHAPE, VALUE, Row, example_values

from flexctl import _core, reference
from flexctl import _testing as testing
from flexctl.reference import CommandTable as Reference

Core = _core.CommandTable


@pytest.mark.parametrize("w", range(1, 9))
@pytest.mark.parametrize("end", ["hold", "repeat"])
def test_playback_closed_form(w, end):
    gen = testing.rng(10 * w + (end == "repeat"))
    rows = int(gen.integers(1, 60))
    table = gen.normal(size=(rows, w))
    ct = Core(table, dt=2e-4, end=end)
    assert (ct.rows, ct.width, ct.end, ct.k, ct.index) == (rows, w, end, 0, 0)
    n = 3 * rows + 7
    k = np.arange(n)
    idx = np.minimum(k, rows - 1) if end == "hold" else k % rows
    out = np.empty((n, w))
    for i in range(n):
        assert ct.index == idx[i] and ct.t == i * 2e-4
        out[i] = ct.step()
        assert ct.done == (end == "hold" and i + 1 >= rows)
    assert np.array_equal(out, table[idx]) and ct.k == n
    assert not ct.fault and ct.fault_count == 0
    ct.reset()
    assert ct.k == 0 and ct.index == 0
    first = ct.run(n // 2)
    rest = ct.run(n - n // 2)  # run() continues the counter
    assert np.array_equal(np.vstack([first, rest]), out)


def test_one_dimensional_table_is_one_column():
    ct = Core([1.0, 2.0, 3.0], 1e-3)
    assert ct.width == 1 and ct.config.table.shape == (3, 1)
    assert np.array_equal(ct.run(5)[:, 0], [1.0, 2.0, 3.0, 3.0, 3.0]) and ct.done


def test_configure_changes_width_and_keeps_the_old_table_when_rejected():
    ct = Core(np.ones((4, 2)), 1e-3)
    ct.configure(Core.Config(np.arange(15.0).reshape(5, 3), 1e-3, end="repeat"))
    assert (ct.width, ct.rows, ct.end) == (3, 5, "repeat")
    ct.step()
    bad = Core.Config(np.full((2, 6), math.nan), 1e-3)
    res = Core.validate(bad)
    assert not res and res.field == "table" and res.status == _core.Status.NotFinite
    with pytest.raises(ValueError, match="^table:"):
        ct.configure(bad)
    assert (ct.width, ct.rows) == (3, 5) and ct.k == 1  # the old table, and its position, kept
    with pytest.raises(ValueError, match="^dt:"):
        ct.configure(Core.Config(np.ones((2, 6)), 0.0))
    assert ct.width == 3
    np.testing.assert_array_equal(ct.config.table, np.arange(15.0).reshape(5, 3))
    assert "CommandTable.Config(table=" in repr(ct.config)


def test_argument_errors_name_the_parameter():
    for bad, exc in ((None, TypeError), ("x", TypeError), ([1j], TypeError), (np.zeros((0, 2)), ValueError),
                     (np.zeros((3, 9)), ValueError), (np.zeros((2, 2, 2)), ValueError), (1.0, ValueError)):
        with pytest.raises(exc, match="^table:"):
            Core(bad, 1e-3)
    with pytest.raises(ValueError, match="^end:"):
        Core([1.0], 1e-3, end="loop")
    with pytest.raises(TypeError, match="^end:"):
        Core([1.0], 1e-3, end=1)
    with pytest.raises(ValueError, match="^n:|^n "):
        Core([1.0], 1e-3).run(-1)


@pytest.mark.parametrize("end", ["hold", "repeat"])
def test_core_equals_reference(end):
    gen = testing.rng(77)
    table = gen.normal(size=(23, 5))
    core, ref = Core(table, 2e-4, end=end), Reference(table, 2e-4, end=end)
    for _ in range(3):
        a, b = core.run(40), np.asarray(ref.run(40))
        assert np.array_equal(a, b)
        assert (core.k, core.index, core.done) == (ref.k, ref.index, ref.done)
        assert core.t == pytest.approx(ref.t, rel=1e-15)
    assert core.duration == 23 * 2e-4


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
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

ROWS = (
    Row(id="command_table_5", core=_core.CommandTable, reference=reference.CommandTable, good=CT_GOOD,
        invalid=CT_INVALID, limits=lambda cfg: (np.min(cfg["table"]), np.max(cfg["table"])), run_plain=ct_run,
        run_plain_ref=ct_run, method_args={"run": (4,)}),
    Row(id="command_table_1_repeat", core=_core.CommandTable, reference=reference.CommandTable,
        good=dict(table=np.cos(np.arange(37) * 0.3), dt=1e-3, end="repeat"), invalid=(),
        limits=lambda cfg: (np.min(cfg["table"]), np.max(cfg["table"])), run_plain=ct_run, run_plain_ref=ct_run),
)


def test_example_shows_what_it_says():
    """examples/09_command_table.py (mirrored by its C++ twin, tests/test_examples.py): hold: the 11 rows once, then the last row (done); repeat: row k mod 8."""
    v = example_values("command_table")
    assert v["x"][-4:] == [1.0] * 4
    assert v["done"] == [0] * 10 + [1] * 4
    assert all(np.diff(v["x"]) >= 0)
    assert v["y"][8:] == v["y"][:12]
    assert max(v["y"]) == 1.0

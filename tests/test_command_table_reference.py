"""flexctl.reference.CommandTable: the rows played one per sample (Xu & Meckl, Fig. 8: the offline-designed
feedforward and nominal state), hold and repeat from the integer step counter, validation naming the field."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from flexctl import _testing as testing
from flexctl._contract import ConfigError
from flexctl.reference import CommandTable
from flexctl.reference.command_table import K_MAX

NAN, INF = math.nan, math.inf
TABLE = np.array([[1.0, -1.0], [2.0, -2.0], [3.0, -3.0]])


def test_hold_plays_the_rows_then_holds_the_last():
    c = CommandTable(TABLE, dt=0.5)
    assert (c.rows, c.width, c.end) == (3, 2, "hold")
    seen = []
    for k in range(6):
        assert c.k == k and c.index == min(k, 2) and c.done == (k >= 3)
        seen.append(c.step())
    np.testing.assert_array_equal(np.array(seen), TABLE[[0, 1, 2, 2, 2, 2]])
    assert c.k == 6 and c.done and c.index == 2
    assert not c.fault and c.fault_count == 0


def test_repeat_plays_the_table_as_a_period():
    c = CommandTable(TABLE, dt=0.5, end="repeat")
    out = c.run(8)
    np.testing.assert_array_equal(out, TABLE[[0, 1, 2, 0, 1, 2, 0, 1]])
    assert c.index == 8 % 3 and not c.done and c.k == 8


def test_run_equals_repeated_step_and_continues():
    gen = testing.rng(1170)
    tab = gen.normal(size=(7, 5))
    for end in ("hold", "repeat"):
        a, b = CommandTable(tab, dt=1e-3, end=end), CommandTable(tab, dt=1e-3, end=end)
        first = a.run(4)
        rest = a.run(10)
        steps = np.array([b.step() for _ in range(14)])
        np.testing.assert_array_equal(np.vstack([first, rest]), steps)
        assert a.run(0).shape == (0, 5)


def test_time_is_the_step_count_times_dt():
    # 0.1 added ten times is 0.9999999999999999; k dt is exact here: 10 * 0.1 == 1.0
    c = CommandTable([0.0], dt=0.1)
    assert c.t == 0.0
    c.run(10)
    assert c.t == 1.0 == 10 * 0.1
    acc = 0.0
    for _ in range(10):
        acc += 0.1
    assert acc != c.t
    c.run(3)
    assert c.t == 13 * 0.1
    assert CommandTable(np.zeros((3, 2)), dt=0.1).duration == 3 * 0.1


def test_dt_is_a_scalar():
    with pytest.raises(TypeError, match=r"^dt:"):
        CommandTable(TABLE, dt=[0.1])


def test_one_dimensional_table_is_one_column():
    c = CommandTable([5.0, 6.0, 7.0], dt=1.0)
    assert (c.rows, c.width) == (3, 1)
    np.testing.assert_array_equal(c.run(4), [[5.0], [6.0], [7.0], [7.0]])
    assert c.config["table"].shape == (3, 1)


def test_single_row_table():
    for end in ("hold", "repeat"):
        c = CommandTable([[4.0, 2.0]], dt=1.0, end=end)
        np.testing.assert_array_equal(c.run(3), [[4.0, 2.0]] * 3)
        assert c.index == 0 and c.done == (end == "hold")


def test_reset_and_config_round_trip():
    c = CommandTable(TABLE, dt=0.25, end="repeat")
    first = c.run(5)
    c.reset()
    assert c.k == 0 and c.t == 0.0 and c.index == 0
    np.testing.assert_array_equal(c.run(5), first)
    d = CommandTable(**c.config)
    np.testing.assert_array_equal(d.run(5), first)


def test_outputs_and_config_are_copies():
    tab = TABLE.copy()
    c = CommandTable(tab, dt=1.0)
    tab[0, 0] = 99.0  # the caller's array is not the table
    row = c.step()
    row[1] = 42.0  # nor is the returned row
    cfg = c.config
    cfg["table"][1, 0] = 77.0
    c.reset()
    np.testing.assert_array_equal(c.run(3), TABLE)


def test_the_step_counter_saturates_and_never_wraps():
    h = CommandTable(TABLE, dt=1.0)
    h._k = K_MAX - 1  # as after 2^64 - 2 steps
    h.step()
    assert h.k == K_MAX
    np.testing.assert_array_equal(h.step(), TABLE[2])
    assert h.k == K_MAX and h.done and h.index == 2
    r = CommandTable(TABLE, dt=1.0, end="repeat")
    r._k = K_MAX
    assert r.index == K_MAX % 3  # exact integer arithmetic, no float rounding of k
    np.testing.assert_array_equal(r.step(), TABLE[K_MAX % 3])
    assert r.k == K_MAX


def test_repeat_index_is_integer_for_large_counts():
    # k = 2^53 + 1 is not a double; a float k would give the row of 2^53
    r = CommandTable(TABLE, dt=1.0, end="repeat")
    r._k = 2**53 + 1
    assert r.index == (2**53 + 1) % 3 != (2**53) % 3


# -- validation ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("table", [[], np.zeros((0, 3)), np.zeros((3, 0)), np.zeros((2, 2, 2)), 1.0])
def test_empty_or_misshapen_tables_name_table(table):
    with pytest.raises(ValueError, match=r"^table:"):
        CommandTable(table, dt=1.0)


@pytest.mark.parametrize("bad", [NAN, INF, -INF])
def test_non_finite_entries_are_not_finite(bad):
    tab = TABLE.copy()
    tab[1, 1] = bad
    with pytest.raises(ConfigError, match=r"^table:") as exc:
        CommandTable(tab, dt=1.0)
    assert (exc.value.field, exc.value.status) == ("table", "NotFinite")
    tab[1, 1] = sys.float_info.max  # any finite entry is a command: the largest too
    np.testing.assert_array_equal(CommandTable(tab, dt=1.0).run(3), tab)


@pytest.mark.parametrize("dt,status", [(0.0, "OutOfRange"), (-1.0, "OutOfRange"), (NAN, "NotFinite"),
                                       (INF, "NotFinite"), (5e-324, "NotFinite")])
def test_bad_dt(dt, status):
    with pytest.raises(ConfigError, match=r"^dt:") as exc:
        CommandTable(TABLE, dt=dt)
    assert exc.value.status == status


def test_end_must_be_hold_or_repeat():
    with pytest.raises(ValueError, match=r"^end:"):
        CommandTable(TABLE, dt=1.0, end="loop")
    with pytest.raises(TypeError, match=r"^end:"):
        CommandTable(TABLE, dt=1.0, end=None)


@pytest.mark.parametrize("name", ["table", "dt"])
@pytest.mark.parametrize("odd", [None, True, "1", b"\x01", 1 + 0j])
def test_type_errors_name_the_field(name, odd):
    kw = dict(table=TABLE, dt=1.0)
    kw[name] = odd
    with pytest.raises(TypeError, match=rf"^{name}:"):
        CommandTable(**kw)


def test_run_count_is_a_non_negative_integer():
    c = CommandTable(TABLE, dt=1.0)
    with pytest.raises(ValueError, match=r"^n:"):
        c.run(-1)
    with pytest.raises(TypeError, match=r"^n:"):
        c.run(2.0)
    assert c.k == 0

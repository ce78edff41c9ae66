"""Sweeps that scale out: flexctl.sweep on threads, processes and a local dask cluster gives the serial table."""

from __future__ import annotations

import concurrent.futures as cf
import functools
import subprocess
import sys

import numpy as np
import pytest
import scipy.stats as stats
import tqdm  # noqa: F401  (in the test extra: the bar below is tqdm's)

from flexctl import _core, shaping, sim, sweep
from flexctl.papers.plants import TwoMass

DT = 1e-2
N = 1200


def residual(k: float, wn_design: float = 1.0, kind: str = "zvd") -> dict:
    """Peak and tail deflection of a two-mass plant of stiffness ``k`` under a step shaped in C++ for ``wn_design``
    times the nominal (k = 1) mode (module level: process pools and dask pickle it by reference)."""
    plant = TwoMass(1.0, 1.0, k)
    core = _core.ImpulseShaper(getattr(shaping, kind)(wn_design * np.sqrt(2.0)), DT)  # nominal: k = 1
    u = core.run(np.r_[np.zeros(10), np.ones(N - 10)]) * 0.01
    d = plant.deflection(sim.run_linear(plant, u, DT)) - 0.01 * plant.m2 / ((plant.m1 + plant.m2) * k)  # - static
    return {"peak": float(np.max(np.abs(d))), "tail": float(np.max(np.abs(d[-600:])))}


def fails_at_three(k: float) -> float:
    if k == 3.0:
        raise ArithmeticError("k: diverged at 3")
    return k


GRID = {"k": [0.5, 1.0, 2.0], "wn_design": [0.9, 1.0, 1.1], "kind": ["zv", "zvd"]}


@pytest.fixture(scope="module")
def serial():
    return sweep.grid(residual, GRID, progress=False)


@pytest.fixture
def dask_client():
    """A local in-process cluster, 1 worker with 2 threads (torn down before later tests fork process pools)."""
    import dask.distributed as distributed  # the extra flexctl[distributed] (in the test extra); imported here: slow

    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        yield client


def test_serial_table_is_the_grid_in_order(serial):
    assert len(serial) == 18
    assert [(r["k"], r["wn_design"], r["kind"]) for r in serial[:3]] == [(0.5, 0.9, "zv"), (0.5, 0.9, "zvd"),
                                                                         (0.5, 1.0, "zv")]
    by = {(r["k"], r["wn_design"], r["kind"]): r for r in serial}
    # a shaper designed on the mode leaves (almost) no tail; 10 % off, ZVD leaves less than ZV
    assert by[(1.0, 1.0, "zvd")]["tail"] < 1e-3 * by[(1.0, 1.0, "zvd")]["peak"]
    assert by[(1.0, 1.1, "zvd")]["tail"] < by[(1.0, 1.1, "zv")]["tail"]


@pytest.mark.parametrize("how", ["threads", "thread_pool", "processes", "process_pool"])
def test_threads_and_processes_give_the_serial_table(serial, how):
    if how == "threads":
        rows = sweep.grid(residual, GRID, n_jobs=2, progress=False)
    elif how == "processes":
        rows = sweep.grid(residual, GRID, n_jobs=2, executor="processes", chunksize=4, progress=False)
    else:
        cls = cf.ThreadPoolExecutor if how == "thread_pool" else cf.ProcessPoolExecutor
        with cls(max_workers=2) as pool:
            rows = sweep.grid(residual, GRID, executor=pool, progress=False)
            assert pool.submit(int, "7").result() == 7  # the caller's executor is not shut down
    assert rows == serial


@pytest.mark.slow  # a local dask cluster's start-up (the thread and process executors stay fast)
def test_dask_executor_gives_the_serial_table(serial, dask_client):
    ex = dask_client.get_executor()
    assert sweep.grid(residual, GRID, executor=ex, progress=False) == serial
    assert sweep.grid(residual, GRID, executor=ex, chunksize=5, progress=False) == serial
    got = sweep.monte_carlo(residual, {"k": stats.uniform(0.5, 1.5)}, 6, executor=ex, progress=False)
    assert got == sweep.monte_carlo(residual, {"k": stats.uniform(0.5, 1.5)}, 6, progress=False)


def test_monte_carlo_draws_in_the_caller():
    dists = {"k": stats.loguniform(0.3, 3.0), "wn_design": lambda gen, n: gen.normal(1.0, 0.05, n), "kind": 0}
    simulate = functools.partial(_mc_point)
    rows = sweep.monte_carlo(simulate, dists, 8, seed=5, progress=False)
    assert [r["sample"] for r in rows] == list(range(8))
    gen = np.random.default_rng(5)  # the same draws, parameter by parameter, in the mapping's order
    k = stats.loguniform(0.3, 3.0).rvs(size=8, random_state=gen)
    wn = gen.normal(1.0, 0.05, 8)
    assert [r["k"] for r in rows] == k.tolist() and [r["wn_design"] for r in rows] == wn.tolist()
    assert all(r["kind"] == 0.0 and r["result"] == r["k"] * r["wn_design"] for r in rows)
    for opts in ({"n_jobs": 2}, {"n_jobs": 2, "executor": "processes", "chunksize": 3}):
        assert sweep.monte_carlo(simulate, dists, 8, seed=5, progress=False, **opts) == rows
    assert sweep.monte_carlo(simulate, dists, 8, seed=6, progress=False) != rows
    with pytest.raises(ValueError, match="^distributions: 'k' gave shape"):
        sweep.monte_carlo(simulate, {"k": lambda gen, n: np.zeros(n + 1)}, 3)
    with pytest.raises(ValueError, match="^n: "):
        sweep.monte_carlo(simulate, dists, 0)


def _mc_point(k, wn_design, kind):
    return k * wn_design


def test_stable_range_and_evaluate_in_parallel_equal_serial():
    def stable(x):
        return (0.2 < x < 7.0, round(x, 6))

    grid = np.geomspace(0.1, 10.0, 9)
    want = sweep.stable_range(stable, grid, 1.0, rtol=1e-3, progress=False)
    assert sweep.stable_range(stable, grid, 1.0, rtol=1e-3, progress=False, n_jobs=2) == want
    assert want["stable_range"][0] == pytest.approx(0.2, rel=2e-3)
    pts = list(range(23))
    assert sweep.evaluate(lambda x: x * x, pts, n_jobs=3, chunksize=4, progress=False) == [x * x for x in pts]


def test_first_error_is_raised_and_options_are_checked():
    for opts in ({}, {"n_jobs": 2}, {"n_jobs": 2, "executor": "processes"}):
        with pytest.raises(ArithmeticError, match="k: diverged at 3"):
            sweep.evaluate(fails_at_three, [1.0, 2.0, 3.0, 4.0], progress=False, **opts)
    with pytest.raises(ValueError, match="^n_jobs: expected >= 1"):
        sweep.evaluate(abs, [1], n_jobs=0)
    with pytest.raises(TypeError, match="^n_jobs: expected an integer"):
        sweep.evaluate(abs, [1], n_jobs=True)
    with cf.ThreadPoolExecutor(1) as pool, pytest.raises(ValueError, match="^n_jobs: give n_jobs or an executor"):
        sweep.evaluate(abs, [1], n_jobs=2, executor=pool)
    with pytest.raises(TypeError, match="^executor: expected a concurrent.futures.Executor"):
        sweep.evaluate(abs, [1], executor=object())
    with pytest.raises(ValueError, match="^executor: expected 'threads', 'processes'"):
        sweep.evaluate(abs, [1], executor="gpu")
    with pytest.raises(ValueError, match="^chunksize: "):
        sweep.evaluate(abs, [1], chunksize=0)


@pytest.mark.parametrize("have_tqdm", [True, False])
def test_progress_goes_to_stderr_with_or_without_tqdm(capsys, monkeypatch, have_tqdm):
    if not have_tqdm:
        monkeypatch.setitem(sys.modules, "tqdm", None)
        monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    bar = sweep.progress_bar(4, "x", True)
    assert isinstance(bar, sweep.Progress) is not have_tqdm
    bar.close()
    rows = sweep.grid(lambda k: k, {"k": [1, 2, 3, 4, 5]}, progress=True, label="my sweep", n_jobs=2)
    assert [r["result"] for r in rows] == [1, 2, 3, 4, 5]
    out, err = capsys.readouterr()
    assert out == "" and "my sweep" in err and "5/5" in err


def test_shaper_batch_run_releases_the_gil():
    """The bench's workload: while ImpulseShaper.run works without the GIL this thread runs, and finds the object
    busy (the shared batch guard); the result is the serial one."""
    import threading

    x = np.ones(4_000_000)
    want = _core.ImpulseShaper(shaping.zvd(3.0), 1e-3).run(x)
    core = _core.ImpulseShaper(shaping.zvd(3.0), 1e-3)
    got, refused = {}, []
    worker = threading.Thread(target=lambda: got.setdefault("y", core.run(x)))
    worker.start()
    while worker.is_alive() and not refused:
        try:
            core.fault_count  # noqa: B018
        except RuntimeError as exc:
            refused.append(str(exc))
    worker.join()
    assert refused and "in use by a run() in progress" in refused[0]
    assert got["y"].tobytes() == want.tobytes()


@pytest.mark.slow  # bench/threads.py --quick, a bench run in a subprocess
def test_bench_threads_runs(root):
    """bench/threads.py --quick prints its table (the speed-up itself is measured, never asserted)."""
    proc = subprocess.run([sys.executable, str(root / "bench" / "threads.py"), "--quick", "--json"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    import json

    data = json.loads(proc.stdout)
    assert {r["threads"] for r in data["runs"]} >= {1, 2}
    assert all(r["seconds"] > 0 and r["identical"] for r in data["runs"])

"""The peers of bench/run.py: what a user would use instead of each flexctl block, timed in the same run
on the same inputs, each with a check that both sides compute the same thing (an AssertionError, not
a silent row, when they do not). Every function returns a list of rows
{"name", "ours", "peer_ns", "ours_ns", "unit", "check"}; the ratio peer_ns / ours_ns > 1 means we are
faster. A peer whose package is missing is left out with a printed note (ruckig, python-control:
``pip install flexctl[bench]``).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from flexctl import _core
from flexctl.papers.plants.two_mass import TwoMass
from flexctl.sim import run_linear


def _row(name: str, ours: str, peer_ns: float, ours_ns: float, unit: str, check: str, **extra) -> dict:
    return {"name": name, "ours": ours, "peer_ns": peer_ns, "ours_ns": ours_ns, "unit": unit, "check": check, **extra}


ROUNDS = 3  # alternating rounds of paired()


def paired(per_call_ns, peer, ours, number: int, per: float) -> tuple[float, float]:
    """(peer, ours) ns per `per` units: ROUNDS rounds that alternate the two sides (each round a best of
    repeats of `number` calls), each side its best round. Timed one after the other, a burst of the shared
    cores' load during one side's repeats moved a ratio across 1 (ruckig update() 0.93 in one run, 1.9-3.5
    in others); alternated, both sides see the same load."""
    got = [(per_call_ns(peer, number), per_call_ns(ours, number)) for _ in range(ROUNDS)]
    return min(g[0] for g in got) / per, min(g[1] for g in got) / per


def shaper(per_call_ns, name: str, amplitudes, times, x: np.ndarray) -> list[dict]:
    """scipy.signal.lfilter (the taps as a dense FIR) and numpy shifted slices vs ImpulseShaper.run."""
    core = _core.ImpulseShaper(amplitudes, times, 1e-3)
    ours_y = core.run(x)

    def ours():
        core.reset()
        core.run(x)

    d, w = core.taps
    b = np.zeros(d[-1] + 1)
    b[d] = w

    def slices():
        y = np.zeros_like(x)
        for dj, wj in zip(d, w):  # y[n] += w_j x[n - d_j], zero history (the shaper's reset state)
            y[dj:] += wj * x[: x.size - dj]
        return y

    for got, what in ((signal.lfilter(b, [1.0], x), "lfilter"), (slices(), "slices")):
        assert np.allclose(got, ours_y, rtol=0, atol=1e-12 * np.abs(x).max()), f"{what} != ImpulseShaper.run"
    check = "outputs equal to 1e-12 of max|x|"
    return [_row("scipy.signal.lfilter", name, *paired(per_call_ns, lambda: signal.lfilter(b, [1.0], x), ours, 1,
                                                       x.size), "ns/sample", check),
            _row("numpy shifted slices", name, *paired(per_call_ns, slices, ours, 1, x.size), "ns/sample", check)]


def ruckig(per_call_ns, traj: dict, quick: bool) -> list[dict]:
    """ruckig (1 DoF, acceleration-limited; jerk and velocity unbounded): offline calculate() vs
    constructing a TimeOptimalTrajectory (both plan the move), and online update() per control cycle vs
    TimeOptimalTrajectory.step(); the planned durations are asserted equal (1e-9 relative)."""
    try:
        from ruckig import InputParameter, OutputParameter, Result, Ruckig, Trajectory
    except ImportError:
        print("note: ruckig is not installed (pip install flexctl[bench]): its peer rows are left out")
        return []
    d, i, u, g, dt = traj["distance"], traj["inertia"], traj["u_max"], traj["gamma"], 1e-3
    a = u / (g * i)

    def fresh_input():
        inp = InputParameter(1)
        inp.current_position, inp.target_position = [0.0], [d]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1e300], [a], [float("inf")]
        return inp

    inp, otg, plan = fresh_input(), Ruckig(1), Trajectory(1)
    assert otg.calculate(inp, plan) in (Result.Working, Result.Finished), "ruckig rejected the move"
    core = _core.TimeOptimalTrajectory(d, i, u, gamma=g, dt=dt)
    assert abs(plan.duration - core.duration) <= 1e-9 * core.duration, (plan.duration, core.duration)
    number = 2_000 if quick else 20_000
    make = _core.TimeOptimalTrajectory
    rows = [_row("ruckig calculate()", "time_optimal_trajectory",
                 *paired(per_call_ns, lambda: otg.calculate(inp, plan), lambda: make(d, i, u, g, dt), number, 1),
                 "ns per plan",
                 f"durations equal: {plan.duration:.9g} s vs {core.duration:.9g} s",
                 peer_duration=plan.duration, ours_duration=core.duration)]
    # online: one update() per cycle, its output fed back (what a ruckig control loop does)
    online, state = Ruckig(1, dt), fresh_input()
    out = OutputParameter(1)
    cycles = 2_000 if quick else 12_000

    def peer_cycles():
        online.reset()
        s = fresh_input()
        for _ in range(cycles):
            online.update(s, out)
            out.pass_to_input(s)

    def ours_cycles():
        core.reset()
        step = core.step
        for _ in range(cycles):
            step()

    online.update(state, out)
    online_duration = out.trajectory.duration
    assert abs(online_duration - core.duration) <= 1e-9 * core.duration, (online_duration, core.duration)
    peer_cycles()
    ours_position = core.sample(cycles).ravel()[0]
    assert abs(out.new_position[0] - ours_position) <= 1e-9 * d, "ruckig and ours differ along the move"
    rows.append(_row("ruckig update()", "time_optimal_trajectory", *paired(per_call_ns, peer_cycles, ours_cycles, 1,
                                                                         cycles), "ns per cycle",
                     f"durations equal ({online_duration:.9g} s), positions after {cycles} cycles equal to 1e-9",
                     peer_duration=online_duration, ours_duration=core.duration))
    return rows


def two_mass(per_call_ns, quick: bool) -> list[dict]:
    """python-control forced_response and scipy.signal.dlsim vs flexctl.sim.run_linear: the two-mass
    plant's exact ZOH discretisation driven by the same input, states asserted equal (1e-9)."""
    plant, dt = TwoMass(), 1e-3
    n = 2_000 if quick else 20_000
    u = np.sin(np.arange(n) * dt * 3.0)
    ours = run_linear(plant, u, dt)
    ad, bd = plant.discretize(dt)
    c, dmat = np.eye(4), np.zeros((4, 1))
    _, _, xs = signal.dlsim((ad, bd, c, dmat, dt), u[:, None])
    assert np.allclose(xs, ours[:-1], rtol=0, atol=1e-9), "dlsim != flexctl.sim.run_linear"
    ours_run = lambda: run_linear(plant, u, dt)  # noqa: E731
    check = "states equal to 1e-9"
    rows = [_row("scipy.signal.dlsim", "flexctl.sim.run_linear",
                 *paired(per_call_ns, lambda: signal.dlsim((ad, bd, c, dmat, dt), u[:, None]), ours_run, 1, n),
                 "ns/sample", check)]
    try:
        import control
    except ImportError:
        print("note: python-control is not installed (pip install flexctl[bench]): its peer row is left out")
        return rows
    sys = control.ss(ad, bd, c, dmat, dt)
    t = np.arange(n) * dt
    resp = control.forced_response(sys, t, u)
    assert np.allclose(np.asarray(resp.states).T, ours[:-1], rtol=0, atol=1e-9), "forced_response != run_linear"
    rows.append(_row("control.forced_response", "flexctl.sim.run_linear",
                     *paired(per_call_ns, lambda: control.forced_response(sys, t, u), ours_run, 1, n), "ns/sample",
                     check))
    return rows


def preisach(per_call_ns, table: np.ndarray, name: str, quick: bool) -> list[dict]:
    """A plain numpy relay grid (one +-1 relay per cell of the Everett table, thresholds on the grid
    nodes, weight the cell's mass, updated with vectorised masks each sample) vs Preisach.run, on a
    history of nested reversals whose samples are grid nodes, where both models are exact: outputs
    asserted equal (1e-9 of the span)."""
    g = table.shape[0]
    u_min, u_max = -1.0, 2.0
    h = (u_max - u_min) / (g - 1)
    n = 600 if quick else 6_000
    k = np.arange(n)
    depth = 8
    amp = np.round((g - 1) * 0.48 * (1.0 - ((k // 6) % depth) / (depth + 1)))
    mid = (g - 1) // 2
    ext = lambda b: mid + np.where(b & 1, -amp, amp)  # noqa: E731  (alternating extrema on nodes)
    a, b = ext(k // 6), ext(k // 6 + 1)
    nodes = np.rint(a + (b - a) * (k % 6 + 1) / 6.0)
    u = u_min + nodes * h
    e = np.where(np.tri(g, dtype=bool, k=-1), table, 0.0)  # E(i, j), 0 on and above the diagonal
    ii, jj = np.nonzero(np.tri(g, dtype=bool, k=-1))  # relay (i, j): up at u_i, down at u_j
    mass = e[ii, jj] - np.where(ii - 1 > jj, e[ii - 1, jj], 0.0) - np.where(ii > jj + 1, e[ii, jj + 1], 0.0) \
        + np.where(ii - 1 > jj + 1, e[ii - 1, jj + 1], 0.0)
    up_at, down_at, total = u_min + ii * h, u_min + jj * h, e[g - 1, 0]

    def relays():
        state = np.zeros(ii.size, dtype=bool)  # negative saturation
        y = np.empty(n)
        for t in range(n):
            state |= up_at <= u[t] + 1e-12
            state &= ~(down_at >= u[t] - 1e-12)
            y[t] = 2.0 * mass[state].sum() - total
        return y

    core = _core.Preisach(table, u_min, u_max)
    ours = core.run(u)
    assert np.allclose(relays(), ours, rtol=0, atol=1e-9 * total), "relay grid != Preisach.run"

    def run():
        core.reset()
        core.run(u)

    return [_row("numpy relay grid", name, *paired(per_call_ns, relays, run, 1, n), "ns/sample",
                 "outputs equal to 1e-9 of E_T on grid-node inputs")]

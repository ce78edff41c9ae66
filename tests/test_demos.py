"""The command line and the demos' published numbers (each demo runs once per session: tests/_demo_cache.py)."""

from __future__ import annotations

import json

import pytest

import _demo_cache
from _demo_cache import cli
from flexctl.papers import demos


def test_list_names_every_demo():
    out = cli("demo", "--list")
    assert out.returncode == 0
    listed = [line.split()[0] for line in out.stdout.splitlines() if line.strip()]
    assert listed == demos.names()
    assert "shaping" in listed


def test_list_aligns_the_summaries():
    out = cli("demo", "--list")
    lines = [line for line in out.stdout.splitlines() if line.strip()]
    starts = {len(line) - len(line.split(maxsplit=1)[1]) for line in lines}
    assert len(starts) == 1, out.stdout  # one column, however long the longest name


def test_list_json_maps_names_to_summaries():
    out = cli("demo", "--list", "--json")
    assert out.returncode == 0, out.stderr
    listed = json.loads(out.stdout)
    assert list(listed) == demos.names()
    assert all(listed[n] == demos.load(n).SUMMARY for n in listed)


def test_list_imports_no_demo(tmp_path):
    """--list reads each SUMMARY from the source: importing the nine demos (scipy.signal, scipy.stats, the
    plants) took seconds for a listing."""
    import subprocess
    import sys

    code = ("import sys, contextlib, io\nfrom flexctl.__main__ import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    main(['demo', '--list'])\n"
            "print(sorted(m for m in sys.modules if m.startswith('flexctl.papers.demos.')))")
    out = subprocess.run([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, check=True)
    assert out.stdout.strip() == "[]"
    assert [demos.summary(n) for n in demos.names()] == [demos.load(n).SUMMARY for n in demos.names()]
    with pytest.raises(ValueError, match="unknown demo"):
        demos.summary("nonsense")


def test_unknown_demo_is_an_error():
    out = cli("demo", "nonsense")
    assert out.returncode == 2 and "unknown demo" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("plot, why", [
    ("{tmp}/missing/dir/out.png", "does not exist"),
    ("{tmp}/out.notaformat", "unsupported file type"),
    # a second spelling of a refusal already checked, each a fresh interpreter: slow
    pytest.param("{tmp}/out.PNGX", "unsupported file type", marks=pytest.mark.slow),
    ("", "empty"),
    pytest.param("   ", "empty", marks=pytest.mark.slow),
    ("{tmp}", "is a directory"),
])
def test_bad_plot_target_fails_before_the_demo_runs(tmp_path, plot, why):
    # 'two-mass' takes about a minute: a quick failure proves the check comes before the run
    out = cli("demo", "two-mass", "--plot", plot.format(tmp=tmp_path), "--json", timeout=30)
    assert out.returncode == 2, out.stderr
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and why in lines[0], out.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # a demo run through the command line with its figure
def test_plot_without_extension_reports_the_file_written(tmp_path):
    out = cli("demo", "hysteresis", "--plot", str(tmp_path / "noext"))  # the quickest demo: any one shows the naming
    assert out.returncode == 0, out.stderr
    written = tmp_path / "noext.png"
    assert [p.name for p in tmp_path.iterdir()] == ["noext.png"]
    assert out.stdout.strip().splitlines()[-1] == f"plot written to {written}"
    assert written.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow  # the demo run through the command line (tests/_demo_cache.py): 3-20 s
def test_shaping_demo_numbers():
    shaping_metrics = _demo_cache.metrics("shaping")
    cases = {(c["shaper"], c["stiffness_ratio"]): c for c in shaping_metrics["cases"]}
    assert set(s for s, _ in cases) == {"none", "zv", "zvd", "zvdd", "ei"}
    assert set(r for _, r in cases) == {0.8, 1.0, 1.2}
    for ratio in (0.8, 1.0, 1.2):
        # p2p deflection of a unit force step: 2 F m2 / ((m1 + m2) k) = 1 / k
        assert cases[("none", ratio)]["residual"] == pytest.approx(1.0 / ratio, rel=1e-2)
    assert cases[("zv", 1.0)]["residual"] < 1e-6 * cases[("none", 1.0)]["residual"]
    for ratio in (0.8, 1.2):
        r = {s: cases[(s, ratio)]["residual"] for s in ("zv", "zvd", "zvdd", "ei")}
        assert r["zvdd"] < r["zvd"] < r["zv"]
        # EI keeps the residual under its 5 % tolerance across +/-20 % stiffness (+/-10 % frequency)
        assert r["ei"] < 0.05 * cases[("none", ratio)]["residual"]
    # EI trades its zero at the nominal for robustness: about vtol of the unshaped residual
    assert cases[("ei", 1.0)]["residual"] == pytest.approx(0.05, rel=2e-2)
    durations = {s: cases[(s, 1.0)]["duration"] for s in ("zv", "zvd", "zvdd", "ei")}
    assert durations["zv"] < durations["zvd"] < durations["zvdd"]
    assert durations["ei"] == pytest.approx(durations["zvd"], rel=1e-9)  # both one damped period


@pytest.mark.slow  # the demo run through the command line (tests/_demo_cache.py): 3-20 s
def test_learning_robot_demo_numbers():
    """Sliding-mode repetitive learning on the R-theta-Z robot (circle of Fig. 5, planar square): the claims of
    the paper's sec. 3.2 with its gains, and the faster K_L = 15 K that settles as the paper's runs did."""
    m = _demo_cache.metrics("learning-robot")
    assert m["params"]["K_L"] == [150.0, 850.0, 950.0] and m["params"]["periods"] == 10
    for path in ("circle", "square"):
        rows, fast = m[path], m["fast"][path]
        assert [r["period"] for r in rows] == list(range(1, 11)) and len(fast) == 10
        assert set(rows[0]) == {"period", "rms_learning", "max_learning", "rms_smc", "max_smc"}
        rms = [r["rms_learning"] for r in rows]
        smc = [r["rms_smc"] for r in rows]
        # the learning error falls over the first five periods (and on), plain SMC repeats itself
        assert all(b < a for a, b in zip(rms[:5], rms[1:5]))
        assert all(b < a for a, b in zip(rms, rms[1:]))
        assert max(smc[1:]) < 1.01 * min(smc[1:])
        # after five periods it is below SMC's, and with the paper's K_L it shrinks only ~10 % per period:
        # the one-period map's DC gain K_L (T/N) / (m K) = 0.075 / 0.12 / 0.125
        assert all(r["rms_learning"] < 0.75 * r["rms_smc"] and r["max_learning"] < r["max_smc"] for r in rows[5:])
        assert rows[-1]["rms_learning"] < 0.45 * rows[-1]["rms_smc"]
        ratios = [b / a for a, b in zip(rms[2:], rms[3:])]
        assert all(0.8 < q < 0.95 for q in ratios), ratios
        # K_L = 15 K: well below SMC after five periods, and little change after (the paper's observation)
        f = [r["rms"] for r in fast]
        assert all(b < a for a, b in zip(f, f[1:]))
        assert all(fr["rms"] < 0.2 * r["rms_smc"] for fr, r in zip(fast[4:], rows[4:]))
        assert f[9] > 0.4 * f[5]
        # the learned feedforward approaches the plant's inverse-dynamics input w_d(t) period by period
        ff = m["feedforward"][path]
        d = [r["learning"] for r in ff]
        assert all(b < a for a, b in zip(d, d[1:]))
        df = [r["fast"] for r in ff]
        assert all(b < a for a, b in zip(df, df[1:])) and df[-1] < 0.15 < d[-1]
    # the square's corner overshoots shrink too
    corners = m["corners"]
    learn = [c["learning"] for c in corners]
    assert all(b < a for a, b in zip(learn, learn[1:]))
    assert all(c["learning"] < c["smc"] for c in corners) and corners[5]["learning"] < 0.8 * corners[5]["smc"]
    assert corners[5]["fast"] < 0.3 * corners[5]["smc"]
    # gravity on Z: the Gamma integral takes it first, the learning (which integrates s, and s contains the
    # integral) takes it over at its own rate, 1 - K_L (T/N) / (m K) = 0.875 per period for Z
    g = m["gravity_z"]
    for path in ("circle", "square"):
        learned = [r["learning"]["learned"] for r in g[path]]
        assert all(b > a for a, b in zip(learned, learned[1:])) and learned[-1] < 0.9 * g["M4_g"]
        fb = [r["learning"]["feedback"] for r in g[path]]
        shrink = [b / a for a, b in zip(fb[2:], fb[3:])]
        assert all(0.85 < q < 0.92 for q in shrink), shrink
        for r in g[path]:
            for var in ("learning", "smc", "fast"):
                assert r[var]["learned"] + r[var]["feedback"] == pytest.approx(g["M4_g"], rel=0.05)
        assert g[path][-1]["fast"]["learned"] == pytest.approx(g["M4_g"], rel=0.02)
        assert g[path][-1]["smc"]["learned"] == 0.0


@pytest.mark.slow  # each demo run with --plot
@pytest.mark.parametrize("name", demos.names())
def test_plot_written(name):
    png = _demo_cache.plot(name)
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow  # the demo run through the command line (tests/_demo_cache.py): 3-20 s
def test_hysteresis_demo_numbers():
    import numpy as np

    from flexctl import hysteresis as hy
    from flexctl.papers.demos import hysteresis as demo
    from flexctl.reference import Preisach

    m = _demo_cache.metrics("hysteresis")
    assert set(m) == {"demo", "max_inverse_error", "eps", "hysteresis_width", "compensated_width",
                      "iterations_mean", "iterations_max", "identification_error"}
    assert m["eps"] == pytest.approx(0.002 * 100.0, rel=1e-15)  # 0.2 % of the 100 V input range (the paper's)
    assert 0.0 < m["max_inverse_error"] <= m["eps"]
    # the CNIA output follows f_d within eps on both branches, so the loop closes to at most 2 eps
    assert m["compensated_width"] <= 2.0 * m["eps"]
    assert m["hysteresis_width"] > 40.0 * m["compensated_width"]
    assert 1.0 <= m["iterations_mean"] <= m["iterations_max"] <= 60
    assert 0.0 < m["identification_error"] < 1e-2
    # the same numbers from the reference model of the same identification (the demo may run the compiled core)
    e, lo, hi = hy.pzt_everett(demo.TRUTH_GRID)
    truth = Preisach(e, lo, hi)
    forc = hy.forc_experiment(truth, np.linspace(lo, hi, demo.N_ALPHA + 1)[1:], lo, hi, demo.N_BETA)
    fitted = Preisach(hy.fit_forc(forc, demo.FIT_GRID), lo, hi)
    f_d = hy.decaying_triangle(demo.AMPLITUDE, demo.PERIODS, demo.SAMPLES, demo.DECAY)
    assert m["hysteresis_width"] == pytest.approx(hy.loop_width(f_d, fitted.run(f_d)), abs=1e-9)


@pytest.mark.slow  # the demo run through the command line (tests/_demo_cache.py): 3-20 s
def test_mirror_descent_arm_claims():
    """Nazin, Alazki & Poznyak (2023) sec. 6 on the PMDC arm: the issue's claims, from the published numbers."""
    import numpy as np

    from flexctl.papers.demos import mirror_descent_arm as demo

    m = _demo_cache.metrics("mirror-descent-arm")
    assert set(m) == {"t", "F", "bound", "strong_bound", "allowance", "max_abs_s", "max_norm_d1", "radius",
                      "rms_error", "peak_voltage", "peak_current", "smc_rms_error", "smc_max_abs_s"}
    t, F = np.array(m["t"]), np.array(m["F"])
    bound, strong = np.array(m["bound"]), np.array(m["strong_bound"])
    assert len(t) == len(F) == len(bound) == len(strong) >= 100
    assert t[0] == 0.0 and t[-1] == pytest.approx(demo.T_END, abs=demo.SUBSAMPLE * demo.DT)
    # the chosen start satisfies eq. 19: ||eta|| <= r, eta = theta d2(0) + d1(0) with d2(0) = -x2*(0)
    eta = demo.THETA * -demo.reference_path(0.0)[1] + np.array(demo.D1_0)
    assert np.linalg.norm(eta) <= m["radius"] == demo.RADIUS
    assert F[0] == pytest.approx(np.sum(np.abs(demo.D1_0)), abs=1e-9)
    assert bound[0] == pytest.approx(F[0]) and strong[0] == pytest.approx(F[0] + 0.5 * eta @ eta / demo.THETA)
    # s starts at 0 (exactly) and stays within the discretisation band (t + theta)(2 k + f_max) dt
    short = demo.simulate("mirror-descent", t_end=0.01)
    np.testing.assert_array_equal(short["s"][0], np.zeros(3))
    assert 0.0 < m["max_abs_s"] <= float(demo.s_band(demo.T_END))
    # d1 never leaves the admissible ball (Remark 1); it stays near its start
    assert m["max_norm_d1"] <= m["radius"]
    assert m["max_norm_d1"] == pytest.approx(np.linalg.norm(demo.D1_0), rel=0.05)
    # F(d1(t)) under both bounds plus the stated allowance, which is small against the initial cost
    assert m["allowance"] == pytest.approx(demo.allowance()) and m["allowance"] < 0.25 * F[0]
    assert np.all(F <= bound + m["allowance"])
    assert np.all(F <= strong + m["allowance"])
    assert F[-1] < 0.05 * F[0]  # the cost does decrease like the bound, not just under it
    # tracking under the disturbance: millimetres at the end
    assert m["rms_error"] < 5e-3
    # plain SMC, honestly: a reaching phase (|s(0)| = |d2(0) + c d1(0)|_inf = 0.5) and a lower steady error
    s0 = np.max(np.abs(-demo.reference_path(0.0)[1] + demo.SMC_SLOPE * np.array(demo.D1_0)))
    assert m["smc_max_abs_s"] == pytest.approx(s0, rel=1e-9)
    assert m["smc_rms_error"] < m["rms_error"]
    # the drive, in the reading of sec. 6.5 the PmdcArm docstring states: within a 48 V supply and a 10 A current
    # limit, and at least the current that holds the arm at the start
    from flexctl.papers.plants import PmdcArm

    arm = PmdcArm()
    hold = float(np.max(np.abs(arm.holding_current(demo.initial_state(arm)[:3]))))
    assert 1.0 < hold < m["peak_current"] < 10.0
    assert 5.0 < m["peak_voltage"] < 48.0

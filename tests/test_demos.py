"""The command line and the demos' published numbers."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from flexctl import demos


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flexctl", *args], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, timeout=900)


def test_list_names_every_demo():
    out = cli("demo", "--list")
    assert out.returncode == 0
    listed = [line.split()[0] for line in out.stdout.splitlines() if line.strip()]
    assert listed == demos.names()
    assert "shaping" in listed


def test_unknown_demo_is_an_error():
    out = cli("demo", "nonsense")
    assert out.returncode != 0 and "unknown demo" in out.stderr


@pytest.fixture(scope="module")
def shaping_metrics():
    out = cli("demo", "shaping", "--json")
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)  # stdout is exactly one JSON object


def test_shaping_demo_numbers(shaping_metrics):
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


def test_plot_written(tmp_path):
    png = tmp_path / "shaping.png"
    out = cli("demo", "shaping", "--plot", str(png), "--json")
    assert out.returncode == 0, out.stderr
    json.loads(out.stdout)
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

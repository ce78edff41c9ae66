"""flexctl.plot: every function writes a PNG, draws the numbers it is given (residual curves and insensitivity
bands equal flexctl.shaping's, loops equal the model's run), and refuses bad input naming the argument."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from flexctl import _testing, shaping
from flexctl import hysteresis as hy
from flexctl import plot

PNG = b"\x89PNG\r\n\x1a\n"
WN = 2 * np.pi * 3.0
T = np.linspace(0.0, 2.0, 201)


def _shapers(zeta: float = 0.0):
    """Designs for (WN, zeta), and the unshaped step (no band: vibration 1 at WN)."""
    return {"zv": shaping.zv(WN, zeta), "zvd": shaping.zvd(WN, zeta), "ei": shaping.ei(WN, zeta, 0.05),
            "ei3": shaping.ei3(WN, zeta), "none": shaping.custom([1.0], [0.0])}


def _model():
    e, lo, hi = hy.pzt_everett(16)
    return hy.preisach_model(e, lo, hi), lo, hi


def _loop_input():
    return hy.decaying_triangle(40.0, 3, 60, 0.7)


CASES = {
    "responses": lambda path: plot.responses(
        T, {"x": np.sin(3 * T), "u held": np.cos(3 * T)[:-1]}, limits=(-0.5, 0.5), target=1.0, path=path),
    "responses-own-times-step": lambda path: plot.responses(
        None, [(T[:50], T[:50] ** 2), (T, np.exp(-T))], labels=["a", "b"], step=True, logy=True, path=path),
    "residual_vibration": lambda path: plot.residual_vibration(_shapers(0.05), WN, 0.05, path=path),
    "residual_vibration-one": lambda path: plot.residual_vibration(shaping.zvd(WN), WN, path=path),
    "hysteresis_loop-arrays": lambda path: plot.hysteresis_loop(
        _loop_input(), {"y": 0.9 * _loop_input()}, diagonal=True, path=path),
    "hysteresis_loop-model": lambda path: plot.hysteresis_loop(_loop_input(), _model()[0], path=path),
    "learning_error-line": lambda path: plot.learning_error(
        {"rms": np.geomspace(1.0, 1e-3, 10), "max": np.geomspace(3.0, 1e-2, 10)}, path=path),
    "learning_error-bar": lambda path: plot.learning_error(
        _testing.rng().normal(size=(6, 40)), kind="bar", logy=False, labels=["e"], path=path),
    "spectrum": lambda path: plot.spectrum(
        np.linspace(0.0, 20.0, 201), 1e-3 + 1.0 / (1.0 + (np.linspace(0.0, 20.0, 201) - 3.0) ** 2),
        modes=[(WN, 0.02)], band=0.1, path=path),
}


@pytest.mark.slow  # matplotlib drawing and writing each figure (the argument checks of flexctl.plot stay fast)
@pytest.mark.parametrize("name", list(CASES))
def test_each_function_writes_a_png(tmp_path, name):
    path = tmp_path / f"{name}.png"
    ax = CASES[name](path)
    assert path.stat().st_size > 5_000 and path.read_bytes()[:8] == PNG
    assert ax.lines or ax.patches  # something was drawn on the axes handed back


def test_panels_compose_and_save(tmp_path):
    fig, (a, b) = plot.figure(2, 1, size=(6, 6), sharex=True, title="two panels")
    plot.responses(T, np.column_stack([T, 2 * T]), labels=["T", "2T"], ax=a)
    plot.learning_error([[3.0, 2.0, 1.0]], ax=b)
    out = plot.save(fig, str(tmp_path / "two.png"))
    assert out.read_bytes()[:8] == PNG
    assert [line.get_label() for line in a.lines[:2]] == ["T", "2T"]
    np.testing.assert_array_equal(a.lines[1].get_ydata(), 2 * T)


def test_figure_without_extension_gets_matplotlibs_default(tmp_path):
    plot.responses(T, T, path=tmp_path / "noext")
    assert (tmp_path / "noext.png").read_bytes()[:8] == PNG


@pytest.mark.slow  # matplotlib drawing the figure
@pytest.mark.parametrize("zeta, level", [(0.0, 0.05), (0.05, 0.05), (0.0, 0.1)])
def test_residual_curves_and_bands_are_shapings(zeta, level):
    shapers = _shapers(zeta)
    ax = plot.residual_vibration(shapers, WN, zeta, level=level, span=(0.3, 1.7), points=301)
    r = np.linspace(0.3, 1.7, 301)
    bands = {p.get_gid(): p for p in ax.patches}
    for line, (name, s) in zip(ax.lines, shapers.items()):
        np.testing.assert_allclose(line.get_xdata(), r, rtol=0, atol=0)
        np.testing.assert_allclose(line.get_ydata(), shaping.residual_vibration(s, r * WN, zeta), rtol=0, atol=0)
        lo, hi = shaping.insensitivity(s, WN, zeta, level)
        if np.isnan(lo):
            assert f"insensitivity:{name}" not in bands and name == "none"
            continue
        band = bands[f"insensitivity:{name}"]
        assert band.get_x() == lo
        assert band.get_x() + band.get_width() == pytest.approx(hi, rel=0, abs=1e-15)
        assert band.get_facecolor()[:3] == pytest.approx(plot.matplotlib().colors.to_rgb(line.get_color()))
        assert f"= {hi - lo:.3g})" in line.get_label()
    # the wider-band shapers come out wider (EI3 > EI > ZVD > ZV at 5 %): a check that could fail
    width = {n: b.get_width() for n, b in ((g.split(":")[1], b) for g, b in bands.items())}
    assert width["ei3"] > width["ei"] > width["zv"] and width["zvd"] > width["zv"]


def test_band_reaching_past_the_span_is_clipped_to_it():
    s = shaping.ei3(WN)
    lo, hi = shaping.insensitivity(s, WN)
    ax = plot.residual_vibration(s, WN, span=(0.9, 1.1))
    (band,) = ax.patches
    assert lo < 0.9 and hi > 1.1
    assert band.get_x() == 0.9 and band.get_x() + band.get_width() == pytest.approx(1.1, abs=1e-15)


def test_held_input_is_drawn_over_all_but_the_last_time():
    u = np.cos(T)[:-1]
    ax = plot.responses(T, {"u": u}, limits=(-2.0, 3.0))
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), T[:-1])
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), u)
    assert sorted(line.get_ydata()[0] for line in ax.lines[1:]) == [-2.0, 3.0]  # the band's edges


def test_loop_of_a_model_is_its_run_from_reset():
    model, _, _ = _model()
    u = _loop_input()
    model.reset()
    expected = np.asarray(model.run(u), dtype=np.float64)
    model.run(np.full(5, 30.0))  # leave it in another state: the plot must reset it
    ax = plot.hysteresis_loop(u, model)
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), u)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), expected)
    assert np.ptp(expected) > 0 and not np.allclose(expected, expected[::-1])  # an actual loop


def test_learning_error_reduces_periods_by_rms_or_max():
    e = _testing.rng().normal(size=(7, 50))
    ax = plot.learning_error({"rms": e, "max": e}, styles={"max": {"fmt": "s--"}})
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.sqrt(np.mean(e * e, axis=1)), rtol=1e-15)
    ax = plot.learning_error(e, reduce="max", periods=np.arange(10, 17))
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), np.max(np.abs(e), axis=1))
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), np.arange(10, 17))


def test_spectrum_marks_the_modes_in_hz():
    f = np.linspace(0.0, 10.0, 101)
    ax = plot.spectrum(f, 1.0 + f, modes=[(WN, 0.01), (2 * WN, 0.02)], band=0.1)
    assert [line.get_xdata()[0] for line in ax.lines[1:]] == pytest.approx([3.0, 6.0], rel=1e-15)
    assert len(ax.patches) == 2 and ax.patches[0].get_x() == pytest.approx(2.7, rel=1e-15)
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), f[1:])  # 0 Hz left out of the log plot


BAD = [
    ("t", ValueError, lambda: plot.responses([0.0, np.nan], [1.0, 2.0])),
    ("t", ValueError, lambda: plot.responses(None, [1.0, 2.0])),
    ("traces", ValueError, lambda: plot.responses(T, {"x": T[:10]})),
    ("traces", TypeError, lambda: plot.responses(T, "abc")),
    ("traces", TypeError, lambda: plot.responses(T, object())),
    ("traces", ValueError, lambda: plot.responses(T, {})),
    ("labels", ValueError, lambda: plot.responses(T, [T, T], labels=["one"])),
    ("limits", ValueError, lambda: plot.responses(T, T, limits=(1.0, -1.0))),
    ("limits", ValueError, lambda: plot.responses(T, T, limits=(1.0,))),
    ("target", TypeError, lambda: plot.responses(T, T, target="one")),
    ("styles", TypeError, lambda: plot.responses(T, {"x": T}, styles={"x": "r--"})),
    ("lw", ValueError, lambda: plot.responses(T, T, lw=0.0)),
    ("ax", TypeError, lambda: plot.responses(T, T, ax="axes")),
    ("path", TypeError, lambda: plot.responses(T, T, path=3)),
    ("path", ValueError, lambda: plot.responses(T, T, path=" ")),
    ("title", TypeError, lambda: plot.responses(T, T, title=1)),
    ("shapers", TypeError, lambda: plot.residual_vibration([0.5, 0.5], WN)),
    ("shapers", TypeError, lambda: plot.residual_vibration({"zv": "zv"}, WN)),
    ("shapers", ValueError, lambda: plot.residual_vibration([], WN)),
    ("wn", ValueError, lambda: plot.residual_vibration(shaping.zv(WN), -1.0)),
    ("zeta", ValueError, lambda: plot.residual_vibration(shaping.zv(WN), WN, 1.0)),
    ("level", ValueError, lambda: plot.residual_vibration(shaping.zv(WN), WN, level=1.5)),
    ("span", ValueError, lambda: plot.residual_vibration(shaping.zv(WN), WN, span=(0.0, 2.0))),
    ("points", ValueError, lambda: plot.residual_vibration(shaping.zv(WN), WN, points=1)),
    ("u", ValueError, lambda: plot.hysteresis_loop([[1.0, 2.0]], [1.0, 2.0])),
    ("outputs", ValueError, lambda: plot.hysteresis_loop([1.0, 2.0, 3.0], [1.0, 2.0])),
    ("outputs", TypeError, lambda: plot.hysteresis_loop([1.0, 2.0], [True, False])),
    ("errors", ValueError, lambda: plot.learning_error({"a": [1.0, 2.0], "b": [1.0]})),
    ("errors", ValueError, lambda: plot.learning_error(np.zeros((2, 2, 2)))),
    ("errors", ValueError, lambda: plot.learning_error([1.0, np.inf])),
    ("periods", ValueError, lambda: plot.learning_error([1.0, 2.0], periods=[1.0])),
    ("kind", ValueError, lambda: plot.learning_error([1.0, 2.0], kind="pie")),
    ("reduce", ValueError, lambda: plot.learning_error([1.0, 2.0], reduce="mean")),
    ("f_hz", ValueError, lambda: plot.spectrum([0.0, np.nan], [1.0, 1.0])),
    ("psd", ValueError, lambda: plot.spectrum([0.0, 1.0], [1.0, -1.0])),
    ("psd", ValueError, lambda: plot.spectrum([0.0, 1.0], [1.0])),
    ("modes", ValueError, lambda: plot.spectrum([0.0, 1.0], [1.0, 1.0], modes=[(-1.0, 0.0)])),
    ("band", ValueError, lambda: plot.spectrum([0.0, 1.0], [1.0, 1.0], band=2.0)),
    ("rows", ValueError, lambda: plot.figure(0, 1)),
    ("cols", TypeError, lambda: plot.figure(1, 1.5)),
    ("size", ValueError, lambda: plot.figure(size=(4.0, -1.0))),
    ("fig", TypeError, lambda: plot.save("figure", "x.png")),
    ("which", ValueError, lambda: plot.style(plot.figure()[1], which="all")),
    ("axes", TypeError, lambda: plot.style([1, 2])),
]


@pytest.mark.parametrize("name, exc, call", BAD, ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(BAD)])
def test_bad_input_names_the_argument(tmp_path, monkeypatch, name, exc, call):
    monkeypatch.chdir(tmp_path)  # nothing may be written, wherever a bad call would write
    with pytest.raises(exc) as info:
        call()
    assert str(info.value).startswith(f"{name}: "), str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_without_matplotlib_the_error_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    with pytest.raises(ImportError, match=r"pip install 'flexctl\[plot\]'"):
        plot.responses(T, T)
    with pytest.raises(ImportError, match=r"^flexctl.plot needs matplotlib"):
        plot.matplotlib()

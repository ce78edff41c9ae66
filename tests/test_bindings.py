"""The shared binding layer of flexctl._core: objects safe before __init__, one set of argument
converters, Status/Result exposure, Config + validate/configure/config, batch run() and step_into."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from flexctl import _core, shaping

IS, SM, TR = _core.ImpulseShaper, _core.Smcpe, _core.TimeOptimalTrajectory
SHAPER_KW = dict(amplitudes=[1.0, 2.0, 1.0], times=[0.0, 0.0105, 0.021], dt=1e-3)
SMCPE_KW = dict(dt=1e-3, surface=[1.0, 3.0, 3.0], P=1.0, k=0.5, eps=0.1, B=2.0, u_min=-1.0, u_max=1.0)
SMCPE2_KW = dict(dt=1e-3, surface=[[1.0, 2.0], [3.0, 3.0]], P=[1.0, 2.0], k=0.2, eps=0.05,
                 B=[[1.0, 0.2], [0.0, 2.0]], u_min=-5.0, u_max=5.0)
TRAJ_KW = dict(distance=1.0, inertia=2.0, u_max=1.0, gamma=20.0, dt=1e-3)
GOOD = {IS: SHAPER_KW, SM: SMCPE_KW, TR: TRAJ_KW}
OTHER = {IS: dict(SHAPER_KW, dt=2e-3, rounding="nearest"), SM: SMCPE2_KW, TR: dict(TRAJ_KW, distance=-3.0, jerk_max=2.0)}
POSITIONAL = {IS: ["amplitudes", "times", "dt"], SM: list(SMCPE_KW), TR: ["distance", "inertia", "u_max", "gamma", "dt"]}


def smcpe_inputs(m: int, n: int, t: int = 200, seed: int = 0):
    gen = np.random.default_rng(seed)
    X = np.cumsum(0.01 * gen.normal(size=(t, m, n)), axis=0)
    XD = np.cumsum(0.01 * gen.normal(size=(t, m, n + 1)), axis=0)
    return X, XD


# -- 1. every method and property of an object whose __init__ never ran ------------------------------------------
UNINIT_SCRIPT = textwrap.dedent(r"""
    import json, sys
    import numpy as np
    from flexctl import _core
    ARGS = {  # arguments that would be valid for an initialised object
        ("ImpulseShaper", "step"): (0.5,), ("ImpulseShaper", "run"): (np.ones(3),),
        ("ImpulseShaper", "configure"): (_core.ImpulseShaper.Config([1.0], [0.0], 1e-3),),
        ("Smcpe", "step"): (np.zeros(4), np.zeros(5)), ("Smcpe", "step_into"): (np.zeros(1), np.zeros(4), np.zeros(5)),
        ("Smcpe", "run"): (np.zeros((2, 1, 4)), np.zeros((2, 1, 5))), ("Smcpe", "set_input_matrix"): (1.0,),
        ("Smcpe", "run_linear_plant"): (np.eye(2), np.ones(2), np.ones((4, 2)), np.zeros((2, 1, 5))),
        ("Smcpe", "configure"): (_core.Smcpe.Config(1e-3, [1.0], 1.0, 1.0, 0.1, 1.0, -1.0, 1.0),),
        ("TimeOptimalTrajectory", "sample"): (3,), ("TimeOptimalTrajectory", "run"): (3,),
        ("TimeOptimalTrajectory", "configure"): (_core.TimeOptimalTrajectory.Config(1.0, 1.0, 1.0),),
    }
    classes = [_core.ImpulseShaper, _core.Smcpe, _core.TimeOptimalTrajectory, _core.ImpulseShaper.Config,
               _core.Smcpe.Config, _core.TimeOptimalTrajectory.Config, _core.Result]
    out = []
    for cls in classes:
        short = cls.__qualname__
        for name in sorted(n for n in dir(cls) if not n.startswith("_")):
            attr = cls.__dict__.get(name)
            if name in ("Config", "validate") or attr is None:
                continue
            obj = cls.__new__(cls)
            calls = []
            if isinstance(attr, property):
                calls.append(("get", lambda: getattr(obj, name)))
                if attr.fset is not None:
                    calls.append(("set", lambda: setattr(obj, name, getattr(cls(), name) if "Config" in short else 1.0)))
            else:
                calls.append(("call", lambda: getattr(obj, name)(*ARGS.get((short, name), ()))))
            for how, f in calls:
                try:
                    f()
                    out.append([short, name, how, "no error"])
                except Exception as exc:  # noqa: BLE001 - the type and the text are what is checked
                    out.append([short, name, how, type(exc).__name__ + ": " + str(exc)])
    for cls in (_core.ImpulseShaper, _core.Smcpe, _core.TimeOptimalTrajectory):  # a Config never initialised
        try:
            cls.validate(cls.Config.__new__(cls.Config))
            out.append([cls.__name__, "validate", "call", "no error"])
        except Exception as exc:  # noqa: BLE001
            out.append([cls.__name__, "validate", "call", type(exc).__name__ + ": " + str(exc)])
    print(json.dumps(out))
""")


def test_uninitialised_objects_raise_type_error_everywhere():
    proc = subprocess.run([sys.executable, "-c", UNINIT_SCRIPT], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"crashed (rc {proc.returncode}): {proc.stderr[-2000:]}"
    rows = json.loads(proc.stdout)
    seen = {(cls, name) for cls, name, _, _ in rows}
    for cls, names in {"ImpulseShaper": ["step", "run", "reset", "taps", "delay_samples", "fault", "fault_count",
                                         "input_bound", "configured", "config", "configure"],
                       "Smcpe": ["step", "step_into", "run", "reset", "set_input_matrix", "s", "perturbation", "u",
                                 "M", "N", "fault", "fault_count", "configured", "config", "configure"],
                       "TimeOptimalTrajectory": ["step", "sample", "run", "reset", "duration", "peak_acceleration",
                                                 "dt", "index", "configured", "config", "configure"],
                       "ImpulseShaper.Config": ["amplitudes", "times", "count", "dt", "rounding", "y_min", "y_max"],
                       "Smcpe.Config": ["dt", "surface", "P", "k", "eps", "B", "u_min", "u_max"],
                       "TimeOptimalTrajectory.Config": ["distance", "inertia", "u_max", "gamma", "dt", "jerk_max"],
                       "Result": ["status", "field", "rule", "message"]}.items():
        for name in names:
            assert (cls, name) in seen, (cls, name)
    for cls, name, how, result in rows:
        if name == "validate":
            assert result.startswith("TypeError: config: ") and "__init__ was not called" in result, result
        else:
            assert result == f"TypeError: {cls}: __init__ was not called", (cls, name, how, result)


def test_second_init_is_harmless():
    s = IS(**SHAPER_KW)
    y = s.run(np.ones(30))
    s.__init__([1.0], [0.0], 1e-3)  # ignored (retuning is configure())
    s.reset()
    np.testing.assert_array_equal(s.run(np.ones(30)), y)


def test_method_on_an_object_of_another_class_is_a_type_error():
    with pytest.raises(TypeError, match="^ImpulseShaper"):
        IS.step(TR(**TRAJ_KW), 1.0)


# -- 2. one set of converters -----------------------------------------------------------------------------------------
NOT_REAL = [True, np.bool_(True), "1", b"1", bytearray(b"1"), memoryview(b"1"), 1j, np.complex128(1), object(), None,
            [1.0, None]]


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_non_real_scalars_are_type_errors_naming_the_parameter(bad):
    with pytest.raises(TypeError, match="^dt"):
        TR(1.0, 1.0, 1.0, dt=bad)
    with pytest.raises(TypeError, match="^distance"):
        TR(bad, 1.0, 1.0)
    with pytest.raises(TypeError, match="^dt"):
        SM(**dict(SMCPE_KW, dt=bad))
    with pytest.raises(TypeError, match="^P"):
        SM(**dict(SMCPE_KW, P=bad))
    with pytest.raises(TypeError, match="^dt"):
        IS(**dict(SHAPER_KW, dt=bad))
    with pytest.raises(TypeError, match="^x"):
        IS(**SHAPER_KW).step(bad)
    with pytest.raises(TypeError, match="^x0"):
        IS(**SHAPER_KW).reset(bad)
    if bad is not None:  # None is "no jerk limit"
        with pytest.raises(TypeError, match="^jerk_max"):
            TR(1.0, 1.0, 1.0, jerk_max=bad)


def test_the_reported_acceptance_of_bool_dt_is_gone():
    with pytest.raises(TypeError, match="^distance"):
        TR(True, 1.0, 1.0, dt=True)


@pytest.mark.parametrize("bad", [bytearray(b"\x01\x02\x03\x04"), memoryview(b"\x01\x02\x03\x04"),
                                 np.array([True] * 4), np.array([1j] * 4), np.array(["a"] * 4),
                                 np.array([1.0] * 4, dtype=object), [True, False, True, True]], ids=repr)
def test_non_real_arrays_are_type_errors_not_uint8(bad):
    with pytest.raises(TypeError, match="^amplitudes"):
        IS(bad, [0.0, 0.1, 0.2, 0.3], 1e-3)
    with pytest.raises(TypeError, match="^x"):
        IS(**SHAPER_KW).run(bad)
    with pytest.raises(TypeError, match="^x"):
        SM(**SMCPE_KW).step(bad, np.zeros(5))
    with pytest.raises(TypeError, match="^surface"):
        SM(**dict(SMCPE_KW, surface=bad[:3]))


def test_every_real_input_form_gives_the_same_result():
    X, XD = smcpe_inputs(1, 4)
    ref = SM(**SMCPE_KW)
    want = np.array([ref.step(x, xd) for x, xd in zip(X, XD)])
    forms = [lambda a: a, lambda a: a.tolist(), lambda a: a.astype(">f8"), lambda a: np.asfortranarray(a),
             lambda a: np.repeat(a, 2, axis=-1)[..., ::2], lambda a: a[0], lambda a: a.astype(np.longdouble)]
    for form in forms:
        c = SM(**SMCPE_KW)
        got = np.array([c.step(form(x), form(xd)) for x, xd in zip(X, XD)])
        np.testing.assert_array_equal(got, want)
    cfg = dict(SMCPE_KW, dt=np.float32(1e-3), P=np.int8(1), k=np.float16(0.5), B=2, eps=np.array(0.1))
    c = SM(**cfg)
    assert c.config.dt == np.float32(1e-3) and c.config.P[0] == 1.0 and c.config.B[0, 0] == 2.0
    s = IS(np.array([1, 2, 1], dtype=np.int16), (0.0, 0.0105, 0.021), 1e-3)
    t = IS(**SHAPER_KW)
    x = np.sin(np.arange(100) * 0.1)
    np.testing.assert_array_equal(s.run(x), t.run(x))
    np.testing.assert_array_equal(IS(**SHAPER_KW).run(x.astype(np.float32)), IS(**SHAPER_KW).run(x.astype(np.float32).astype(float)))
    np.testing.assert_array_equal(IS(**SHAPER_KW).run(x[::-1]), IS(**SHAPER_KW).run(x[::-1].copy()))


K_RANGE = "must be in [0, 2**63 - 1]"


@pytest.mark.parametrize("k", [2**63, 2**64, -1, -(2**70), np.uint64(2**63), np.int64(-5)], ids=repr)
def test_sample_index_out_of_range(k):
    tr = TR(**TRAJ_KW)
    with pytest.raises((ValueError, OverflowError)) as exc:
        tr.sample(k)
    assert str(exc.value).startswith("k: " + K_RANGE), str(exc.value)
    if -(2**63) <= k < 2**64:
        with pytest.raises((ValueError, OverflowError)) as exc:
            tr.sample(np.array([0, k], dtype=np.uint64 if k >= 0 else np.int64))
        assert str(exc.value).startswith("k: " + K_RANGE), str(exc.value)
    with pytest.raises((ValueError, OverflowError)) as exc:
        tr.run(k)
    assert str(exc.value).startswith("n: "), str(exc.value)


@pytest.mark.parametrize("k", [1.0, np.float64(2.0), True, np.bool_(False), "3", None, 1j, np.array([0.5])], ids=repr)
def test_sample_index_type(k):
    tr = TR(**TRAJ_KW)
    with pytest.raises(TypeError, match="^k"):
        tr.sample(k)
    if not isinstance(k, np.ndarray):
        with pytest.raises(TypeError, match="^n"):
            tr.run(k)


def test_sample_index_forms_agree():
    tr = TR(**TRAJ_KW)
    k = 2**63 - 1
    want = tr.sample(np.array([3, 1000, k], dtype=np.int64))
    np.testing.assert_array_equal(tr.sample(3), want[:1])
    np.testing.assert_array_equal(tr.sample(np.int32(3)), want[:1])
    np.testing.assert_array_equal(tr.sample(np.uint64(k)), want[2:])
    np.testing.assert_array_equal(tr.sample(np.array([3, 1000, k], dtype=np.uint64)), want)
    np.testing.assert_array_equal(tr.sample([3, 1000, k]), want)
    np.testing.assert_array_equal(tr.sample(np.array([3, 200], dtype=np.uint8)), tr.sample(np.array([3, 200])))
    assert tr.run(np.int64(4)).shape == (4, 5)


# -- 3. Status and Result ------------------------------------------------------------------------------------------------
def test_status_enum_is_complete():
    """_core.Status is every enumerator of the core's flexctl::Status, read from status.hpp itself."""
    import re
    from pathlib import Path

    header = (Path(__file__).resolve().parents[1] / "cpp" / "include" / "flexctl" / "status.hpp").read_text()
    body = re.search(r"enum class Status : std::uint8_t \{(.*?)\};", header, re.S).group(1)
    names = re.findall(r"^\s*(\w+)(?: = 0)?,", body, re.M)
    assert names[0] == "Ok" and len(names) >= 5
    assert list(_core.Status.__members__) == names
    assert [int(v) for v in _core.Status.__members__.values()] == list(range(len(names)))
    assert _core.Status.Ok.description == "ok"
    assert all(s.description and s.description != "unknown status" for s in _core.Status.__members__.values())


@pytest.mark.parametrize("cls,kw,field", [
    (IS, dict(SHAPER_KW, dt=0.0), "dt"), (IS, dict(SHAPER_KW, dt=float("nan")), "dt"),
    (IS, dict(SHAPER_KW, times=[0.0, 0.2, 0.1]), "times"), (IS, dict(SHAPER_KW, amplitudes=[1.0, -2.0, 1.0]), "amplitudes"),
    (SM, dict(SMCPE_KW, eps=0.0), "eps"), (SM, dict(SMCPE_KW, surface=[1.0, -3.0, 3.0]), "surface"),
    (SM, dict(SMCPE_KW, B=0.0), "B"), (SM, dict(SMCPE_KW, u_min=2.0), "u_min"),
    (TR, dict(TRAJ_KW, inertia=-1.0), "inertia"), (TR, dict(TRAJ_KW, gamma=float("inf")), "gamma"),
    (TR, dict(TRAJ_KW, dt=0.0), "dt"),
])
def test_rejection_message_is_the_cores(cls, kw, field):
    r = cls.validate(cls.Config(**kw))  # never raises for a bad value
    assert isinstance(r, _core.Result) and not r and r.field == field and r.status != _core.Status.Ok
    assert r.message == f"{r.field}: {r.status.description} ({r.rule})"
    assert repr(r) == f"Result(Status.{r.status.name}, field='{field}')"
    with pytest.raises(ValueError) as exc:
        cls(**kw)
    assert str(exc.value) == r.message
    ok = cls.validate(cls.Config(**GOOD[cls]))
    assert ok and ok.status == _core.Status.Ok and ok.field == "" and ok.message == ""


def test_binding_level_shape_checks_name_the_python_parameter():
    with pytest.raises(ValueError, match="^amplitudes: expected a 1-D array of 1 to 128"):
        IS(np.ones(129), np.zeros(129), 1e-3)
    cfg = IS.Config([1.0], [0.0], 1e-3)  # refused when set (a long array is not copied first), the old value kept
    for name in ("amplitudes", "times"):
        with pytest.raises(ValueError, match=f"^{name}: expected a 1-D array of 1 to 128"):
            setattr(cfg, name, np.ones(129))
    assert cfg.count == 1 and cfg.times.tolist() == [0.0]
    with pytest.raises(ValueError, match="^times: must have the same length"):
        IS([1.0, 1.0], [0.0], 1e-3)
    with pytest.raises(ValueError, match="^B: .*M <= 3"):
        SM(**dict(SMCPE_KW, B=np.eye(4), surface=[1.0], P=1.0))
    with pytest.raises(ValueError, match="^surface"):
        SM(**dict(SMCPE_KW, surface=[1.0, 4.0, 6.0, 4.0]))
    with pytest.raises(ValueError, match="^P"):
        SM(**dict(SMCPE_KW, P=[1.0, 2.0]))
    cfg = SM.Config(**dict(SMCPE_KW, surface=[[1.0, 3.0, 3.0]]))
    cfg.B = np.eye(2)  # each field's own shape is fine; their agreement is checked at validate()
    with pytest.raises(ValueError, match="^surface"):
        SM.validate(cfg)
    with pytest.raises(ValueError, match="^jerk_max"):
        TR.Config(**TRAJ_KW, jerk_max=0.0)
    with pytest.raises(ValueError, match="^rounding"):
        IS.Config(**SHAPER_KW, rounding="floor")


# -- 4. Config, validate, configure, config ------------------------------------------------------------------------------
@pytest.mark.parametrize("cls,kw", [(IS, SHAPER_KW), (SM, SMCPE_KW), (SM, SMCPE2_KW), (TR, TRAJ_KW),
                                    (TR, dict(TRAJ_KW, jerk_max=0.5))])
def test_constructor_is_config_plus_configure(cls, kw):
    a = cls(**kw)
    b = cls(**OTHER[cls])  # retuned in place to the same Config
    b.configure(cls.Config(**kw))
    c = cls.__new__(cls)
    c.__init__(*[kw[n] for n in POSITIONAL[cls] if n in kw], **{n: v for n, v in kw.items() if n not in POSITIONAL[cls]})
    assert a.configured and b.configured and c.configured
    if cls is IS:
        x = np.sin(np.arange(200) * 0.1)
        outs = [o.run(x) for o in (a, b, c)]
    elif cls is SM:
        X, XD = smcpe_inputs(a.M, a.N)
        outs = [o.run(X, XD) for o in (a, b, c)]
    else:
        outs = [o.run(300) for o in (a, b, c)]
    for o in outs[1:]:
        assert o.tobytes() == outs[0].tobytes()


def test_config_fields_read_write_and_config_is_a_copy():
    s = IS(**SHAPER_KW, rounding="nearest", y_min=-2.0, y_max=3.0)
    cfg = s.config
    assert cfg.count == 3 and cfg.rounding == "nearest" and (cfg.y_min, cfg.y_max, cfg.dt) == (-2.0, 3.0, 1e-3)
    np.testing.assert_array_equal(cfg.amplitudes, [1.0, 2.0, 1.0])
    assert isinstance(cfg.amplitudes, np.ndarray) and cfg.amplitudes.dtype == np.float64
    cfg.amplitudes = [1.0, 1.0]
    cfg.times = [0.0, 0.05]
    cfg.y_max = 0.25
    assert s.config.count == 3 and s.config.y_max == 3.0  # the copy changed, not the shaper
    s.configure(cfg)
    assert s.config.count == 2 and s.delay_samples == 50 and s.run(np.ones(5))[-1] == 0.25
    sc = IS.Config(shaping.zv(5.0), 1e-3)
    assert sc.count == 2 and sc.rounding == "split"

    c = SM(**SMCPE_KW)
    k = c.config
    assert (k.B.shape, k.surface.shape, k.P.shape) == ((1, 1), (1, 3), (1,))
    k.P = 3.0
    assert k.P == 3.0 and c.config.P[0] == 1.0
    t = TR(**TRAJ_KW)
    assert t.config.jerk_max is None and t.config.gamma == 20.0
    k = t.config
    k.jerk_max = 0.5
    t.configure(k)
    assert t.config.jerk_max == 0.5 and t.jerk_time > 0.0
    k.jerk_max = None
    t.configure(k)
    assert t.config.jerk_max is None and t.jerk_time == 0.0


@pytest.mark.parametrize("cls,kw,bad", [(IS, SHAPER_KW, dict(dt=-1.0)), (IS, SHAPER_KW, dict(times=[0.0, 0.1, 100.0])),
                                         (SM, SMCPE_KW, dict(B=0.0)), (SM, SMCPE_KW, dict(SMCPE2_KW, B=[[1, 2], [2, 4]])),
                                         (TR, TRAJ_KW, dict(u_max=0.0))])
def test_rejected_configure_keeps_the_old_configuration(cls, kw, bad):
    obj, ref = cls(**kw), cls(**kw)
    with pytest.raises(ValueError):
        obj.configure(cls.Config(**dict(kw, **bad)))
    if cls is IS:
        x = np.sin(np.arange(200) * 0.1)
        assert obj.run(x).tobytes() == ref.run(x).tobytes()
    elif cls is SM:
        assert (obj.M, obj.N) == (1, 4)
        X, XD = smcpe_inputs(1, 4)
        assert obj.run(X, XD).tobytes() == ref.run(X, XD).tobytes()
    else:
        assert obj.duration == ref.duration and obj.run(100).tobytes() == ref.run(100).tobytes()


def test_smcpe_configure_can_change_the_shape():
    c = SM(**SMCPE_KW)
    c.configure(SM.Config(**SMCPE2_KW))
    assert (c.M, c.N) == (2, 3)
    X, XD = smcpe_inputs(2, 3)
    assert c.run(X, XD).tobytes() == SM(**SMCPE2_KW).run(X, XD).tobytes()
    default = SM.Config()
    assert (default.dt, default.B, default.eps) == (0.0, 1.0, 1.0)
    assert SM.validate(default).field == "dt"


# -- 5. batch run(), step(), step_into() ------------------------------------------------------------------------------
def test_shaper_step_is_a_float_and_run_matches_steps():
    s, r = IS(**SHAPER_KW), IS(**SHAPER_KW)
    y = s.step(0.3)
    assert type(y) is float
    x = np.sin(np.arange(5000) * 0.01)
    x[100] = np.nan
    x[200] = 2.0 * s.input_bound  # finite but not storable: a fault
    s.reset()
    want = np.array([r.step(v) for v in x])
    got = s.run(x)
    assert got.tobytes() == want.tobytes()
    assert s.fault_count == r.fault_count == 2
    assert s.input_bound == 2.0 ** np.floor(np.log2(s.input_bound))


def test_smcpe_step_into():
    c, r = SM(**SMCPE2_KW), SM(**SMCPE2_KW)
    X, XD = smcpe_inputs(2, 3)
    out = np.empty(2)
    for x, xd in zip(X, XD):
        assert c.step_into(out, x, xd) is out
        np.testing.assert_array_equal(out, r.step(x, xd))
    with pytest.raises(TypeError, match="^out"):
        c.step_into(np.empty(2, dtype=np.float32), X[0], XD[0])
    with pytest.raises(TypeError, match="^out"):
        c.step_into(np.empty(4)[::2], X[0], XD[0])
    with pytest.raises(ValueError, match="^out"):
        c.step_into(np.empty(3), X[0], XD[0])
    frozen = np.empty(2)
    frozen.flags.writeable = False
    with pytest.raises(TypeError, match="^out"):
        c.step_into(frozen, X[0], XD[0])
    u = c.step(X[0], XD[0])
    assert u is not c.step(X[0], XD[0]) and u.shape == (2,)


def test_trajectory_run_matches_steps():
    a, b = TR(**TRAJ_KW, jerk_max=0.3), TR(**TRAJ_KW, jerk_max=0.3)
    rows = a.run(3000)
    assert rows.tobytes() == np.array([b.step() for _ in range(3000)]).tobytes()
    assert a.index == b.index == 3000


def test_docstrings_cite_papers():
    for obj in (IS, SM, TR):
        assert "Jalili & Olgac" in obj.__doc__
        assert "ALGORITHMS" not in obj.__doc__ and "seed" not in obj.__doc__.lower()


def test_config_repr_shows_every_field():
    """A Config read back from a running controller prints as its fields (to paste into firmware)."""
    cases = [
        (_core.Smcpe(1e-3, [1.0, 3.0, 3.0], 1.0, 0.5, 0.1, 1.0, -1.0, 1.0),
         ["dt", "surface", "P", "k", "eps", "B", "u_min", "u_max"]),
        (_core.ImpulseShaper([1.0, 1.0], [0.0, 0.1], 1e-3), ["amplitudes", "times", "count", "dt", "rounding"]),
        (_core.TimeOptimalTrajectory(1.0, 2.0, 1.0, 20.0, 1e-3), ["distance", "inertia", "u_max", "gamma", "jerk_max"]),
    ]
    for obj, fields in cases:
        text = repr(obj.config)
        assert text.startswith(type(obj).__name__ + ".Config(") and text.endswith(")"), text
        for f in fields:
            assert f"{f}=" in text, (f, text)
    assert "jerk_max=None" in repr(_core.TimeOptimalTrajectory(1.0, 2.0, 1.0).config)


NESTED_CONFIGS = [name for name in dir(_core) if isinstance(getattr(_core, name), type)
                  and isinstance(getattr(getattr(_core, name), "Config", None), type)]


@pytest.mark.parametrize("name", NESTED_CONFIGS)
def test_a_config_class_names_itself_in_full(name):
    """Every Config names itself as <Class>.Config in messages that show a type (C-level tp_name) and in its repr,
    never as a bare flexctl._core.Config shared by all nine."""
    cfg = getattr(_core, name).Config()
    with pytest.raises(TypeError, match=rf"^model: expected Preisach, got flexctl\._core\.{name}\.Config$"):
        _core.Cnia(cfg)
    assert repr(cfg).startswith(f"{name}.Config(")
    assert type(cfg).__qualname__ == f"{name}.Config"


def _choice_fields():
    from contract import REGISTRY

    seen = set()
    for row in REGISTRY:
        for name, v in row.good.items():
            if isinstance(v, str) and (row.core, name) not in seen:
                seen.add((row.core, name))
                yield pytest.param(row, name, id=f"{row.id}-{name}")


class _Shows(str):
    """A str whose __str__ and __eq__ tell another story than its own characters."""

    def __str__(self):
        return "not-a-choice"

    def __eq__(self, other):
        return False

    __hash__ = str.__hash__


@pytest.mark.parametrize("row,name", list(_choice_fields()))
def test_a_choice_is_read_from_the_string_itself(row, name):
    """Core and reference read a choice from the string's characters: a subclass's __str__/__eq__ decides nothing;
    strings UTF-8 cannot encode or that hold a NUL are refused with a message naming the field, whole."""
    good = row.good[name]
    for impl in ("core", "reference"):
        obj = row.make(impl, **{name: _Shows(good)})
        cfg = obj.config
        got = getattr(cfg, name) if not isinstance(cfg, dict) else cfg[name]
        assert type(got) is str and str.__eq__(got, good), (impl, got)
    for bad in ("\udcff", good + "\x00", "\x00" + good):
        for impl in ("core", "reference"):
            with pytest.raises(ValueError, match=rf"^{name}: ") as err:
                row.make(impl, **{name: bad})
            assert "\x00" not in str(err.value) and (impl == "reference" or "x00" in str(err.value) or "udcff" in str(err.value))


def _every_function_of_core():
    """(label, callable) for every class, nested Config, constructor, method and static method of _core."""
    def walk(scope, label):
        for name in sorted(vars(scope)):
            v = getattr(scope, name)
            if isinstance(v, type) and v.__module__ == _core.__name__ and name != "__class__":
                yield f"{label}{name}", v
                yield from walk(v, f"{label}{name}.")
            elif callable(v) and not isinstance(v, type) and (not name.startswith("__") or name == "__init__"):
                yield f"{label}{name}", v
    return list(walk(_core, ""))


def test_a_keyword_name_that_utf8_cannot_encode_is_refused_everywhere():
    """pybind11's dispatcher writes keyword names into its 'incompatible arguments' message as UTF-8 outside any try
    block: f(**{"\\udcff": 1}) aborted the process. Every function of _core now refuses it with a TypeError that
    shows the name escaped."""
    funcs = _every_function_of_core()
    assert len(funcs) > 100
    for label, f in funcs:
        with pytest.raises(TypeError) as err:
            f(**{"\udcff": 1})
        if type(f).__name__ in ("builtin_function_or_method", "method"):  # pybind11's own: the name is shown
            assert "udcff" in str(err.value), (label, str(err.value))


@pytest.mark.parametrize("cls", ["TimeOptimalTrajectory", "CommandTable"])
def test_a_run_too_long_to_allocate_names_n(cls):
    from contract import REGISTRY

    row = next(r for r in REGISTRY if r.core is getattr(_core, cls))
    with pytest.raises(MemoryError, match=r"^n: the \(1000000000000, \d+\) float64 result cannot be allocated"):
        row.make("core").run(10**12)


def _with_inputs():
    from contract import WITH_INPUTS

    return [pytest.param(r, id=r.id) for r in WITH_INPUTS]


@pytest.mark.parametrize("row", _with_inputs())
def test_a_batch_too_large_to_copy_names_its_array(row):
    """A broadcast record of 10**11 samples (no memory of its own) must be copied to run: the MemoryError names
    the argument, as every refusal does, instead of numpy's unnamed message."""
    from flexctl import _testing as testing

    args = [np.asarray(a) for a in row.batch(row.inputs(testing.rng(0), 2))]
    args[0] = np.broadcast_to(args[0][:1], (10**11,) + args[0].shape[1:])
    with pytest.raises(MemoryError, match=r"^[A-Za-z_]\w*: .* cannot be allocated"):
        row.make("core").run(*args)


def test_an_object_that_only_claims_to_be_an_integer_is_refused_naming_the_parameter():
    class Claims:
        __class__ = np.int64  # isinstance(x, np.integer) is True, but it is no integer

    with pytest.raises(TypeError, match=r"^n: expected an integer"):
        _core.TimeOptimalTrajectory(distance=1.0, inertia=1.0, u_max=1.0).run(Claims())


@pytest.mark.parametrize("row,name", list(_choice_fields()))
def test_a_refused_choice_is_shown_cut_short(row, name):
    """A 10 MB value is not repeated in the message: the first characters (whole UTF-8 characters) and '...'."""
    for bad in ("x" * 10**6, "\u00e9" * 10**5):
        with pytest.raises(ValueError, match=rf"^{name}: ") as err:
            row.make("core", **{name: bad})
        assert len(str(err.value)) < 300 and str(err.value).endswith("...'")

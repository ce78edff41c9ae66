"""TO-SMCPE and SI-SMCPE on the two-mass plant under stiffness error (Jalili & Olgac (1998) sec. 4.2, Fig. 9).

Set-up (Jalili & Olgac (1998) eq. 27-32)
---------------------------
Plant ``m1 x1'' + k (x1 - x2) = u``, ``m2 x2'' - k (x1 - x2) = 0``, m1 = m2 = 1, output x2, move from rest
to x2 = 1, ``|u| <= 1``. Simulated exactly (ZOH at dt = 1 ms, :meth:`TwoMass.discretize`) with the *true*
stiffness k in {0.4, 0.7, 1.0, 3.5} for 40 s; the controller only knows the nominal k = 1.

Controller: :class:`flexctl._core.Smcpe` with M = 1, N = 4 on ``x = [x2, x2', x2'', x2''']``, where
x2'' and x2''' are reconstructed from the measured states with the nominal stiffness (eq. 30,
:meth:`TwoMass.measure`), and ``B = k_nom/(m1 m2) = 1`` (eq. 28). With that reconstruction the gain
the perturbation estimator sees is exactly ``B`` whatever the true k.

Why SMCPE is robust to k here (derivation, checked by the sweep)
----------------------------------------------------------------
Write ``c = k_nom/k``. The reconstructed x2'' is c times the true one, so when SMCPE holds
``s = e''' + C2 e'' + C1 e' + C0 e = 0`` on the reconstructed derivatives, the output obeys
``c x2''' + c C2 x2'' + C1 x2' + C0 x2 = (reference terms)``. A cubic with positive coefficients is
Hurwitz iff ``(c C2) C1 > c C0``, i.e. ``C1 C2 > C0``: the sliding motion is stable for *every* c > 0.
What limits the range in practice: (a) for small k (large c) two roots approach the origin (for the
chosen surface and k = 0.1: -0.046 +- 0.18j, a 22 s time constant), so the run does not settle in 40 s;
(b) for large k the term ``C1 (x2'' - x2''_reconstructed) = C1 (1 - c) x2''`` in s' is not seen by the
estimator (it estimates x2'''' only) and must be beaten by the boundary layer's gain k/eps; when it is
not, the loop falls into a limit cycle at the actuator limits.

Parameters and why
------------------
* Surface (eq. 29, coefficients not legible in the paper): ``(lambda + 1)^3``, ``C = [C0, C1, C2] = [1, 3, 3]``.
  A triple pole at -1 (1 s time constant) is below the nominal flexible mode (sqrt 2 rad/s), so |u| <= 1
  suffices to stay on it, and fast against the ~15 s move; C1 C2 / C0 = 9 (the robustness margin above).
* ``P = 0``: the paper's runs with the saturated actuator use P = 0 (Fig. 7(b),(d), Fig. 8).
* ``k = 1``, ``eps = 0.1``: inside the boundary layer s decays at k/eps = 10 rad/s, ten times the surface
  poles. eps = 0.2 (5 rad/s) loses the runs above k ~ 7 (limit cycle (b)), eps = 0.05 doubles TO's
  control jumps (below) for no gain in range.
* TO-SMCPE reference: :class:`flexctl.reference.TimeOptimalTrajectory` for the rigidised model ``(m1 + m2) x'' = u``,
  distance 1, gamma = 20 (the paper's choice for Fig. 9), ``|u| <= 1``, derivatives 0..4 fed as xd. The
  primary profile is **jerk-limited** with ``jerk_max = 0.0125`` m/s^3 (2 s jerk ramps, 14.8 s instead of
  12.65 s). Reason: with N = 4 the surface contains e'' and xi contains C1 e'', so the bang-bang profile's
  jumps of xd'' (2a = 0.05 at t_s/2) go straight into u: ``du ~ ((k/eps + P) C2 + C1) 2a / B = 1.65`` (clipped
  to the actuator range), no smaller than the shaper's. The paper says so itself (sec. 4.2.4: "discontinuities
  in TO-SMCPE appear because of the s-dynamic defined in eqn (29) ... the sliding function uses the second
  derivative ... Further improvements ... by smoothing the second derivative"). The jerk limit is that
  smoothing: xd'' is continuous, only xd''' steps (by J), and the largest control jump is predicted as
  ``(k/eps + P + C2) J / B = 13 x 0.0125 = 0.1625``. The paper's unsmoothed **bang-bang** TO-SMCPE is run
  too and reported under ``"variants"`` with ``"profile": "bang-bang"`` (``"cases"`` holds one TO-SMCPE and
  one SI-SMCPE entry per k).
* SI-SMCPE reference: a unit step through four ZV sequences convolved (the paper: "four impulse sequences are
  convolved"), all at the nominal wn = sqrt 2 rad/s: ``ZV^4 = ZVDDD``, impulses 1:4:6:4:1 / 16 at multiples
  of pi/wn (8.9 s). The plant has one flexible mode, so the four sequences can only be of that mode; and
  the paper stresses that the shaper needs the (uncertain) frequency, i.e. it was designed at the nominal
  one. (Designing the four ZVs at the four test stiffnesses instead would use the unknown true plant;
  it gives max_du ~0.61 because no impulse exceeds 1/16.) The shaped command is a staircase, so its
  desired derivatives 1..4 are zero (the paper's SI-SMCPE); delays between samples are split
  (``ImpulseShaper`` default). Each step of the staircase enters s through C0 e, so u jumps by
  ``(k/eps + P) C0 A_i / B`` (up to 3.75 for the 6/16 impulse: clipped by the actuator).

Metrics per case
----------------
``final_error = |x2(40 s) - 1|``; ``overshoot = max(0, max x2 - 1)`` (fraction of the unit move);
``settling_time``: the first time after which ``|x2 - 1| <= 0.02`` for the rest of the run (``None`` if it
never does); ``peak_u = max |u|``; ``max_du = max |u_k - u_(k-1)|`` with ``u_(-1) = 0`` (the actuator rests
before t = 0) and the time t_k at which it occurs; ``stable``: the
test of :func:`is_stable`. ``run()`` adds the stiffness sweep (:func:`stiffness_sweep`, built on the generic
:func:`flexctl.sweep.stable_range`) of
both primary schemes under ``"sweep"``, on :data:`SWEEP_GRID` (0.1 to 20, ratio 10^0.1, ends bisected to 1 %).

What the sweep finds (1 ms, 40 s): TO-SMCPE is stable for about 0.30 <= k <= 12.3 and SI-SMCPE for
0.29 <= k <= 10.1, against 0.44 < k < 3.27 for the H-infinity design. The two ends differ in kind, as the
derivation predicts: at the low end the runs are bounded and still converging, only too slowly for the 40 s
window (k = 0.1 is within 1 % by 120 s); above the high end u settles into a limit cycle between the actuator
limits and never converges.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ... import _core, _validate, shaping, sim, sweep
from ... import plot as fplot
from ..plants import TwoMass
from ...reference.time_optimal_trajectory import TimeOptimalTrajectory, at

NAME = "two-mass"
SUMMARY = "TO-/SI-SMCPE on the two-mass plant at k = 0.4/0.7/1/3.5 (nominal 1) and the stable stiffness range"

DT = 1e-3
T_END = 40.0
K_NOMINAL = 1.0
K_VALUES = (0.4, 0.7, 1.0, 3.5)  # Jalili & Olgac Fig. 9
M1 = M2 = 1.0
DISTANCE = 1.0
U_MAX = 1.0
GAMMA = 20.0
JERK_MAX = 0.0125  # m/s^3: 2 s ramps of the 0.025 m/s^2 acceleration (see the module docstring)
SURFACE = (1.0, 3.0, 3.0)  # C0, C1, C2 of (lambda + 1)^3
P_GAIN = 0.0
K_SWITCH = 1.0
EPS = 0.1
SETTLING_BAND = 0.02
#: Largest |x1|, |x2| (m) a stable run may reach.
BOUND = 10.0
#: A simulation stops (its remaining samples NaN) once some |state| exceeds this: diverged.
DIVERGED = 1e6
#: Length of the final window (s) that must lie within TOLERANCE of the target.
TAIL = 2.0
#: Allowed |x2 - 1| over the final window.
TOLERANCE = 1e-2
#: Default grid of :func:`stiffness_sweep`: 21 points, geometric over [0.1, 10] (ratio 10^0.1 ~ 1.26; contains
#: 0.1, 1 and 10).
K_GRID = tuple(float(k) for k in np.geomspace(0.1, 10.0, 21))
#: The demo's grid: K_GRID continued to 10^1.3 ~ 20, because both schemes are still stable at k = 10 and the
#: upper end is only found beyond it.
SWEEP_GRID = tuple(float(10.0 ** (i / 10.0)) for i in range(-10, 14))

#: (method, profile) pairs the demo reports; the first of each method is its primary profile.
SCHEMES = (("TO-SMCPE", "jerk-limited"), ("TO-SMCPE", "bang-bang"), ("SI-SMCPE", "zv^4"))
_PROFILES = {"TO-SMCPE": ("jerk-limited", "bang-bang"), "SI-SMCPE": ("zv^4",)}


def default_profile(method: str) -> str:
    """The primary reference profile of ``method``."""
    if method not in _PROFILES:
        raise ValueError(f"method: expected one of {', '.join(_PROFILES)}, got {method!r}")
    return _PROFILES[method][0]


def nominal_wn() -> float:
    """Nominal flexible-mode frequency sqrt(k_nom (m1 + m2)/(m1 m2)), rad/s (eq. 32)."""
    return TwoMass(M1, M2, K_NOMINAL).wn


def shaper() -> shaping.Shaper:
    """SI-SMCPE's impulse train: four ZV sequences at the nominal wn, convolved (= ZVDDD)."""
    z = shaping.zv(nominal_wn())
    return shaping.convolve(z, z, z, z)


def trajectory(profile: str = "jerk-limited") -> TimeOptimalTrajectory:
    """TO-SMCPE's profile: rigid model (m1 + m2) x'' = u, |u| <= 1, distance 1, gamma = 20."""
    if profile not in _PROFILES["TO-SMCPE"]:
        raise ValueError(f"profile: expected one of {', '.join(_PROFILES['TO-SMCPE'])}, got {profile!r}")
    return TimeOptimalTrajectory(DISTANCE, M1 + M2, U_MAX, gamma=GAMMA, jerk_max=JERK_MAX if profile == "jerk-limited" else None)


def reference_duration(method: str, profile: str | None = None) -> float:
    """When the reference reaches its final value, s."""
    profile = default_profile(method) if profile is None else profile
    return trajectory(profile).duration if method == "TO-SMCPE" else shaper().duration


def reference(method: str, profile: str | None, n: int, dt: float = DT) -> np.ndarray:
    """Desired derivatives 0..4 at t_k = k dt, shape (n, 5).

    TO-SMCPE: the sampled profile (impulses of its jerk/snap omitted, see
    flexctl.reference.time_optimal_trajectory.at). SI-SMCPE: the shaped unit step in column 0 and zeros elsewhere
    (a staircase has zero derivatives between its steps).
    """
    profile = default_profile(method) if profile is None else profile
    t = sim.time_vector(n, dt)
    if method == "TO-SMCPE":
        return at(trajectory(profile), t, order=4)
    if profile not in _PROFILES["SI-SMCPE"]:
        raise ValueError(f"profile: expected one of {', '.join(_PROFILES['SI-SMCPE'])}, got {profile!r}")
    xd = np.zeros((n, 5))
    xd[:, 0] = _core.ImpulseShaper(shaper(), dt).run(np.full(n, DISTANCE))
    return xd


def controller(dt: float = DT) -> _core.Smcpe:
    """The SMCPE of every case: M = 1, N = 4, B = k_nom/(m1 m2), |u| <= 1."""
    b = TwoMass(M1, M2, K_NOMINAL).nominal_input_gain(K_NOMINAL)
    return _core.Smcpe(dt, list(SURFACE), P_GAIN, K_SWITCH, EPS, b, -U_MAX, U_MAX)


def predicted_to_max_du() -> float:
    """Largest control jump of the jerk-limited TO-SMCPE: xd''' steps by J, s by J and xi by C2 J."""
    b = TwoMass(M1, M2, K_NOMINAL).nominal_input_gain(K_NOMINAL)
    return (K_SWITCH / EPS + P_GAIN + SURFACE[2]) * JERK_MAX / b


@functools.lru_cache(maxsize=32)
def simulate(method: str, k: float, profile: str | None = None, t_end: float = T_END, dt: float = DT):
    """Closed-loop run with true stiffness ``k``.

    Returns
    -------
    t : numpy.ndarray, shape (n + 1,)
    states : numpy.ndarray, shape (n + 1, 4)
        ``[x1, x2, v1, v2]`` at t_0..t_n.
    u : numpy.ndarray, shape (n,)
        Applied force (after the actuator clamp), held on [t_k, t_k+1).
    faulted : bool
        The controller reported a non-finite input or result.

    The arrays are read-only (results are cached for ``plot`` after ``run``).
    """
    n = int(round(t_end / dt))
    xd = reference(method, profile, n, dt)
    plant = TwoMass(M1, M2, k)
    ad, bd = plant.discretize(dt)
    # The reconstruction of eq. 30 is linear in the state: y = C x with C built from measure() itself
    # (it uses the masses and k_nom only, never the true k), so the 40 000-step loop runs in C++
    # (sim.run_closed_loop -> Smcpe.run_linear_plant). A run is cut (NaN from there on) once a state
    # leaves DIVERGED (|u| <= 1 keeps every state of a 40 s run far below it).
    cmeas = plant.measure(np.eye(4), K_NOMINAL).T
    ctl = controller(dt)
    states, u2 = sim.run_closed_loop(ctl, ad, bd, cmeas, xd, state_bound=DIVERGED)
    u = u2[:, 0]
    faulted = ctl.fault_count > 0  # a fresh controller: some step faulted
    t = sim.time_vector(n + 1, dt)
    for a in (t, states, u):
        a.setflags(write=False)
    return t, states, u, bool(faulted)


# -- stability of a run and the stable stiffness range ---------------------------------------------------------------
def tail_error(x2, dt: float, target: float = 1.0, tail: float = TAIL) -> float:
    """``max |x2 - target|`` over the last ``tail`` seconds of the samples ``x2`` (inf if not finite)."""
    y = np.asarray(x2, dtype=np.float64)
    m = max(1, int(round(_validate.positive(tail, "tail") / _validate.positive(dt, "dt"))))
    w = y[-m:]
    return float(np.max(np.abs(w - target))) if np.all(np.isfinite(w)) else math.inf


def is_stable(states, dt: float, faulted: bool = False, target: float = 1.0) -> bool:
    """A two-mass run is *stable* when, over the whole run, (1.) the controller never faulted and every state
    stayed finite with ``|x1|, |x2| <= BOUND`` (ten times the move: bounded), and (2.) ``max |x2 - target|
    <= TOLERANCE`` over the last ``TAIL`` seconds (converged and staying there; a final window rather than the
    last sample keeps a sustained oscillation that happens to pass through the target from counting).

    A practical, finite-horizon test: a run that is asymptotically stable but too slow to settle within the
    horizon counts as not stable (what limits the range at low k), and so does a bounded limit cycle at the
    actuator limits (what limits it at high k).

    Parameters
    ----------
    states : array_like, shape (n + 1, 4)
        ``[x1, x2, v1, v2]`` at every sample.
    dt : float
        Sample period, s.
    faulted : bool
        Whether the controller reported a fault during the run.
    target : float
        The commanded final position of x2.
    """
    x = np.asarray(states, dtype=np.float64)
    if faulted or not np.all(np.isfinite(x)):
        return False
    if np.max(np.abs(x[:, :2])) > BOUND:
        return False
    return tail_error(x[:, 1], dt, target) <= TOLERANCE


def stiffness_sweep(method: str, k_values=None, *, profile: str | None = None, refine: bool = True,
                    rtol: float = 0.01, progress: bool | None = None, **simulate_kwargs) -> dict:
    """Stable stiffness range of one scheme, the counterpart of Wie & Liu's 0.44 < k < 3.27 for H-infinity
    (Jalili & Olgac 1998, sec. 4.2.4): :func:`flexctl.sweep.stable_range` with :func:`is_stable` of
    :func:`simulate` runs, around the nominal k = 1, ends bisected in log k.

    Parameters
    ----------
    method : {"TO-SMCPE", "SI-SMCPE"}
    k_values : array_like, optional
        Ascending true stiffnesses to try, N/m (> 0); must bracket the nominal 1. Default :data:`K_GRID`.
    profile : str, optional
        The scheme's reference profile; default the primary one (:func:`default_profile`).
    refine : bool
        Bisect each end of the stable range (in log k) to relative width ``rtol``.
    rtol : float
        Relative precision of the refined ends (> 0).
    progress : bool, optional
        Progress bar on stderr. Default: only for 10 runs or more with stderr a terminal.
    **simulate_kwargs
        Passed to :func:`simulate` (``t_end``, ``dt``).

    Returns
    -------
    dict
        ``method``, ``profile``, ``k`` (the grid), ``stable`` (per grid point), ``tail_error`` (per grid
        point, m; ``None`` where not finite), ``stable_range`` ``[low, high]``, ``open_low``/``open_high``,
        ``brackets`` (``{"low": [unstable, stable], "high": [stable, unstable]}``, ``None`` for an open end),
        ``runs`` (simulations made) and ``definition`` (text).

    Raises
    ------
    ValueError
        Unknown method/profile, a non-positive or unsorted ``k_values``, or no stable grid point around
        the nominal stiffness.
    """
    ks = np.asarray(K_GRID if k_values is None else k_values, dtype=np.float64)
    if ks.ndim != 1 or ks.size < 2 or not np.all(np.isfinite(ks)) or np.any(ks <= 0) or np.any(np.diff(ks) <= 0):
        raise ValueError("k_values: expected at least two ascending positive stiffnesses")
    profile = default_profile(method) if profile is None else profile
    reference(method, profile, 1)  # validates method/profile before any long run
    dt = simulate_kwargs.get("dt", DT)

    def stable_at(k: float) -> tuple[bool, float]:
        _, states, _, faulted = simulate(method, float(k), profile=profile, **simulate_kwargs)
        return is_stable(states, dt, faulted), tail_error(states[:, 1], dt)

    r = sweep.stable_range(stable_at, ks, K_NOMINAL, refine=refine, rtol=rtol, progress=progress,
                           label=f"stiffness sweep {method}", name="k_values")
    return {
        "method": method,
        "profile": profile,
        "k": r["values"],
        "stable": r["stable"],
        "tail_error": [e if math.isfinite(e) else None for e in r["extra"]],
        "stable_range": r["stable_range"],
        "open_low": r["open_low"],
        "open_high": r["open_high"],
        "brackets": r["brackets"],
        "runs": r["runs"],
        "definition": (f"bounded (no fault, finite, |x1|,|x2| <= {BOUND:g} m) and max|x2 - 1| <= {TOLERANCE:g} "
                       f"over the last {TAIL:g} s of the run; range = consecutive stable grid points around k = "
                       f"{K_NOMINAL:g}, ends bisected in log k to {rtol:g}"),
    }


def settling_time(t, y, target: float = 1.0, band: float = SETTLING_BAND):
    """First time after which ``|y - target| <= band`` holds to the end (None if it never does)."""
    out = np.abs(np.asarray(y) - target) > band
    if not np.all(np.isfinite(y)) or out[-1]:
        return None
    idx = np.nonzero(out)[0]
    return 0.0 if idx.size == 0 else float(t[idx[-1] + 1])


def case_metrics(method: str, k: float, profile: str | None = None) -> dict:
    """The JSON row of one case."""
    profile = default_profile(method) if profile is None else profile
    t, states, u, faulted = simulate(method, k, profile)
    x2 = states[:, 1]
    # The actuator rests at u = 0 before t = 0, so the first sample's jump from rest counts too.
    du = np.abs(np.diff(u, prepend=0.0))
    j = int(np.nanargmax(du))
    finite = bool(np.all(np.isfinite(states)))
    return {
        "method": method,
        "profile": profile,
        "k": k,
        "final_error": float(abs(x2[-1] - DISTANCE)) if finite else None,
        "overshoot": float(max(0.0, np.max(x2) - DISTANCE) / DISTANCE) if finite else None,
        "settling_time": settling_time(t, x2),
        "peak_u": float(np.nanmax(np.abs(u))),
        "max_du": float(du[j]),
        "max_du_time": float(t[j]),
        "stable": is_stable(states, DT, faulted),
        "reference_duration": reference_duration(method, profile),
    }


def run(with_sweep: bool = True) -> dict:
    every = [case_metrics(m, k, p) for m, p in SCHEMES for k in K_VALUES]
    # "cases": one TO-SMCPE and one SI-SMCPE entry per k (keyed by method and k); the paper's
    # unsmoothed bang-bang TO-SMCPE goes to "variants" with the same fields.
    cases = [c for c in every if c["profile"] != "bang-bang"]
    variants = [c for c in every if c["profile"] == "bang-bang"]
    sh = shaper()
    out = {
        "demo": NAME,
        "dt": DT,
        "t_end": T_END,
        "k_nominal": K_NOMINAL,
        "parameters": {
            "surface": list(SURFACE),
            "P": P_GAIN,
            "k_switch": K_SWITCH,
            "eps": EPS,
            "B": TwoMass(M1, M2, K_NOMINAL).nominal_input_gain(K_NOMINAL),
            "u_max": U_MAX,
            "gamma": GAMMA,
            "jerk_max": JERK_MAX,
            "shaper": {"name": "zv^4 at nominal wn", "wn": nominal_wn(),
                       "amplitudes": sh.amplitudes.tolist(), "times": sh.times.tolist()},
            "predicted_to_max_du": predicted_to_max_du(),
        },
        "cases": cases,
        "variants": variants,
        "h_infinity_stable_range": [0.44, 3.27],  # Wie & Liu, as quoted by Jalili & Olgac (1998)
    }
    if with_sweep:
        out["sweep"] = {m: stiffness_sweep(m, SWEEP_GRID) for m in ("TO-SMCPE", "SI-SMCPE")}
    return out


def _fmt(x, spec):
    return "-" if x is None else format(x, spec)


def report(metrics: dict) -> str:
    lines = [f"{'method':9s} {'profile':12s} {'k':>5s} {'final err':>10s} {'overshoot':>9s} {'t_s(2%)':>8s} "
             f"{'peak u':>7s} {'max du':>7s} {'at t':>7s} stable"]
    for c in metrics["cases"] + metrics["variants"]:
        lines.append(
            f"{c['method']:9s} {c['profile']:12s} {c['k']:5.2f} {_fmt(c['final_error'], '10.2e')} "
            f"{_fmt(c['overshoot'], '9.4f')} {_fmt(c['settling_time'], '8.2f')} {c['peak_u']:7.3f} "
            f"{c['max_du']:7.3f} {c['max_du_time']:7.3f} {'yes' if c['stable'] else 'NO'}"
        )
    p = metrics["parameters"]
    lines.append(f"predicted max du of jerk-limited TO-SMCPE: {p['predicted_to_max_du']:.4f}")
    if "sweep" in metrics:
        lo, hi = metrics["h_infinity_stable_range"]
        lines.append(f"stable stiffness range (H-infinity of Wie & Liu: {lo} < k < {hi}):")
        for m, s in metrics["sweep"].items():
            a, b = s["stable_range"]
            lines.append(f"  {m:9s} [{a:.3f}{'-' if s['open_low'] else ''}, {b:.3f}{'+' if s['open_high'] else ''}]"
                         f"  ({s['runs']} runs)")
        lines.append("  " + next(iter(metrics["sweep"].values()))["definition"])
    return "\n".join(lines)


def plot(metrics: dict, path: str) -> None:
    fig, axes = fplot.figure(2, len(K_VALUES), size=(4 * len(K_VALUES), 7), sharex=True,
                             title="two-mass SMCPE, nominal k = 1 (Jalili & Olgac 1998, Fig. 9)")
    styles = {("TO-SMCPE", "jerk-limited"): "C0", ("TO-SMCPE", "bang-bang"): "C2", ("SI-SMCPE", "zv^4"): "C1"}
    for col, k in enumerate(K_VALUES):
        runs = {f"{m} {p}": simulate(m, k, p) for m, p in styles}
        colors = {f"{m} {p}": {"color": c} for (m, p), c in styles.items()}
        fplot.responses(None, {name: (t, states[:, 1]) for name, (t, states, _, _) in runs.items()},
                        styles=colors, target=1.0, xlabel=None, ylabel="x2 [m]", title=f"k = {k}",
                        legend=col == 0, ax=axes[0, col])
        fplot.responses(None, {name: (t[:-1], u) for name, (t, _, u, _) in runs.items()}, styles=colors,
                        limits=(-U_MAX, U_MAX), lw=0.8, ylabel="u [N]", legend=False, ax=axes[1, col])
    fplot.save(fig, path)

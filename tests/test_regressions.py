"""The defects reported against the controllers, each reproduced exactly as it was reported.

Every test here failed on the code before the fix (configurations accepted whose derived quantities overflow,
core and reference disagreeing on extreme but finite values, an unclamped rest value, and huge finite inputs
that left the state poisoned so that later moderate inputs faulted forever).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexctl import _core, reference
from flexctl.reference import TimeOptimalTrajectory as TrajectoryTwin

NAN = math.nan
SMCPE = dict(dt=1e-3, surface=[1.0, 3.0, 3.0], P=1.0, k=0.5, eps=0.1, B=1.0, u_min=-1.0, u_max=1.0)
BOTH = [_core.Smcpe, reference.Smcpe]


@pytest.mark.parametrize("impl", BOTH, ids=["core", "reference"])
@pytest.mark.parametrize("fld", ["dt", "eps"])
def test_a_reciprocal_that_overflows_is_rejected(impl, fld):
    """dt = 5e-324 or eps = 5e-324 used to be accepted, and the core then faulted at rest (1/dt, 1/eps = inf)."""
    with pytest.raises(ValueError, match=f"^{fld}:"):
        impl(**dict(SMCPE, **{fld: 5e-324}))


def test_trajectory_that_cannot_be_represented_is_rejected():
    """Used to give positions 1e68 times outside [0, D]."""
    with pytest.raises(ValueError, match="^distance:"):
        _core.TimeOptimalTrajectory(1e-300, 3.79e145, 2.77e152, 2.9e-122, 2.18e-180, 1.797e308)
    with pytest.raises(ValueError, match="^distance:"):
        TrajectoryTwin(1e-300, 3.79e145, 2.77e152, 2.9e-122, jerk_max=1.797e308)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("over,accepted", [
    (dict(surface=[1e308] * 3), True),        # Hurwitz (a1 a2 > a0); the core's Routh test overflowed
    (dict(B=1e200 * np.eye(2), surface=[[1.0, 3.0, 3.0]] * 2), True),  # det = 1e400 overflows; B is fine
])
def test_core_and_reference_accept_the_same_smcpe_configurations(over, accepted):
    for impl in BOTH:
        impl(**dict(SMCPE, **over))  # raises if rejected


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_core_and_reference_reject_an_overflowing_amplitude_sum():
    for impl in (_core.ImpulseShaper, reference.ImpulseShaper):
        with pytest.raises(ValueError, match="^amplitudes:"):
            impl([1e308, 1e308], [0.0, 0.1], 1e-3)


@pytest.mark.parametrize("impl", BOTH, ids=["core", "reference"])
def test_the_rest_value_is_clamped(impl):
    """A fault before any good step returned 0 with limits [0.5, 1]."""
    c = impl(1e-3, [1, 3, 3], 1, 0.5, 0.1, 1, 0.5, 1)
    assert c.step([NAN, 0, 0, 0], [0] * 5).tolist() == [0.5]
    assert c.fault


@pytest.mark.parametrize("impl", BOTH, ids=["core", "reference"])
def test_smcpe_resumes_after_huge_finite_inputs(impl):
    """Used to leave every later step([0], [0, 0]) faulted forever (perturbation = inf)."""
    c = impl(1.0, [], 0.0, 0.0, 1.0, 1e308, -1.0, 1.0)
    c.step([0], [0, -1e308])
    c.step([1e308], [0, 0])
    c.step([NAN], [0, 0])
    for _ in range(50):
        u = c.step([0], [0, 0])
        assert not c.fault and np.isfinite(u).all()
    assert np.isfinite(c.perturbation).all()


@pytest.mark.parametrize("impl", [_core.ImpulseShaper, reference.ImpulseShaper], ids=["core", "reference"])
def test_shaper_resumes_after_a_huge_finite_input(impl):
    """Ten 1.0, one 1e308, then 1.0: used to fault again on a good input 500 samples later."""
    sh = impl([3.0, -2.0], [0.0, 0.5], 1e-3, y_min=-10, y_max=10)
    x = np.r_[np.ones(10), 1e308, np.ones(700)]
    faults = []
    for v in x:
        y = sh.step(v)
        assert -10 <= y <= 10
        faults.append(sh.fault)
    assert np.flatnonzero(faults).tolist() == [10]  # only the huge input itself (|x| max|w| overflows)


@pytest.mark.parametrize("impl", BOTH, ids=["core", "reference"])
def test_an_intermediate_overflow_is_not_a_fault(impl):
    """u = -1e308 lies inside [-1e308, 1e308]: the core used to fault (d + u overflowed), the reference did not."""
    c = impl(1.0, [], 0.0, 0.0, 1.0, 1.0, -1e308, 1e308)
    assert c.step([0], [0, -1e308]).tolist() == [-1e308]
    assert not c.fault

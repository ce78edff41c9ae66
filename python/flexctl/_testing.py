"""The seeded randomizer shared by the tests and the benchmark (same inputs in both). Private: not part of
the public API (a development helper, like :mod:`flexctl._devtools`)."""

from __future__ import annotations

import numpy as np

from ._shapers import Shaper, custom

#: Default seed of every randomized test input and benchmark input.
SEED = 20261212


def rng(seed: int = SEED) -> np.random.Generator:
    """A numpy Generator with the project's seed."""
    return np.random.default_rng(seed)


def random_shaper(gen: np.random.Generator, dt: float = 1e-3, max_impulses: int = 8,
                  max_delay_samples: float = 400.0) -> Shaper:
    """Random impulse train: positive amplitudes, ascending times up to max_delay_samples * dt,
    deliberately including delays that fall between samples and coincident times."""
    n = int(gen.integers(1, max_impulses + 1))
    amps = gen.uniform(0.05, 1.0, n)
    gaps = gen.uniform(0.0, max_delay_samples / max(n - 1, 1), n)
    gaps[0] = 0.0
    gaps[gen.random(n) < 0.15] = 0.0  # coincident impulses
    return custom(amps, np.cumsum(gaps) * dt)


def random_signal(gen: np.random.Generator, n: int) -> np.ndarray:
    """Steps, ramps and noise mixed: the kind of command a shaper sees."""
    levels = np.repeat(gen.normal(0.0, 1.0, n // 50 + 1), 50)[:n]
    ramp = np.cumsum(gen.normal(0.0, 0.01, n))
    return levels + ramp + gen.normal(0.0, 0.05, n)

"""Demos: each module has ``NAME``, ``SUMMARY``, ``run() -> dict`` (JSON-ready metrics),
``report(metrics) -> str`` and ``plot(metrics, path)``."""

from __future__ import annotations

import importlib

_MODULES = {
    "shaping": "flexctl.demos.shaping",
    "two-mass": "flexctl.demos.two_mass",
    "hub-beam": "flexctl.demos.hub_beam",
    "hysteresis": "flexctl.demos.hysteresis",
    "mirror-descent-arm": "flexctl.demos.mirror_descent_arm",
    "learning-robot": "flexctl.demos.learning_robot",
    "stm-scan": "flexctl.demos.stm_scan",
    "stm-closed-loop": "flexctl.demos.stm_closed_loop",
    "calibrate": "flexctl.demos.calibrate",
}


def names() -> list[str]:
    return list(_MODULES)


def load(name: str):
    if name not in _MODULES:
        raise ValueError(f"demo: unknown demo {name!r}; available: {', '.join(_MODULES)}")
    return importlib.import_module(_MODULES[name])

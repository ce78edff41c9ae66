"""Demos: each module has ``NAME``, ``SUMMARY``, ``run() -> dict`` (JSON-ready metrics),
``report(metrics) -> str`` and ``plot(metrics, path)``."""

from __future__ import annotations

import ast
import importlib
import importlib.util

_MODULES = {
    "shaping": "flexctl.papers.demos.shaping",
    "two-mass": "flexctl.papers.demos.two_mass",
    "hub-beam": "flexctl.papers.demos.hub_beam",
    "hysteresis": "flexctl.papers.demos.hysteresis",
    "mirror-descent-arm": "flexctl.papers.demos.mirror_descent_arm",
    "learning-robot": "flexctl.papers.demos.learning_robot",
    "stm-scan": "flexctl.papers.demos.stm_scan",
    "stm-closed-loop": "flexctl.papers.demos.stm_closed_loop",
    "calibrate": "flexctl.papers.demos.calibrate",
}


def names() -> list[str]:
    return list(_MODULES)


def check(name: str) -> None:
    """ValueError (one line, the demos listed) unless ``name`` is a demo."""
    if name not in _MODULES:
        raise ValueError(f"demo: unknown demo {name!r}; available: {', '.join(_MODULES)}")


def load(name: str):
    check(name)
    return importlib.import_module(_MODULES[name])


def summary(name: str) -> str:
    """The demo's one-line ``SUMMARY``, read from its source without importing it (``demo --list`` stays
    instant: importing every demo loads scipy.signal, scipy.stats and the plants)."""
    check(name)
    spec = importlib.util.find_spec(_MODULES[name])
    tree = ast.parse(spec.loader.get_source(spec.name))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "SUMMARY" for t in node.targets):
            return ast.literal_eval(node.value)
    return load(name).SUMMARY  # a computed summary: import the module after all

"""Plant models of the source papers, simulated at a fixed step."""

from .two_mass import TwoMass

__all__ = ["TwoMass"]

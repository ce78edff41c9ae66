"""Plain-Python/numpy reference implementations, written from the equations.

Each class mirrors the API of its :mod:`flexctl._core` counterpart but shares no code or algorithm
structure with the C++ (for example, the reference shaper interpolates an unbounded input history
instead of running a precomputed FIR on a ring buffer), so that agreement means something.
"""

from .command_table import CommandTable
from .impulse_shaper import ImpulseShaper
from .mirror_descent_ism import MirrorDescentIsm
from .preisach import Cnia, Preisach, RelayGrid
from .repetitive_learning_smc import RepetitiveLearningSmc
from .smcpe import Smcpe
from .state_feedback import StateFeedback

__all__ = ["Cnia", "ImpulseShaper", "MirrorDescentIsm", "Preisach", "RelayGrid", "RepetitiveLearningSmc", "Smcpe"]
__all__ += ["CommandTable", "StateFeedback"]

"""flexctl: fixed-step discrete controllers for uncertain, flexible and hysteretic machines.

The C++17/Eigen core is header-only (``cpp/include/flexctl``) and bound as :mod:`flexctl._core`.
Every controller also has a plain-numpy reference in :mod:`flexctl.reference`, written from the
equations, so that agreement between the two means something.

Conventions: SI units, frequencies in rad/s, a fixed sample period ``dt`` in seconds, and time as an
integer step counter times ``dt``.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]

"""Plant models of the source papers, simulated at a fixed step."""

from .hub_beam import HubBeam
from .pmdc_arm import PmdcArm
from .pzt import PZT
from .r_theta_z import RThetaZRobot
from .two_mass import TwoMass

__all__ = ["HubBeam", "PmdcArm", "PZT", "RThetaZRobot", "TwoMass"]

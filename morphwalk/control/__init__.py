"""The COM controller: dynamics morphing (eqs. 22, 26, 28, 29) and the regulator ZMP (37, 38)."""

from morphwalk.control.morphing import desired_zmp, lateral_energy, morphing_gain
from morphwalk.control.regulator import regulator_zmp

__all__ = ["desired_zmp", "lateral_energy", "morphing_gain", "regulator_zmp"]

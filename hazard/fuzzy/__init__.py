"""Vectorised Mamdani fuzzy engine: membership functions, variables, rule bases,
exact defuzzification (Howard & Seraji 2004, sections II-B, II-C and eq. 5).
"""

from landsight.hazard.fuzzy.defuzz import peak_area_average
from landsight.hazard.fuzzy.membership import (
    Gaussian,
    LeftShoulder,
    Membership,
    PiecewiseLinear,
    RightShoulder,
    Shoulder,
    Trapezoid,
    Triangle,
    membership_from_dict,
)
from landsight.hazard.fuzzy.rules import Inference, Rule, RuleBase
from landsight.hazard.fuzzy.variables import FuzzyVariable

__all__ = [
    "FuzzyVariable",
    "Gaussian",
    "Inference",
    "LeftShoulder",
    "Membership",
    "PiecewiseLinear",
    "RightShoulder",
    "Rule",
    "RuleBase",
    "Shoulder",
    "Trapezoid",
    "Triangle",
    "membership_from_dict",
    "peak_area_average",
]

"""The hazard scale: the output fuzzy variable of every T-hazard rule base.

Howard & Seraji 2004, Fig. 2 (docs/method.md section 2): hazard values are gray levels
0..255, 255 = safe (light), 0 = unsafe (black), with four output sets. The paper
draws them as triangles; the breakpoints below are this project's reading of the
figure (defaults, overridable in any rule-base TOML file):

=========== =============== ====
set         triangle a,b,c  peak
=========== =============== ====
UNSAFE      0, 0, 85        0
VERY-RISKY  0, 85, 170      85
RISKY       85, 170, 255    170
SAFE        170, 255, 255   255
=========== =============== ====

Fusion (paper eq. 5) fuzzifies each sensor's hazard value against these same sets
and uses their peaks and areas, see :func:`landsight.hazard.fuzzy.peak_area_average`.
"""

from __future__ import annotations

from types import MappingProxyType

from landsight.hazard.fuzzy.membership import Triangle
from landsight.hazard.fuzzy.variables import FuzzyVariable

#: The hazard range (gray levels).
HAZARD_RANGE = (0.0, 255.0)

#: The paper's four output sets (read-only mapping, in order unsafe -> safe).
HAZARD_SETS = MappingProxyType({
    "UNSAFE": Triangle(0.0, 0.0, 85.0),
    "VERY-RISKY": Triangle(0.0, 85.0, 170.0),
    "RISKY": Triangle(85.0, 170.0, 255.0),
    "SAFE": Triangle(170.0, 255.0, 255.0),
})


def hazard_output_variable(name: str = "hazard") -> FuzzyVariable:
    """The hazard output variable: :data:`HAZARD_SETS` on :data:`HAZARD_RANGE`."""
    return FuzzyVariable(name=name, sets=dict(HAZARD_SETS), range=HAZARD_RANGE,
                         units="gray level (255 safe)")

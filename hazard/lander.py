"""Lander tolerances: the footprint and limits that define hazard for a lander.

Howard & Seraji 2004 (section III) and METHOD.md section 9: landers are specified
against slopes of about 10-15 deg over their footprint and rocks taller than about
0.3-0.55 m, with footprints about 3-5 m across. The defaults below (4 m, 15 deg,
0.5 m) are this project's choice within those ranges, not the paper's values.
The default input-set breakpoints of the rule bases are expressed in units of these
limits (``scale`` keys in ``hazard/rules/*.toml``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from scenes.errors import require_range


@dataclass(frozen=True)
class LanderSpec:
    """Lander tolerances.

    Parameters
    ----------
    footprint_m : float
        Footprint diameter (m), > 0. Default 4 m (project default). Also the default
        plane-fit window of the lidar/radar hazard maps and of the ground truth.
    slope_limit_deg : float
        Largest tolerable slope over the footprint (deg), in (0, 90). STEEP is full here.
    obstacle_limit_m : float
        Tallest tolerable obstacle (m), > 0. ROCKY is full here.
    """

    footprint_m: float = 4.0
    slope_limit_deg: float = 15.0
    obstacle_limit_m: float = 0.5

    def __post_init__(self) -> None:
        # upper bounds only reject absurd (or infinite) values
        object.__setattr__(self, "footprint_m", require_range(
            "footprint_m", self.footprint_m, 0.0, 1e4, low_inclusive=False))
        object.__setattr__(self, "slope_limit_deg", require_range(
            "slope_limit_deg", self.slope_limit_deg, 0.0, 90.0, low_inclusive=False,
            high_inclusive=False))
        object.__setattr__(self, "obstacle_limit_m", require_range(
            "obstacle_limit_m", self.obstacle_limit_m, 0.0, 1e3, low_inclusive=False))

    def params(self) -> dict[str, float]:
        """Parameters a rule-base TOML ``scale`` key may name."""
        return asdict(self)

    def to_dict(self) -> dict:
        return asdict(self)

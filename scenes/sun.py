"""The sun as seen from the terrain: direction and irradiance.

Azimuth is measured in degrees clockwise from north (+y) toward east (+x);
elevation in degrees above the horizontal. The unit vector toward the sun is
``s = (sin az cos el, cos az cos el, sin el)`` in the world ENU frame of
:mod:`landsight.scenes.grid`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import Bounds, InputError, require_range
from landsight.scenes.body import BODIES, DEFAULT_BODY, TSI_1AU_W_M2, get_body

#: Mean solar irradiance at Mars' mean distance (1.524 AU), W/m^2 - the default
#: (:data:`landsight.scenes.body.DEFAULT_BODY`).
MARS_SOLAR_IRRADIANCE_W_M2 = BODIES["mars"].mean_irradiance_w_m2
#: Solar irradiance on a body 0.1 AU or farther from the sun (a third of Mercury's
#: perihelion distance), W/m^2: at most TSI / 0.1^2 = 136100; more is no landing site's.
IRRADIANCE_W_M2_RANGE = Bounds(0.0, TSI_1AU_W_M2 / 0.1 ** 2, low_inclusive=False)
#: Solar angular diameter at 1 AU, degrees.
SUN_ANGULAR_DIAMETER_1AU_DEG = 0.533


@dataclass(frozen=True)
class Sun:
    """Sun direction and strength.

    Parameters
    ----------
    elevation_deg : float
        Above the horizon, in (0, 90].
    azimuth_deg : float
        Clockwise from north, any finite value (wrapped to [0, 360)).
    irradiance_w_m2 : float
        Irradiance on a surface facing the sun, W/m^2, > 0 (default: Mars mean).
    sky_fraction : float
        Weak diffuse sky term as a fraction of the direct irradiance, in [0, 1).
    distance_au : float
        Heliocentric distance (AU), sets the solar disc's angular size.
    disc : bool
        Render the sun as a disc of :attr:`angular_diameter_deg` (penumbrae, and the
        ``shadow_fraction`` ground truth; :mod:`landsight.renderers.sun_disc`) instead of a
        point at infinity (hard shadows, the default).
    body : str
        The body it shines on (:data:`landsight.scenes.body.BODIES`), recorded with the
        frame; the other fields are not derived from it here
        (:mod:`landsight.studies.config.body_defaults` does that).
    """

    elevation_deg: float = 30.0
    azimuth_deg: float = 135.0
    irradiance_w_m2: float = MARS_SOLAR_IRRADIANCE_W_M2
    sky_fraction: float = 0.0
    distance_au: float = BODIES[DEFAULT_BODY].mean_distance_au
    disc: bool = False
    body: str = DEFAULT_BODY

    def __post_init__(self) -> None:
        require_range("sun_elevation_deg", self.elevation_deg, 0.0, 90.0, low_inclusive=False)
        if not np.isfinite(self.azimuth_deg):
            raise InputError("sun_azimuth_deg", f"must be finite, got {self.azimuth_deg!r}")
        object.__setattr__(self, "azimuth_deg", float(self.azimuth_deg) % 360.0)
        IRRADIANCE_W_M2_RANGE.check("irradiance_w_m2", self.irradiance_w_m2)
        require_range("sky_fraction", self.sky_fraction, 0.0, 1.0, high_inclusive=False)
        require_range("distance_au", self.distance_au, 0.0, None, low_inclusive=False)
        object.__setattr__(self, "disc", bool(self.disc))
        get_body(self.body)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector from the ground toward the sun (world ENU), float64."""
        az, el = np.radians(self.azimuth_deg), np.radians(self.elevation_deg)
        return np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])

    @property
    def angular_diameter_deg(self) -> float:
        """Apparent solar disc diameter at ``distance_au``, degrees."""
        return SUN_ANGULAR_DIAMETER_1AU_DEG / self.distance_au

    def to_dict(self) -> dict:
        return {"elevation_deg": self.elevation_deg, "azimuth_deg": self.azimuth_deg,
                "irradiance_w_m2": self.irradiance_w_m2, "sky_fraction": self.sky_fraction,
                "distance_au": self.distance_au, "disc": self.disc, "body": self.body}

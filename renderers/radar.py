"""Radar sensor model: a few wide beams with a Gaussian antenna pattern.

Implements the paper's radar (Howard & Seraji 2004, section II-B; docs/method.md section 3
and Table II of section 6: 100 m - 10 km range, 8 x 8 beams, coarse 4.4 deg beams that
see large-scale slope only) as a ray-cast model on the Mitsuba terrain scene (the shared
model: :mod:`landsight.renderers.beam_sensor`; casting: :mod:`landsight.renderers.ray_trace`).

Modelling choices of this project (defaults, not the paper's values, all configurable):

* ``beamwidth_deg`` is the full half-power (-3 dB) width of the one-way Gaussian antenna
  gain ``G(psi) = exp(-4 ln 2 (psi / beamwidth)^2)``; the echo is weighted by the
  two-way gain ``G^2``. Each beam is sampled by ``subrays`` rays (default 1024, an
  equal-area sunflower pattern) over a cone of full angle ``footprint_factor *
  beamwidth`` (default 2: out to -12 dB one-way).
* Range as the **leading edge** (the nearest sub-ray whose echo power is at least
  ``threshold_db`` (default -10 dB) relative to the beam's strongest sub-ray) or as the
  power-weighted **centroid** of the footprint's ranges.
* Default field of view ``None`` means ``beams x beamwidth`` (35.2 deg for 8 x 8).
* Noise: Gaussian ``noise_m + noise_range_frac * R`` (default 0.5 m), quantisation
  ``range_resolution_m`` (default 0.1 m), range gate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import Bounds, InputError, require_range
from landsight.renderers.beam_pattern import subray_pattern
from landsight.renderers.beam_sensor import BeamSensorModel
from landsight.renderers.scan import RangeScan, scan_frame
from landsight.scenes.pose import Mount, Pose

#: Radar range modes: the leading edge and the power-weighted centroid.
RANGE_MODES = ("leading-edge", "centroid")
#: Valid full half-power beamwidth, degrees.
BEAMWIDTH_DEG_RANGE = Bounds(0.0, 60.0, low_inclusive=False)


@dataclass(frozen=True, kw_only=True)
class RadarModel(BeamSensorModel):
    """Radar settings (defaults: docs/method.md Table II where it has a value, else this
    project's choice - see the module docstring).

    Parameters
    ----------
    beamwidth_deg : float
        Full half-power beamwidth (deg), > 0; default 4.4. Also the beam width of the
        default field of view (``cols * beamwidth_deg``).
    footprint_factor : float
        Sampled cone full angle over the beamwidth, default 2.
    threshold_db : float
        Leading-edge threshold relative to the beam's peak sub-ray power (dB, <= 0),
        default -10.
    range_mode : str
        One of :data:`RANGE_MODES`, default ``"leading-edge"``.
    rows, cols, fov_x_deg, fov_y_deg, subrays, noise_m, noise_range_frac,
    range_resolution_m, min_range_m, max_range_m, max_incidence_deg, jitter_deg
        As :class:`landsight.renderers.beam_sensor.BeamSensorModel`; defaults 8 x 8 beams,
        1024 sub-rays, 0.5 m noise, 0.1 m resolution, a 100 - 10000 m window and a 90 deg
        incidence limit (no dropout: the echo power already falls as ``cos(incidence)``).
    """

    SENSOR = "radar"
    RANGE_MODES = RANGE_MODES

    # the radar's defaults of the shared fields (meaning, ranges, checks: BeamSensorModel)
    rows: int = 8
    cols: int = 8
    subrays: int = 1024
    range_mode: str = "leading-edge"
    noise_m: float = 0.5
    range_resolution_m: float = 0.1
    min_range_m: float = 100.0
    max_range_m: float = 10000.0
    max_incidence_deg: float = 90.0
    beamwidth_deg: float = 4.4
    footprint_factor: float = 2.0
    threshold_db: float = -10.0

    def __post_init__(self) -> None:
        BEAMWIDTH_DEG_RANGE.check("beamwidth_deg", self.beamwidth_deg)
        require_range("footprint_factor", self.footprint_factor, 0.0, 4.0, low_inclusive=False)
        if self.beamwidth_deg * self.footprint_factor >= 170.0:
            raise InputError("footprint_factor", "beamwidth_deg * footprint_factor must be "
                                                 "< 170 deg")
        require_range("threshold_db", self.threshold_db, -60.0, 0.0)
        super().__post_init__()

    @property
    def beam_width_deg(self) -> float:
        """The half-power beamwidth (deg)."""
        return self.beamwidth_deg

    @property
    def threshold_rel(self) -> float:
        """The leading-edge threshold as a power ratio, ``10^(threshold_db / 10)``."""
        return float(10.0 ** (self.threshold_db / 10.0))

    def two_way_gain(self, psi_rad):
        """Two-way antenna power gain ``G(psi)^2`` at off-axis angle ``psi_rad`` (rad)."""
        bw = np.radians(self.beamwidth_deg)
        return np.exp(-8.0 * np.log(2.0) * (np.asarray(psi_rad) / bw) ** 2)

    def subrays_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """Sub-ray tangent offsets ``(K, 2)`` and two-way-gain weights ``(K,)`` of one beam."""
        half = 0.5 * np.radians(self.beamwidth_deg) * self.footprint_factor
        return subray_pattern(self.subrays, half, self.two_way_gain)


def scan_radar(ts, pose: Pose, model: RadarModel | None = None, *, seed: int = 0,
               mount: Mount | None = None,
               beam_tangents: tuple[np.ndarray, np.ndarray] | None = None) -> RangeScan:
    """Take one radar frame of a terrain scene.

    Parameters
    ----------
    ts : renderers.scene.TerrainScene
    pose : Pose
        Sensor pose; the spacecraft pose when ``mount`` is given.
    model : RadarModel, optional
        Default :class:`RadarModel()`.
    seed : int
        Seed of the noise and jitter draws.
    mount : Mount, optional
        Sensor offset and tilt on the spacecraft.
    beam_tangents : (tan_right, tan_up), optional
        Custom beam layout (two 2-D arrays of one shape) instead of the regular grid;
        it overrides the model's rows, cols and field of view.

    Returns
    -------
    RangeScan
        All invalid, with a :class:`RuntimeWarning`, when no beam returns.
    """
    return scan_frame(ts, pose, model or RadarModel(), seed=seed, mount=mount,
                      beam_tangents=beam_tangents)

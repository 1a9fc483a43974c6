"""Radar sensor model: a few wide beams with a Gaussian antenna pattern.

Implements the paper's radar (Howard & Seraji 2004, section II-B; docs/method.md section 3
and Table II of section 6: 100 m - 10 km range, 8 x 8 beams, coarse 4.4 deg beams that
see large-scale slope only) as a ray-cast model on the Mitsuba terrain scene (casting in
:mod:`landsight.renderers.rays`).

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

from dataclasses import asdict, dataclass

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.renderers.rays import check_beam_model, check_seed, model_tangents, subray_pattern
from landsight.renderers.scan import RangeScan, scan_frame
from landsight.scenes.pose import Mount, Pose

#: Radar range estimators.
RANGE_MODES = ("leading_edge", "centroid")


@dataclass(frozen=True)
class RadarModel:
    """Radar settings (defaults: docs/method.md Table II where it has a value, else this
    project's choice - see the module docstring).

    Parameters
    ----------
    rows, cols : int
        Beams, default 8 x 8.
    fov_x_deg, fov_y_deg : float or None
        Full field of view across columns / rows (deg); None: ``cols * beamwidth_deg``.
    beamwidth_deg : float
        Full half-power beamwidth (deg), > 0; default 4.4.
    subrays : int
        Sub-rays per beam, default 1024.
    footprint_factor : float
        Sampled cone full angle over the beamwidth, default 2.
    range_mode : str
        One of :data:`RANGE_MODES`, default ``"leading_edge"``.
    threshold_db : float
        Leading-edge threshold relative to the beam's peak sub-ray power (dB, <= 0),
        default -10.
    noise_m, noise_range_frac : float
        Range noise sigma ``noise_m + noise_range_frac * R`` (m); default 0.5 m, 0.
    range_resolution_m : float
        Range quantisation step (m), 0 = off; default 0.1.
    min_range_m, max_range_m : float
        Range window (m); default 100 - 10000.
    max_incidence_deg : float
        Sub-rays hitting at a larger incidence angle (deg) do not return; default 90
        (no dropout: the echo power already falls as ``cos(incidence)``).
    jitter_deg : float
        Per-frame attitude noise sigma on roll, pitch and yaw (deg), default 0.
    """

    rows: int = 8
    cols: int = 8
    fov_x_deg: float | None = None
    fov_y_deg: float | None = None
    beamwidth_deg: float = 4.4
    subrays: int = 1024
    footprint_factor: float = 2.0
    range_mode: str = "leading_edge"
    threshold_db: float = -10.0
    noise_m: float = 0.5
    noise_range_frac: float = 0.0
    range_resolution_m: float = 0.1
    min_range_m: float = 100.0
    max_range_m: float = 10000.0
    max_incidence_deg: float = 90.0
    jitter_deg: float = 0.0

    def __post_init__(self) -> None:
        require_range("beamwidth_deg", self.beamwidth_deg, 0.0, 60.0, low_inclusive=False)
        require_range("footprint_factor", self.footprint_factor, 0.0, 4.0, low_inclusive=False)
        if self.beamwidth_deg * self.footprint_factor >= 170.0:
            raise InputError("footprint_factor", "beamwidth_deg * footprint_factor must be "
                                                 "< 170 deg")
        require_range("threshold_db", self.threshold_db, -60.0, 0.0)
        if self.range_mode not in RANGE_MODES:
            raise InputError("range_mode", f"must be one of {', '.join(RANGE_MODES)}, "
                                           f"got {self.range_mode!r}")
        check_beam_model(self)

    @property
    def field_of_view_deg(self) -> tuple[float, float]:
        """Resolved ``(fov_x_deg, fov_y_deg)``."""
        fx = self.fov_x_deg if self.fov_x_deg is not None else self.cols * self.beamwidth_deg
        fy = self.fov_y_deg if self.fov_y_deg is not None else self.rows * self.beamwidth_deg
        return float(fx), float(fy)

    def to_dict(self) -> dict:
        """Settings with the field of view resolved."""
        d = asdict(self)
        d["fov_x_deg"], d["fov_y_deg"] = self.field_of_view_deg
        return d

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
    model = model or RadarModel()
    tr, tu, settings = model_tangents(model, beam_tangents)
    offsets, weights = model.subrays_pattern()
    reduction = "leading_edge" if model.range_mode == "leading_edge" else "mean"
    return scan_frame(ts, pose, sensor="radar", model=settings, tan_right=tr, tan_up=tu,
                      offsets=offsets, weights=weights, reduction=reduction,
                      threshold_rel=float(10.0 ** (model.threshold_db / 10.0)),
                      noise_m=model.noise_m, noise_range_frac=model.noise_range_frac,
                      resolution_m=model.range_resolution_m, min_range_m=model.min_range_m,
                      max_range_m=model.max_range_m, max_incidence_deg=model.max_incidence_deg,
                      jitter_deg=model.jitter_deg, seed=check_seed(seed), mount=mount)

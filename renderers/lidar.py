"""Lidar sensor model: a flash array of narrow beams with divergence, noise and dropout.

Implements the paper's lidar (Howard & Seraji 2004, section II-B; docs/method.md section 3
and Table II of section 6: 0.5 m - 1.5 km range, 1 mrad beams, 128 x 128 image) as a
ray-cast model on the Mitsuba terrain scene (the shared model:
:mod:`landsight.renderers.beam_sensor`; casting: :mod:`landsight.renderers.ray_trace`).

Modelling choices of this project (defaults, not the paper's values, all configurable):

* Beam divergence is the **full** cone angle at which the Gaussian intensity falls to
  ``1/e^2`` of its peak (the usual laser specification); each beam is sampled by
  ``subrays`` rays over that cone (deterministic equal-area sunflower pattern, weights
  ``exp(-2 (psi / psi_edge)^2)``). A beam straddling a rock edge therefore mixes near and
  far ranges over a footprint ``2 R tan(divergence / 2)`` wide at range ``R``.
* Default field of view ``None`` means ``beams x divergence`` (1 mrad beams at 1 mrad
  spacing: footprints tile the ground, 128 mrad = 7.33 deg for 128 beams).
* Range noise: Gaussian ``noise_m + noise_range_frac * R`` (default 5 cm), then
  quantisation to ``range_resolution_m`` (default 1 cm), then the range gate.
* Grazing dropout: sub-rays hitting at more than ``max_incidence_deg`` (default 80 deg)
  from the surface normal return nothing.
* Intensity: ``sum_s w_s albedo cos(incidence) / R^2`` over the returning sub-rays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import Bounds
from landsight.renderers.beam_pattern import subray_pattern
from landsight.renderers.beam_sensor import BeamSensorModel
from landsight.renderers.scan import RangeScan, scan_frame
from landsight.scenes.pose import Mount, Pose

#: Lidar range modes: nearest, farthest, strongest sub-ray, power-weighted footprint mean.
RANGE_MODES = ("first", "last", "strongest", "mean")
#: Valid full 1/e^2 beam divergence, mrad.
DIVERGENCE_MRAD_RANGE = Bounds(0.0, 500.0, low_inclusive=False)


@dataclass(frozen=True, kw_only=True)
class LidarModel(BeamSensorModel):
    """Lidar settings (defaults: docs/method.md Table II where it has a value, else this
    project's choice - see the module docstring).

    Parameters
    ----------
    divergence_mrad : float
        Full ``1/e^2`` beam divergence (mrad), > 0; default 1. Also the beam width of the
        default field of view (``cols * divergence``).
    range_mode : str
        One of :data:`RANGE_MODES`, default ``"first"``.
    rows, cols, fov_x_deg, fov_y_deg, subrays, noise_m, noise_range_frac,
    range_resolution_m, min_range_m, max_range_m, max_incidence_deg, jitter_deg
        As :class:`landsight.renderers.beam_sensor.BeamSensorModel`; defaults 128 x 128
        beams, 16 sub-rays, 0.05 m noise, 1 cm resolution, a 0.5 - 1500 m window and an
        80 deg grazing limit.
    """

    SENSOR = "lidar"
    RANGE_MODES = RANGE_MODES

    # the lidar's defaults of the shared fields (meaning, ranges, checks: BeamSensorModel)
    rows: int = 128
    cols: int = 128
    subrays: int = 16
    range_mode: str = "first"
    noise_m: float = 0.05
    range_resolution_m: float = 0.01
    min_range_m: float = 0.5
    max_range_m: float = 1500.0
    max_incidence_deg: float = 80.0
    divergence_mrad: float = 1.0

    def __post_init__(self) -> None:
        DIVERGENCE_MRAD_RANGE.check("divergence_mrad", self.divergence_mrad)
        super().__post_init__()

    @property
    def beam_width_deg(self) -> float:
        """The divergence in degrees."""
        return float(np.degrees(self.divergence_mrad * 1e-3))

    def subrays_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """Sub-ray tangent offsets ``(K, 2)`` and Gaussian weights ``(K,)`` of one beam."""
        half = 0.5 * self.divergence_mrad * 1e-3
        return subray_pattern(self.subrays, half, lambda psi: np.exp(-2.0 * (psi / half) ** 2))


def scan_lidar(ts, pose: Pose, model: LidarModel | None = None, *, seed: int = 0,
               mount: Mount | None = None,
               beam_tangents: tuple[np.ndarray, np.ndarray] | None = None) -> RangeScan:
    """Take one lidar frame of a terrain scene.

    Parameters
    ----------
    ts : renderers.scene.TerrainScene
        Built with :func:`landsight.renderers.scene.build_scene` (no sun needed).
    pose : Pose
        Sensor pose; the spacecraft pose when ``mount`` is given.
    model : LidarModel, optional
        Default :class:`LidarModel()`.
    seed : int
        Seed of the noise and jitter draws.
    mount : Mount, optional
        Sensor offset and tilt on the spacecraft.
    beam_tangents : (tan_right, tan_up), optional
        A scan pattern instead of the flash array: two arrays of the same 2-D shape
        (the product's beam grid) with each beam's tangent offsets from the boresight;
        it overrides the model's rows, cols and field of view.

    Returns
    -------
    RangeScan
        All invalid, with a :class:`RuntimeWarning`, when no beam returns.
    """
    return scan_frame(ts, pose, model or LidarModel(), seed=seed, mount=mount,
                      beam_tangents=beam_tangents)

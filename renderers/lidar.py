"""Lidar sensor model: a flash array of narrow beams with divergence, noise and dropout.

Implements the paper's lidar (Howard & Seraji 2004, section II-B; docs/method.md section 3
and Table II of section 6: 0.5 m - 1.5 km range, 1 mrad beams, 128 x 128 image) as a
ray-cast model on the Mitsuba terrain scene (casting in :mod:`landsight.renderers.rays`).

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

from dataclasses import asdict, dataclass

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.renderers.rays import check_beam_model, check_seed, model_tangents, subray_pattern
from landsight.renderers.scan import RangeScan, scan_frame
from landsight.scenes.pose import Mount, Pose

#: Lidar return modes: nearest, farthest, strongest sub-ray, power-weighted footprint mean.
RETURN_MODES = ("first", "last", "strongest", "mean")


@dataclass(frozen=True)
class LidarModel:
    """Lidar settings (defaults: docs/method.md Table II where it has a value, else this
    project's choice - see the module docstring).

    Parameters
    ----------
    rows, cols : int
        Flash-array beams, default 128 x 128.
    fov_x_deg, fov_y_deg : float or None
        Full field of view across columns / rows (deg); None: ``cols * divergence``.
    divergence_mrad : float
        Full ``1/e^2`` beam divergence (mrad), > 0; default 1.
    subrays : int
        Sub-rays per beam, default 16.
    return_mode : str
        One of :data:`RETURN_MODES`, default ``"first"``.
    noise_m, noise_range_frac : float
        Range noise sigma ``noise_m + noise_range_frac * R`` (m); default 0.05 m, 0.
    range_resolution_m : float
        Range quantisation step (m), 0 = off; default 0.01.
    min_range_m, max_range_m : float
        Range window (m); default 0.5 - 1500.
    max_incidence_deg : float
        Grazing-incidence dropout limit (deg), default 80.
    jitter_deg : float
        Per-frame attitude noise sigma on roll, pitch and yaw (deg), default 0.
    """

    rows: int = 128
    cols: int = 128
    fov_x_deg: float | None = None
    fov_y_deg: float | None = None
    divergence_mrad: float = 1.0
    subrays: int = 16
    return_mode: str = "first"
    noise_m: float = 0.05
    noise_range_frac: float = 0.0
    range_resolution_m: float = 0.01
    min_range_m: float = 0.5
    max_range_m: float = 1500.0
    max_incidence_deg: float = 80.0
    jitter_deg: float = 0.0

    def __post_init__(self) -> None:
        require_range("divergence_mrad", self.divergence_mrad, 0.0, 500.0, low_inclusive=False)
        if self.return_mode not in RETURN_MODES:
            raise InputError("return_mode", f"must be one of {', '.join(RETURN_MODES)}, "
                                            f"got {self.return_mode!r}")
        check_beam_model(self)

    @property
    def field_of_view_deg(self) -> tuple[float, float]:
        """Resolved ``(fov_x_deg, fov_y_deg)``."""
        div_deg = float(np.degrees(self.divergence_mrad * 1e-3))
        fx = self.fov_x_deg if self.fov_x_deg is not None else self.cols * div_deg
        fy = self.fov_y_deg if self.fov_y_deg is not None else self.rows * div_deg
        return float(fx), float(fy)

    def to_dict(self) -> dict:
        """Settings with the field of view resolved."""
        d = asdict(self)
        d["fov_x_deg"], d["fov_y_deg"] = self.field_of_view_deg
        return d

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
    model = model or LidarModel()
    tr, tu, settings = model_tangents(model, beam_tangents)
    offsets, weights = model.subrays_pattern()
    return scan_frame(ts, pose, sensor="lidar", model=settings, tan_right=tr, tan_up=tu,
                      offsets=offsets, weights=weights, reduction=model.return_mode,
                      threshold_rel=1.0, noise_m=model.noise_m,
                      noise_range_frac=model.noise_range_frac,
                      resolution_m=model.range_resolution_m, min_range_m=model.min_range_m,
                      max_range_m=model.max_range_m, max_incidence_deg=model.max_incidence_deg,
                      jitter_deg=model.jitter_deg, seed=check_seed(seed), mount=mount)

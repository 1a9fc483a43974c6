"""Pinhole intrinsics of the landing camera and its pixel-centre rays (numpy, no Mitsuba).

The camera of Howard & Seraji (2004, section II-C; docs/method.md section 4) as a pinhole
with square pixels (:class:`CameraModel`): full field of view ``fov_x = width * ifov``
(default 1.25 mrad/pixel and 1024 x 1024 pixels, i.e. 73.3 deg - defaults of this
project, not the paper's). Pixel centre ``(row, col)`` looks along
``right * tan_r + up * tan_u + boresight`` (:func:`pixel_directions`) with
``tan_r = (2 (col + 0.5) / W - 1) tan(fov_x / 2)`` and
``tan_u = (1 - 2 (row + 0.5) / H) tan(fov_x / 2) H / W``: image row 0 is the sensor
"up" direction (:mod:`landsight.scenes.pose`), columns run toward sensor "right". Rendering
is :mod:`landsight.renderers.camera`, the ground truth :mod:`landsight.renderers.truth_trace`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import Bounds, InputError, require_range
from landsight.scenes.pose import Pose

#: Default instantaneous field of view, mrad per pixel (project default).
DEFAULT_IFOV_MRAD = 1.25
#: Default image size, pixels.
DEFAULT_SIZE_PX = 1024
#: Valid range, inclusive, of the image side (px): the study config and the CLI read it
#: from here.
RESOLUTION_PX_RANGE = Bounds(1, 16384)


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics with square pixels.

    Parameters
    ----------
    width_px, height_px : int
        Image size in pixels, each in :data:`RESOLUTION_PX_RANGE`.
    ifov_mrad : float
        Instantaneous field of view, mrad per pixel; the full horizontal field of view
        is ``width_px * ifov_mrad`` (must stay below 180 deg).
    """

    width_px: int = DEFAULT_SIZE_PX
    height_px: int = DEFAULT_SIZE_PX
    ifov_mrad: float = DEFAULT_IFOV_MRAD

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            object.__setattr__(self, name,
                               RESOLUTION_PX_RANGE.check_integer(name, getattr(self, name)))
        require_range("ifov_mrad", self.ifov_mrad, 0.0, None, low_inclusive=False)
        fov = self.width_px * self.ifov_mrad * 1e-3
        if not fov < np.pi:
            raise InputError("ifov_mrad", f"width_px * ifov_mrad must be < pi rad (180 deg), "
                                          f"got {np.degrees(fov):.1f} deg")
        object.__setattr__(self, "ifov_mrad", float(self.ifov_mrad))

    @classmethod
    def from_fov(cls, fov_x_deg: float, width_px: int = DEFAULT_SIZE_PX,
                 height_px: int | None = None) -> CameraModel:
        """Intrinsics from the full horizontal field of view (degrees, in (0, 180))."""
        require_range("fov_deg", fov_x_deg, 0.0, 180.0, low_inclusive=False,
                      high_inclusive=False)
        height_px = width_px if height_px is None else height_px
        return cls(width_px, height_px, np.radians(fov_x_deg) * 1e3 / width_px)

    @property
    def fov_x_deg(self) -> float:
        """Full horizontal field of view, degrees."""
        return float(np.degrees(self.width_px * self.ifov_mrad * 1e-3))

    @property
    def tan_half_fov_x(self) -> float:
        return float(np.tan(0.5 * self.width_px * self.ifov_mrad * 1e-3))

    @property
    def shape(self) -> tuple[int, int]:
        """``(height_px, width_px)``."""
        return (self.height_px, self.width_px)

    def pixel_tangents(self) -> tuple[np.ndarray, np.ndarray]:
        """``(tan_right, tan_up)`` of every pixel centre, each shape (H, W), float64."""
        w, h, t = self.width_px, self.height_px, self.tan_half_fov_x
        tan_r = (2.0 * (np.arange(w) + 0.5) / w - 1.0) * t
        tan_u = (1.0 - 2.0 * (np.arange(h) + 0.5) / h) * t * h / w
        return np.broadcast_to(tan_r[None, :], (h, w)), np.broadcast_to(tan_u[:, None], (h, w))

    def to_dict(self) -> dict:
        return {"width_px": self.width_px, "height_px": self.height_px,
                "ifov_mrad": self.ifov_mrad, "fov_x_deg": self.fov_x_deg}


def pixel_directions(camera: CameraModel, pose: Pose) -> np.ndarray:
    """Unit world-frame direction of every pixel centre ray.

    Returns
    -------
    ndarray, shape (H, W, 3), float64
    """
    tan_r, tan_u = camera.pixel_tangents()
    return pose.directions(tan_r, tan_u)


def nadir_altitude_for_footprint(camera: CameraModel, width_m: float, fill: float = 1.0) -> float:
    """Height above flat ground at which a nadir camera's footprint spans ``fill * width_m``.

    The narrower image axis is used, so the whole image lies on the ground when
    ``fill <= 1``.
    """
    require_range("width_m", width_m, 0.0, None, low_inclusive=False)
    require_range("fill", fill, 0.0, None, low_inclusive=False)
    tan_half_min = camera.tan_half_fov_x * min(camera.width_px, camera.height_px) / camera.width_px
    return float(fill * width_m / (2.0 * tan_half_min))

"""Image-space maps: the pixels of a sensor's detector, with what places them on the ground.

A map in image space (a camera T-hazard map before fusion) is not georeferenced: its
cells are detector pixels, and only the sensor's intrinsics and pose say where each one
looks. :class:`ImageGrid` is that grid; :class:`landsight.scenes.grid.GeoGrid` is the
ground grid. A map carries one or the other, so that no code can take image pixels for
metres by accident; :mod:`landsight.fusion.projection` turns one into the other.

Pinhole model of a sensor (camera pixels, lidar and radar beams alike): the detector
is a regular grid in *tangent* space, square cells, centred on the boresight. With
``fov_deg`` the full field of view across the columns and ``cols`` columns, the tangent
pitch of one cell is ``2 tan(fov/2) / cols``; cell ``(row, col)`` looks along

    tan_right = (col + 0.5 - cols / 2) * pitch,   tan_up = (rows / 2 - row - 0.5) * pitch

in the sensor frame of :mod:`landsight.scenes.pose` (image right = +col, image up = -row).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.scenes.pose import Pose


@dataclass(frozen=True)
class SensorIntrinsics:
    """Field of view and detector size of a pinhole sensor (camera, lidar or radar).

    Parameters
    ----------
    fov_deg : float
        Full field of view across the columns, degrees, in (0, 170).
    rows, cols : int
        Pixels or beams of the detector, each >= 1. A map in image space may have a
        different shape (a hazard map computed on windows): it is taken to span the same
        field of view, see :meth:`tan_pitch`.
    """

    fov_deg: float
    rows: int
    cols: int

    def __post_init__(self) -> None:
        require_range("fov_deg", self.fov_deg, 0.0, 170.0, low_inclusive=False,
                      high_inclusive=False)
        if int(self.rows) < 1 or int(self.cols) < 1:
            raise InputError("intrinsics", f"rows and cols must be >= 1, got "
                                           f"{(self.rows, self.cols)}")
        object.__setattr__(self, "rows", int(self.rows))
        object.__setattr__(self, "cols", int(self.cols))
        object.__setattr__(self, "fov_deg", float(self.fov_deg))

    def tan_pitch(self, cols: int | None = None) -> float:
        """Tangent-space size of one cell when the field of view is split in ``cols``
        columns (default: the detector's own ``cols``)."""
        n = self.cols if cols is None else int(cols)
        return 2.0 * np.tan(np.radians(self.fov_deg) / 2.0) / n

    def to_dict(self) -> dict:
        return {"fov_deg": self.fov_deg, "rows": self.rows, "cols": self.cols}

    @classmethod
    def from_dict(cls, d: dict) -> SensorIntrinsics:
        return cls(float(d["fov_deg"]), int(d["rows"]), int(d["cols"]))


@dataclass(frozen=True)
class ImageGrid:
    """The pixel grid of an image-space map.

    Parameters
    ----------
    rows, cols : int
        Map shape (a hazard map computed on windows may be smaller than the detector:
        it spans the same field of view, see :meth:`SensorIntrinsics.tan_pitch`).
    intrinsics : SensorIntrinsics
        Field of view and detector size of the sensor that took the image.
    sensor_pose : Pose
        World pose of the sensor itself when it took the image.
    """

    rows: int
    cols: int
    intrinsics: SensorIntrinsics
    sensor_pose: Pose = field(default_factory=Pose)

    def __post_init__(self) -> None:
        if int(self.rows) < 1 or int(self.cols) < 1:
            raise InputError("grid", f"rows and cols must be >= 1, got {(self.rows, self.cols)}")
        object.__setattr__(self, "rows", int(self.rows))
        object.__setattr__(self, "cols", int(self.cols))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (self.rows, self.cols)

    def check_array(self, array: np.ndarray, name: str = "array") -> np.ndarray:
        """Raise :class:`InputError` unless ``array.shape[:2] == self.shape``."""
        if tuple(np.shape(array)[:2]) != self.shape:
            raise InputError(name, f"shape {np.shape(array)} does not match grid {self.shape}")
        return array

    def to_dict(self) -> dict:
        return {"kind": "image", "rows": self.rows, "cols": self.cols,
                "intrinsics": self.intrinsics.to_dict(),
                "sensor_pose": self.sensor_pose.to_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> ImageGrid:
        return cls(int(d["rows"]), int(d["cols"]), SensorIntrinsics.from_dict(d["intrinsics"]),
                   Pose.from_dict(d["sensor_pose"]))

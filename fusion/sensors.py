"""One sensor's contribution to a fusion: its T-hazard map and what is known about how
it was taken (Howard & Seraji 2004, section II-D; docs/method.md sections 5 and 6).

Every sensor is one :class:`SensorMapInput` in a list, so a fourth sensor is
configuration (one more entry and its certainty rule set), not code.

Pinhole model of a sensor (camera pixels, lidar and radar beams alike): the detector
is a regular grid in *tangent* space, square cells, centred on the boresight. With
``fov_deg`` the full field of view across the columns and ``cols`` columns, the tangent
pitch of one cell is ``2 tan(fov/2) / cols``; cell ``(row, col)`` looks along

    tan_right = (col + 0.5 - cols / 2) * pitch,   tan_up = (rows / 2 - row - 0.5) * pitch

in the sensor frame of :mod:`landsight.scenes.pose` (image right = +col, image up = -row).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.hazard.maps import HazardMap
from landsight.scenes.pose import Mount, Pose

Frame = Literal["ground", "image"]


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


@dataclass(frozen=True, eq=False)
class SensorMapInput:
    """One sensor's T-hazard map and the knowledge needed to place and weight it.

    Parameters
    ----------
    name : str
        Sensor name (``"camera"``, ``"lidar"``, ``"radar"``, ...), unique within a fusion.
    hazard : HazardMap
        The T-hazard map. With ``frame="ground"`` its grid is in world metres (lidar and
        radar maps built from their own ranges); with ``frame="image"`` the array is in
        the sensor's image layout (row 0 = image top) and its grid is ignored until the
        map is placed on the ground (:func:`landsight.fusion.projection.place_image_map`).
    pose : Pose
        Pose of the **spacecraft** reference origin (position in world metres and
        attitude). The sensor's own world pose is ``mount.sensor_pose(pose)``
        (:attr:`sensor_pose`).
    intrinsics : SensorIntrinsics
        Field of view and detector size.
    mount : Mount
        Where the sensor sits on the spacecraft (the paper's o_x, o_y, theta_x, theta_y).
    altitude_m : float
        Distance of the spacecraft above the surface as measured on board (the paper's
        h), metres, > 0. Feeds the certainty rules and the nadir form of eqs. 2-3.
    certainty_rules : str
        Name of the certainty rule set (``fusion/rules/<name>.toml``) or a path to a TOML
        file. Default: the sensor's name.
    frame : {"ground", "image"}
        Whether ``hazard`` is already on a world grid or still in image space.
    context : dict
        Extra scalar inputs of the certainty rule set, e.g. ``{"sun_elevation_deg": 12}``.
        Per-cell inputs come from layers of ``hazard`` with the input's name.
    """

    name: str
    hazard: HazardMap
    pose: Pose = field(default_factory=Pose)
    intrinsics: SensorIntrinsics | None = None
    mount: Mount = field(default_factory=Mount)
    altitude_m: float | None = None
    certainty_rules: str | None = None
    frame: Frame = "ground"
    context: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError("name", "sensor name must be a non-empty string")
        if not isinstance(self.hazard, HazardMap):
            raise InputError(f"{self.name}.hazard", "must be a hazard.maps.HazardMap")
        if self.frame not in ("ground", "image"):
            raise InputError(f"{self.name}.frame", f"must be 'ground' or 'image', got "
                                                   f"{self.frame!r}")
        if self.frame == "image" and self.intrinsics is None:
            raise InputError(f"{self.name}.intrinsics", "an image-space map needs intrinsics")
        if self.altitude_m is None:
            object.__setattr__(self, "altitude_m", float(self.pose.z_m))
        require_range(f"{self.name}.altitude_m", self.altitude_m, 0.0, None,
                      low_inclusive=False)
        object.__setattr__(self, "altitude_m", float(self.altitude_m))
        if self.certainty_rules is None:
            object.__setattr__(self, "certainty_rules", self.name)

    @property
    def sensor_pose(self) -> Pose:
        """World pose of the sensor itself: the mount applied to the spacecraft pose."""
        return self.mount.sensor_pose(self.pose)

    @property
    def ground_z_m(self) -> float:
        """Ground height implied by the on-board altitude: ``pose.z_m - altitude_m``."""
        return float(self.pose.z_m - self.altitude_m)


def check_inputs(sensors) -> list[SensorMapInput]:
    """Check a list of sensors (non-empty, unique names) and return it as a list."""
    sensors = list(sensors)
    if not sensors:
        raise InputError("sensors", "at least one sensor map is required")
    for s in sensors:
        if not isinstance(s, SensorMapInput):
            raise InputError("sensors", f"entries must be SensorMapInput, got {type(s).__name__}")
    names = [s.name for s in sensors]
    if len(set(names)) != len(names):
        raise InputError("sensors", f"sensor names must be unique, got {names}")
    return sensors

"""One sensor's contribution to a fusion: its T-hazard map and what is known about how
it was taken (Howard & Seraji 2004, section II-D; docs/method.md sections 5 and 6).

Every sensor is one :class:`SensorMapInput` in a list, so a fourth sensor is
configuration (one more entry and its certainty rule set), not code.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from landsight.core.errors import InputError, require_range
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.scenes.image_grid import ImageGrid, SensorIntrinsics
from landsight.scenes.pose import Mount, Pose

#: The pinhole model lives with the image grid (landsight.scenes.image_grid).
__all__ = ["SensorIntrinsics", "SensorMapInput", "check_inputs"]


@dataclass(frozen=True, eq=False)
class SensorMapInput:
    """One sensor's T-hazard map and the knowledge needed to place and weight it.

    Parameters
    ----------
    name : str
        Sensor name (``"camera"``, ``"lidar"``, ``"radar"``, ...), unique within a fusion.
    hazard : HazardMap
        The T-hazard map. On a :class:`~landsight.scenes.grid.GeoGrid` it is on the
        ground, in world metres (lidar and radar maps built from their own ranges); on an
        :class:`~landsight.scenes.image_grid.ImageGrid` it is in the sensor's image
        layout (row 0 = image top) until it is placed on the ground
        (:func:`landsight.fusion.projection.place_image_map`).
    pose : Pose
        Pose of the **spacecraft** reference origin (position in world metres and
        attitude). The sensor's own world pose is ``mount.sensor_pose(pose)``
        (:attr:`sensor_pose`).
    intrinsics : SensorIntrinsics, optional
        Field of view and detector size; an image-space map's come from its grid (given
        here too, they must agree).
    mount : Mount
        Where the sensor sits on the spacecraft (the paper's o_x, o_y, theta_x, theta_y).
    altitude_m : float
        Distance of the spacecraft above the surface as measured on board (the paper's
        h), metres, > 0. Feeds the certainty rules and the nadir form of eqs. 2-3.
    certainty_rules : str
        Name of the certainty rule set (``fusion/rules/<name>.toml``) or a path to a TOML
        file. Default: the sensor's name.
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
    context: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError("name", "sensor name must be a non-empty string")
        if not isinstance(self.hazard, HazardMap):
            raise InputError(f"{self.name}.hazard", "must be a hazard.maps.HazardMap")
        grid = self.hazard.grid
        if isinstance(grid, ImageGrid):
            if self.intrinsics is None:
                object.__setattr__(self, "intrinsics", grid.intrinsics)
            elif self.intrinsics != grid.intrinsics:
                raise InputError(f"{self.name}.intrinsics", "differ from those of the image "
                                                            f"grid: {grid.intrinsics}")
        elif not isinstance(grid, GeoGrid):
            raise InputError(f"{self.name}.hazard", "its grid must be a GeoGrid (ground) or an "
                                                    f"ImageGrid (image), got {type(grid).__name__}")
        if self.altitude_m is None:
            object.__setattr__(self, "altitude_m", float(self.pose.z_m))
        require_range(f"{self.name}.altitude_m", self.altitude_m, 0.0, None,
                      low_inclusive=False)
        object.__setattr__(self, "altitude_m", float(self.altitude_m))
        if self.certainty_rules is None:
            object.__setattr__(self, "certainty_rules", self.name)

    @property
    def in_image_space(self) -> bool:
        """Whether the map is still in the sensor's image layout (an ImageGrid)."""
        return isinstance(self.hazard.grid, ImageGrid)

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

"""Sensor and spacecraft pose: position and attitude, one convention for every sensor.

Conventions (stated once, here; world frame as in :mod:`landsight.scenes.grid`, ENU metres):

* Zero attitude is **nadir**: the boresight points along world ``-z``; the sensor's
  image "up" (decreasing row index) is world ``+y`` (north) and image "right"
  (increasing column) is world ``+x`` (east).
* Attitude angles in degrees, applied to the nadir frame as
  ``R = Rz(yaw) @ Ry(-roll) @ Rx(pitch)``:

  - ``roll_deg`` rotates about the north axis; positive tilts the boresight toward
    ``+x`` (east), so a sensor at height ``h`` rolled by ``theta`` looks at
    ``x = h tan(theta)`` - the paper's ``theta_x`` (docs/method.md eq. 3).
  - ``pitch_deg`` rotates about the east axis; positive tilts the boresight toward
    ``+y`` (north): the paper's ``theta_y`` (eq. 2).
  - ``yaw_deg`` rotates about the world vertical; positive turns the image
    counter-clockwise seen from above (east toward north).

* A :class:`Mount` places a sensor on the spacecraft: an offset (m) in the
  spacecraft body frame and a tilt relative to the spacecraft's own attitude.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=np.float64)


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=np.float64)


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=np.float64)


# Columns: sensor right (+col), sensor up (-row), boresight, at zero attitude.
_NADIR_FRAME = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]).T


def attitude_matrix(roll_deg: float = 0.0, pitch_deg: float = 0.0,
                    yaw_deg: float = 0.0) -> np.ndarray:
    """World-from-nadir rotation ``Rz(yaw) Ry(-roll) Rx(pitch)`` (3 x 3, float64)."""
    return _rz(np.radians(yaw_deg)) @ _ry(-np.radians(roll_deg)) @ _rx(np.radians(pitch_deg))


@dataclass(frozen=True)
class Attitude:
    """Roll, pitch, yaw in degrees (see module docstring); zero is nadir."""

    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    yaw_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("roll_deg", "pitch_deg", "yaw_deg"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise InputError(name, f"must be finite, got {v!r}")

    def matrix(self) -> np.ndarray:
        return attitude_matrix(self.roll_deg, self.pitch_deg, self.yaw_deg)


@dataclass(frozen=True)
class Pose:
    """Position (m, world ENU) and attitude of a sensor or the spacecraft.

    Parameters
    ----------
    x_m, y_m, z_m : float
        Position of the optical/phase centre in the world frame, metres.
    attitude : Attitude
        Orientation relative to nadir.
    """

    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 1000.0
    attitude: Attitude = field(default_factory=Attitude)

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.z_m], dtype=np.float64)

    def rotation(self) -> np.ndarray:
        """World-from-sensor rotation; columns are sensor right, up and boresight."""
        return self.attitude.matrix() @ _NADIR_FRAME

    @property
    def right(self) -> np.ndarray:
        """Unit vector of increasing image column, world frame."""
        return self.rotation()[:, 0]

    @property
    def up(self) -> np.ndarray:
        """Unit vector of decreasing image row (image top), world frame."""
        return self.rotation()[:, 1]

    @property
    def boresight(self) -> np.ndarray:
        """Unit viewing direction, world frame."""
        return self.rotation()[:, 2]

    def directions(self, tan_right: np.ndarray, tan_up: np.ndarray) -> np.ndarray:
        """Unit world directions for rays with tangent offsets from the boresight.

        Parameters
        ----------
        tan_right, tan_up : array_like
            ``tan`` of the angle toward image right / image up in the sensor frame.

        Returns
        -------
        ndarray, shape ``(..., 3)``, float64
        """
        tr = np.asarray(tan_right, dtype=np.float64)
        tu = np.asarray(tan_up, dtype=np.float64)
        rot = self.rotation()
        d = (tr[..., None] * rot[:, 0] + tu[..., None] * rot[:, 1] + rot[:, 2])
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def ground_intercept(self, ground_z_m: float = 0.0) -> tuple[float, float]:
        """Where the boresight meets the horizontal plane ``z = ground_z_m``.

        Raises
        ------
        InputError
            When the boresight does not point toward that plane.
        """
        d = self.boresight
        dz = ground_z_m - self.z_m
        if d[2] * dz <= 0:
            raise InputError("attitude", "boresight does not intersect the ground plane")
        t = dz / d[2]
        return (self.x_m + t * d[0], self.y_m + t * d[1])

    def to_dict(self) -> dict:
        return {"x_m": self.x_m, "y_m": self.y_m, "z_m": self.z_m,
                "roll_deg": self.attitude.roll_deg, "pitch_deg": self.attitude.pitch_deg,
                "yaw_deg": self.attitude.yaw_deg}

    @classmethod
    def from_dict(cls, d: dict) -> Pose:
        return cls(float(d["x_m"]), float(d["y_m"]), float(d["z_m"]),
                   Attitude(float(d.get("roll_deg", 0.0)), float(d.get("pitch_deg", 0.0)),
                            float(d.get("yaw_deg", 0.0))))


@dataclass(frozen=True)
class Mount:
    """Where a sensor sits on the spacecraft.

    Parameters
    ----------
    offset_x_m, offset_y_m, offset_z_m : float
        Offset of the sensor from the spacecraft reference origin, in the spacecraft
        body frame (at zero attitude: x east, y north, z up), metres (the paper's o_x, o_y).
    tilt : Attitude
        Sensor attitude relative to the spacecraft (the paper's theta_x = roll,
        theta_y = pitch).
    """

    offset_x_m: float = 0.0
    offset_y_m: float = 0.0
    offset_z_m: float = 0.0
    tilt: Attitude = field(default_factory=Attitude)

    def sensor_pose(self, spacecraft: Pose) -> Pose:
        """The world pose of the sensor on a spacecraft at ``spacecraft``."""
        body = spacecraft.attitude.matrix()
        offset = body @ np.array([self.offset_x_m, self.offset_y_m, self.offset_z_m])
        pos = spacecraft.position + offset
        world_from_sensor_nadir = body @ self.tilt.matrix()
        roll, pitch, yaw = attitude_angles(world_from_sensor_nadir)
        return Pose(float(pos[0]), float(pos[1]), float(pos[2]), Attitude(roll, pitch, yaw))


def attitude_angles(matrix: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`attitude_matrix`: ``(roll_deg, pitch_deg, yaw_deg)``.

    ``R = Rz(y) Ry(-r) Rx(p)`` has third row ``(sin r, cos r sin p, cos r cos p)``
    and first column ``(cos y cos r, sin y cos r, sin r)``.
    """
    m = np.asarray(matrix, dtype=np.float64)
    roll = np.arcsin(np.clip(m[2, 0], -1.0, 1.0))
    pitch = np.arctan2(m[2, 1], m[2, 2])
    yaw = np.arctan2(m[1, 0], m[0, 0])
    return float(np.degrees(roll)), float(np.degrees(pitch)), float(np.degrees(yaw))

"""The range-scan product of an active sensor (lidar, radar) and its EXR file.

A :class:`RangeScan` is the beam grid of one frame: per-beam range, valid mask, world
points, return intensity, the beam layout and the pose it was taken from (docs/method.md
section 3: range data that become elevation maps). It holds no Mitsuba object.

EXR layout (:func:`write_scan` / :func:`read_scan`), one pixel per beam, rows x cols:

========== ======================================================================
channel    content
========== ======================================================================
range      measured range along the beam centre (m); 0 where not valid
valid      1.0 where the beam returned, else 0.0
P.X P.Y    world point ``origin + range * direction`` minus ``points_offset_m``
P.Z        (m); 0 where not valid
intensity  received power (relative, m^-2); 0 where not valid
========== ======================================================================

The header document (attribute ``landsight``) holds ``product: "range_scan"``, the
sensor name, the pose, the beam pattern (a flash array by its parameters, any other
layout by its tangents), the model settings, seed,
``points_offset_m``, and free-form metadata (nominal pose, variant, versions, ...).
World points are stored as float32 offsets from ``points_offset_m`` (zero for local
terrains, the scene-frame offset for georeferenced ones) so that a metre is never lost
at planetary coordinates; :class:`RangeScan` snaps its points to that representation,
so the file round trip is bit-exact.

:func:`scan_frame` is the shared frame driver of the lidar and radar models (pose with
mount and jitter, :func:`landsight.renderers.ray_trace.measure_beams`: casting and range
measurement, product).
"""

from __future__ import annotations

import os
from dataclasses import MISSING, dataclass, field
from dataclasses import fields as dataclass_fields
from functools import lru_cache
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.core.exr import DEFAULT_COMPRESSION, read_exr, write_exr
from landsight.core.rng import rng_stream
from landsight.renderers.backend import current_variant
from landsight.renderers.beam_pattern import flash_tangents
from landsight.renderers.beam_sensor import BeamSensorModel, check_seed
from landsight.renderers.ray_trace import measure_beams
from landsight.scenes.pose import Attitude, Mount, Pose

CHANNELS = ("range", "valid", "P.X", "P.Y", "P.Z", "intensity")


def _zero_where_invalid(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """``values`` with +0 where not ``valid`` (a new array).

    Multiplying by the mask is several times faster than ``np.where`` on a lidar frame;
    the rare non-finite values it cannot clear take the ``where`` path, and ``+ 0`` turns
    the ``-0`` of negative values times False into ``+0``.
    """
    out = values * valid
    if not np.isfinite(out).all():
        return np.where(valid, values, values.dtype.type(0))
    out += values.dtype.type(0)
    return out


def _snap(values: np.ndarray, offset: float, valid: np.ndarray) -> np.ndarray:
    """float64 values exactly representable as ``offset + float32``; ``offset`` where not
    ``valid``."""
    rel = _zero_where_invalid((values - offset).astype(np.float32), valid)
    return offset + rel.astype(np.float64)


@dataclass(frozen=True, eq=False)
class RangeScan:
    """One frame of an active sensor, on its beam grid.

    Parameters
    ----------
    range_m : ndarray, shape (rows, cols), float32
        Measured range along each beam centre (m); 0 where not valid.
    valid : ndarray of bool, shape (rows, cols)
        True where the beam returned (inside the range window, above the grazing limit,
        on terrain).
    x_m, y_m, z_m : ndarray, shape (rows, cols), float64
        World points ``position + range * direction`` (m); equal to ``points_offset_m``
        where not valid.
    intensity : ndarray, shape (rows, cols), float32
        Received power, ``sum_s w_s albedo cos(incidence) / range^2`` (relative units).
    tan_right, tan_up : ndarray, shape (rows, cols), float64
        Beam centres as tangent offsets from the boresight (see :mod:`landsight.scenes.pose`).
    pose : Pose
        The sensor pose the frame was taken from (after mounting and attitude jitter).
    sensor : str
        ``"lidar"`` or ``"radar"``.
    model : dict
        The sensor model's settings (``dataclasses.asdict`` of the model).
    seed : int
        Seed of the frame's random draws (noise, jitter).
    points_offset_m : tuple of 3 float
        Offset of the stored float32 points (see module docstring).
    metadata : dict
        Provenance, JSON-serialisable.
    """

    range_m: np.ndarray
    valid: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    intensity: np.ndarray
    tan_right: np.ndarray
    tan_up: np.ndarray
    pose: Pose
    sensor: str = "lidar"
    model: dict = field(default_factory=dict)
    seed: int = 0
    points_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        valid = np.asarray(self.valid, dtype=bool)
        if valid.ndim != 2:
            raise InputError("valid", f"must be 2-D (rows, cols), got shape {valid.shape}")
        shape = valid.shape
        off = tuple(float(v) for v in self.points_offset_m)
        arrays = {"range_m": np.float32, "intensity": np.float32, "x_m": np.float64,
                  "y_m": np.float64, "z_m": np.float64, "tan_right": np.float64,
                  "tan_up": np.float64}
        for name, dtype in arrays.items():
            a = np.asarray(getattr(self, name), dtype=dtype)
            if a.shape != shape:
                raise InputError(name, f"shape {a.shape} differs from valid {shape}")
            object.__setattr__(self, name, a)
        for name, o in zip(("x_m", "y_m", "z_m"), off, strict=True):
            object.__setattr__(self, name, _snap(getattr(self, name), o, valid))
        for name in ("range_m", "intensity"):
            object.__setattr__(self, name, _zero_where_invalid(getattr(self, name), valid))
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "points_offset_m", off)

    @classmethod
    def _from_canonical(cls, **fields) -> RangeScan:
        """A scan from arrays already in the form ``__post_init__`` brings them to (the
        dtypes above, 2-D, one shape, zeros and ``points_offset_m`` where not valid,
        points ``offset + float32``): :func:`scan_frame` builds them so, and skipping the
        normalisation saves a noticeable share of a bare lidar trace."""
        obj = object.__new__(cls)
        for f in dataclass_fields(cls):
            value = fields[f.name] if f.name in fields else (
                f.default_factory() if f.default_factory is not MISSING else f.default)
            object.__setattr__(obj, f.name, value)
        return obj

    @property
    def shape(self) -> tuple[int, int]:
        """Beam grid ``(rows, cols)``."""
        return self.valid.shape

    @property
    def directions(self) -> np.ndarray:
        """Unit beam-centre directions, world frame, shape ``(rows, cols, 3)``."""
        return self.pose.directions(self.tan_right, self.tan_up)

    @property
    def points(self) -> np.ndarray:
        """World points, shape ``(rows, cols, 3)``, float64."""
        return np.stack([self.x_m, self.y_m, self.z_m], axis=-1)

    def valid_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, y, z)`` of the valid beams only, each shape ``(n_valid,)``."""
        v = self.valid
        if v.all():  # views, not copies, for the common full-coverage frame
            return self.x_m.ravel(), self.y_m.ravel(), self.z_m.ravel()
        return self.x_m[v], self.y_m[v], self.z_m[v]

    @property
    def coverage(self) -> float:
        """Share of beams that returned."""
        return float(self.valid.mean())


def write_scan(path: str | os.PathLike, scan: RangeScan,
               compression: str = DEFAULT_COMPRESSION) -> Path:
    """Write ``scan`` to an EXR file (channels :data:`CHANNELS`, metadata in the header;
    ``compression`` one of :data:`landsight.core.exr.COMPRESSIONS`)."""
    off = scan.points_offset_m
    ch = {"range": scan.range_m, "valid": scan.valid.astype(np.float32)}
    for name, a, o in zip(("P.X", "P.Y", "P.Z"), (scan.x_m, scan.y_m, scan.z_m), off,
                          strict=True):
        ch[name] = (a - o).astype(np.float32)
    ch["intensity"] = scan.intensity
    meta = {"product": "range_scan", "sensor": scan.sensor, "pose": scan.pose.to_dict(),
            "model": scan.model, "seed": int(scan.seed), "points_offset_m": list(off),
            "beam_pattern": _pattern_record(scan), "metadata": scan.metadata}
    return write_exr(path, ch, meta, compression=compression)


def read_scan(path: str | os.PathLike) -> RangeScan:
    """Read a scan written by :func:`write_scan`."""
    ch, meta = read_exr(path)
    if meta.get("product") != "range_scan":
        raise InputError(str(path), "EXR header is not a landsight range scan")
    missing = [c for c in CHANNELS if c not in ch]
    if missing:
        raise InputError(str(path), f"missing channels {missing}")
    off = tuple(float(v) for v in meta["points_offset_m"])
    pts = [o + ch[c].astype(np.float64) for c, o in zip(("P.X", "P.Y", "P.Z"), off, strict=True)]
    tan_right, tan_up = _pattern_tangents(meta["beam_pattern"])
    return RangeScan(range_m=ch["range"], valid=ch["valid"] > 0.5, x_m=pts[0], y_m=pts[1],
                     z_m=pts[2], intensity=ch["intensity"], tan_right=tan_right, tan_up=tan_up,
                     pose=Pose.from_dict(meta["pose"]), sensor=meta.get("sensor", "unknown"),
                     model=meta.get("model", {}), seed=int(meta.get("seed", 0)),
                     points_offset_m=off, metadata=meta.get("metadata", {}))


def _pattern_record(scan: RangeScan) -> dict:
    """The beam layout for the header: a flash array by its parameters (recomputed
    bit-identically on read), any other pattern by its tangents."""
    rows, cols = scan.shape
    fov = scan.model.get("fov_x_deg"), scan.model.get("fov_y_deg")
    if scan.model.get("pattern") == "flash" and None not in fov:
        tr, tu = flash_tangents(rows, cols, float(fov[0]), float(fov[1]))
        if np.array_equal(tr, scan.tan_right) and np.array_equal(tu, scan.tan_up):
            return {"kind": "flash", "rows": rows, "cols": cols, "fov_x_deg": float(fov[0]),
                    "fov_y_deg": float(fov[1])}
    return {"kind": "custom", "tan_right": scan.tan_right.tolist(),
            "tan_up": scan.tan_up.tolist()}


def _pattern_tangents(record: dict) -> tuple[np.ndarray, np.ndarray]:
    if record.get("kind") == "flash":
        return flash_tangents(int(record["rows"]), int(record["cols"]),
                              float(record["fov_x_deg"]), float(record["fov_y_deg"]))
    return (np.asarray(record["tan_right"], dtype=np.float64),
            np.asarray(record["tan_up"], dtype=np.float64))


def jittered_pose(pose: Pose, sigma_deg: float, rng: np.random.Generator) -> Pose:
    """The pose with seeded Gaussian attitude noise (per frame) on roll, pitch and yaw.

    ``sigma_deg == 0`` returns ``pose`` unchanged and draws nothing from ``rng``.
    """
    if sigma_deg == 0:
        return pose
    dr_, dp, dy = rng.normal(0.0, sigma_deg, 3)
    a = pose.attitude
    return Pose(pose.x_m, pose.y_m, pose.z_m,
                Attitude(a.roll_deg + float(dr_), a.pitch_deg + float(dp), a.yaw_deg + float(dy)))


def scan_frame(ts, pose: Pose, model: BeamSensorModel, *, seed: int, mount: Mount | None = None,
               beam_tangents: tuple[np.ndarray, np.ndarray] | None = None,
               metadata: dict | None = None) -> RangeScan:
    """Take one frame: pose (mount, jitter), beam casting, range measurement, product.

    The shared driver of :func:`landsight.renderers.lidar.scan_lidar` and
    :func:`landsight.renderers.radar.scan_radar`, whose parameters it takes (``model`` is
    their sensor model, ``metadata`` extends the product's). ``pose`` is the spacecraft
    pose when ``mount`` is given, else the sensor pose.
    Random draws, in this order from ``numpy.random.default_rng(seed)``: three attitude
    jitter normals (only when ``jitter_deg > 0``), then the range noise
    (:func:`landsight.renderers.ray_trace.measure_beams`: one integer seeding per-beam PCG32
    streams in JIT variants, one normal per beam in scalar variants).
    When no beam returns, a :class:`RuntimeWarning` says so and the scan is all invalid.
    """
    import warnings

    seed = check_seed(seed)
    tan_right, tan_up, settings = model.beam_grid(beam_tangents)
    offsets, weights = model.subrays_pattern()
    rng = rng_stream(seed, "scan.frame")
    sensor_pose = mount.sensor_pose(pose) if mount is not None else pose
    actual = jittered_pose(sensor_pose, model.jitter_deg, rng)
    shape = np.shape(tan_right)
    beams = measure_beams(ts, actual, tan_right, tan_up, offsets, weights,
                          min_range_m=model.min_range_m, max_range_m=model.max_range_m,
                          max_incidence_deg=model.max_incidence_deg,
                          range_mode=model.range_mode, threshold_rel=model.threshold_rel,
                          noise_m=model.noise_m, noise_range_frac=model.noise_range_frac,
                          resolution_m=model.range_resolution_m, rng=rng)
    valid = beams.valid
    # world points: the scene-frame float32 points (0 where not valid) plus the frame
    # offset, which is the product's own representation (points_offset_m + float32)
    offset = tuple(float(v) for v in ts.frame.offset)
    px, py, pz = (offset[i] + beams.points_scene_m[:, i].astype(np.float64) for i in range(3))
    if not valid.any():
        warnings.warn(f"landsight {model.SENSOR}: no beam returned (altitude outside the "
                      f"{model.min_range_m:g}-{model.max_range_m:g} m range window, or the "
                      "attitude sees no ground); the scan and its elevation map are all "
                      "UNKNOWN", RuntimeWarning, stacklevel=3)
    meta = {"nominal_pose": sensor_pose.to_dict(), "variant": current_variant(),
            "versions": dict(_versions())}
    if mount is not None:
        from dataclasses import asdict

        meta["spacecraft_pose"] = pose.to_dict()
        meta["mount"] = asdict(mount)
    meta.update(metadata or {})
    v2 = valid.reshape(shape)
    return RangeScan._from_canonical(
        range_m=beams.range_m.reshape(shape), valid=v2,
        x_m=px.reshape(shape), y_m=py.reshape(shape), z_m=pz.reshape(shape),
        intensity=beams.power.reshape(shape),
        tan_right=np.asarray(tan_right, dtype=np.float64),
        tan_up=np.asarray(tan_up, dtype=np.float64), pose=actual, sensor=model.SENSOR,
        model=settings, seed=seed, points_offset_m=offset, metadata=meta)


@lru_cache(maxsize=1)
def _versions() -> dict:
    from importlib import metadata as im

    out = {}
    for pkg in ("landsight", "mitsuba", "drjit", "numpy"):
        try:
            out[pkg] = im.version(pkg)
        except im.PackageNotFoundError:
            out[pkg] = None
    return out

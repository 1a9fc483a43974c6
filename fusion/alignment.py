"""Data transformation: placing every sensor's T-hazard map on one common grid.

Implements Howard & Seraji 2004, section II-D (docs/method.md section 5) in two forms.

Nadir form (the paper, eqs. 2-4)
    The spacecraft is assumed to point straight down. Sensor ``i``, mounted at offset
    ``(o_x, o_y)`` and tilted by ``(theta_x, theta_y)`` (:class:`landsight.scenes.pose.Mount`:
    ``theta_x`` = roll, toward +x; ``theta_y`` = pitch, toward +y), at altitude ``h``
    images a footprint whose centroid is offset from the spacecraft by

        o'_x = h tan(theta_x) + o_x        (3)
        o'_y = h tan(theta_y) + o_y        (2)

    The map is taken as a regular grid of cell size ``r_i`` centred there
    (:func:`nadir_grid`); the fused centre is the mean of the centroids, eq. 4
    (:func:`common_centre_cells`, literally in cells; the grids use its metric form,
    the mean of ``o'`` in metres, which is ``r c`` when all ``r_i`` are equal).

General form (beyond the paper: its first stated limitation)
    Each map is placed by its sensor's own rays with the full pose - spacecraft
    attitude, mount offset and tilt: an image-space map (camera) is projected onto the
    horizontal plane at the ground height the active sensors measured
    (:func:`measured_ground_z`; never ground truth) by inverse projection of every
    target cell into the image (:func:`place_image_map`); a map that already carries a
    world grid (lidar, radar: built from their own ranges) keeps it. For a nadir
    spacecraft with untilted sensors both forms give the same grid and values.

Translation, UNKNOWN border padding and scaling to the common resolution are then one
step: every placed map is resampled (:mod:`landsight.fusion.resample`, nearest or area-weighted,
chosen per map) onto the common grid (:func:`common_grid`: by default the coarsest cell
size and an extent, centred on the common centre, that holds every map - the largest
extent when the maps are concentric), so cells a sensor did not see are UNKNOWN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.fusion.resample import Method, check_method, resample_map
from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput, check_inputs
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Mount, Pose

Form = Literal["general", "nadir"]
FORMS = ("general", "nadir")


# --- the paper's nadir form (eqs. 2-4) --------------------------------------------------
def centroid_offset_nadir(altitude_m: float, mount: Mount) -> tuple[float, float]:
    """Footprint centroid offset ``(o'_x, o'_y)`` (m) of a sensor, paper eqs. 2-3.

    Parameters
    ----------
    altitude_m : float
        Spacecraft height above the surface ``h``, metres, > 0.
    mount : Mount
        Offset ``(o_x, o_y)`` (m) and tilt (``theta_x`` = roll, ``theta_y`` = pitch, deg).

    Returns
    -------
    (float, float)
        ``(h tan(theta_x) + o_x, h tan(theta_y) + o_y)``, metres.
    """
    h = require_range("altitude_m", altitude_m, 0.0, None, low_inclusive=False)
    return (h * np.tan(np.radians(mount.tilt.roll_deg)) + mount.offset_x_m,
            h * np.tan(np.radians(mount.tilt.pitch_deg)) + mount.offset_y_m)


def common_centre_cells(offsets_m, resolutions_m) -> tuple[float, float]:
    """The fused map's centre ``(c_x, c_y)`` of paper eq. 4, literally, in cells.

    ``c_x = (1/n) sum_i o'^i_x / r_i`` (and likewise for y).

    Parameters
    ----------
    offsets_m : array_like, shape (n, 2)
        Centroid offsets ``(o'_x, o'_y)`` of the n sensors, metres.
    resolutions_m : array_like, shape (n,)
        Cell size ``r_i`` of each map, metres, > 0.
    """
    o = np.asarray(offsets_m, dtype=np.float64).reshape(-1, 2)
    r = np.asarray(resolutions_m, dtype=np.float64).reshape(-1)
    if len(o) == 0 or len(o) != len(r):
        raise InputError("offsets_m", "need one (o'_x, o'_y) per resolution, n >= 1")
    if np.any(~np.isfinite(r)) or np.any(r <= 0):
        raise InputError("resolutions_m", "must all be finite and > 0")
    c = (o / r[:, None]).mean(axis=0)
    return float(c[0]), float(c[1])


def nadir_resolution_m(sensor: SensorMapInput) -> float:
    """Cell size ``r_i`` (m) of a sensor's map in the nadir form.

    A world-grid map keeps its cell size; an image-space map has ``h * pitch``, the
    ground size of one cell seen straight down from altitude ``h``.
    """
    if sensor.frame == "ground":
        return sensor.hazard.grid.cell_size_m
    return sensor.altitude_m * sensor.intrinsics.tan_pitch(sensor.hazard.grid.cols)


def nadir_grid(sensor: SensorMapInput) -> GeoGrid:
    """Where the nadir form puts a sensor's map: a ``r_i`` grid of the map's shape,
    centred on ``(x, y)`` of the spacecraft plus the eq. 2-3 centroid offset."""
    ox, oy = centroid_offset_nadir(sensor.altitude_m, sensor.mount)
    rows, cols = sensor.hazard.grid.shape
    return GeoGrid.centered(rows, cols, nadir_resolution_m(sensor),
                            sensor.pose.x_m + ox, sensor.pose.y_m + oy)


def place_nadir(sensor: SensorMapInput) -> HazardMap:
    """The sensor's map placed by the paper's nadir form (:func:`nadir_grid`)."""
    h = sensor.hazard
    return HazardMap(value=h.value, unknown=h.unknown, grid=nadir_grid(sensor),
                     sensor=h.sensor, layers=dict(h.layers),
                     metadata={**h.metadata, "placement": "nadir"})


# --- the general form: rays with the full pose ------------------------------------------
def _ray_plane(pose: Pose, tan_right, tan_up, ground_z_m: float):
    """Ground points (x, y) where rays with the given tangent offsets meet z = ground_z_m."""
    d = pose.directions(tan_right, tan_up)
    dz = ground_z_m - pose.z_m
    if dz >= 0:
        raise InputError("ground_z_m", f"must be below the sensor (z = {pose.z_m:g} m), got "
                                       f"{ground_z_m:g}")
    if np.any(d[..., 2] >= -1e-9):
        raise InputError("attitude", "part of the field of view does not meet the ground "
                                     "plane (horizon in view): give the target grid")
    t = dz / d[..., 2]
    return pose.x_m + t * d[..., 0], pose.y_m + t * d[..., 1]


def image_footprint(sensor_pose: Pose, intrinsics: SensorIntrinsics, ground_z_m: float,
                    shape: tuple[int, int] | None = None) -> np.ndarray:
    """Ground corners of an image's field of view on the plane ``z = ground_z_m``.

    Returns
    -------
    ndarray, shape (4, 2)
        ``(x, y)`` (m) of the top-left, top-right, bottom-right, bottom-left corners.
    """
    rows, cols = shape if shape is not None else (intrinsics.rows, intrinsics.cols)
    p = intrinsics.tan_pitch(cols)
    hx, hy = 0.5 * cols * p, 0.5 * rows * p
    x, y = _ray_plane(sensor_pose, np.array([-hx, hx, hx, -hx]), np.array([hy, hy, -hy, -hy]),
                      ground_z_m)
    return np.stack([x, y], axis=-1)


def boresight_centroid(sensor: SensorMapInput, ground_z_m: float) -> tuple[float, float]:
    """Footprint centroid of the general form: where the sensor's boresight meets the
    ground plane, with the full pose (spacecraft attitude, mount offset and tilt)."""
    return sensor.sensor_pose.ground_intercept(ground_z_m)


def _image_coords(sensor_pose: Pose, x, y, ground_z_m: float, pitch: float, rows: int,
                  cols: int):
    """Fractional (row, col) in the image of ground points; NaN behind the sensor."""
    rot = sensor_pose.rotation()
    dx = np.asarray(x, dtype=np.float64) - sensor_pose.x_m
    dy = np.asarray(y, dtype=np.float64) - sensor_pose.y_m
    dz = ground_z_m - sensor_pose.z_m
    xs = dx * rot[0, 0] + dy * rot[1, 0] + dz * rot[2, 0]
    ys = dx * rot[0, 1] + dy * rot[1, 1] + dz * rot[2, 1]
    zs = dx * rot[0, 2] + dy * rot[1, 2] + dz * rot[2, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        zs = np.where(zs > 0, zs, np.nan)
        col = xs / zs / pitch + 0.5 * cols - 0.5
        row = 0.5 * rows - 0.5 - ys / zs / pitch
    return row, col


def place_image_map(value: np.ndarray, unknown: np.ndarray, sensor_pose: Pose,
                    intrinsics: SensorIntrinsics, ground_z_m: float, *,
                    grid: GeoGrid | None = None, cell_size_m: float | None = None,
                    method: Method = "nearest", supersample: int = 4, sensor: str = "camera",
                    metadata: dict | None = None) -> HazardMap:
    """Project an image-space hazard map onto the ground plane (inverse projection).

    Every target cell centre is projected into the image with the pinhole model of
    :mod:`landsight.fusion.sensors` from the sensor's full pose; cells outside the image (or
    behind the sensor) are UNKNOWN.

    Parameters
    ----------
    value : ndarray, shape (rows, cols)
        Hazard 0..255 in image layout (row 0 = image top). It spans the whole field of
        view, whatever its shape.
    unknown : ndarray of bool, shape (rows, cols)
        UNKNOWN pixels.
    sensor_pose : Pose
        World pose of the sensor (not of the spacecraft).
    intrinsics : SensorIntrinsics
        Field of view.
    ground_z_m : float
        Height of the ground plane, metres, below the sensor.
    grid : GeoGrid, optional
        Target grid. Default: the footprint's bounding box with ``cell_size_m``.
    cell_size_m : float, optional
        Default: the ground size of one image cell at the boresight
        (slant range times tangent pitch), ``h * pitch`` for a nadir view.
    method : {"nearest", "area"}
        ``"nearest"``: the image cell containing the projected centre. ``"area"``: the
        mean of the known image cells under ``supersample x supersample`` points spread
        over the target cell (an approximation of area weighting); UNKNOWN when none of
        the points hits a known image cell.
    supersample : int
        Points per target cell edge for ``"area"``, >= 1.
    sensor : str
        Sensor name of the result.
    metadata : dict, optional
        Provenance copied into the result.

    Returns
    -------
    HazardMap
        On ``grid``, float32 values, ``layers`` empty.
    """
    check_method(method)
    value = np.asarray(value, dtype=np.float64)
    unknown = np.asarray(unknown, dtype=bool)
    if value.ndim != 2 or unknown.shape != value.shape:
        raise InputError("value", f"must be 2-D with an unknown mask of the same shape, got "
                                  f"{value.shape} and {unknown.shape}")
    if grid is None:
        grid = footprint_grid(sensor_pose, intrinsics, ground_z_m, value.shape, cell_size_m)
    out, out_known = project_image_array(value, ~unknown, sensor_pose, intrinsics, ground_z_m,
                                         grid, method, supersample)
    meta = dict(metadata or {})
    meta.update({"placement": "general", "sensor_pose": sensor_pose.to_dict(),
                 "intrinsics": intrinsics.to_dict(), "ground_z_m": float(ground_z_m)})
    return HazardMap(value=np.clip(out, 0.0, 255.0).astype(np.float32), unknown=~out_known,
                     grid=grid, sensor=sensor, metadata=meta)


def footprint_grid(sensor_pose: Pose, intrinsics: SensorIntrinsics, ground_z_m: float,
                   shape: tuple[int, int], cell_size_m: float | None = None) -> GeoGrid:
    """The bounding-box grid of an image's ground footprint.

    ``cell_size_m`` defaults to the ground size of one image cell at the boresight
    (slant range times tangent pitch): ``h * pitch`` for a nadir view.
    """
    pitch = intrinsics.tan_pitch(shape[1])
    if cell_size_m is None:
        cx, cy = sensor_pose.ground_intercept(ground_z_m)
        slant = float(np.linalg.norm(np.array([cx, cy, ground_z_m]) - sensor_pose.position))
        cell_size_m = slant * pitch
    require_range("cell_size_m", cell_size_m, 0.0, None, low_inclusive=False)
    corners = image_footprint(sensor_pose, intrinsics, ground_z_m, shape)
    return GeoGrid.from_bounds(corners[:, 0].min(), corners[:, 1].min(),
                               corners[:, 0].max(), corners[:, 1].max(), cell_size_m)


def project_image_array(values: np.ndarray, known: np.ndarray, sensor_pose: Pose,
                        intrinsics: SensorIntrinsics, ground_z_m: float, grid: GeoGrid,
                        method: Method = "nearest",
                        supersample: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Sample an image-space array at the ground cells of ``grid`` (inverse projection).

    Same sampling as :func:`place_image_map`, on raw float values. The ground plane
    maps to the image by a homography, so ``"nearest"`` runs as one OpenCV perspective
    warp (:func:`image_homography`; pixel coordinates rounded to nearest); ``"area"``
    and grids beyond OpenCV's size limit use the explicit per-point projection.

    Returns
    -------
    values : ndarray, shape ``grid.shape``, float32 (nearest) or float64 (0 where unknown)
    known : ndarray of bool, shape ``grid.shape``
    """
    check_method(method)
    if int(supersample) < 1:
        raise InputError("supersample", f"must be >= 1, got {supersample!r}")
    if method == "nearest" and max(grid.shape) < 32000 and max(np.shape(values)) < 32000:
        return _project_nearest_warp(values, known, sensor_pose, intrinsics, ground_z_m, grid)
    return _project_points(values, known, sensor_pose, intrinsics, ground_z_m, grid, method,
                           supersample)


def image_homography(sensor_pose: Pose, pitch: float, rows: int, cols: int, ground_z_m: float,
                     grid: GeoGrid) -> np.ndarray:
    """3 x 3 matrix taking target cell ``(col, row, 1)`` of ``grid`` (on the plane
    ``z = ground_z_m``) to homogeneous image pixel coordinates ``(u w, v w, w)``, with
    pixel centres at integers; ``w`` is the depth along the boresight (> 0 in front)."""
    rot = sensor_pose.rotation()
    cs = grid.cell_size_m
    # World offset of a target cell centre from the sensor: linear in (col, row, 1).
    d = np.array([[cs, 0.0, grid.origin_x_m + 0.5 * cs - sensor_pose.x_m],
                  [0.0, -cs, grid.origin_y_m - 0.5 * cs - sensor_pose.y_m],
                  [0.0, 0.0, ground_z_m - sensor_pose.z_m]])
    lx, ly, lz = rot.T @ d  # sensor-frame right, up, boresight components
    return np.array([lx / pitch + (0.5 * cols - 0.5) * lz,
                     (0.5 * rows - 0.5) * lz - ly / pitch,
                     lz])


def _project_nearest_warp(values, known, sensor_pose, intrinsics, ground_z_m, grid):
    import cv2

    values = np.asarray(values, dtype=np.float32)
    known = np.asarray(known, dtype=bool) & np.isfinite(values)
    rows, cols = values.shape
    m = image_homography(sensor_pose, intrinsics.tan_pitch(cols), rows, cols, ground_z_m, grid)
    size = (grid.cols, grid.rows)
    flags = cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP
    out = cv2.warpPerspective(np.where(known, values, np.float32(0.0)), m, size, flags=flags,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
    ok = cv2.warpPerspective(known.astype(np.uint8), m, size, flags=flags,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=0) > 0
    # Depth is linear over the grid: if a corner is behind the sensor, mask those cells.
    corners = m[2] @ np.array([[0, grid.cols - 1, 0, grid.cols - 1],
                               [0, 0, grid.rows - 1, grid.rows - 1], [1, 1, 1, 1]])
    if np.any(corners <= 0):
        depth = (m[2, 0] * np.arange(grid.cols)[None, :] + m[2, 1] * np.arange(grid.rows)[:, None]
                 + m[2, 2])
        ok &= depth > 0
    return np.where(ok, out, np.float32(0.0)), ok


def _project_points(values, known, sensor_pose, intrinsics, ground_z_m, grid, method,
                    supersample):
    """Explicit inverse projection of ``supersample^2`` points per target cell."""
    values = np.asarray(values, dtype=np.float64)
    known = np.asarray(known, dtype=bool) & np.isfinite(values)
    rows, cols = values.shape
    pitch = intrinsics.tan_pitch(cols)
    n = 1 if method == "nearest" else int(supersample)
    offs = (np.arange(n) + 0.5) / n - 0.5  # sub-point offsets, in target cells
    acc = np.zeros(grid.shape, dtype=np.float64)
    hits = np.zeros(grid.shape, dtype=np.float64)
    xc, yc = grid.x_centers_m, grid.y_centers_m
    for dv in offs:
        for du in offs:
            x = (xc + du * grid.cell_size_m)[None, :]
            y = (yc - dv * grid.cell_size_m)[:, None]
            r, c = _image_coords(sensor_pose, x, y, ground_z_m, pitch, rows, cols)
            ri = np.floor(r + 0.5)
            ci = np.floor(c + 0.5)
            inside = (ri >= 0) & (ri < rows) & (ci >= 0) & (ci < cols)  # NaN -> False
            ri = np.where(inside, ri, 0).astype(np.intp)
            ci = np.where(inside, ci, 0).astype(np.intp)
            ok = inside & known[ri, ci]
            acc += np.where(ok, values[ri, ci], 0.0)
            hits += ok
    out_known = hits > 0
    out = np.zeros(grid.shape, dtype=np.float64)
    np.divide(acc, hits, out=out, where=out_known)
    return out, out_known


def measured_ground_z(sensors, elevation_layer: str = "elevation_m") -> float:
    """Ground height (m) the spacecraft measured itself - never ground truth.

    The median of the known cells of the ``elevation_layer`` layer of the world-grid
    maps (lidar, radar: built from their own ranges) when any has one; otherwise the
    median over sensors of ``pose.z_m - altitude_m`` (the on-board altitude).
    """
    sensors = check_inputs(sensors)
    samples = []
    for s in sensors:
        if s.frame == "ground" and elevation_layer in s.hazard.layers and s.name != "truth":
            layer = np.asarray(s.hazard.layers[elevation_layer], dtype=np.float64)
            ok = s.hazard.known & np.isfinite(layer)
            if ok.any():
                samples.append(layer[ok])
    if samples:
        return float(np.median(np.concatenate(samples)))
    return float(np.median([s.ground_z_m for s in sensors]))


def place_general(sensor: SensorMapInput, ground_z_m: float, method: Method = "nearest",
                  grid: GeoGrid | None = None, layers=True) -> HazardMap:
    """The sensor's map placed by the general form (see the module docstring).

    An image-space map is projected with :func:`place_image_map` (onto ``grid`` when
    given, else onto its own footprint grid); a world-grid map is returned as it is
    (or resampled onto ``grid``). ``layers`` as in :func:`landsight.fusion.resample.resample_map`.
    """
    h = sensor.hazard
    keep = set(h.layers) if layers is True else set(layers or ())
    if sensor.frame == "image":
        placed = place_image_map(h.value, h.unknown, sensor.sensor_pose, sensor.intrinsics,
                                 ground_z_m, grid=grid, method=method, sensor=h.sensor,
                                 metadata=h.metadata)
        if keep & set(h.layers):
            out_layers = {}
            for name, layer in h.layers.items():
                if name not in keep:
                    continue
                lv, lk = project_image_array(layer, h.known, sensor.sensor_pose,
                                             sensor.intrinsics, ground_z_m, placed.grid, method)
                out_layers[name] = np.where(lk, lv, np.nan).astype(np.float32)
            placed = HazardMap(placed.value, placed.unknown, placed.grid, placed.sensor,
                               out_layers, placed.metadata)
        return placed
    if grid is None:
        return h
    return resample_map(h, grid, method, layers=keep)


# --- the common grid and the whole transformation ---------------------------------------
def common_grid(maps, centre_m: tuple[float, float] | None = None,
                cell_size_m: float | None = None) -> GeoGrid:
    """The fused grid: coarsest cell size, centred on ``centre_m``, holding every map.

    Parameters
    ----------
    maps : sequence of HazardMap
        Placed maps (world grids).
    centre_m : (float, float), optional
        Centre of the fused map (m). Default: the mean of the maps' grid centres.
    cell_size_m : float, optional
        Default: the largest (coarsest) cell size among the maps (the paper's choice).

    Returns
    -------
    GeoGrid
        Symmetric about ``centre_m``; its half-extent is the largest distance from the
        centre to any map edge, so concentric maps give the largest map's extent.
    """
    maps = list(maps)
    if not maps:
        raise InputError("maps", "at least one map is required")
    if cell_size_m is None:
        cell_size_m = max(m.grid.cell_size_m for m in maps)
    require_range("cell_size_m", cell_size_m, 0.0, None, low_inclusive=False)
    if centre_m is None:
        centre_m = tuple(np.mean([m.grid.center_m for m in maps], axis=0))
    cx, cy = float(centre_m[0]), float(centre_m[1])
    b = np.array([m.grid.bounds for m in maps])
    half_w = max(np.max(np.abs(b[:, [0, 2]] - cx)), 0.5 * cell_size_m)
    half_h = max(np.max(np.abs(b[:, [1, 3]] - cy)), 0.5 * cell_size_m)
    # Round up to whole cells, tolerating float round-off of an exact fit.
    cols = max(1, int(np.ceil(2.0 * half_w / cell_size_m - 1e-6)))
    rows = max(1, int(np.ceil(2.0 * half_h / cell_size_m - 1e-6)))
    return GeoGrid.centered(rows, cols, cell_size_m, cx, cy)


@dataclass(frozen=True, eq=False)
class Alignment:
    """Result of the data transformation.

    Attributes
    ----------
    grid : GeoGrid
        The common grid.
    maps : tuple of HazardMap
        Each sensor's map on ``grid``, in the order of the input list.
    placed : tuple of HazardMap
        Each map placed on the ground on its own grid (before resampling); an image-space
        map is projected straight onto the common grid when the study gives that grid.
    centroids_m : ndarray, shape (n, 2)
        Footprint centroids ``(x, y)`` used for the common centre, world metres.
    ground_z_m : float
        Ground plane height used for image-space maps.
    form : str
        ``"general"`` or ``"nadir"``.
    """

    grid: GeoGrid
    maps: tuple
    placed: tuple
    centroids_m: np.ndarray
    ground_z_m: float
    form: str


def align(sensors, form: Form = "general", grid: GeoGrid | None = None,
          methods: str | dict | None = None, cell_size_m: float | None = None,
          ground_z_m: float | None = None, layers=()) -> Alignment:
    """Place every sensor's map and resample all onto one common grid.

    Parameters
    ----------
    sensors : sequence of SensorMapInput
        n >= 1 sensors (the paper: n >= 3).
    form : {"general", "nadir"}
        Placement: full pose (default) or the paper's eqs. 2-4.
    grid : GeoGrid, optional
        Common grid asked for by the study. Default: :func:`common_grid` centred on the
        mean footprint centroid (eq. 4 in metres) with ``cell_size_m``.
    methods : str or dict of str to str, optional
        Resampling per map: one method for all, or ``{sensor name: method}``; missing
        names use ``"nearest"`` (a default of this project).
    cell_size_m : float, optional
        Cell size of the default grid (default: coarsest map).
    ground_z_m : float, optional
        Ground plane for image-space maps (default: :func:`measured_ground_z`).
    layers : iterable of str or bool
        Map layers to carry onto the common grid (default none; True for all).

    Returns
    -------
    Alignment
    """
    sensors = check_inputs(sensors)
    if form not in FORMS:
        raise InputError("form", f"must be one of {FORMS}, got {form!r}")
    if isinstance(methods, str) or methods is None:
        per = {s.name: methods or "nearest" for s in sensors}
    elif isinstance(methods, dict):
        unknown_names = set(methods) - {s.name for s in sensors}
        if unknown_names:
            raise InputError("methods", f"names no sensor: {sorted(unknown_names)}")
        per = {s.name: methods.get(s.name, "nearest") for s in sensors}
    else:
        raise InputError("methods", "must be a method name or a dict of sensor name to method")
    for name, m in per.items():
        check_method(m, f"methods[{name!r}]")
    if ground_z_m is None:
        ground_z_m = measured_ground_z(sensors)
    if form == "nadir":
        placed = [place_nadir(s) for s in sensors]
        centroids = [m.grid.center_m for m in placed]
    else:
        # An image-space map goes straight onto a given common grid (one projection).
        placed = [place_general(s, ground_z_m, per[s.name], grid if s.frame == "image" else None,
                                layers=layers) for s in sensors]
        centroids = [boresight_centroid(s, ground_z_m) if s.frame == "image"
                     else m.grid.center_m for s, m in zip(sensors, placed, strict=True)]
    centroids = np.asarray(centroids, dtype=np.float64)
    if grid is None:
        grid = common_grid(placed, tuple(centroids.mean(axis=0)), cell_size_m)
    maps = []
    for s, m in zip(sensors, placed, strict=True):
        if form == "general" and s.frame == "image":
            # Project straight onto the common grid: one sampling step, not two.
            maps.append(m if m.grid == grid else
                        place_general(s, ground_z_m, per[s.name], grid, layers=layers))
        else:
            maps.append(resample_map(m, grid, per[s.name], layers=layers))
    return Alignment(grid=grid, maps=tuple(maps), placed=tuple(placed), centroids_m=centroids,
                     ground_z_m=float(ground_z_m), form=form)

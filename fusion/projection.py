"""Inverse projection of image-space maps onto a ground plane (pinhole model, full pose).

The general form of the data transformation (:mod:`landsight.fusion.alignment`) places
an image-space map (camera) on the horizontal plane ``z = ground_z_m`` by projecting every
target cell centre into the image with the pinhole model of
:mod:`landsight.fusion.sensors` from the sensor's full world pose (spacecraft attitude,
mount offset and tilt); target cells outside the image or behind the sensor are UNKNOWN.
``"nearest"`` sampling is one OpenCV perspective warp (the ground plane maps to the image
by a homography, :func:`image_homography`); ``"area"`` averages ``supersample x
supersample`` points per target cell.
"""

from __future__ import annotations

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.fusion.resample import Method, check_method
from landsight.fusion.sensors import SensorIntrinsics
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose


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


def image_coords(sensor_pose: Pose, x, y, ground_z_m, pitch: float, rows: int, cols: int):
    """Fractional ``(row, col)`` in the image of world points; NaN behind the sensor.

    ``x, y`` and ``ground_z_m`` (metres, world) broadcast together: a scalar
    ``ground_z_m`` is the ground plane, an array gives every point its own height (a
    DEM). Pixel centres are at integers; ``pitch`` is the tangent size of one pixel.
    """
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
            r, c = image_coords(sensor_pose, x, y, ground_z_m, pitch, rows, cols)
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

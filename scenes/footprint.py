"""Where a sensor's field of view meets the ground, and whether that is on the terrain.

A sensor at a world pose with a rectangular field of view sees, on the horizontal plane
``z = ground_z_m``, the quadrilateral its corner rays meet (rays at or above the
horizon do not reach it). Studies check it before imaging, so that a spacecraft placed
kilometres from a real DEM's projected coordinates fails with one line saying by how
much, instead of a frame that sees nothing.
"""

from __future__ import annotations

import math

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.pose import Pose


def ground_footprint(pose: Pose, fov_x_deg: float, fov_y_deg: float,
                     ground_z_m: float) -> np.ndarray:
    """The ground points of the field of view's corners and centre, shape ``(k, 2)``
    (world x, y in m; only the rays that reach the plane, ``k`` from 0 to 5)."""
    tx = math.tan(math.radians(fov_x_deg) / 2.0)
    ty = math.tan(math.radians(fov_y_deg) / 2.0)
    tan_r = np.array([-tx, tx, tx, -tx, 0.0])
    tan_u = np.array([ty, ty, -ty, -ty, 0.0])
    d = pose.directions(tan_r, tan_u)
    dz = ground_z_m - pose.z_m
    hits = d[:, 2] * dz > 0
    t = dz / np.where(hits, d[:, 2], 1.0)
    pts = np.stack([pose.x_m + t * d[:, 0], pose.y_m + t * d[:, 1]], axis=-1)
    return pts[hits]


def footprint_gap_m(points: np.ndarray, bounds: tuple[float, float, float, float]) -> float:
    """Distance (m) between the box around ``points`` and the terrain's ``bounds``
    ``(xmin, ymin, xmax, ymax)``; 0 where they overlap."""
    x0, y0 = points.min(axis=0)
    x1, y1 = points.max(axis=0)
    bx0, by0, bx1, by1 = bounds
    gx = max(bx0 - x1, x0 - bx1, 0.0)
    gy = max(by0 - y1, y0 - by1, 0.0)
    return float(math.hypot(gx, gy))


def check_footprint_on_terrain(name: str, pose: Pose, fov_x_deg: float, fov_y_deg: float,
                               ground_z_m: float, bounds: tuple[float, float, float, float],
                               field: str = "spacecraft.x_m") -> None:
    """Raise :class:`InputError` (naming ``field``) when the sensor ``name`` would see no
    terrain: its field of view misses the terrain's ``bounds`` or looks above the horizon.
    """
    pts = ground_footprint(pose, fov_x_deg, fov_y_deg, ground_z_m)
    if len(pts) == 0:
        raise InputError(field, f"the {name} looks above the horizon: its field of view "
                                "never meets the ground")
    gap = footprint_gap_m(pts, bounds)
    if gap > 0:
        cx, cy = pts[-1] if len(pts) == 5 else pts.mean(axis=0)
        raise InputError(field, f"the {name}'s footprint misses the terrain by {gap:.0f} m "
                                f"(it looks at x = {cx:.0f} m, y = {cy:.0f} m; the terrain "
                                f"spans x {bounds[0]:.0f}..{bounds[2]:.0f} m, y "
                                f"{bounds[1]:.0f}..{bounds[3]:.0f} m); positions are metres "
                                "from the terrain's centre unless coordinates = \"world\"")

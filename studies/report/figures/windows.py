"""Windows onto georeferenced maps: extents, the bounds of known cells, square views.

A final-step fused grid spans every sensor's grid, known or not (an all-UNKNOWN radar map
covers the terrain), so the report zooms its map panels, descent tracks and 3-D view
onto the known cells and the markers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from landsight.scenes.grid import GeoGrid


def extent_of(grid: GeoGrid) -> tuple[float, float, float, float]:
    """The world extent ``(xmin, xmax, ymin, ymax)`` (m) of a grid, as matplotlib wants it."""
    xmin, ymin, xmax, ymax = grid.bounds
    return (xmin, xmax, ymin, ymax)


def square_view(xs: Sequence[float], ys: Sequence[float], margin_frac: float = 0.08,
                min_side_m: float = 10.0) -> tuple[float, float, float, float]:
    """A square window ``(xmin, xmax, ymin, ymax)`` (m) around the points, with a margin
    of ``margin_frac`` of the side on each side; the side is at least ``min_side_m``."""
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    side = max(x1 - x0, y1 - y0, min_side_m) * (1 + 2 * margin_frac)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return (cx - side / 2, cx + side / 2, cy - side / 2, cy + side / 2)


def known_bounds(grid: GeoGrid, unknown: np.ndarray) -> tuple[float, float, float, float] | None:
    """Outer edges ``(xmin, ymin, xmax, ymax)`` (m) of the known cells of a map on
    ``grid`` (``unknown``: bool, the grid's shape); None if no cell is known."""
    known = ~np.asarray(unknown, bool)
    if not known.any():
        return None
    r = np.flatnonzero(known.any(axis=1))
    c = np.flatnonzero(known.any(axis=0))
    cs = grid.cell_size_m
    return (grid.origin_x_m + c[0] * cs, grid.origin_y_m - (r[-1] + 1) * cs,
            grid.origin_x_m + (c[-1] + 1) * cs, grid.origin_y_m - r[0] * cs)


def zoom_view(grid: GeoGrid, unknown: np.ndarray, marks: Sequence, min_share: float = 0.5
              ) -> tuple[float, float, float, float] | None:
    """Axes limits around the known cells and markers (objects with ``x_m``, ``y_m``) of a
    map whose known part is less than ``min_share`` of its width or height; None when
    the whole map reads fine."""
    kb = known_bounds(grid, unknown)
    if kb is None:
        return None
    if (kb[2] - kb[0] >= min_share * grid.width_m
            and kb[3] - kb[1] >= min_share * grid.height_m):
        return None
    xs = [kb[0], kb[2], *[m.x_m for m in marks]]
    ys = [kb[1], kb[3], *[m.y_m for m in marks]]
    return square_view(xs, ys, margin_frac=0.1, min_side_m=4 * grid.cell_size_m)

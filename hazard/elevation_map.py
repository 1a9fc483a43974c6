"""Elevation maps: range-sensor points gridded onto a georeferenced grid.

The first step of the paper's lidar and radar hazard maps (Howard & Seraji 2004,
section II-B; docs/method.md section 3): range data become an elevation map on a grid,
whose cells then get a plane fit for slope and roughness. Plain numpy - no Mitsuba - so
that real sensor point clouds go through exactly the same code as simulated ones.

* Each point falls in the cell containing it (:meth:`landsight.scenes.grid.GeoGrid.rc_of`);
  points outside the grid are ignored.
* Per cell the mean, min or max of its points' ``z`` is the elevation.
* Cells without a point are UNKNOWN (a boolean mask; the elevation there is 0 and
  meaningless).
* Hole filling is off by default. When on, only holes - UNKNOWN regions enclosed by
  known cells, not the unobserved area around the footprint - are filled, by linear
  interpolation from the surrounding known cells (nearest known cell where the
  interpolation is undefined), optionally only up to ``max_hole_cells`` cells per hole;
  filled cells stay marked in a separate ``filled`` mask and are no longer UNKNOWN.

Plain arrays, no files: :mod:`landsight.studies.products.mapfiles` writes the elevation as a
GeoTIFF and reads it back.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import Bounds, InputError
from landsight.core.fields import set_array_fields
from landsight.hazard.maps import UnknownMasked
from landsight.scenes.grid import GeoGrid

#: An elevation map's cell, metres: at most 10 km (a 60 deg radar beam from the highest
#: 20 km start altitude spans 23 km: coarser cells hold a whole map in one).
MAP_CELL_M_RANGE = Bounds(0.0, 1e4, low_inclusive=False)

REDUCERS = ("mean", "min", "max")


@dataclass(frozen=True, eq=False)
class ElevationMap(UnknownMasked):
    """Gridded elevation with UNKNOWN and filled masks.

    Parameters
    ----------
    elevation_m : ndarray, shape (rows, cols), float32
        World ``z`` (m) per cell; 0 under ``unknown``.
    unknown : ndarray of bool, shape (rows, cols)
        True where no point fell (and the cell was not filled).
    filled : ndarray of bool, shape (rows, cols)
        True where the value comes from hole filling (never True where ``count > 0``).
    count : ndarray of int32, shape (rows, cols)
        Points per cell.
    grid : GeoGrid
    reducer : str
        How points in a cell were combined (:data:`REDUCERS`).
    metadata : dict
        Provenance (sensor, pose, ...), JSON-serialisable.
    """

    elevation_m: np.ndarray
    unknown: np.ndarray
    filled: np.ndarray
    count: np.ndarray
    grid: GeoGrid
    reducer: str = "mean"
    metadata: dict = field(default_factory=dict)
    _values = "elevation_m"  # what masked() masks (a class attribute, not a field)

    def __post_init__(self) -> None:
        set_array_fields(self, {"elevation_m": np.float32, "unknown": bool, "filled": bool,
                                "count": np.int32}, self.grid.check_array)
        object.__setattr__(self, "elevation_m",
                           np.where(self.unknown, np.float32(0), self.elevation_m))


def grid_covering(x_m, y_m, cell_size_m: float, margin_m: float = 0.0) -> GeoGrid:
    """The smallest grid of ``cell_size_m`` cells, with edges on multiples of the cell size,
    covering every point plus ``margin_m``.

    Snapping the edges to the cell size makes maps of one cell size from different
    frames or sensors share cell boundaries.

    Raises
    ------
    InputError
        Without any finite point, or for a cell size that is not > 0.
    """
    if not (np.isfinite(cell_size_m) and cell_size_m > 0):
        raise InputError("cell_size_m", f"must be a finite number > 0, got {cell_size_m!r}")
    x = np.asarray(x_m, dtype=np.float64).ravel()
    y = np.asarray(y_m, dtype=np.float64).ravel()
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        raise InputError("points", "no finite point to cover")
    x, y = x[ok], y[ok]
    c = float(cell_size_m)
    # GeoGrid.contains keeps xmin <= x < xmax and ymin < y <= ymax
    xmin = np.floor((x.min() - margin_m) / c) * c
    xmax = (np.floor((x.max() + margin_m) / c) + 1) * c
    ymin = (np.ceil((y.min() - margin_m) / c) - 1) * c
    ymax = np.ceil((y.max() + margin_m) / c) * c
    cols = max(1, int(round((xmax - xmin) / c)))
    rows = max(1, int(round((ymax - ymin) / c)))
    return GeoGrid(float(xmin), float(ymax), c, rows, cols)


def grid_points(x_m, y_m, z_m, grid: GeoGrid, reducer: str = "mean", fill_holes: bool = False,
                max_hole_cells: int | None = None, metadata: dict | None = None) -> ElevationMap:
    """Grid points onto ``grid``.

    Parameters
    ----------
    x_m, y_m, z_m : array_like, shape (N,) (any shape, flattened)
        World coordinates (m). Non-finite points are ignored.
    grid : GeoGrid
    reducer : {"mean", "min", "max"}
        Per-cell combination of the points' ``z``.
    fill_holes : bool
        Fill enclosed UNKNOWN regions (see module docstring); default False.
    max_hole_cells : int, optional
        With ``fill_holes``, leave holes larger than this many cells UNKNOWN.
    metadata : dict, optional
        Stored on the map.

    Returns
    -------
    ElevationMap
        All UNKNOWN (no error) when no point falls on the grid.
    """
    _check_gridding(reducer, max_hole_cells)
    x, y, z = _finite_points(x_m, y_m, z_m, grid)
    return _grid_inside(x, y, z, grid, reducer, fill_holes, max_hole_cells, metadata)


def _finite_points(x_m, y_m, z_m, grid: GeoGrid | None = None):
    """The points as flat float64 arrays, without non-finite ones (and, with ``grid``,
    without those outside it)."""
    x = np.asarray(x_m, dtype=np.float64).ravel()
    y = np.asarray(y_m, dtype=np.float64).ravel()
    z = np.asarray(z_m, dtype=np.float64).ravel()
    if not (x.shape == y.shape == z.shape):
        raise InputError("points", f"x, y, z sizes differ: {x.size}, {y.size}, {z.size}")
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
    if grid is not None:
        ok &= grid.contains(x, y)
    if not ok.all():
        x, y, z = x[ok], y[ok], z[ok]
    return x, y, z


def _check_gridding(reducer: str, max_hole_cells: int | None) -> None:
    if reducer not in REDUCERS:
        raise InputError("reducer", f"must be one of {', '.join(REDUCERS)}, got {reducer!r}")
    if max_hole_cells is not None and int(max_hole_cells) < 1:
        raise InputError("max_hole_cells", f"must be >= 1 or None, got {max_hole_cells!r}")


def _grid_inside(x: np.ndarray, y: np.ndarray, z: np.ndarray, grid: GeoGrid, reducer: str,
                 fill_holes: bool, max_hole_cells: int | None,
                 metadata: dict | None) -> ElevationMap:
    """:func:`grid_points` for float64 points already known finite and inside ``grid``."""
    # the points are inside the grid, so their distances from its NW corner in cells are
    # >= 0 and truncation is the floor of GeoGrid.rc_of (without its np.floor passes)
    r = ((grid.origin_y_m - y) / grid.cell_size_m).astype(np.int64)
    c = ((x - grid.origin_x_m) / grid.cell_size_m).astype(np.int64)
    # a point exactly on the south or east outer edge belongs to the last row / column
    np.minimum(r, grid.rows - 1, out=r)
    np.minimum(c, grid.cols - 1, out=c)
    flat = r * grid.cols + c
    n = grid.rows * grid.cols
    # one pass over the points per statistic (bincount), one over the cells
    count = np.bincount(flat, minlength=n)
    unknown = (count == 0).reshape(grid.shape)
    if reducer == "mean":
        # an empty cell's sum is 0 and its count is lifted to 1: 0 there, no 0 / 0
        elev = np.bincount(flat, weights=z, minlength=n) / np.maximum(count, 1)
    else:
        elev = np.full(n, np.inf if reducer == "min" else -np.inf)
        (np.minimum if reducer == "min" else np.maximum).at(elev, flat, z)
        elev = np.where(unknown.ravel(), 0.0, elev)
    elev = elev.reshape(grid.shape)
    filled = np.zeros(grid.shape, bool)
    if fill_holes and (~unknown).any():
        elev, filled = _fill_holes(elev, unknown, max_hole_cells)
        unknown = unknown & ~filled
    return ElevationMap(elevation_m=elev.astype(np.float32), unknown=unknown, filled=filled,
                        count=count.reshape(grid.shape).astype(np.int32), grid=grid,
                        reducer=reducer, metadata=dict(metadata or {}))


def _fill_holes(elev: np.ndarray, unknown: np.ndarray,
                max_hole_cells: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation into enclosed UNKNOWN regions (nearest cell as fallback)."""
    from scipy import ndimage
    from scipy.interpolate import LinearNDInterpolator

    known = ~unknown
    holes = ndimage.binary_fill_holes(known) & unknown
    if max_hole_cells is not None and holes.any():
        lab, nlab = ndimage.label(holes)
        sizes = np.bincount(lab.ravel(), minlength=nlab + 1)
        holes = holes & (sizes[lab] <= int(max_hole_cells))
    if not holes.any():
        return elev, holes
    ring = ndimage.binary_dilation(holes, iterations=2) & known
    rr, cc = np.nonzero(ring)
    hr, hc = np.nonzero(holes)
    out = elev.copy()
    vals = np.full(hr.size, np.nan)
    if rr.size >= 3:
        try:
            interp = LinearNDInterpolator(np.column_stack([rr, cc]), elev[rr, cc])
            vals = interp(np.column_stack([hr, hc]))
        except Exception:  # degenerate (collinear) ring: Qhull refuses; use nearest below
            vals = np.full(hr.size, np.nan)
    miss = ~np.isfinite(vals)
    if miss.any():
        _, (ir, ic) = ndimage.distance_transform_edt(unknown, return_indices=True)
        vals[miss] = elev[ir[hr[miss], hc[miss]], ic[hr[miss], hc[miss]]]
    out[hr, hc] = vals
    return out, holes


def elevation_from_scan(scan, cell_size_m: float | None = None, grid: GeoGrid | None = None,
                        reducer: str = "mean", fill_holes: bool = False,
                        max_hole_cells: int | None = None) -> ElevationMap:
    """Grid the valid points of a range scan (any object with ``valid_points()``).

    Parameters
    ----------
    scan : renderers.scan.RangeScan
    cell_size_m : float, optional
        Cell size of a grid covering the points (:func:`grid_covering`); needed when
        ``grid`` is not given.
    grid : GeoGrid, optional
        Grid to use instead.

    Raises
    ------
    InputError
        When neither ``grid`` nor ``cell_size_m`` is given, or when the scan has no valid
        point and no ``grid`` was given (there is nothing to cover).
    """
    x, y, z = scan.valid_points()
    meta = {"sensor": getattr(scan, "sensor", "unknown")}
    pose = getattr(scan, "pose", None)
    if pose is not None:
        meta["pose"] = pose.to_dict()
    if grid is None:
        if cell_size_m is None:
            raise InputError("cell_size_m", "give a cell size or a grid")
        _check_gridding(reducer, max_hole_cells)
        x, y, z = _finite_points(x, y, z)
        # a grid covering the points holds every one of them: no containment test
        grid = grid_covering(x, y, cell_size_m)
        return _grid_inside(x, y, z, grid, reducer, fill_holes, max_hole_cells, meta)
    return grid_points(x, y, z, grid, reducer=reducer, fill_holes=fill_holes,
                       max_hole_cells=max_hole_cells, metadata=meta)


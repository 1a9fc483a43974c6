"""The georeferenced grid that carries every map in landsight.

Coordinate conventions (stated once, here):

* World frame: local east-north-up, metres. ``x`` east, ``y`` north, ``z`` up.
* A grid is north-up. Row 0 is the northern edge, rows increase southward,
  columns increase eastward - the same layout as a north-up GeoTIFF and as a
  nadir camera image with north at the top.
* ``origin_x_m, origin_y_m`` are the world coordinates of the **outer corner** of
  the north-west cell (the top-left corner of pixel (0, 0)), exactly like the
  ``c, f`` terms of a GDAL/rasterio affine transform.
* The centre of cell ``(row, col)`` is at
  ``x = origin_x_m + (col + 0.5) * cell_size_m``,
  ``y = origin_y_m - (row + 0.5) * cell_size_m``.

Maps of different sensors are aligned only through their grids, never by
array shape (see :mod:`landsight.fusion`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from landsight.core.errors import InputError


@dataclass(frozen=True)
class GeoGrid:
    """A north-up raster grid in metres.

    Parameters
    ----------
    origin_x_m, origin_y_m : float
        World coordinates (m) of the top-left (north-west) corner of cell (0, 0).
    cell_size_m : float
        Square cell edge (m), > 0.
    rows, cols : int
        Grid shape, each >= 1.
    """

    origin_x_m: float
    origin_y_m: float
    cell_size_m: float
    rows: int
    cols: int

    def __post_init__(self) -> None:
        if not (np.isfinite(self.cell_size_m) and self.cell_size_m > 0):
            raise InputError("cell_size_m",
                             f"must be a finite number > 0, got {self.cell_size_m!r}")
        if int(self.rows) < 1 or int(self.cols) < 1:
            raise InputError("shape", f"rows and cols must be >= 1, got {(self.rows, self.cols)}")
        if not (np.isfinite(self.origin_x_m) and np.isfinite(self.origin_y_m)):
            raise InputError("origin", "origin_x_m and origin_y_m must be finite")
        object.__setattr__(self, "rows", int(self.rows))
        object.__setattr__(self, "cols", int(self.cols))
        object.__setattr__(self, "origin_x_m", float(self.origin_x_m))
        object.__setattr__(self, "origin_y_m", float(self.origin_y_m))
        object.__setattr__(self, "cell_size_m", float(self.cell_size_m))

    # --- construction -------------------------------------------------------------
    @classmethod
    def centered(cls, rows: int, cols: int, cell_size_m: float, center_x_m: float = 0.0,
                 center_y_m: float = 0.0) -> GeoGrid:
        """A grid of ``rows x cols`` cells whose centre is at ``(center_x_m, center_y_m)``."""
        return cls(
            origin_x_m=center_x_m - 0.5 * cols * cell_size_m,
            origin_y_m=center_y_m + 0.5 * rows * cell_size_m,
            cell_size_m=cell_size_m,
            rows=rows,
            cols=cols,
        )

    @classmethod
    def from_bounds(cls, xmin_m: float, ymin_m: float, xmax_m: float, ymax_m: float,
                    cell_size_m: float) -> GeoGrid:
        """The smallest grid of ``cell_size_m`` cells covering the given bounds."""
        cols = max(1, int(np.ceil((xmax_m - xmin_m) / cell_size_m - 1e-9)))
        rows = max(1, int(np.ceil((ymax_m - ymin_m) / cell_size_m - 1e-9)))
        return cls(xmin_m, ymax_m, cell_size_m, rows, cols)

    @classmethod
    def from_affine(cls, transform, rows: int, cols: int) -> GeoGrid:
        """From a rasterio/affine ``Affine`` of a north-up raster with square cells."""
        a, b, c, d, e, f = (transform.a, transform.b, transform.c,
                            transform.d, transform.e, transform.f)
        if abs(b) > 1e-12 or abs(d) > 1e-12:
            raise InputError("transform", "rotated rasters are not supported (b and d must be 0)")
        if not (a > 0 and e < 0):
            raise InputError("transform", f"must be north-up (a > 0, e < 0), got a={a}, e={e}")
        if abs(a + e) > 1e-6 * abs(a):
            raise InputError("transform", f"cells must be square, got {a} x {-e} m")
        return cls(c, f, a, rows, cols)

    # --- properties ---------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (self.rows, self.cols)

    @property
    def width_m(self) -> float:
        return self.cols * self.cell_size_m

    @property
    def height_m(self) -> float:
        return self.rows * self.cell_size_m

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the outer cell edges, metres."""
        return (self.origin_x_m, self.origin_y_m - self.height_m,
                self.origin_x_m + self.width_m, self.origin_y_m)

    @property
    def center_m(self) -> tuple[float, float]:
        xmin, ymin, xmax, ymax = self.bounds
        return (0.5 * (xmin + xmax), 0.5 * (ymin + ymax))

    @property
    def x_centers_m(self) -> np.ndarray:
        """Cell-centre x (m) of each column, shape ``(cols,)``, float64."""
        return self.origin_x_m + (np.arange(self.cols) + 0.5) * self.cell_size_m

    @property
    def y_centers_m(self) -> np.ndarray:
        """Cell-centre y (m) of each row, shape ``(rows,)``, float64 (decreasing)."""
        return self.origin_y_m - (np.arange(self.rows) + 0.5) * self.cell_size_m

    def to_affine(self):
        """The equivalent rasterio ``Affine`` transform."""
        from affine import Affine

        return Affine(self.cell_size_m, 0.0, self.origin_x_m, 0.0, -self.cell_size_m,
                      self.origin_y_m)

    # --- conversions --------------------------------------------------------------
    def meshgrid(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre coordinates ``(x, y)`` each of shape ``(rows, cols)``, metres."""
        return np.meshgrid(self.x_centers_m, self.y_centers_m)

    def xy_of(self, row, col) -> tuple[np.ndarray, np.ndarray]:
        """World ``(x, y)`` (m) of cell centres; ``row``/``col`` may be fractional."""
        row = np.asarray(row, dtype=np.float64)
        col = np.asarray(col, dtype=np.float64)
        return (self.origin_x_m + (col + 0.5) * self.cell_size_m,
                self.origin_y_m - (row + 0.5) * self.cell_size_m)

    def fractional_rc_of(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """Continuous ``(row, col)`` with cell centres at integers."""
        x_m = np.asarray(x_m, dtype=np.float64)
        y_m = np.asarray(y_m, dtype=np.float64)
        return ((self.origin_y_m - y_m) / self.cell_size_m - 0.5,
                (x_m - self.origin_x_m) / self.cell_size_m - 0.5)

    def rc_of(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """Integer ``(row, col)`` of the cell containing each point (may be out of range)."""
        # floor of the distance from the outer edge in cells: the same cell as rounding
        # fractional_rc_of, without its two float round trips
        x_m = np.asarray(x_m, dtype=np.float64)
        y_m = np.asarray(y_m, dtype=np.float64)
        r = np.floor((self.origin_y_m - y_m) / self.cell_size_m)
        c = np.floor((x_m - self.origin_x_m) / self.cell_size_m)
        return r.astype(np.int64), c.astype(np.int64)

    def contains(self, x_m, y_m) -> np.ndarray:
        """Boolean mask: point lies inside the grid's outer edges."""
        xmin, ymin, xmax, ymax = self.bounds
        x_m = np.asarray(x_m)
        y_m = np.asarray(y_m)
        return (x_m >= xmin) & (x_m < xmax) & (y_m > ymin) & (y_m <= ymax)

    def with_cell_size(self, cell_size_m: float) -> GeoGrid:
        """A grid over the same bounds with another cell size (extent rounded up)."""
        xmin, ymin, xmax, ymax = self.bounds
        return GeoGrid.from_bounds(xmin, ymin, xmax, ymax, cell_size_m)

    def replace(self, **changes) -> GeoGrid:
        return replace(self, **changes)

    def check_array(self, array: np.ndarray, name: str = "array") -> np.ndarray:
        """Raise :class:`InputError` unless ``array.shape[:2] == self.shape``."""
        if tuple(np.shape(array)[:2]) != self.shape:
            raise InputError(name, f"shape {np.shape(array)} does not match grid {self.shape}")
        return array

    def to_dict(self) -> dict:
        return {"origin_x_m": self.origin_x_m, "origin_y_m": self.origin_y_m,
                "cell_size_m": self.cell_size_m, "rows": self.rows, "cols": self.cols}

    @classmethod
    def from_dict(cls, d: dict) -> GeoGrid:
        return cls(float(d["origin_x_m"]), float(d["origin_y_m"]), float(d["cell_size_m"]),
                   int(d["rows"]), int(d["cols"]))


def sample_nearest(grid: GeoGrid, values: np.ndarray, x_m, y_m,
                   fill: float = np.nan) -> np.ndarray:
    """The value of the cell of ``grid`` that contains each world point (nearest cell).

    Parameters
    ----------
    grid : GeoGrid
    values : ndarray, shape (rows, cols)
        A map on ``grid``.
    x_m, y_m : array_like, same shape
        World coordinates, metres; NaN allowed (gives ``fill``).
    fill : float
        The value off the grid and at NaN points.

    Returns
    -------
    ndarray, float64, the shape of ``x_m``
    """
    values = grid.check_array(np.asarray(values), "values")
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    finite = np.isfinite(x) & np.isfinite(y)
    inside = finite & grid.contains(np.where(finite, x, np.inf), np.where(finite, y, np.inf))
    r, c = grid.rc_of(np.where(inside, x, grid.origin_x_m), np.where(inside, y, grid.origin_y_m))
    # a point a rounding error inside the far edge may floor onto the next cell
    r, c = np.clip(r, 0, grid.rows - 1), np.clip(c, 0, grid.cols - 1)
    out = np.full(x.shape, float(fill))
    out[inside] = values[r[inside], c[inside]]
    return out

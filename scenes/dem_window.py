"""Large DEMs read by window: the part the sensors can see, and a low-resolution skirt.

Issue 17, point 5. A full HiRISE or LOLA product (10^4 x 10^4 posts and more) does not
fit a scene (about 256 bytes a cell, :data:`landsight.studies.cli.options.SCENE_BYTES_PER_CELL`),
and a sensor sees a small part of it. A DEM of more than :data:`WHOLE_DEM_MAX_CELLS`
posts (or any DEM with ``read="window"``) is therefore read as

* a **window** (:meth:`LargeDem.window`): the box around the sensors' ground footprints
  (:func:`footprint_polygon`, on the plane of the lowest skirt cell under them, so that
  rays over a valley, which reach farther than over the median plane, stay in the
  window) plus a margin
  (:data:`WINDOW_MARGIN_FRACTION` of the box and the caller's ``margin_m``, e.g. the
  lander footprint), snapped outward to :data:`WINDOW_BLOCK_CELLS`-cell blocks of the
  raster (so that nearby poses share a window), clipped to the raster, read at full
  resolution by :func:`landsight.scenes.dem.load_dem`. Rays that miss the plane or meet
  it farther than :data:`FAR_FIELD_HEIGHTS` times the sensor's height from its nadir
  point are cut there (the ground beyond is seen at under 6 degrees, foreshortened ten
  times); where the box would pass :data:`WINDOW_MAX_CELLS`, that distance shrinks, down
  to :data:`NEAR_FIELD_HEIGHTS` heights, and a window still too large is read at 1/k
  resolution (mean of k x k posts) with a warning;
* a **skirt**: the whole DEM at most :data:`SKIRT_MAX_SIDE` cells a side (an integer
  decimation, GDAL ``average`` resampling, which reads the file's overviews where it has
  them: ``gdaladdo`` or rasterio's ``build_overviews``). The renderer meshes it around
  the window with a watertight seam (:mod:`landsight.renderers.skirt`), so oblique views
  see the far field instead of a black void; it is never ground truth (truth maps are on
  the window only, and camera pixels that hit it carry
  :data:`landsight.renderers.frame.SKIRT_LABEL`).

Positions and altitudes keep their meaning (:class:`TerrainSite`): "the terrain's centre"
is the centre of the whole DEM (from the raster's bounds) and "the median elevation" is
that of the whole DEM, estimated from the skirt's cells. Where the view runs past the
DEM itself there is nothing to show: :func:`off_terrain_fraction` says how much of a
footprint falls off it, for a stated crop.
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.dem import DEM_FIELD, DemInfo, dem_info, load_dem, window_cells
from landsight.scenes.footprint import footprint_gap_m
from landsight.scenes.pose import Pose
from landsight.scenes.terrain import Terrain

#: DEMs of at most this many posts are read whole, as before windows existed (their
#: results do not change); larger ones by window. 4096^2 posts make a scene of ~4 GiB.
WHOLE_DEM_MAX_CELLS = 4096 * 4096
#: Most posts of a full-resolution window (a scene of about 1 GiB).
WINDOW_MAX_CELLS = 2048 * 2048
#: The skirt has at most this many cells on its longer side.
SKIRT_MAX_SIDE = 1024
#: Margin around the footprints' box, as a fraction of its longer side.
WINDOW_MARGIN_FRACTION = 0.10
#: Rays are cut this many sensor heights from the nadir point (beyond: the skirt).
FAR_FIELD_HEIGHTS = 10.0
#: ... and no nearer than this many heights before the window is decimated instead.
NEAR_FIELD_HEIGHTS = 2.0
#: Windows are snapped outward to blocks of this many raster cells.
WINDOW_BLOCK_CELLS = 256
#: How a DEM is read: ``auto`` (whole up to WHOLE_DEM_MAX_CELLS posts, else by window),
#: ``whole`` or ``window``.
DEM_READS = ("auto", "whole", "window")
#: Points per edge of the field of view sampled for a footprint.
FOOTPRINT_SAMPLES = 16


@dataclass(frozen=True)
class View:
    """A sensor's view: its pose and full rectangular field of view (degrees)."""

    pose: Pose
    fov_x_deg: float
    fov_y_deg: float
    name: str = "sensor"


def footprint_polygon(view: View, ground_z_m: float, far_m: float,
                      samples: int = FOOTPRINT_SAMPLES) -> np.ndarray:
    """The ground the view sees on the plane ``z = ground_z_m`` out to ``far_m``.

    The border of the field of view is sampled (``samples`` points per edge); each ray
    meets the plane, and a ray that meets it farther than ``far_m`` from the nadir point
    (or never, at or above the horizon) is cut at ``far_m`` along its azimuth.

    Returns
    -------
    ndarray, shape (4 * samples, 2)
        World ``x, y`` (m) of the polygon's vertices, in order around it (a ray pointing
        straight up gives the nadir point).
    """
    tx = math.tan(math.radians(view.fov_x_deg) / 2.0)
    ty = math.tan(math.radians(view.fov_y_deg) / 2.0)
    s = np.linspace(-1.0, 1.0, samples, endpoint=False)
    one = np.ones(samples)
    tan_r = np.concatenate([s * tx, one * tx, -s * tx, -one * tx])
    tan_u = np.concatenate([one * ty, -s * ty, -one * ty, s * ty])
    d = view.pose.directions(tan_r, tan_u)
    nadir = np.array([view.pose.x_m, view.pose.y_m])
    dz = ground_z_m - view.pose.z_m
    meets = d[:, 2] * dz > 0
    t = np.where(meets, dz / np.where(meets, d[:, 2], 1.0), np.inf)
    horiz = np.hypot(d[:, 0], d[:, 1])
    reach = t * horiz  # horizontal distance to where the ray meets the plane
    dist = np.minimum(np.where(meets, reach, np.inf), far_m)
    unit = d[:, :2] / np.where(horiz > 1e-12, horiz, 1.0)[:, None]
    return nadir + np.where(horiz[:, None] > 1e-12, dist[:, None] * unit, 0.0)


def polygon_area(points: np.ndarray) -> float:
    """Area (m^2) of a simple polygon, shoelace formula."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def clip_polygon(points: np.ndarray, bounds: tuple[float, float, float, float]) -> np.ndarray:
    """The part of a polygon inside the box ``bounds`` (Sutherland-Hodgman), shape (k, 2)."""
    xmin, ymin, xmax, ymax = bounds
    poly = [tuple(p) for p in points]
    for axis, limit, keep_below in ((0, xmin, False), (0, xmax, True), (1, ymin, False),
                                    (1, ymax, True)):
        if not poly:
            break
        def inside(p, a=axis, v=limit, below=keep_below) -> bool:
            return p[a] <= v if below else p[a] >= v

        out = []
        for i, cur in enumerate(poly):
            prev = poly[i - 1]
            if inside(cur) != inside(prev):
                f = (limit - prev[axis]) / (cur[axis] - prev[axis])
                out.append((prev[0] + f * (cur[0] - prev[0]), prev[1] + f * (cur[1] - prev[1])))
            if inside(cur):
                out.append(cur)
        poly = out
    return np.array(poly, dtype=np.float64).reshape(-1, 2)


def off_terrain_fraction(view: View, ground_z_m: float,
                         bounds: tuple[float, float, float, float],
                         far_m: float | None = None) -> float:
    """Share of a view's footprint (:func:`footprint_polygon`, out to ``far_m``, default
    :data:`FAR_FIELD_HEIGHTS` heights) that falls outside the terrain's ``bounds``:
    where the view runs past the DEM there is nothing to render (a stated crop)."""
    height = max(view.pose.z_m - ground_z_m, 1e-3)
    far = FAR_FIELD_HEIGHTS * height if far_m is None else far_m
    poly = footprint_polygon(view, ground_z_m, far)
    area = polygon_area(poly)
    if area <= 0:
        return 0.0
    return float(min(1.0, max(0.0, 1.0 - polygon_area(clip_polygon(poly, bounds)) / area)))


@dataclass(frozen=True)
class TerrainSite:
    """What positions and altitudes refer to: the whole terrain, read or not.

    Attributes
    ----------
    bounds : (xmin, ymin, xmax, ymax)
        Outer edges of the whole DEM (or terrain), metres.
    reference_elevation_m : float
        Its median valid elevation, metres (of the skirt's cells for a large DEM).
    """

    bounds: tuple[float, float, float, float]
    reference_elevation_m: float

    @property
    def center_m(self) -> tuple[float, float]:
        xmin, ymin, xmax, ymax = self.bounds
        return (0.5 * (xmin + xmax), 0.5 * (ymin + ymax))

    @property
    def width_m(self) -> float:
        return self.bounds[2] - self.bounds[0]

    @property
    def height_m(self) -> float:
        return self.bounds[3] - self.bounds[1]


def terrain_site(terrain: Terrain) -> TerrainSite:
    """The :class:`TerrainSite` of a terrain: its own grid and median elevation, or, for a
    window of a DEM (``metadata["raster_bounds"]``), the whole raster's bounds and the
    reference elevation recorded with the window (the window's median where none is)."""
    md = terrain.metadata
    z = md.get("reference_elevation_m")
    if z is None:
        z = float(np.median(terrain.elevation_m[terrain.valid_mask]))
    bounds = md.get("raster_bounds")
    bounds = terrain.grid.bounds if bounds is None else tuple(float(b) for b in bounds)
    return TerrainSite(bounds=bounds, reference_elevation_m=float(z))


@dataclass(frozen=True, eq=False)
class DemWindow:
    """Where a large DEM is read (:meth:`LargeDem.window`).

    Attributes
    ----------
    bounds : (xmin, ymin, xmax, ymax)
        On raster cell edges, metres.
    decimation : int
        1: full resolution; k: cells of k x k posts (the window did not fit).
    reference_elevation_m : float
        The whole DEM's median elevation (recorded in the terrain's metadata).
    skirt : Terrain or None
        The whole DEM at low resolution (None where the window is the whole DEM).
    far_m : float
        Where the rays were cut, metres from the nadir point (the largest over views).
    ground_z_m : float
        The plane the footprints were taken on: the lowest skirt elevation under them.
    """

    bounds: tuple[float, float, float, float]
    decimation: int
    reference_elevation_m: float
    skirt: Terrain | None
    far_m: float
    ground_z_m: float

    @property
    def key(self) -> tuple:
        """What identifies the read (for caches): bounds and decimation."""
        return (*self.bounds, self.decimation)


@dataclass(frozen=True, eq=False)
class LargeDem:
    """A DEM read by window: its header, its skirt and its site (:func:`large_dem`)."""

    info: DemInfo
    skirt: Terrain
    site: TerrainSite

    def window(self, views: list[View], margin_m: float = 0.0,
               margin_fraction: float = WINDOW_MARGIN_FRACTION,
               max_cells: int = WINDOW_MAX_CELLS, field: str = "spacecraft.x_m",
               skirt: bool = True) -> DemWindow:
        """The window the ``views`` see (module docstring), with ``margin_m`` metres more
        on every side.

        Raises
        ------
        InputError
            Naming ``field``: the views' footprints miss the DEM.
        """
        full = self.info.grid
        z = self.site.reference_elevation_m

        def box(scale: float, ground_z: float) -> tuple[int, int, int, int]:
            pts = [footprint_polygon(v, ground_z, scale * FAR_FIELD_HEIGHTS
                                     * max(v.pose.z_m - ground_z, full.cell_size_m))
                   for v in views]
            pts.append(np.array([[v.pose.x_m, v.pose.y_m] for v in views]))
            p = np.vstack(pts)
            (x0, y0), (x1, y1) = p.min(axis=0), p.max(axis=0)
            pad = margin_fraction * max(x1 - x0, y1 - y0) + margin_m
            return _block_cells(full, (x0 - pad, y0 - pad, x1 + pad, y1 + pad))

        # the footprints on the plane of the lowest ground they cover (from the skirt):
        # over a valley the rays reach farther than on the median plane
        ground = z
        for _ in range(4):
            low = self._lowest(box(1.0, ground))
            if low is None or low >= ground - 1e-6:
                break
            ground = low

        def cells(scale: float) -> int:
            r = box(scale, ground)
            return r[2] * r[3]

        lo = NEAR_FIELD_HEIGHTS / FAR_FIELD_HEIGHTS
        scale, k = 1.0, 1
        if cells(1.0) > max_cells:
            if cells(lo) > max_cells:
                scale = lo
                k = math.ceil(math.sqrt(cells(lo) / max_cells))
            else:  # the largest far-field cut whose window fits
                a, b = lo, 1.0
                for _ in range(30):
                    m = 0.5 * (a + b)
                    a, b = (m, b) if cells(m) <= max_cells else (a, m)
                scale = a
        r0, c0, h, w = box(scale, ground)
        if h < 2 * k or w < 2 * k:
            raise InputError(field, self._miss_message(views, z))
        c = full.cell_size_m
        bounds = (full.origin_x_m + c0 * c, full.origin_y_m - (r0 + h) * c,
                  full.origin_x_m + (c0 + w) * c, full.origin_y_m - r0 * c)
        if k > 1:
            warnings.warn(f"landsight: the sensors see {h * w} cells of '{self.info.path}', "
                          f"more than the {max_cells} of a window: read at 1/{k} resolution "
                          f"({k * c:g} m cells); fly lower or narrow the field of view for "
                          "full resolution", RuntimeWarning, stacklevel=2)
        whole = (r0, c0, h, w) == (0, 0, full.rows, full.cols)
        return DemWindow(bounds=bounds, decimation=k, reference_elevation_m=z,
                         skirt=self.skirt if skirt and not whole else None,
                         far_m=scale * FAR_FIELD_HEIGHTS * max(v.pose.z_m - ground
                                                                for v in views),
                         ground_z_m=ground)

    def _lowest(self, cells: tuple[int, int, int, int]) -> float | None:
        """The lowest valid skirt elevation over raster cells ``(row_off, col_off, rows,
        cols)`` (None where there is none)."""
        r0, c0, h, w = cells
        k = max(1, round(self.skirt.grid.cell_size_m / self.info.grid.cell_size_m))
        sl = np.s_[r0 // k:-(-(r0 + h) // k), c0 // k:-(-(c0 + w) // k)]
        z = self.skirt.elevation_m[sl][self.skirt.valid_mask[sl]]
        return float(z.min()) if z.size else None

    def _miss_message(self, views: list[View], ground_z_m: float) -> str:
        b = self.info.grid.bounds
        far = [FAR_FIELD_HEIGHTS * max(v.pose.z_m - ground_z_m, 1.0) for v in views]
        pts = np.vstack([footprint_polygon(v, ground_z_m, f)
                         for v, f in zip(views, far, strict=True)])
        cx, cy = pts.mean(axis=0)
        return (f"the sensors' footprints miss the DEM by {footprint_gap_m(pts, b):.0f} m "
                f"(they look at x = {cx:.0f} m, y = {cy:.0f} m; the DEM spans x "
                f"{b[0]:.0f}..{b[2]:.0f} m, y {b[1]:.0f}..{b[3]:.0f} m)")


def _block_cells(grid, bounds) -> tuple[int, int, int, int]:
    """:func:`landsight.scenes.dem.window_cells` snapped outward to
    :data:`WINDOW_BLOCK_CELLS` blocks, clipped to the raster."""
    r0, c0, h, w = window_cells(grid, bounds)
    if h == 0 or w == 0:
        return r0, c0, 0, 0
    b = WINDOW_BLOCK_CELLS
    r1 = min(grid.rows, -(-(r0 + h) // b) * b)
    c1 = min(grid.cols, -(-(c0 + w) // b) * b)
    r0, c0 = (r0 // b) * b, (c0 // b) * b
    return r0, c0, r1 - r0, c1 - c0


def large_dem(path: str | os.PathLike, band: int = 1, read: str = "auto",
              whole_max_cells: int = WHOLE_DEM_MAX_CELLS,
              skirt_max_side: int = SKIRT_MAX_SIDE) -> LargeDem | None:
    """The DEM at ``path`` as a :class:`LargeDem` when it is read by window, else None
    (read it whole with :func:`landsight.scenes.dem.load_dem`).

    ``read``: one of :data:`DEM_READS`. The header and the skirt are read once per file
    version and kept (a study's samples plan their windows on them).

    Raises
    ------
    InputError
        Field ``terrain.dem_read`` for an unknown ``read``; ``--dem`` as
        :func:`landsight.scenes.dem.load_dem`.
    """
    if read not in DEM_READS:
        raise InputError("terrain.dem_read", f"must be one of {', '.join(DEM_READS)}, "
                                             f"got {read!r}")
    if read == "whole":
        return None
    p = Path(path)
    try:
        stat = p.stat()
    except OSError:
        dem_info(p, band)  # the loader's own one-line error
        raise
    return _large_dem(str(p.resolve()), stat.st_mtime_ns, stat.st_size, int(band), read,
                      int(whole_max_cells), int(skirt_max_side))


@functools.lru_cache(maxsize=2)
def _large_dem(path: str, mtime_ns: int, size: int, band: int, read: str,
               whole_max_cells: int, skirt_max_side: int) -> LargeDem | None:
    info = dem_info(path, band)
    if read == "auto" and info.cells <= whole_max_cells:
        return None
    k = max(1, math.ceil(max(info.grid.rows, info.grid.cols) / skirt_max_side))
    skirt = load_dem(path, band, decimation=k)
    z = float(np.median(skirt.elevation_m[skirt.valid_mask]))
    return LargeDem(info=info, skirt=skirt, site=TerrainSite(info.grid.bounds, z))


def load_window(path: str | os.PathLike, window: DemWindow, band: int = 1) -> Terrain:
    """Read a :class:`DemWindow` of a DEM (:func:`landsight.scenes.dem.load_dem`); the
    metadata gains ``reference_elevation_m`` (the whole DEM's) and ``skirt`` (its grid,
    or None)."""
    if not isinstance(window, DemWindow):
        raise InputError(DEM_FIELD, f"a window must be a DemWindow, got {type(window).__name__}")
    terrain = load_dem(path, band, window=window.bounds, decimation=window.decimation)
    terrain.metadata.update(
        reference_elevation_m=window.reference_elevation_m,
        skirt=None if window.skirt is None else window.skirt.grid.to_dict())
    return terrain

"""The camera against a real image: Gale crater DEM rendered under a fitted sun vs HiRISE.

An example script (not part of the installed package): the radiometric models of the
camera (:mod:`landsight.renderers.regolith`) are checked against a real orbital image of
the same ground. It needs the ``mars_gale_1m`` folder of the real-data collection
described in docs/data.md (never copied into the repository): ``dem.tif``, a 1 m DEM of
a dune field and outcrop in Gale crater (Mars2000 equidistant cylindrical, sphere of
radius 3 396 190 m), and ``ortho_tiles/``, the HiRISE orthoimage of that ground as
web-map tiles (TMS scheme, y counted from the south, spherical web-mercator on the same
sphere). The script

1. georeferences the tiles: tile pixel -> (lon, lat) by the spherical-mercator tile
   formulas, (lon, lat) -> DEM metres by ``x = R lon``, ``y = R lat`` (the DEM's
   equirectangular projection with standard parallel 0; checked against
   ``rasterio.warp.transform`` in the tests), and samples the image at the DEM's cell
   centres (area-averaged to the 1 m cells);
2. renders the DEM with an **orthographic** nadir camera whose pixels are the DEM cells
   over the tiles' footprint (Mitsuba, direct sun light, one model per run);
3. fits the sun azimuth and elevation that maximise the Pearson correlation between the
   rendered and the real image over the footprint: a coarse grid (Lambert) followed by a
   Nelder-Mead refinement per reflectance model;
4. prints the fit per model (a table, then one JSON line) and, with ``--out``, writes
   the figure real / rendered / difference (both images standardised).

The surface albedo is uniform (the DEM carries no albedo), so dark dune sand and bright
outcrop are a difference no reflectance model can explain: correlations measure shading
and shadows only. The dataset's image and acquisition geometry are not given with the
data (docs/data.md), so the fitted sun is this example's result, not a catalogued value.

What the fit can and cannot tell: the sun **azimuth** is sharply determined (the
correlation changes sign across it), the **elevation** hardly: to first order in the
slopes every model's shading is ``a + b (grad z . s_h)`` whatever the elevation, and a
correlation is blind to ``a`` and ``b``. Only cast shadows and second-order terms depend
on it, and on this gentle ground the correlation varies by less than 0.01 for
elevations from 5 to 60 deg (measured), so the fitted elevation is one point of a broad
plateau. Model differences (a few 0.001 in r) are of the same size as the spread of
the correlation between quadrants of the footprint (:func:`quadrant_correlations`).

The result on this data (the fitted sun and r per model, full resolution, 4 spp) and
the figure it writes, ``docs/img/gale_fit.png``, are in docs/rendering.md.

Usage::

    .venv/bin/python examples/gale_real_image.py path/to/mars_gale_1m/dem.tif \\
        [--out docs/img/gale_fit.png] [--spp 4] [--downsample 1] [--models lambert,hapke]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid

#: Radius of the Mars2000 sphere of both the DEM and the tiles, metres.
MARS_RADIUS_M = 3396190.0
#: Web-map tile edge, pixels.
TILE_PX = 256
#: Reflectance models compared by the example (their Mars presets).
MODELS = ("lambert", "lommel-seeliger", "lunar-lambert", "hapke")
#: Coarse grid of the sun search (degrees), project choice.
COARSE_AZIMUTHS_DEG = tuple(float(a) for a in range(0, 360, 20))
COARSE_ELEVATIONS_DEG = (15.0, 30.0, 45.0, 60.0, 75.0)


# --- georeferencing ---------------------------------------------------------------------------
def tile_bounds_lonlat(z: int, x: int, y_tms: int) -> tuple[float, float, float, float]:
    """``(lon_west, lat_south, lon_east, lat_north)`` of a TMS tile, degrees."""
    n = 2**z
    y_xyz = n - 1 - y_tms

    def lat(yy: float) -> float:
        return math.degrees(math.atan(math.sinh(math.pi * (1.0 - 2.0 * yy / n))))

    return x / n * 360.0 - 180.0, lat(y_xyz + 1), (x + 1) / n * 360.0 - 180.0, lat(y_xyz)


def lonlat_to_world_pixel(lon_deg, lat_deg, z: int) -> tuple[np.ndarray, np.ndarray]:
    """Global web-map pixel coordinates (column, row from the north edge) at zoom ``z``.

    Pixel ``(c, r)`` covers ``[c, c + 1) x [r, r + 1)``; its centre is at ``+ 0.5``.
    """
    n = 2**z * TILE_PX
    lon = np.asarray(lon_deg, np.float64)
    lat = np.radians(np.asarray(lat_deg, np.float64))
    col = (lon + 180.0) / 360.0 * n
    row = (1.0 - np.log(np.tan(np.pi / 4.0 + lat / 2.0)) / np.pi) / 2.0 * n
    return col, row


def dem_xy_to_lonlat(x_m, y_m, radius_m: float = MARS_RADIUS_M):
    """Equirectangular (standard parallel 0, central meridian 0) metres to degrees."""
    return (np.degrees(np.asarray(x_m, np.float64) / radius_m),
            np.degrees(np.asarray(y_m, np.float64) / radius_m))


@dataclass(frozen=True, eq=False)
class Mosaic:
    """The tiles of one zoom level stitched: gray image, alpha mask, global pixel origin."""

    image: np.ndarray  # (H, W) float64, 0..255
    valid: np.ndarray  # (H, W) bool
    zoom: int
    col0: int  # global pixel column of image column 0
    row0: int  # global pixel row (from the north) of image row 0


def load_mosaic(folder: Path, zoom: int = 17) -> Mosaic:
    """Stitch every ``{zoom}/{x}/{y}.png`` TMS tile of ``folder`` into one gray image."""
    import cv2

    zdir = Path(folder) / str(zoom)
    tiles = sorted((int(p.parent.name), int(p.stem), p) for p in zdir.glob("*/*.png"))
    if not tiles:
        raise InputError(str(zdir), "no web-map tiles found")
    n = 2**zoom
    xs = [t[0] for t in tiles]
    ys_xyz = [n - 1 - t[1] for t in tiles]
    x0, y0 = min(xs), min(ys_xyz)
    w = (max(xs) - x0 + 1) * TILE_PX
    h = (max(ys_xyz) - y0 + 1) * TILE_PX
    img = np.zeros((h, w))
    ok = np.zeros((h, w), bool)
    for x, y_tms, path in tiles:
        rgba = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if rgba is None:
            raise InputError(str(path), "unreadable tile")
        gray = rgba[..., :3].astype(np.float64).mean(axis=-1)
        alpha = rgba[..., 3] > 0 if rgba.shape[-1] == 4 else np.ones(gray.shape, bool)
        r = (n - 1 - y_tms - y0) * TILE_PX
        c = (x - x0) * TILE_PX
        img[r:r + TILE_PX, c:c + TILE_PX] = gray
        ok[r:r + TILE_PX, c:c + TILE_PX] = alpha
    return Mosaic(img, ok, zoom, x0 * TILE_PX, y0 * TILE_PX)


def image_on_grid(mosaic: Mosaic, grid: GeoGrid,
                  radius_m: float = MARS_RADIUS_M) -> tuple[np.ndarray, np.ndarray]:
    """The mosaic sampled at the cell centres of ``grid`` (a DEM-CRS grid).

    The image is first box-averaged over one cell's extent in image pixels (area
    sampling), then interpolated bilinearly at the cell centres.

    Returns
    -------
    image : ndarray, shape (rows, cols), float64 (NaN outside the tiles)
    valid : ndarray of bool, shape (rows, cols)
    """
    import cv2
    from scipy.ndimage import map_coordinates

    xs = grid.origin_x_m + (np.arange(grid.cols) + 0.5) * grid.cell_size_m
    ys = grid.origin_y_m - (np.arange(grid.rows) + 0.5) * grid.cell_size_m
    xx, yy = np.meshgrid(xs, ys)
    lon, lat = dem_xy_to_lonlat(xx, yy, radius_m)
    col, row = lonlat_to_world_pixel(lon, lat, mosaic.zoom)
    c = col - mosaic.col0 - 0.5  # array index of the pixel centre
    r = row - mosaic.row0 - 0.5
    # metres per image pixel at this latitude (web mercator scale 1 / cos(lat))
    m_per_px = (2 * np.pi * radius_m * np.cos(np.radians(np.mean(lat)))
                / (2**mosaic.zoom * TILE_PX))
    k = max(1, int(round(grid.cell_size_m / m_per_px)))
    img = cv2.blur(mosaic.image, (k, k)) if k > 1 else mosaic.image
    out = map_coordinates(img, [r, c], order=1, mode="constant", cval=np.nan)
    inside = (r >= 0) & (c >= 0) & (r <= mosaic.image.shape[0] - 1) & (
        c <= mosaic.image.shape[1] - 1)
    ok = map_coordinates(mosaic.valid.astype(np.float64), [r, c], order=1, mode="constant",
                         cval=0.0) > 0.999
    valid = inside & ok & np.isfinite(out)
    return np.where(valid, out, np.nan), valid


def footprint_grid(grid: GeoGrid, valid: np.ndarray, margin_cells: int = 2) -> GeoGrid:
    """The bounding box of the ``valid`` cells, shrunk by ``margin_cells``, as a sub-grid
    of ``grid``. A few cells inside may still be invalid (the image's own no-data corners
    are NaN in the real image and left out of the correlation)."""
    rows = np.flatnonzero(valid.any(axis=1))
    cols = np.flatnonzero(valid.any(axis=0))
    if rows.size == 0 or cols.size == 0:
        raise InputError("ortho_tiles", "the tiles do not cover the DEM")
    r0, r1 = rows.min() + margin_cells, rows.max() - margin_cells
    c0, c1 = cols.min() + margin_cells, cols.max() - margin_cells
    if r1 <= r0 or c1 <= c0:
        raise InputError("ortho_tiles", "the tiles' footprint is narrower than the margin")
    return GeoGrid(grid.origin_x_m + c0 * grid.cell_size_m,
                   grid.origin_y_m - r0 * grid.cell_size_m, grid.cell_size_m,
                   int(r1 - r0 + 1), int(c1 - c0 + 1))


# --- orthographic render ---------------------------------------------------------------------
def ortho_sensor(tscene, window: GeoGrid, pixel_m: float | None = None):
    """A nadir orthographic Mitsuba sensor whose pixels tile ``window`` (north up)."""
    from landsight.renderers.backend import mitsuba

    mi = mitsuba()
    px = window.cell_size_m if pixel_m is None else pixel_m
    cols = int(round(window.cols * window.cell_size_m / px))
    rows = int(round(window.rows * window.cell_size_m / px))
    zmin, zmax = tscene.terrain.elevation_range_m()
    cx = window.origin_x_m + 0.5 * window.cols * window.cell_size_m
    cy = window.origin_y_m - 0.5 * window.rows * window.cell_size_m
    top = np.array([cx, cy, zmax + 10.0])
    o = tscene.frame.to_scene(top)
    half_w, half_h = 0.5 * cols * px, 0.5 * rows * px
    to_world = (mi.ScalarTransform4f().look_at(origin=list(map(float, o)),
                                               target=list(map(float, o - [0, 0, 1])),
                                               up=[0.0, 1.0, 0.0])
                @ mi.ScalarTransform4f().scale([half_w, half_h, 1.0]))
    return mi.load_dict({
        "type": "orthographic", "to_world": to_world, "near_clip": 1.0,
        "far_clip": float(zmax - zmin + 30.0),
        "film": {"type": "hdrfilm", "width": cols, "height": rows, "rfilter": {"type": "box"},
                 "pixel_format": "rgb", "component_format": "float32"}})


def render_ortho(tscene, sensor, spp: int = 4, seed: int = 0) -> np.ndarray:
    """Band radiance (mean of RGB) of an orthographic render, shape (rows, cols)."""
    from landsight.renderers.backend import mitsuba

    mi = mitsuba()
    img = mi.render(tscene.scene, sensor=sensor, integrator=mi.load_dict({"type": "direct"}),
                    spp=spp, seed=seed)
    return np.array(img, dtype=np.float64).mean(axis=-1)


def block_mean(a: np.ndarray, k: int) -> np.ndarray:
    """Mean over k x k blocks (trailing rows/columns that do not fill a block dropped)."""
    if k == 1:
        return a
    h, w = (a.shape[0] // k) * k, (a.shape[1] // k) * k
    return a[:h, :w].reshape(h // k, k, w // k, k).mean(axis=(1, 3))


def quadrant_correlations(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Correlations of ``a`` and ``b`` on the four quadrants of the footprint, shape (4,)."""
    h, w = a.shape[0] // 2, a.shape[1] // 2
    return np.array([correlation(a[r:r + h, c:c + w], b[r:r + h, c:c + w])
                     for r in (0, h) for c in (0, w)])


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two images over the pixels finite in both."""
    m = np.isfinite(a) & np.isfinite(b)
    x, y = a[m] - a[m].mean(), b[m] - b[m].mean()
    den = math.sqrt(float((x * x).sum() * (y * y).sum()))
    return float((x * y).sum() / den) if den > 0 else 0.0


# --- the fit -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class SunFit:
    """Best sun for one reflectance model, and the correlation it reaches."""

    reflectance: str
    azimuth_deg: float
    elevation_deg: float
    correlation: float
    evaluations: int

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class GaleSetup:
    """The loaded example: terrain, the footprint window and the real image on it."""

    terrain: object
    window: GeoGrid
    real: np.ndarray  # (rows, cols) on the window, block-averaged by ``downsample``
    downsample: int


def load_gale(dem: Path, tiles: Path | None = None, zoom: int = 17,
              downsample: int = 1) -> GaleSetup:
    """Load the DEM and the orthoimage on the DEM cells of the tiles' footprint.

    ``tiles`` defaults to the ``ortho_tiles`` folder beside ``dem``; ``downsample`` > 1
    renders and compares on k x k blocks of cells (fast tests).
    """
    from landsight.scenes.dem import load_dem

    dem = Path(dem)
    terrain = load_dem(dem)
    mosaic = load_mosaic(dem.parent / "ortho_tiles" if tiles is None else Path(tiles), zoom)
    img, valid = image_on_grid(mosaic, terrain.grid)
    window = footprint_grid(terrain.grid, valid)
    g = terrain.grid
    r0 = int(round((g.origin_y_m - window.origin_y_m) / g.cell_size_m))
    c0 = int(round((window.origin_x_m - g.origin_x_m) / g.cell_size_m))
    real = img[r0:r0 + window.rows, c0:c0 + window.cols]
    k = int(downsample)
    if k > 1:
        window = GeoGrid(window.origin_x_m, window.origin_y_m, window.cell_size_m * k,
                         window.rows // k, window.cols // k)
        real = block_mean(real, k)
    return GaleSetup(terrain, window, real, k)


def _scene_for(setup: GaleSetup, model: str, sun):
    from landsight.renderers.regolith import preset_surface
    from landsight.renderers.scene import build_scene

    return build_scene(setup.terrain, sun, preset_surface("mars", model))


def fit_sun(setup: GaleSetup, model: str, start: tuple[float, float] | None = None,
            spp: int = 4, coarse: bool = True, step_deg: float = 10.0,
            tol_deg: float = 0.25) -> SunFit:
    """Sun azimuth/elevation maximising the correlation of model render and real image.

    Parameters
    ----------
    setup : GaleSetup
    model : str
        Reflectance model (its Mars preset, :func:`landsight.renderers.regolith.preset_surface`).
    start : (azimuth_deg, elevation_deg), optional
        Start of the refinement; default the best point of the coarse grid.
    spp : int
        Samples per pixel of each render.
    coarse : bool
        Search :data:`COARSE_AZIMUTHS_DEG` x :data:`COARSE_ELEVATIONS_DEG` first (when no
        ``start`` is given).
    step_deg, tol_deg : float
        Initial simplex size and the angular tolerance of the Nelder-Mead refinement.
    """
    from scipy.optimize import minimize

    from landsight.scenes.sun import Sun

    if start is None and not coarse:
        raise InputError("start", "give a start or allow the coarse search")
    tscene = _scene_for(setup, model, Sun(45.0, 0.0))
    sensor = ortho_sensor(tscene, setup.window)
    cache: dict[tuple[float, float], float] = {}

    def corr(az: float, el: float) -> float:
        key = (round(az % 360.0, 6), round(min(max(el, 1.0), 89.0), 6))
        if key not in cache:
            tscene.set_sun(Sun(key[1], key[0]))
            cache[key] = correlation(render_ortho(tscene, sensor, spp), setup.real)
        return cache[key]

    if start is None:
        grid = [(az, el) for el in COARSE_ELEVATIONS_DEG for az in COARSE_AZIMUTHS_DEG]
        start = max(grid, key=lambda p: corr(*p))
    x0 = np.array(start, np.float64)
    simplex = np.array([x0, x0 + [step_deg, 0.0], x0 + [0.0, step_deg / 2]])
    res = minimize(lambda p: -corr(p[0], p[1]), x0, method="Nelder-Mead",
                   options={"initial_simplex": simplex, "xatol": tol_deg, "fatol": 1e-5,
                            "maxfev": 120})
    az, el = float(res.x[0]) % 360.0, float(min(max(res.x[1], 1.0), 89.0))
    return SunFit(model, az, el, corr(az, el), len(cache))


def render_at(setup: GaleSetup, model: str, azimuth_deg: float, elevation_deg: float,
              spp: int = 16) -> np.ndarray:
    """The model's orthographic render on the footprint under one sun."""
    from landsight.scenes.sun import Sun

    tscene = _scene_for(setup, model, Sun(elevation_deg, azimuth_deg))
    return render_ortho(tscene, ortho_sensor(tscene, setup.window), spp)


def standardise(a: np.ndarray) -> np.ndarray:
    m = np.isfinite(a)
    return (a - a[m].mean()) / a[m].std()


def write_figure(real: np.ndarray, rendered: np.ndarray, path: Path, title: str) -> Path:
    """Real / rendered / difference (standardised images) as a small PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zr, zm = standardise(real), standardise(rendered)
    fig, axes = plt.subplots(1, 3, figsize=(9.0, 3.3), dpi=64)
    for ax, img, name, cmap, lim in ((axes[0], zr, "HiRISE (real)", "gray", 2.5),
                                     (axes[1], zm, "rendered", "gray", 2.5),
                                     (axes[2], zr - zm, "real - rendered", "RdBu_r", 3.0)):
        ax.imshow(img, cmap=cmap, vmin=-lim, vmax=lim, interpolation="nearest")
        ax.set_title(name, fontsize=10)
        ax.set_axis_off()
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=64)
    plt.close(fig)
    return path


def run_example(dem: Path, out: Path | None = None, spp: int = 4,
                models: tuple[str, ...] = MODELS, downsample: int = 1) -> list[SunFit]:
    """The whole example: coarse grid with Lambert, refinement per model, figure.

    Lambert is always fitted first (its coarse grid starts every other model's
    refinement); ``out`` None writes no figure.
    """
    setup = load_gale(dem, downsample=downsample)
    lam = fit_sun(setup, "lambert", spp=spp)
    fits = [lam] + [fit_sun(setup, m, start=(lam.azimuth_deg, lam.elevation_deg), spp=spp,
                            step_deg=4.0) for m in models if m != "lambert"]
    best = max(fits, key=lambda f: f.correlation)
    if out is not None:
        w = setup.window
        rendered = render_at(setup, best.reflectance, best.azimuth_deg, best.elevation_deg)
        write_figure(setup.real, rendered, out,
                     f"Gale crater, {w.cols * w.cell_size_m:g} x {w.rows * w.cell_size_m:g} m: "
                     f"{best.reflectance}, sun az {best.azimuth_deg:.1f} el "
                     f"{best.elevation_deg:.1f} deg, r = {best.correlation:.3f}")
    return fits


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dem", nargs="?", help="the Gale DEM, mars_gale_1m/dem.tif (docs/data.md)")
    ap.add_argument("--out", help="figure path (PNG); default: no figure")
    ap.add_argument("--spp", type=int, default=4, help="samples per pixel of the fit renders")
    ap.add_argument("--downsample", type=int, default=1,
                    help="compare on k x k blocks of DEM cells (default 1: full resolution)")
    ap.add_argument("--models", default=",".join(MODELS),
                    help=f"reflectance models, comma-separated (default {','.join(MODELS)})")
    args = ap.parse_args(argv)
    models = tuple(m for m in args.models.split(",") if m)
    why = ("give the DEM path, e.g. path/to/mars_gale_1m/dem.tif (see docs/data.md)"
           if args.dem is None else
           f"DEM {args.dem} does not exist" if not Path(args.dem).is_file() else
           f"models must be among {','.join(MODELS)}" if set(models) - set(MODELS) else
           "--spp and --downsample must be >= 1" if min(args.spp, args.downsample) < 1 else None)
    if why is not None:
        print(f"usage: {ap.prog} DEM [--out PNG] [--spp N] [--downsample K] [--models M,...]: "
              f"{why}", file=sys.stderr)
        return 2
    from landsight.renderers.backend import set_variant

    set_variant()
    fits = run_example(Path(args.dem), args.out and Path(args.out), args.spp, models,
                       args.downsample)
    print(f"{'model':<16} {'azimuth':>8} {'elevation':>9} {'r':>7} {'renders':>7}")
    for f in fits:
        print(f"{f.reflectance:<16} {f.azimuth_deg:8.2f} {f.elevation_deg:9.2f} "
              f"{f.correlation:7.4f} {f.evaluations:7d}")
    print(json.dumps({"fits": [f.to_dict() for f in fits], "figure": args.out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Albedo maps from georeferenced rasters, resampled onto a terrain's grid.

Issue 17, point 10: a per-cell albedo (:attr:`landsight.scenes.surface.Surface.albedo_map`)
read with rasterio from any one-band raster GDAL opens (GeoTIFF, PDS3 IMG, ISIS3 cube,
...), the band's scale and offset applied, and resampled (``rasterio.warp.reproject``)
onto the terrain's :class:`landsight.scenes.grid.GeoGrid`: bilinear where the map's
pixels are as large as the terrain's cells or larger, the average of the covered pixels
where they are smaller (a finer map is averaged down, not point-sampled). No
reprojection is done: the map must be in the DEM's CRS (a procedural terrain has none;
its map must have none either, in the terrain's local metres). Cells the map does not
cover (or where it is nodata) take the scalar albedo, with a warning giving their
fraction.

The values are the albedo-like parameter of the reflectance model (Lambert albedo,
normal albedo, Hapke's ``w``) in [0, 1]. An orthoimage is *not* an albedo map as it
stands: it carries the shading of its own sun (divide out a shading estimate first,
e.g. a Lambert rendering of the DEM under the image's sun, or use an albedo or
normal-albedo product).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.terrain import Terrain

#: The CRS given to both sides of a resampling between two grids without a CRS (a
#: procedural terrain and a map in its local metres): the same on both, so no transform.
_LOCAL_CRS = 'LOCAL_CS["landsight local metres",UNIT["metre",1]]'


def read_albedo_map(path: str | os.PathLike, terrain: Terrain, albedo: float,
                    field: str = "surface.albedo_map") -> np.ndarray:
    """An albedo raster resampled onto ``terrain``'s grid; uncovered cells take ``albedo``.

    Parameters
    ----------
    path : str or path-like
        One-band raster, values in [0, 1] (after its scale and offset), in the terrain's
        CRS (none for a procedural terrain).
    terrain : Terrain
        Its grid is the output's; ``metadata["crs_wkt"]`` is its CRS (absent: none).
    albedo : float
        Scalar albedo in [0, 1] of the cells the map does not cover.
    field : str
        The option or config key named in errors (``--albedo``, ``surface.albedo_map``).

    Returns
    -------
    ndarray, shape (rows, cols), float32
        Albedo per terrain cell, in [0, 1].

    Raises
    ------
    InputError
        Naming ``field``: a missing or unreadable file, more than one band, another CRS,
        no overlap with the terrain, or values outside [0, 1].

    Warns
    -----
    RuntimeWarning
        When some valid terrain cells are not covered, with their fraction.
    """
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioError

    p = Path(path)
    if not p.is_file():
        raise InputError(field, f"albedo map '{p}' not found")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)  # checked below
            ds = rasterio.open(p)
        with ds:
            if ds.count != 1:
                raise InputError(field, f"albedo map '{p}' has {ds.count} bands, needs one "
                                        "(an RGB orthoimage is not an albedo map)")
            _check_crs(p, ds.crs, terrain, field)
            band = ds.read(1, masked=True)
            scale = ds.scales[0] if ds.scales else 1.0
            offset = ds.offsets[0] if ds.offsets else 0.0
            transform, crs = ds.transform, ds.crs
            pixel_m = min(abs(transform.a), abs(transform.e))
            bounds = ds.bounds
    except RasterioError as err:
        raise InputError(field, f"cannot read '{p}' as a raster: {err}") from None
    values = np.ma.getdata(band).astype(np.float64) * (scale or 1.0) + (offset or 0.0)
    valid = ~np.ma.getmaskarray(band) & np.isfinite(values)
    if not valid.any():
        raise InputError(field, f"albedo map '{p}' has no valid pixel")
    lo, hi = float(values[valid].min()), float(values[valid].max())
    if lo < 0.0 or hi > 1.0:
        raise InputError(field, f"albedo map '{p}' must hold values in [0, 1], got "
                                f"[{lo:.4g}, {hi:.4g}]")
    g = terrain.grid
    xmin, ymin, xmax, ymax = g.bounds
    if (bounds.left >= xmax or bounds.right <= xmin or bounds.bottom >= ymax
            or bounds.top <= ymin):
        raise InputError(field, f"albedo map '{p}' (x {bounds.left:.6g}..{bounds.right:.6g}, "
                                f"y {bounds.bottom:.6g}..{bounds.top:.6g} m) does not overlap "
                                f"the terrain (x {xmin:.6g}..{xmax:.6g}, y {ymin:.6g}.."
                                f"{ymax:.6g} m)")
    out = _resample(np.where(valid, values, np.nan).astype(np.float32), transform,
                    crs, terrain, average=pixel_m < g.cell_size_m)
    missing = ~np.isfinite(out)
    uncovered = missing & terrain.valid_mask
    if uncovered.any():
        frac = uncovered.sum() / max(int(terrain.valid_mask.sum()), 1)
        warnings.warn(f"albedo map '{p}' does not cover {frac:.1%} of the terrain's cells: "
                      f"they take the scalar albedo {albedo:g}", RuntimeWarning, stacklevel=2)
    # bilinear weights stay in [0, 1]; clip float32 round-off at the bounds
    return np.clip(np.where(missing, albedo, out), 0.0, 1.0).astype(np.float32)


def _check_crs(path: Path, crs, terrain: Terrain, field: str) -> None:
    """The map's CRS is the terrain's (both none for a procedural terrain)."""
    from rasterio.crs import CRS

    wkt = terrain.metadata.get("crs_wkt") or ""
    own = CRS.from_wkt(wkt) if wkt else None
    if own is None and crs is None:
        return
    if own is None:
        raise InputError(field, f"albedo map '{path}' is in {crs.to_string()}, the terrain has "
                                "no CRS (local metres): give a map without one")
    if crs is None:
        raise InputError(field, f"albedo map '{path}' has no CRS; it must be in the DEM's "
                                f"({own.to_string()})")
    if crs != own:
        raise InputError(field, f"albedo map '{path}' is in {crs.to_string()}, not the DEM's "
                                f"{own.to_string()}: reproject it first (e.g. gdalwarp -t_srs)")


def _resample(values: np.ndarray, transform, crs, terrain: Terrain,
              average: bool) -> np.ndarray:
    """``values`` (NaN = no data) on the terrain grid; NaN where nothing covers a cell."""
    from rasterio.crs import CRS
    from rasterio.warp import Resampling, reproject

    same = crs if crs is not None else CRS.from_wkt(_LOCAL_CRS)
    out = np.full(terrain.shape, np.nan, np.float32)
    reproject(values, out, src_transform=transform, src_crs=same,
              dst_transform=terrain.grid.to_affine(), dst_crs=same, src_nodata=np.nan,
              dst_nodata=np.nan,
              resampling=Resampling.average if average else Resampling.bilinear)
    return out

"""Real DEMs in and out through rasterio (GDAL): GeoTIFF, PDS3 IMG, ISIS3 cube, ...

Issue 2, section 2: real terrain for the testbed. :func:`load_dem` reads one
band of any raster GDAL opens into a :class:`landsight.scenes.terrain.Terrain`: nodata
(and non-finite values) become the nodata mask, the cell size and the origin
come from the file's affine transform (:meth:`landsight.scenes.grid.GeoGrid.from_affine`,
north-up square cells only), and the band's scale and offset, when the file
has them (common in PDS3 DEMs), are applied. The CRS and the source path go
into ``Terrain.metadata``. A real DEM has no rock or crater tables; its label
raster is ground everywhere except nodata.

Note that the world frame of a real DEM is the file's projected frame (its
``x, y`` in metres), and that ISIS3 "DEM" cubes may hold planetary radius
rather than elevation - the values are used as they are.

:func:`save_geotiff` writes a float32, single-band GeoTIFF with NaN as nodata,
for elevation and other maps on a :class:`landsight.scenes.grid.GeoGrid`.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.terrain import Terrain

#: Field named in the errors of :func:`load_dem` (the CLI option).
DEM_FIELD = "--dem"
#: Largest plausible elevation magnitude (m). Olympus Mons rises 22 km and the deepest
#: basins lie about 9 km down; beyond 1e5 m a value is an unflagged nodata (GDAL's
#: float32 -3.4e38 is common), which would otherwise read as terrain.
MAX_ELEVATION_M = 1e5


def load_dem(path: str | os.PathLike, band: int = 1) -> Terrain:
    """Load one band of a georeferenced raster DEM.

    Parameters
    ----------
    path : str or path-like
        Any raster GDAL opens (GeoTIFF, PDS3 ``.IMG``/``.LBL``, ISIS3 ``.cub``,
        PDS4 ``.xml``, ENVI, ...).
    band : int
        1-based band index, default 1.

    Returns
    -------
    Terrain
        ``elevation_m`` float32 (scale and offset applied), ``nodata_mask``
        from the nodata value, the dataset mask and non-finite values, grid
        from the transform; ``name`` is the path; ``metadata`` holds
        ``source``, ``crs`` (rasterio's ``CRS.to_string()``: an authority code
        such as ``"ESRI:103885"`` where one exists, else WKT; ``""`` when
        absent), ``crs_wkt``, ``driver``, ``band``, ``nodata`` and ``units``.

    Raises
    ------
    InputError
        Field ``--dem``: the file is missing or unreadable, the band does not
        exist, the DEM is smaller than 2 x 2, every cell is nodata, or the
        cells are not square, north-up and unrotated (or the file has no
        georeferencing).
    """
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioError

    p = Path(path)
    if not p.exists():
        raise InputError(DEM_FIELD, f"file '{p}' not found")
    if p.is_dir():
        raise InputError(DEM_FIELD, f"'{p}' is a folder, not a DEM file")
    try:
        with warnings.catch_warnings():
            # A file without georeferencing is reported as an InputError below.
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            ds = rasterio.open(p)
        with ds:
            if isinstance(band, bool) or not isinstance(band, int | np.integer) \
                    or not 1 <= band <= ds.count:
                raise InputError("band", f"must be an integer in [1, {ds.count}] for '{p}', "
                                         f"got {band!r}")
            rows, cols = ds.height, ds.width
            if rows < 2 or cols < 2:
                raise InputError(DEM_FIELD, f"DEM '{p}' must be at least 2 x 2 cells, "
                                            f"got {rows} x {cols}")
            if ds.crs is not None and ds.crs.is_geographic:
                raise InputError(DEM_FIELD, _degrees_message(p, ds))
            try:
                grid = GeoGrid.from_affine(ds.transform, rows, cols)
            except InputError as err:
                hint = (" (the file has no georeferencing)" if ds.transform.is_identity
                        else "")
                raise InputError(DEM_FIELD, f"'{p}': {err.message}{hint}") from None
            data = ds.read(band, masked=True)
            valid = ds.read_masks(band) > 0
            scale = ds.scales[band - 1] if ds.scales else 1.0
            offset = ds.offsets[band - 1] if ds.offsets else 0.0
            crs = ds.crs
            meta = {
                "source": str(p.resolve()),
                "crs": "" if crs is None else crs.to_string(),
                "crs_wkt": "" if crs is None else crs.to_wkt(),
                "driver": ds.driver,
                "band": int(band),
                "nodata": None if ds.nodata is None else float(ds.nodata),
                "units": ds.units[band - 1] if ds.units else None,
            }
    except RasterioError as err:
        raise InputError(DEM_FIELD, f"cannot read '{p}' as a raster: {err}") from None
    values = np.ma.getdata(data).astype(np.float64)
    mask = np.ma.getmaskarray(data) | ~valid | ~np.isfinite(values)
    if mask.all():
        raise InputError(DEM_FIELD, f"DEM '{p}' has no valid cell (all nodata)")
    if scale not in (None, 1.0) or offset not in (None, 0.0):
        values = values * (1.0 if scale is None else scale) + (0.0 if offset is None else offset)
    wild = ~mask & (np.abs(values) > MAX_ELEVATION_M)
    if wild.any():
        warnings.warn(f"landsight: {int(wild.sum())} cells of '{p}' have elevations beyond "
                      f"+-{MAX_ELEVATION_M:g} m (an unflagged nodata value?): they are "
                      "UNKNOWN", RuntimeWarning, stacklevel=2)
        mask = mask | wild
    if mask.all():
        raise InputError(DEM_FIELD, f"DEM '{p}' has no valid cell (all nodata)")
    values[mask] = 0.0  # Terrain replaces masked values by the valid median
    return Terrain(elevation_m=values.astype(np.float32), grid=grid, nodata_mask=mask,
                   name=str(p), metadata=meta)


def _degrees_message(path: Path, ds) -> str:
    """Why a DEM in degrees is refused, and the projection to use (one line)."""
    from rasterio.transform import xy

    lon, lat = xy(ds.transform, ds.height / 2, ds.width / 2, offset="ul")  # the centre
    try:
        radius = float(ds.crs.to_dict().get("R") or ds.crs.to_dict().get("a") or 0.0)
    except (AttributeError, TypeError, ValueError):
        radius = 0.0
    r = f" +R={radius:.0f}" if radius else ""
    return (f"'{path}' is in degrees (geographic CRS {ds.crs.to_string()}), not metres; "
            f"reproject it to a local metric frame first, e.g. gdalwarp -t_srs "
            f"'+proj=eqc +lat_ts={lat:.4f} +lat_0={lat:.4f} +lon_0={lon:.4f}{r} +units=m' "
            f"{path.name} {path.stem}_m.tif")


def save_geotiff(path: str | os.PathLike, array: np.ndarray, grid: GeoGrid,
                 nodata_mask: np.ndarray | None = None, crs=None, dtype: str = "float32",
                 nodata: float | None = None) -> Path:
    """Write a 2-D map on a grid as a single-band GeoTIFF
    (:func:`landsight.core.geotiff.write_geotiff`: atomic, the permissions of every product).

    Float32 by default with NaN nodata; ``dtype="uint8"`` writes bytes with the
    ``nodata`` value given (required then) for the cells under ``nodata_mask``.

    Parameters
    ----------
    path : str or path-like
        Output file; its folder must exist. Written to a temporary file in the
        same folder, then renamed, so a reader never sees a partial file.
    array : ndarray, shape ``grid.shape``
        Values (cast to float32). Non-finite values are written as nodata.
    grid : GeoGrid
        Georeferencing (origin and cell size become the affine transform).
    nodata_mask : ndarray of bool, shape ``grid.shape``, optional
        True where the cell has no data (written as NaN).
    crs : str, rasterio CRS or None
        Coordinate reference system (e.g. a WKT or PROJ string, or the
        ``metadata["crs_wkt"]`` of a loaded DEM); None writes none (local frame).
    dtype : {"float32", "uint8"}
        Sample type.
    nodata : float, optional
        Nodata value of a ``uint8`` file (default for float32: NaN).

    Returns
    -------
    pathlib.Path
        The written path.

    Raises
    ------
    InputError
        Wrong array shape or dimensionality, bad mask shape, bad CRS, or a
        missing output folder.
    """
    from landsight.core.geotiff import write_geotiff

    a = np.asarray(array)
    if a.ndim != 2:
        raise InputError("array", f"must be 2-D, got {a.ndim}-D")
    grid.check_array(a, "array")
    if dtype not in ("float32", "uint8"):
        raise InputError("dtype", f"must be 'float32' or 'uint8', got {dtype!r}")
    if dtype == "uint8":
        if nodata is None or not 0 <= nodata <= 255:
            raise InputError("nodata", f"a uint8 GeoTIFF needs a nodata value in [0, 255], "
                                       f"got {nodata!r}")
        if not np.isfinite(a).all() or a.min() < 0 or a.max() > 255:
            raise InputError("array", "a uint8 GeoTIFF takes finite values in [0, 255]")
        out = np.rint(a).astype(np.uint8)
        fill = np.uint8(nodata)
    else:
        out = a.astype(np.float32, copy=True)
        out[~np.isfinite(out)] = np.nan
        fill, nodata = np.float32(np.nan), float("nan")
    if nodata_mask is not None:
        m = np.asarray(nodata_mask, dtype=bool)
        grid.check_array(m, "nodata_mask")
        out[m] = fill
    return write_geotiff(path, out, grid.to_affine(), crs=crs, nodata=nodata)

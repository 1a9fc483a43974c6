"""GeoTIFF files through rasterio (GDAL), written atomically.

The raster twin of :mod:`landsight.core.exr`: :func:`write_geotiff` writes one band
(:func:`write_geotiff_bands` a stack of bands, with their descriptions) with its affine
transform, CRS and nodata value to a temporary file in the destination folder and
renames it into place
(:func:`landsight.core.atomic.atomic_path`, so a GeoTIFF gets the same permissions as
every EXR and PNG product); :func:`read_geotiff` reads one band back with its mask and
georeferencing. Grids, maps and DEMs are the callers' business
(:func:`landsight.scenes.dem.save_geotiff`, :mod:`landsight.studies.products.mapfiles`): here a
raster is an array and an ``Affine``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from landsight.core.atomic import atomic_path
from landsight.core.errors import InputError

#: Sample types :func:`write_geotiff` writes.
GEOTIFF_DTYPES = ("float32", "uint8")


def write_geotiff(path: str | os.PathLike, band: np.ndarray, transform, crs=None,
                  nodata: float | None = None, description: str | None = None) -> Path:
    """Write a 2-D array as a deflate-compressed single-band GeoTIFF, atomically.

    Parameters
    ----------
    path : path-like
        Destination ``.tif`` file; its folder must exist.
    band : ndarray, shape (rows, cols), float32 or uint8
        The samples, written as they are (float32 with the floating-point predictor).
    transform : affine.Affine
        Pixel-to-world transform (e.g. :meth:`landsight.scenes.grid.GeoGrid.to_affine`).
    crs : str, rasterio CRS or None
        Coordinate reference system (WKT, PROJ string, authority code...); None writes
        none (a local frame).
    nodata : float, optional
        The band's nodata value (NaN for float32 maps).
    description : str, optional
        The band's description (GDAL's, e.g. the channel name).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        A band that is not 2-D float32 or uint8, a CRS rasterio cannot parse, or a
        missing destination folder.
    """
    a = np.asarray(band)
    if a.ndim != 2 or a.dtype.name not in GEOTIFF_DTYPES:
        raise InputError("band", f"must be a 2-D {' or '.join(GEOTIFF_DTYPES)} array, got "
                                 f"{a.dtype} {a.shape}")
    return write_geotiff_bands(path, a[None], transform, crs=crs, nodata=nodata,
                               descriptions=None if description is None else (description,))


def write_geotiff_bands(path: str | os.PathLike, bands: np.ndarray, transform, crs=None,
                        nodata: float | None = None,
                        descriptions: tuple[str, ...] | None = None) -> Path:
    """Write a stack of 2-D arrays as a deflate-compressed multi-band GeoTIFF, atomically.

    Parameters
    ----------
    path : path-like
        Destination ``.tif`` file; its folder must exist.
    bands : ndarray, shape (bands, rows, cols), float32 or uint8
        One band per leading index, band 1 first.
    transform, crs, nodata
        As in :func:`write_geotiff` (``nodata`` for every band).
    descriptions : tuple of str, optional
        One description per band.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        Bands that are not 3-D float32 or uint8, descriptions not one per band, a CRS
        rasterio cannot parse, or a missing destination folder.
    """
    import rasterio
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    p = Path(path)
    a = np.asarray(bands)
    if a.ndim != 3 or a.dtype.name not in GEOTIFF_DTYPES:
        raise InputError("bands", f"must be a 3-D {' or '.join(GEOTIFF_DTYPES)} array, got "
                                  f"{a.dtype} {a.shape}")
    if descriptions is not None and len(descriptions) != a.shape[0]:
        raise InputError("descriptions", f"need one per band ({a.shape[0]}), got "
                                         f"{len(descriptions)}")
    crs_obj = None
    if crs is not None:
        try:
            crs_obj = crs if isinstance(crs, CRS) else CRS.from_user_input(crs)
        except CRSError as err:
            raise InputError("crs", f"not a valid coordinate reference system: {err}") from None
    if not p.parent.is_dir():
        raise InputError("path", f"folder '{p.parent}' does not exist")
    dtype = a.dtype.name
    with atomic_path(p, suffix=".tmp.tif") as tmp, rasterio.open(
            tmp, "w", driver="GTiff", width=a.shape[2], height=a.shape[1], count=a.shape[0],
            dtype=dtype, transform=transform, crs=crs_obj, nodata=nodata, compress="deflate",
            predictor=3 if dtype == "float32" else 1) as ds:
        ds.write(a)
        for i, text in enumerate(descriptions or ()):
            ds.set_band_description(i + 1, text)
    return p


def read_geotiff(path: str | os.PathLike) -> tuple[np.ma.MaskedArray, object]:
    """Read band 1 of a raster file.

    Returns
    -------
    band : numpy masked array, shape (rows, cols)
        The samples, masked where they are nodata.
    transform : affine.Affine
        Pixel-to-world transform.

    Raises
    ------
    InputError
        The file does not exist.
    """
    import rasterio

    p = Path(path)
    if not p.is_file():
        raise InputError(str(p), "file does not exist")
    with rasterio.open(p) as src:
        return src.read(1, masked=True), src.transform

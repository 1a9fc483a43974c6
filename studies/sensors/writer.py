"""The one writer of every sensor's products: a product's file format follows from its
type and its file name's suffix, the same for the built-in sensors and a user's.

=====================  ==========  ==================================================
product                suffix      written by
=====================  ==========  ==================================================
camera frame           ``.exr``    :func:`landsight.renderers.frame.write_frame`
camera frame           ``.png``    :func:`landsight.renderers.frame.write_preview_png`
range scan             ``.exr``    :func:`landsight.renderers.scan.write_scan`
elevation map          ``.tif``    :func:`landsight.studies.products.mapfiles.write_elevation_map`
T-hazard map           ``.exr``    :func:`landsight.studies.products.mapfiles.write_hazard_map`
=====================  ==========  ==================================================
"""

from __future__ import annotations

from pathlib import Path

from landsight.core.errors import InputError
from landsight.studies.sensors.base import SensorProducts


def write_product(path: Path, product, compression: str = "none",
                  crs: str | None = None) -> Path:
    """Write one product to ``path`` in the format its type and suffix name.

    Parameters
    ----------
    path : Path
        The file; its suffix picks the format where a type has two (a frame's EXR or PNG).
    product : CameraFrame, RangeScan, ElevationMap or HazardMap
        What to write.
    compression : str
        EXR compression (``[output] exr_compression``).
    crs : str or None
        The terrain's CRS (WKT) for GeoTIFFs; None: a procedural (local) frame.
    """
    from landsight.hazard.elevation_map import ElevationMap
    from landsight.hazard.maps import HazardMap
    from landsight.renderers.frame import CameraFrame
    from landsight.renderers.scan import RangeScan

    suffix = path.suffix.lower()
    if isinstance(product, CameraFrame) and suffix in (".exr", ".png"):
        from landsight.renderers.frame import write_frame, write_preview_png

        if suffix == ".png":
            return write_preview_png(product, path)
        return write_frame(product, path, compression=compression)
    if isinstance(product, RangeScan) and suffix == ".exr":
        from landsight.renderers.scan import write_scan

        return write_scan(path, product, compression=compression)
    if isinstance(product, ElevationMap) and suffix == ".tif":
        from landsight.studies.products.mapfiles import write_elevation_map

        return write_elevation_map(path, product, crs=crs)
    if isinstance(product, HazardMap) and suffix == ".exr":
        from landsight.studies.products.mapfiles import write_hazard_map

        return write_hazard_map(path, product, compression=compression)
    raise InputError(path.name, f"no writer for a {type(product).__name__} as "
                                f"'{suffix or 'no suffix'}' (module docstring lists them)")


def write_products(products: SensorProducts, declared: list[str], folder: Path,
                   compression: str = "none", crs: str | None = None) -> list[Path]:
    """Write every file of one sensor's products into ``folder``, in the order the sensor
    declared them; a product it did not declare, or a declared one it did not produce,
    is an error (the product schema is the sensor's promise to its users)."""
    names = list(products.files)
    if sorted(names) != sorted(declared):
        raise InputError(f"sensors.{products.sensor}",
                         f"produced {sorted(names)}, declared {sorted(declared)}")
    return [write_product(Path(folder) / name, products.files[name], compression, crs)
            for name in declared]

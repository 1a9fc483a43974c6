"""Map products as files: hazard and fused maps in EXR, PNG and GeoTIFF, elevation and
truth maps in GeoTIFF.

The map types are plain arrays (:class:`landsight.hazard.maps.HazardMap`,
:class:`landsight.fusion.fuse.FusedMap`, :class:`landsight.hazard.elevation_map.ElevationMap`);
this module is where they become files and come back. The channels and headers are a
user contract:

hazard map (``*_hazard.exr``, ``hazard.exr``)
    the value channel (``T`` unless told otherwise), ``unknown`` (1.0 where UNKNOWN),
    ``landable`` (1.0 where the map's landing decision lets the lander land, 0 elsewhere
    and under ``unknown``; :mod:`landsight.hazard.landing`) and one float32 channel per
    layer; header: ``grid``, ``sensor``, ``metadata`` (with the ``decision``) and
    ``value_channel``.
fused map (``fused.exr``)
    ``H``, ``B``, ``unknown``, ``landable`` (what site selection qualifies), ``resolved``
    (1 where a sensor whose cells resolve the lander saw the ground; fusions with a
    lander) and one channel ``B.<sensor>`` per fused sensor (its certainty factor beta, 0
    where it is UNKNOWN); header: ``grid``, ``sensor = "fused"``, ``value_channel = "H"``,
    ``sensors`` and ``metadata`` (so it reads as a hazard map too, with value channel
    ``H``). Files of earlier versions have no ``B.<sensor>`` or ``landable`` channels
    and still read.
previews (``*.png``)
    :meth:`landsight.hazard.maps.HazardMap.preview` and
    :meth:`landsight.fusion.fuse.FusedMap.preview`, 8-bit.
elevation (``elevation.tif``, ``*_elevation.tif``)
    float32 GeoTIFF, UNKNOWN cells as nodata (NaN).
GeoTIFF maps (``hazard.tif``, ``fused.tif``, ``landable.tif``, ``truth.tif``)
    ground maps only, with the grid's transform and the terrain's CRS (none for a local
    frame): ``hazard.tif`` float32 band 1 the hazard value (0-255), ``fused.tif`` float32
    bands ``H`` and ``B``, both with UNKNOWN cells as nodata (NaN); ``landable.tif`` and
    ``truth.tif`` bytes, 255 landable (safe) / 0 not / nodata :data:`TRUTH_TIF_NODATA`
    (127) where UNKNOWN.

Every write is atomic (:mod:`landsight.core.atomic`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.core.exr import DEFAULT_COMPRESSION, read_exr, write_exr
from landsight.core.geotiff import read_geotiff, write_geotiff, write_geotiff_bands
from landsight.core.png import write_png
from landsight.fusion.fuse import FusedMap
from landsight.hazard.elevation_map import ElevationMap
from landsight.hazard.maps import HazardMap
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.scenes.image_grid import ImageGrid, SensorIntrinsics
from landsight.scenes.pose import Pose

#: Channels every fused-map EXR has.
FUSED_CHANNELS = ("H", "B", "unknown")
#: Prefix of a fused map's per-sensor certainty channels: ``B.camera``, ``B.lidar``...
SENSOR_CERTAINTY_PREFIX = "B."
#: Nodata value of a truth or landable GeoTIFF (neither 0 = unsafe nor 255 = safe).
TRUTH_TIF_NODATA = 127
#: The landable channel of hazard and fused maps (1 landable, 0 not; UNKNOWN in ``unknown``).
LANDABLE_CHANNEL = "landable"
#: A fused map's cells seen by a sensor that resolves the lander (1; only they can be
#: landable, :attr:`landsight.fusion.fuse.FusedMap.resolved`).
RESOLVED_CHANNEL = "resolved"


# --- hazard maps ----------------------------------------------------------------------------
def map_grid(meta: dict) -> GeoGrid | ImageGrid:
    """The grid recorded in a map file's header: a ground grid, or an image's pixel grid
    (``"kind": "image"``; files of earlier versions said so in their metadata instead)."""
    d = meta["grid"]
    legacy = meta.get("metadata", {})
    try:
        if d.get("kind") == "image":
            return ImageGrid.from_dict(d)
        if legacy.get("frame") == "image":
            return ImageGrid(int(d["rows"]), int(d["cols"]),
                             SensorIntrinsics.from_dict(legacy["intrinsics"]),
                             Pose.from_dict(legacy["sensor_pose"]))
        return GeoGrid.from_dict(d)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError("grid", f"malformed grid in the header ({exc.__class__.__name__}: "
                                 f"{exc}); an image-space map needs its intrinsics and "
                                 "sensor_pose") from None



def write_hazard_map(path: str | os.PathLike, hazard: HazardMap, value_channel: str = "T",
                     compression: str = DEFAULT_COMPRESSION) -> Path:
    """Write a hazard map as EXR: ``value_channel``, ``unknown`` and the layers; grid and
    metadata in the header.

    Parameters
    ----------
    path : path-like
        Destination ``.exr`` file; its folder must exist.
    hazard : HazardMap
    value_channel : str
        Name of the hazard value channel (default ``"T"``).
    compression : str
        One of :data:`landsight.core.exr.COMPRESSIONS`.

    Returns
    -------
    Path
        The written file.
    """
    ch = {value_channel: hazard.value, "unknown": hazard.unknown.astype(np.float32),
          LANDABLE_CHANNEL: hazard.landable().astype(np.float32)}
    for k, layer in hazard.layers.items():
        if k != LANDABLE_CHANNEL:
            ch[k] = np.asarray(layer, dtype=np.float32)
    meta = {"grid": hazard.grid.to_dict(), "sensor": hazard.sensor,
            "metadata": hazard.metadata, "value_channel": value_channel}
    return write_exr(path, ch, meta, compression=compression)


def read_hazard_map(path: str | os.PathLike, value_channel: str | None = None) -> HazardMap:
    """Read a map written by :func:`write_hazard_map` (or a fused map, as its ``H``).

    Parameters
    ----------
    path : path-like
    value_channel : str, optional
        Channel of the hazard values (default: as recorded in the header, else ``"T"``);
        every other channel but ``unknown`` becomes a layer.

    Raises
    ------
    InputError
        Not a readable EXR file, no landsight grid in its header, or no such channel.
    """
    ch, meta = read_exr(path)
    if "grid" not in meta:
        raise InputError(str(path), "EXR header has no landsight grid (not a hazard map)")
    name = value_channel or meta.get("value_channel", "T")
    if name not in ch:
        raise InputError(str(path), f"has no channel {name!r} (channels: {sorted(ch)})")
    unknown = ch.pop("unknown", np.zeros_like(ch[name])) > 0.5
    ch.pop(LANDABLE_CHANNEL, None)  # derived from the map and its decision, not a layer
    value = ch.pop(name)
    try:
        grid = map_grid(meta)
    except InputError as exc:
        raise InputError(str(path), exc.message) from None
    return HazardMap(value=value, unknown=unknown, grid=grid,
                     sensor=meta.get("sensor", "unknown"), layers=ch,
                     metadata=meta.get("metadata", {}))


def write_hazard_png(path: str | os.PathLike, hazard: HazardMap,
                     title: str = "T-hazard") -> Path:
    """Write :meth:`landsight.hazard.maps.HazardMap.preview` (paper gray scale, UNKNOWN dim
    red) as PNG, enlarged by a whole factor where small, above its colour bar
    (:func:`landsight.studies.products.colour_bar.with_colour_bar`)."""
    from landsight.studies.products.colour_bar import with_colour_bar

    return write_png(path, with_colour_bar(hazard.preview(), title))


# --- fused maps -----------------------------------------------------------------------------
def write_fused_map(path: str | os.PathLike, fused: FusedMap,
                    compression: str = DEFAULT_COMPRESSION) -> Path:
    """Write a fused map as EXR with channels ``H``, ``B``, ``unknown`` and ``B.<sensor>``
    for each of ``fused.betas``; grid and metadata in the header (readable by
    :func:`read_hazard_map` too, value channel ``H``); ``compression`` one of
    :data:`landsight.core.exr.COMPRESSIONS`."""
    meta = {"grid": fused.grid.to_dict(), "sensor": "fused", "value_channel": "H",
            "sensors": list(fused.sensors), "metadata": fused.metadata}
    ch = {"H": fused.hazard.value, "B": fused.certainty,
          "unknown": fused.unknown.astype(np.float32),
          LANDABLE_CHANNEL: fused.landable().astype(np.float32)}
    if fused.resolved is not None:
        ch[RESOLVED_CHANNEL] = fused.resolved.astype(np.float32)
    for name, beta in zip(fused.sensors, fused.betas, strict=False):
        ch[SENSOR_CERTAINTY_PREFIX + name] = np.broadcast_to(
            np.asarray(beta, dtype=np.float32), fused.grid.shape)
    return write_exr(path, ch, meta, compression=compression)


def read_fused_map(path: str | os.PathLike) -> FusedMap:
    """Read a file written by :func:`write_fused_map`: no aligned maps; the betas from
    the ``B.<sensor>`` channels when every sensor has one, else none (earlier files).

    Raises
    ------
    InputError
        Not a readable EXR file, or one without the fused channels or a grid.
    """
    ch, meta = read_exr(path)
    missing = set(FUSED_CHANNELS) - set(ch)
    if missing or "grid" not in meta:
        raise InputError(str(path), f"not a fused map (missing {sorted(missing) or 'grid'})")
    grid = GeoGrid.from_dict(meta["grid"])
    hz = HazardMap(value=ch["H"], unknown=ch["unknown"] > 0.5, grid=grid, sensor="fused",
                   metadata=meta.get("metadata", {}))
    sensors = tuple(meta.get("sensors", ()))
    keys = [SENSOR_CERTAINTY_PREFIX + name for name in sensors]
    betas = tuple(ch[k] for k in keys) if all(k in ch for k in keys) else ()
    resolved = ch[RESOLVED_CHANNEL] > 0.5 if RESOLVED_CHANNEL in ch else None
    return FusedMap(hazard=hz, certainty=ch["B"], sensors=sensors, betas=betas,
                    metadata=meta.get("metadata", {}), resolved=resolved)


def write_fused_png(path: str | os.PathLike, fused: FusedMap) -> Path:
    """Write :meth:`landsight.fusion.fuse.FusedMap.preview` (H and B side by side) as PNG."""
    return write_png(path, fused.preview())


# --- elevation maps -------------------------------------------------------------------------
def write_elevation_map(path: str | os.PathLike, emap: ElevationMap, crs=None) -> Path:
    """Write the elevation as a float32 GeoTIFF with UNKNOWN cells as nodata (NaN).

    Through :func:`landsight.scenes.dem.save_geotiff`; ``crs`` as there (None for a local
    frame). Point counts and the filled mask are not written.
    """
    return save_geotiff(path, emap.elevation_m, emap.grid, nodata_mask=emap.unknown, crs=crs)


def read_elevation_map(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, GeoGrid]:
    """Read an elevation GeoTIFF (:func:`write_elevation_map`).

    Returns
    -------
    elevation_m : ndarray float32 (rows, cols)
        0 under ``unknown``.
    unknown : ndarray bool (rows, cols)
        Nodata or non-finite cells.
    grid : GeoGrid
        From the file's transform.
    """
    band, transform = read_geotiff(path)
    grid = GeoGrid.from_affine(transform, *band.shape)
    unknown = np.ma.getmaskarray(band) | ~np.isfinite(band.filled(0))
    elev = np.where(unknown, np.float32(0), band.filled(0)).astype(np.float32)
    return elev, unknown, grid


# --- GeoTIFF maps ---------------------------------------------------------------------------
def _ground_grid(grid: GeoGrid | ImageGrid, what: str) -> GeoGrid:
    """The map's ground grid; an image-space map has no affine transform."""
    if isinstance(grid, ImageGrid):
        raise InputError(what, "is in image space (no ground transform): only ground maps "
                               "are written as GeoTIFF")
    return grid


def _nan_where(band: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    return np.where(unknown, np.float32(np.nan), np.asarray(band, dtype=np.float32))


def write_hazard_geotiff(path: str | os.PathLike, hazard: HazardMap, crs=None) -> Path:
    """Write a ground hazard map's value (0-255) as a float32 GeoTIFF band, UNKNOWN as
    nodata (NaN); band description the sensor; ``crs`` a WKT, PROJ string or rasterio CRS
    (e.g. a DEM's ``metadata["crs_wkt"]``), None for a local frame.

    Raises
    ------
    InputError
        An image-space map (:class:`landsight.scenes.image_grid.ImageGrid`), or as
        :func:`landsight.core.geotiff.write_geotiff`.
    """
    grid = _ground_grid(hazard.grid, "hazard")
    return write_geotiff(path, _nan_where(hazard.value, hazard.unknown), grid.to_affine(),
                         crs=crs, nodata=float("nan"), description=hazard.sensor)


def write_fused_geotiff(path: str | os.PathLike, fused: FusedMap, crs=None) -> Path:
    """Write a fused map as a two-band float32 GeoTIFF: band 1 ``H`` (0-255), band 2 ``B``
    (certainty), UNKNOWN as nodata (NaN) in both; ``crs`` as in
    :func:`write_hazard_geotiff`.

    Raises
    ------
    InputError
        As :func:`write_hazard_geotiff`.
    """
    grid = _ground_grid(fused.grid, "fused")
    bands = np.stack([_nan_where(fused.hazard.value, fused.unknown),
                      _nan_where(fused.certainty, fused.unknown)])
    return write_geotiff_bands(path, bands, grid.to_affine(), crs=crs, nodata=float("nan"),
                               descriptions=("H", "B"))


def write_landable_geotiff(path: str | os.PathLike, landable: np.ndarray,
                           unknown: np.ndarray, grid: GeoGrid | ImageGrid, crs=None) -> Path:
    """Write a landable mask as a byte GeoTIFF: 255 landable, 0 not, :data:`TRUTH_TIF_NODATA`
    where ``unknown`` (the layout of ``truth.tif``, so the two compare cell by cell);
    ``crs`` as in :func:`write_hazard_geotiff`.

    Raises
    ------
    InputError
        An image-space grid.
    """
    grid = _ground_grid(grid, "landable")
    return write_truth_geotiff(path, landable, unknown, grid, crs=crs)


def write_truth_geotiff(path: str | os.PathLike, safe: np.ndarray, unknown: np.ndarray,
                        grid: GeoGrid, crs=None) -> Path:
    """Write a binary truth as a byte GeoTIFF: 255 safe, 0 unsafe, :data:`TRUTH_TIF_NODATA`
    where ``unknown``; ``safe`` and ``unknown`` bool arrays of ``grid.shape``, ``crs`` as
    in :func:`write_hazard_geotiff`."""
    return save_geotiff(path, np.where(safe, 255, 0), grid, nodata_mask=unknown, crs=crs,
                        dtype="uint8", nodata=TRUTH_TIF_NODATA)

"""``landsight hazard``: T-hazard maps of a DEM (and optionally an image of it).

Howard & Seraji 2004, sections II-B and II-C: the DEM gives the lidar/radar
T-hazard (local plane fit -> slope and roughness -> Table I); an image gives the
camera T-hazard (intensity standard deviation, eq. 1 -> camera rules).

``--image`` is a GeoTIFF with its own transform (in the DEM's CRS, sharing ground with
the DEM: another CRS or an image beside the DEM exits 2), or a
plain image (PNG/PGM/TIFF without georeferencing) taken to span the DEM's extent;
colour images are converted to gray, and a zero alpha channel is UNKNOWN. The camera
map is computed on the image's own pixels and resampled onto the DEM grid (area mean
where the image is finer, nearest cell otherwise).

Output: ``OUT/hazard.exr`` with channels exactly ``T``, ``slope_deg``, ``roughness_m``,
``unknown`` (1 = UNKNOWN), ``landable`` (1 where the map's calibrated landing decision,
recorded as ``metadata["decision"]``, lets the lander land; :mod:`landsight.hazard.landing`)
and, with an image, ``T_camera`` and ``intensity_std`` (NaN where the camera map is
UNKNOWN); the grid (origin, cell size, shape) and the run's parameters in the header (and
the DEM's CRS as ``metadata["crs_wkt"]``, when it has one). ``OUT/hazard.tif`` is T as a
float32 GeoTIFF with the DEM's CRS and transform, UNKNOWN as nodata (NaN);
``OUT/landable.tif`` the landable mask as bytes (255 landable, 0 not, 127 UNKNOWN).
``OUT/hazard.png`` is T in the paper's gray scale (255 light
= safe, UNKNOWN dim red), plus ``OUT/hazard_camera.png`` with an image. The last line
of stdout is one JSON summary. Bad input exits with code 2.

``--sensor lidar|radar --altitude M`` tags the DEM's map as that sensor's, measured from
``M`` metres (``hazard.exr`` then also has ``elevation_m``), so that ``landsight fuse``
takes it; with an image, ``OUT/hazard_camera.exr`` (channels ``T``, ``intensity_std``,
``elevation_m``, ``unknown``, ``landable``) is the camera's map, tagged ``camera``.
``--sensor camera`` makes ``hazard.exr`` (and its PNG and GeoTIFF) the camera's map
itself. The default ``--sensor dem`` tags neither (fuse refuses the map and says why).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.studies.cli.logs import get_logger
from landsight.studies.cli.options import add_lander_options
from landsight.studies.cli.output import result, say
from landsight.studies.cli.sections import add_config_option, fill, lander_from_args
from landsight.studies.config.options import HazardOptions
from landsight.studies.config.study import RulesConfig, SpacecraftConfig

log = get_logger(__name__)

PLAIN_IMAGE_SUFFIXES = (".png", ".pgm", ".ppm", ".pnm", ".jpg", ".jpeg", ".bmp")
#: ``--sensor`` values: "dem" leaves the maps untagged (fuse refuses them).
HAZARD_SENSORS = ("dem", "lidar", "radar", "camera")


def register(subparsers) -> None:
    p = subparsers.add_parser("hazard", help="T-hazard maps of a DEM (and an image)",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dem", required=True, metavar="PATH", help="elevation raster (GeoTIFF...)")
    p.add_argument("--image", default=None, metavar="PATH",
                   help="camera image: GeoTIFF, or PNG/PGM/TIFF spanning the DEM extent")
    # the lander's plate diameter is also the default window; its tilt limit and clearance
    # scale the rule sets
    add_lander_options(p, headings=False)
    add_config_option(p, "--window", HazardOptions, "window_m", "plane-fit and eq. 1 "
                      "window, metres: a lander footprint's", "M", "default: the footprint")
    p.add_argument("--roughness", default="max", choices=("max", "rms", "max_exact"),
                   help="roughness: largest residual (O(N), default), RMS, or exact largest")
    p.add_argument("--rules", default=None, metavar="PATH",
                   help="terrain rule base TOML, slope x roughness (default: shipped table1)")
    p.add_argument("--camera-rules", default=None, metavar="PATH",
                   help="camera terrain rule base TOML (default: shipped terrain rule base "
                        "camera)")
    p.add_argument("--sensor", default="dem", choices=HAZARD_SENSORS,
                   help="the sensor the maps stand for, so that landsight fuse takes them: "
                        "lidar or radar (the DEM is its elevation map; default rules the "
                        "study's for that sensor) or camera (hazard.exr is then the --image's "
                        "map); dem (default) tags none")
    add_config_option(p, "--altitude", SpacecraftConfig, "altitude_m",
                      "the sensor's distance to the surface when it measured, metres, "
                      "recorded for fuse's certainty rules", "M",
                      default="default: none recorded")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.set_defaults(func=run)


def _to_gray(data: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bands-last image -> (gray float64, UNKNOWN mask from alpha / non-finite)."""
    a = np.asarray(data)
    unknown = np.zeros(a.shape[:2], bool)
    if a.ndim == 3:
        if a.shape[2] in (2, 4):
            unknown |= a[:, :, -1] == 0
            a = a[:, :, :-1]
        a = a.astype(np.float64)
        # ITU-R BT.601 luma of RGB (bands in file order R, G, B); one band stays as it is
        a = a[:, :, 0] if a.shape[2] == 1 else a[:, :, :3] @ np.array([0.299, 0.587, 0.114])
    elif a.ndim != 2:
        raise InputError("--image", f"must be a 2-D image or bands-last, got shape {a.shape}")
    a = a.astype(np.float64)
    return a, unknown | ~np.isfinite(a)


def read_image(path: Path, dem_grid, dem_crs: str | None = None):
    """The image as ``(gray, unknown, grid)``: its own GeoTIFF grid, or the DEM's extent.

    A georeferenced image must be in the DEM's CRS (``dem_crs``, WKT; not checked where
    either has none) and share ground with the DEM (``dem_grid``); its coordinates are
    converted to metres from the CRS's linear unit, as the DEM's are.
    """
    from landsight.scenes.crs import crs_units
    from landsight.scenes.grid import GeoGrid

    if path.is_dir():
        raise InputError("--image", f"'{path}' is a folder, not an image file")
    if not path.is_file():
        raise InputError("--image", f"{path} does not exist")
    grid = None
    if path.suffix.lower() in PLAIN_IMAGE_SUFFIXES:
        import cv2

        data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if data is None:
            raise InputError("--image", f"{path} is not a readable image")
        if data.ndim == 3:  # OpenCV reads BGR(A): reorder to RGB(A)
            data = data[:, :, [2, 1, 0, 3][:data.shape[2]]] if data.shape[2] >= 3 else data
    else:
        import rasterio
        from rasterio.errors import RasterioIOError

        try:
            with rasterio.open(path) as ds:
                data = np.moveaxis(ds.read(), 0, -1)
                if data.shape[2] == 1:
                    data = data[:, :, 0]
                georef = ds.crs is not None or not ds.transform.is_identity
                if georef:
                    grid = GeoGrid.from_affine(ds.transform, ds.height, ds.width)
                    _check_image_crs(path, ds.crs, dem_crs)
                    f = 1.0 if ds.crs is None else crs_units(ds.crs).horizontal_m
                    if f != 1.0:  # the world frame is metres, as the DEM's
                        grid = GeoGrid(grid.origin_x_m * f, grid.origin_y_m * f,
                                       grid.cell_size_m * f, grid.rows, grid.cols)
                    _check_image_overlap(path, grid, dem_grid)
                nodata = ds.nodata
        except RasterioIOError as exc:
            raise InputError("--image", f"{path} is not a readable raster ({exc})") from None
        if nodata is not None and data.ndim == 2:
            data = np.where(data == nodata, np.nan, data.astype(np.float64))
    gray, unknown = _to_gray(data)
    if grid is None:
        rows, cols = gray.shape
        cx, cy = dem_grid.width_m / cols, dem_grid.height_m / rows
        if abs(cx - cy) > 0.01 * max(cx, cy):
            raise InputError("--image", f"a plain image spanning the DEM must have its aspect "
                                        f"ratio: pixels would be {cx:g} x {cy:g} m")
        grid = GeoGrid(dem_grid.origin_x_m, dem_grid.origin_y_m, 0.5 * (cx + cy), rows, cols)
    return gray, unknown, grid


def _check_image_crs(path: Path, crs, dem_crs: str | None) -> None:
    """A georeferenced image in another CRS than the DEM's would be overlaid at the wrong
    place (or on another body): refused, with both CRSs named."""
    from landsight.scenes.crs import crs_label, same_crs

    if crs is None or not dem_crs or same_crs(crs, dem_crs):
        return
    raise InputError("--image", f"{path} is in {crs_label(crs)}, the DEM in "
                                f"{crs_label(dem_crs)}: reproject the image onto the DEM's "
                                "CRS (e.g. gdalwarp -t_srs with the DEM's CRS)")


def _check_image_overlap(path: Path, grid, dem_grid) -> None:
    """An image that shares no ground with the DEM gives a camera map of UNKNOWN only."""
    ix0, iy0, ix1, iy1 = grid.bounds
    dx0, dy0, dx1, dy1 = dem_grid.bounds
    if ix0 < dx1 and dx0 < ix1 and iy0 < dy1 and dy0 < iy1:
        return
    raise InputError("--image", f"{path} (x {ix0:.6g}..{ix1:.6g} m, y {iy0:.6g}..{iy1:.6g} m) "
                                f"shares no ground with the DEM (x {dx0:.6g}..{dx1:.6g} m, y "
                                f"{dy0:.6g}..{dy1:.6g} m): give an image of the DEM's terrain")


#: Internal field -> the option a user of this command gave.
_OPTION_OF = {"window_m": "--window", "window_px": "--window", "intensity": "--image",
              "intensity_scale": "--image", "elevation_m": "--dem"}


def window_warning(window_cells: int, cell_size_m: float, wanted_m: float,
                   what: str) -> str | None:
    """Why the plane-fit window is wider than asked, or None where it is not.

    The window is an odd number of cells, at least 3: on a coarse DEM it can span more
    than the lander footprint (or ``--window``), by more than the one cell of rounding.
    """
    window_m = window_cells * cell_size_m
    if window_m <= wanted_m + cell_size_m:
        return None
    return (f"the plane-fit window is {window_cells} cells of {cell_size_m:g} m = "
            f"{window_m:g} m, wider than the {wanted_m:g} m {what} (an odd number of cells, "
            f"at least 3): slope and roughness describe a larger patch than the lander's")


def run(args) -> int:
    try:
        return _run(args)
    except InputError as exc:
        if exc.field in _OPTION_OF:
            raise InputError(_OPTION_OF[exc.field], exc.message) from None
        raise


def _run(args) -> int:
    from landsight.core.exr import write_exr
    from landsight.fusion.resample import resample_map
    from landsight.hazard.maps import HazardMap
    from landsight.hazard.rulebases import load_rule_base
    from landsight.hazard.thazard import (
        active_sensor_hazard,
        camera_hazard,
        default_intensity_scale,
    )
    from landsight.scenes.dem import dem_info, load_dem
    from landsight.studies.cli.options import HAZARD_BYTES_PER_CELL, require_memory
    from landsight.studies.products.mapfiles import (
        LANDABLE_CHANNEL,
        write_hazard_geotiff,
        write_hazard_png,
        write_landable_geotiff,
    )

    lander = lander_from_args(args)
    window = fill(HazardOptions, {"window_m": ("--window", args.window)}).window_m
    sensor = args.sensor
    altitude = (None if args.altitude is None else
                fill(SpacecraftConfig, {"altitude_m": ("--altitude", args.altitude)}).altitude_m)
    if sensor == "camera" and args.image is None:
        raise InputError("--sensor", "camera needs --image (the camera's map is the image's)")
    # options that would otherwise be silently ignored
    if args.camera_rules is not None and args.image is None:
        raise InputError("--camera-rules", "needs --image (the camera rules score an image; "
                                           "without one there is no camera map)")
    if altitude is not None and sensor == "dem":
        raise InputError("--altitude", "needs --sensor lidar, radar or camera (an untagged "
                                       "--sensor dem map records no altitude)")
    if Path(args.dem).is_file():  # a missing file is load_dem's one-line error
        info = dem_info(args.dem)  # the header only: refuse what would not fit, up front
        require_memory("--dem", HAZARD_BYTES_PER_CELL * info.cells,
                       f"the T-hazard maps of a {info.grid.rows} x {info.grid.cols} DEM")
    terrain = load_dem(args.dem)
    log.info("DEM %s: %d x %d cells of %g m", args.dem, *terrain.shape,
             terrain.grid.cell_size_m)
    grid = terrain.grid
    rules = None
    if args.rules is not None:
        rules = load_rule_base(Path(args.rules), lander=lander)
    elif sensor in ("lidar", "radar"):  # a study's default rule base for that sensor
        rules = getattr(RulesConfig(), sensor)
    # a DEM tagged lidar or radar is that sensor's map; the camera's map gets its own tag
    dem_sensor = sensor if sensor in ("lidar", "radar") else "dem"
    tags = {} if altitude is None else {"altitude_m": altitude}
    dem_map = active_sensor_hazard(terrain.elevation_m, terrain.nodata_mask, grid, lander=lander,
                                 rule_base=rules, window_m=window, roughness=args.roughness,
                                 sensor=dem_sensor)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"'{out}' exists and is not a folder")
    why = window_warning(dem_map.metadata["window_cells"], grid.cell_size_m,
                         window or lander.footprint_m,
                         "lander footprint" if window is None else "--window")
    if why:
        log.warning("%s", why)
    channels = {"T": dem_map.value, "slope_deg": dem_map.layers["slope_deg"],
                "roughness_m": dem_map.layers["roughness_m"],
                "unknown": dem_map.unknown.astype(np.float32),
                LANDABLE_CHANNEL: dem_map.landable().astype(np.float32)}
    elevation = np.where(terrain.nodata_mask, np.nan, terrain.elevation_m).astype(np.float32)
    if dem_sensor != "dem":  # what a sensor's map carries in a study (fuse's ground height)
        channels["elevation_m"] = elevation
    meta = {"grid": grid.to_dict(), "sensor": dem_sensor, "value_channel": "T",
            "metadata": dict(dem_map.metadata, dem=str(args.dem), **tags)}
    crs = terrain.metadata.get("crs_wkt") or None
    if crs:  # travels with hazard.exr, so that `landsight fuse` georeferences fused.tif
        meta["metadata"]["crs_wkt"] = crs
    summary = {"exr": str(out / "hazard.exr"), "png": str(out / "hazard.png"),
               "tif": str(out / "hazard.tif"), "landable_tif": str(out / "landable.tif"),
               "rows": grid.rows, "cols": grid.cols, "cell_size_m": grid.cell_size_m,
               "coverage": dem_map.coverage,
               "n_no_rule_fired": dem_map.metadata["n_no_rule_fired"],
               "mean_T": (float(dem_map.value[dem_map.known].mean()) if dem_map.known.any()
                          else None)}
    if args.image is not None:
        gray, unk, img_grid = read_image(Path(args.image), grid, crs)
        scale = default_intensity_scale(gray, unk)
        cam_rules = (load_rule_base(Path(args.camera_rules), lander=lander, intensity_scale=scale)
                     if args.camera_rules else None)
        cam = camera_hazard(gray, img_grid, unknown=unk, window_m=window or lander.footprint_m,
                            rule_base=cam_rules, lander=lander, intensity_scale=scale,
                            keep_strengths=False)
        method = "area" if img_grid.cell_size_m < grid.cell_size_m else "nearest"
        on_dem = resample_map(cam, grid, method=method, layers=["intensity_std"])
        t_cam = np.where(on_dem.unknown, np.nan, on_dem.value).astype(np.float32)
        std = np.where(on_dem.unknown, np.nan, on_dem.layers["intensity_std"]).astype(np.float32)
        channels["T_camera"] = t_cam
        channels["intensity_std"] = std
        meta["camera"] = dict(cam.metadata, image=str(args.image), image_grid=img_grid.to_dict(),
                              resample=method)
        summary["camera_coverage"] = on_dem.coverage
        # the camera's own map, tagged, for fuse (hazard.exr itself with --sensor camera)
        camera_channels = {"T": t_cam, "intensity_std": std, "elevation_m": elevation,
                           "unknown": on_dem.unknown.astype(np.float32)}
        camera_meta = {"grid": grid.to_dict(), "sensor": "camera", "value_channel": "T",
                       "metadata": dict(meta["camera"], dem=str(args.dem), **tags)}
        if crs:
            camera_meta["metadata"]["crs_wkt"] = crs
        camera_map = HazardMap(value=np.where(on_dem.unknown, 0, on_dem.value), grid=grid,
                               unknown=on_dem.unknown, sensor="camera",
                               metadata=camera_meta["metadata"])
        camera_channels[LANDABLE_CHANNEL] = camera_map.landable().astype(np.float32)
        if sensor == "camera":
            channels, meta = camera_channels, camera_meta
            summary.update(coverage=on_dem.coverage, mean_T=float(
                on_dem.value[on_dem.known].mean()) if on_dem.known.any() else None)
        else:
            summary["exr_camera"] = str(out / "hazard_camera.exr")
            summary["png_camera"] = str(out / "hazard_camera.png")
    # hazard.exr's map: the DEM's, or with --sensor camera the image's
    main_map = camera_map if sensor == "camera" else dem_map
    out.mkdir(parents=True, exist_ok=True)  # only now: a failed command creates nothing
    write_exr(out / "hazard.exr", channels, meta)
    write_hazard_png(out / "hazard.png", main_map)
    write_hazard_geotiff(out / "hazard.tif", main_map, crs=crs)
    write_landable_geotiff(out / "landable.tif", main_map.landable(), main_map.unknown, grid,
                           crs=crs)
    if args.image is not None and sensor != "camera":
        write_exr(out / "hazard_camera.exr", camera_channels, camera_meta)
        write_hazard_png(out / "hazard_camera.png", camera_map, title="camera T-hazard")
    say(args, f"landsight hazard: {grid.rows} x {grid.cols} cells of {grid.cell_size_m:g} m, "
              f"coverage {main_map.coverage:.1%} -> {out / 'hazard.exr'}")
    result(args, summary)
    return 0

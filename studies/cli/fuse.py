"""``landsight fuse``: fuse the sensors' T-hazard maps of one frame.

Input files: in every ``DIR`` given, each ``*.exr`` whose landsight header has a
``grid`` and a ``sensor`` (as :func:`landsight.studies.products.mapfiles.write_hazard_map` records
them, e.g.
``camera.hazard.exr``, ``lidar.hazard.exr``, ``radar.hazard.exr``) is one sensor's map;
files whose sensor is ``fused``, ``truth`` or ``unknown`` and files without a grid (raw
frames, scans) are skipped. Two maps of the same sensor are an error.

A map is on the ground (world grid) unless its header's grid is an image grid
(:class:`landsight.scenes.image_grid.ImageGrid`: ``"kind": "image"`` with the sensor's
``intrinsics`` and ``sensor_pose``; files of earlier versions said ``"frame": "image"``
in their metadata). An image-space map is projected onto the ground plane the active
sensors measured (median of their ``elevation_m`` layers), or else
``sensor_pose.z_m - altitude``.

A study sample's folder (``samples/<id>/``, with its ``record.json``) fuses as it is:
the sample's altitude, sun, certainty rule family and fusion settings (eq. 5 form,
placement, resampling, common cell size) fill what the options and the maps' headers
leave open, so that it reproduces the sample's own ``fused.exr``.

Certainty rules: ``--certainty-rules paper`` (the paper's altitude rules, one set per
sensor) or ``sun-aware`` (the camera's set depends on ``--sun-elevation`` and the local
incidence: a layer ``incidence_deg`` of the camera map where it has one, else computed
from ``--sun-elevation``, ``--sun-azimuth`` and the slopes of the ground maps'
``elevation_m`` layers, the finest first (the lidar's, then the radar's); flat ground
where none knows the slope). A sensor without a shipped set (a fourth sensor) names its
TOML file with ``--sensor-rules NAME=PATH``.

The lander's footprint (the sample's lander, else the one the ground maps record) scales
each sensor's certainty by how much of its cell the lander covers, and only cells a
sensor that resolves the lander saw can be landable
(:func:`landsight.fusion.multisensor.fuse_sensors`).

Output: ``OUT/fused.exr`` (channels ``H``, ``B``, ``unknown``, ``landable`` (the fused
decision, what ``select`` qualifies), ``resolved`` and each sensor's certainty
``B.<sensor>``; grid in the header), ``OUT/landable.tif`` (bytes: 255 landable, 0 not,
127 UNKNOWN), ``OUT/fused.tif`` (a float32 GeoTIFF, bands ``H``
and ``B``, UNKNOWN as nodata NaN, with the CRS of the first input map that records one as
``metadata["crs_wkt"]``, as ``landsight hazard`` does, normalised to east/north metre axes)
and ``OUT/fused.png`` (H and B side by side); the last line of stdout is one JSON object.
Bad input exits with code 2: among it maps in different CRSs (or on different bodies).

``--like DEM`` puts the fused grid on the DEM's lattice: its origin on a DEM cell corner,
its cell size the common one rounded to a whole number of DEM cells (at least one), its
extent holding every map; the DEM's CRS must be the maps'. Maps made from that DEM then
fuse onto its own cells, so that ``fused.tif`` overlays it cell for cell.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.crs import normalised_wkt
from landsight.studies.cli.fields import model_default_text
from landsight.studies.cli.logs import get_logger
from landsight.studies.cli.output import result, say
from landsight.studies.cli.renamed import add_removed_option
from landsight.studies.cli.sections import add_config_option, fill
from landsight.studies.config.study import FusionConfig, RulesConfig, SpacecraftConfig, SunConfig

SKIPPED_SENSORS = ("fused", "truth", "unknown", "")

log = get_logger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser("fuse", help="fuse the T-hazard maps of one frame",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dirs", nargs="+", metavar="DIR", help="folders holding *.exr hazard maps")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default: the first DIR)")
    add_config_option(p, "--altitude", SpacecraftConfig, "altitude_m",
                      "spacecraft distance to the surface, metres", "M",
                      default="default: each map's metadata altitude_m")
    add_config_option(p, "--certainty-rules", RulesConfig, "certainty",
                      "certainty rule family", choices=_choices(RulesConfig, "certainty"),
                      default=_or_sample(RulesConfig, "certainty"))
    add_config_option(p, "--sun-elevation", SunConfig, "elevation_deg",
                      "sun elevation, degrees (needed by sun-aware)", "DEG",
                      default="default: the study sample's")
    add_config_option(p, "--sun-azimuth", SunConfig, "azimuth_deg",
                      "sun azimuth, degrees clockwise from north (used by sun-aware)", "DEG")
    p.add_argument("--sensor-rules", action="append", default=[], metavar="NAME=PATH",
                   help="certainty rules TOML of a sensor (repeatable)")
    add_config_option(p, "--form", RulesConfig, "fusion_form",
                      "eq. 5: set of largest degree (literal) or every set",
                      choices=_choices(RulesConfig, "fusion_form"),
                      default=_or_sample(RulesConfig, "fusion_form"))
    add_config_option(p, "--placement", FusionConfig, "placement",
                      "data transformation: full pose (general) or the paper's eqs. 2-4 "
                      "(nadir)", choices=_choices(FusionConfig, "placement"),
                      default=_or_sample(FusionConfig, "placement"))
    add_config_option(p, "--resample", FusionConfig, "resample",
                      "resampling onto the common grid",
                      choices=_choices(FusionConfig, "resample"),
                      default=_or_sample(FusionConfig, "resample"))
    p.add_argument("--allow-disjoint", action="store_true",
                   help="fuse ground maps that share no ground (default: exit 2, the common "
                        "grid would be mostly empty)")
    p.add_argument("--like", default=None, metavar="DEM",
                   help="put the fused grid on this raster's lattice (its cell corners; the "
                        "cell size a whole multiple of its cells) and check its CRS is the "
                        "maps'; e.g. the DEM the maps came from")
    # not a study's 1 m: the paper's choice (fusion.cell_size_m = none), for maps of any cell
    add_config_option(p, "--grid-cell-size", FusionConfig, "cell_size_m",
                      "common grid cell size, metres", "M", dest="grid_cell_size",
                      default="default: the coarsest map's, or a study sample's own")
    add_removed_option(p, "--cell-size", "--grid-cell-size")
    p.set_defaults(func=run)


def _choices(section, key: str) -> tuple:
    """The values a ``Literal`` field of ``section`` allows."""
    return section.model_fields[key].annotation.__args__


def _default(section, key: str):
    return section.model_fields[key].get_default(call_default_factory=True)


def _or_sample(section, key: str) -> str:
    """``--help``'s default of an option a study sample's folder also sets: the study's
    default, or the sample's own value."""
    return f"{model_default_text(section, key)}, or a study sample's own"


#: Options a study's [rules] and [fusion] sections hold -> (section, key): a study
#: sample's folder fills those not given, else the section's default (key None: no
#: default, the coarsest map's cell).
_SAMPLE_KEYS = {"certainty_rules": (RulesConfig, "certainty"),
                "form": (RulesConfig, "fusion_form"),
                "placement": (FusionConfig, "placement"),
                "resample": (FusionConfig, "resample"),
                "grid_cell_size": (FusionConfig, None)}


def find_maps(dirs) -> list[Path]:
    """The sensor hazard map files in ``dirs`` (see the module docstring)."""
    from landsight.core.exr import read_exr

    found = []
    for d in dirs:
        d = Path(d)
        if not d.is_dir():
            raise InputError("DIR", f"{d} is not a folder")
        for f in sorted(d.glob("*.exr")):
            _, meta = read_exr(f)
            if "grid" in meta and meta.get("sensor", "") not in SKIPPED_SENSORS:
                found.append(f)
    return found


def sample_settings(dirs) -> dict:
    """What a study sample's ``record.json`` (in one of ``dirs``) says about the frame:
    ``altitude_m``, ``sun_elevation_deg``, ``sun_azimuth_deg``, ``certainty_rules``, the
    lander's ``footprint_m`` and the fusion's ``form``, ``placement``, ``resample`` and
    ``grid_cell_size`` (empty where no folder is a sample's)."""
    from landsight.studies.products.store import read_json

    for d in dirs:
        record = Path(d) / "record.json"
        if not record.is_file():
            continue
        config = read_json(record).get("config", {})
        craft, sun = config.get("spacecraft", {}), config.get("sun", {})
        fusion, rules = config.get("fusion", {}), config.get("rules", {})
        from landsight.studies.report.results import lander_footprint_m

        found = {"altitude_m": craft.get("altitude_m"),
                 "footprint_m": lander_footprint_m(config),
                 "sun_elevation_deg": sun.get("elevation_deg"),
                 "sun_azimuth_deg": sun.get("azimuth_deg"),
                 "certainty_rules": rules.get("certainty"), "form": rules.get("fusion_form"),
                 "placement": fusion.get("placement"), "resample": fusion.get("resample"),
                 "grid_cell_size": fusion.get("cell_size_m")}
        return {k: v for k, v in found.items() if v is not None}
    return {}


def _sensor_rules(items) -> dict:
    out = {}
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not name or not path.endswith(".toml"):
            raise InputError("--sensor-rules", f"must be NAME=PATH.toml, got {item!r}")
        out[name] = path
    return out


def _check_overlap(maps) -> None:
    """Ground maps whose extents do not meet would span a mostly empty common grid."""
    for i, (fa, a) in enumerate(maps):
        others = [b for j, (_, b) in enumerate(maps) if j != i]
        if not others:
            return
        ax0, ay0, ax1, ay1 = a.grid.bounds
        meets = any(ax0 < b.grid.bounds[2] and b.grid.bounds[0] < ax1 and
                    ay0 < b.grid.bounds[3] and b.grid.bounds[1] < ay1 for b in others)
        if not meets:
            raise InputError("DIR", f"{fa} ({a.sensor}, x {ax0:g}..{ax1:g} m, y {ay0:g}..{ay1:g}"
                                    " m) shares no ground with the other maps; "
                                    "--allow-disjoint fuses them anyway")


def _check_crs(crss) -> None:
    """Maps in different CRSs (or on different bodies) would be overlaid by their numbers
    alone: refused, naming both files, their CRSs and the bodies their radii give."""
    from landsight.scenes.body import body_of_radius, crs_radius_m
    from landsight.scenes.crs import crs_label, same_crs

    known = [(f, c) for f, c in crss if c]
    for f, c in known[1:]:
        f0, c0 = known[0]
        if same_crs(c, c0):
            continue
        bodies = []
        for crs in (c, c0):
            radius = crs_radius_m(crs)
            body = None if radius is None else body_of_radius(radius)
            bodies.append("" if body is None else f" ({body.name})")
        raise InputError("DIR", f"{f} is in {crs_label(c)}{bodies[0]}, {f0} in "
                                f"{crs_label(c0)}{bodies[1]}: fuse maps of one terrain, in "
                                "one CRS")


def _like_grid(path: str, crs):
    """The grid of ``--like`` (a raster read to its header, in metres) after checking that
    its CRS is the maps' ``crs`` (WKT, or None)."""
    from landsight.scenes.crs import crs_label, same_crs
    from landsight.scenes.dem import dem_info

    try:
        info = dem_info(path)
    except InputError as exc:
        raise InputError("--like", exc.message) from None
    if crs and info.crs_wkt and not same_crs(info.crs_wkt, crs):
        raise InputError("--like", f"{path} is in {crs_label(info.crs_wkt)}, the maps in "
                                   f"{crs_label(crs)}: give the DEM the maps came from")
    return info.grid


def run(args) -> int:
    from landsight.fusion.multisensor import fuse_sensors
    from landsight.fusion.sensors import SensorMapInput
    from landsight.scenes.image_grid import ImageGrid
    from landsight.scenes.pose import Pose
    from landsight.studies.products.mapfiles import (
        read_hazard_map,
        write_fused_geotiff,
        write_fused_map,
        write_fused_png,
        write_landable_geotiff,
    )
    from landsight.studies.sensors import certainty_rules_for

    # a study sample's folder: its record fills what the options and the maps leave open
    sample = sample_settings(args.dirs)
    for key, (section, field) in _SAMPLE_KEYS.items():
        if getattr(args, key) is None:
            setattr(args, key, sample.get(key, field and _default(section, field)))
    if args.sun_elevation is None and "sun_elevation_deg" in sample:
        args.sun_elevation = sample["sun_elevation_deg"]
        if args.sun_azimuth is None:
            args.sun_azimuth = sample.get("sun_azimuth_deg")
    # the values a study also has are checked by its sections, with the same ranges
    altitude = (None if args.altitude is None else fill(
        SpacecraftConfig, {"altitude_m": ("--altitude", args.altitude)}).altitude_m)
    sun_cfg = fill(SunConfig, {"elevation_deg": ("--sun-elevation", args.sun_elevation),
                               "azimuth_deg": ("--sun-azimuth", args.sun_azimuth)})
    sun = None if args.sun_elevation is None else sun_cfg.elevation_deg
    if args.certainty_rules == "sun-aware" and sun is None:
        raise InputError("--sun-elevation", "is required with --certainty-rules sun-aware")
    # a study's fusion.cell_size_m range: NaN, inf and 1e308 (a 1 x 1 grid) are refused
    cell = (None if args.grid_cell_size is None else fill(
        FusionConfig, {"cell_size_m": ("--grid-cell-size", args.grid_cell_size)}).cell_size_m)
    extra_rules = _sensor_rules(args.sensor_rules)
    out = Path(args.out) if args.out else Path(args.dirs[0])
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"'{out}' exists and is not a folder")

    files = find_maps(args.dirs)
    if not files:
        raise InputError("DIR", f"no sensor hazard maps (*.exr with a grid and a sensor) in "
                                f"{', '.join(args.dirs)}")
    sensors = []
    elevations = []
    crs = None
    crss = []
    image_grounds = []
    for f in files:
        hm = read_hazard_map(f)
        meta = hm.metadata
        crss.append((f, meta.get("crs_wkt") or None))
        crs = crs or meta.get("crs_wkt") or None
        if any(s.name == hm.sensor for s in sensors):
            raise InputError(str(f), f"a second map of sensor {hm.sensor!r}")
        alt = altitude if altitude is not None else meta.get("altitude_m",
                                                             sample.get("altitude_m"))
        if alt is None:
            raise InputError("--altitude", f"required: {f} has no altitude_m in its metadata "
                                           "(landsight hazard --altitude records it)")
        alt = fill(SpacecraftConfig, {"altitude_m": ("--altitude", alt)}).altitude_m
        if hm.sensor == "dem" and "dem" not in extra_rules:
            raise InputError(str(f), "is a DEM's T-hazard map without a sensor: make it with "
                                     "landsight hazard --sensor lidar|radar|camera --altitude "
                                     "M (or give --sensor-rules dem=PATH)")
        # a plugin sensor's maps fuse with its own certainty rules, as in a study
        rules = extra_rules.get(hm.sensor) or certainty_rules_for(hm.sensor,
                                                                  args.certainty_rules)
        context = ({"sun_elevation_deg": sun, "sun_azimuth_deg": sun_cfg.azimuth_deg}
                   if sun is not None else {})
        if isinstance(hm.grid, ImageGrid):
            pose = hm.grid.sensor_pose
            image_grounds.append(pose.z_m - alt)
            sensors.append(SensorMapInput(hm.sensor, hm, pose, altitude_m=alt,
                                          certainty_rules=rules, context=context))
        else:
            if "elevation_m" in hm.layers:
                layer = np.asarray(hm.layers["elevation_m"], dtype=np.float64)
                ok = hm.known & np.isfinite(layer)
                elevations.append(layer[ok])
            cx, cy = hm.grid.center_m
            sensors.append(SensorMapInput(hm.sensor, hm, Pose(cx, cy, alt), altitude_m=alt,
                                          certainty_rules=rules, context=context))
    _check_crs(crss)
    like = None if args.like is None else _like_grid(args.like, crs)
    ground_maps = [(f, s.hazard) for f, s in zip(files, sensors, strict=True)
                   if not s.in_image_space]
    if not args.allow_disjoint:
        _check_overlap(ground_maps)
    if cell is not None and ground_maps:
        from landsight.studies.config.sizes import fused_grid_bytes, require_memory

        b = np.array([m.grid.bounds for _, m in ground_maps])
        w, h = b[:, 2].max() - b[:, 0].min(), b[:, 3].max() - b[:, 1].min()
        require_memory("--grid-cell-size", fused_grid_bytes(w, h, cell, len(sensors)),
                       f"a common grid of {w:.4g} x {h:.4g} m at {cell:g} m")
    ground = None
    if any(s.in_image_space for s in sensors):
        samples = np.concatenate(elevations) if elevations else np.array([])
        ground = float(np.median(samples)) if samples.size else float(np.median(image_grounds))
    # the lander the maps were made for: its footprint weighs coarse cells down
    footprint = sample.get("footprint_m") or next(
        (s.hazard.metadata["lander"]["footprint_m"] for s in sensors
         if isinstance(s.hazard.metadata.get("lander"), dict)), None)
    fm = fuse_sensors(sensors, form=args.form, placement=args.placement, methods=args.resample,
                      cell_size_m=cell, ground_z_m=ground, footprint_m=footprint, like=like)
    if like is not None and cell is not None and fm.grid.cell_size_m != cell:
        log.warning("--grid-cell-size %g m is not a whole number of --like's %g m cells: the "
                    "fused cells are %g m", cell, like.cell_size_m, fm.grid.cell_size_m)
    out.mkdir(parents=True, exist_ok=True)
    # the CRS written: east/north metre axes, so that PROJ and GIS tools transform it
    crs = normalised_wkt(crs) or None
    if crs:
        fm.metadata["crs_wkt"] = crs
    exr = write_fused_map(out / "fused.exr", fm)
    tif = write_fused_geotiff(out / "fused.tif", fm, crs=crs)
    png = write_fused_png(out / "fused.png", fm)
    land_tif = write_landable_geotiff(out / "landable.tif", fm.landable(), fm.unknown, fm.grid,
                                      crs=crs)
    known = fm.hazard.known
    summary = {"fused": str(exr), "png": str(png), "tif": str(tif),
               "landable_tif": str(land_tif), "sensors": list(fm.sensors),
               "inputs": [str(f) for f in files], "grid": fm.grid.to_dict(),
               "coverage": float(known.mean()),
               "mean_certainty": float(fm.certainty[known].mean()) if known.any() else 0.0,
               "certainty_rules": fm.metadata["certainty_rules"],
               **{k: fm.metadata[k] for k in ("incidence_source", "incidence_share")
                  if k in fm.metadata}}
    say(args, f"fused {len(files)} maps ({', '.join(fm.sensors)}) onto {fm.grid.rows} x "
              f"{fm.grid.cols} cells of {fm.grid.cell_size_m:g} m -> {exr}")
    result(args, summary)
    return 0

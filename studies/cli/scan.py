"""``landsight scan lidar|radar``: one range scan of a terrain, as a one-sample study.

The options fill the sections of a study with the sensor alone (:func:`study_config`),
and the scan is that study's only sample (:mod:`landsight.studies.cli.sample`): the same
world, pose, seeds, sensor object and writer as ``landsight run``, so ``DIR/lidar.exr``
(or ``radar.exr``; the :mod:`landsight.renderers.scan` product), ``DIR/lidar_elevation.tif``
(the scan's points gridded by :mod:`landsight.hazard.elevation_map`; a float32 GeoTIFF
with UNKNOWN cells as nodata) and ``DIR/lidar_hazard.exr`` (its T-hazard map) are
bit-identical to a study sample's with the same settings. Geometry only: the sun does not
matter; the body (``--body``, else the DEM's CRS radius, else mars) is recorded.

The terrain is procedural (``--terrain``, :func:`landsight.scenes.procedural.generate`) or a
real DEM (``--dem``, :func:`landsight.scenes.dem.load_dem`). The sensor sits
``--altitude`` metres above the terrain's median elevation, over ``--x``/``--y`` (metres
from the terrain's centre, or in the CRS with ``--coordinates world``); a DEM of more than
4096^2 posts is read by window as a study reads it (``--dem-read``). The map's cell
defaults to the beams' spacing on the ground, at least the terrain's cell
(:func:`landsight.studies.sensors.beam.elevation_cell_m`). Defaults are the study's
(docs/method.md Table II where it has a value, else this project's choices; see
:mod:`landsight.renderers.lidar`, :mod:`landsight.renderers.radar`).

Every option is checked before anything is written: bad input is one line on stderr
naming the option and its allowed range, exit code 2, and ``--out`` is not created; so is
a pose whose footprint misses the terrain. An altitude outside the sensor's range window
is not an error: the scan has no return, the map is UNKNOWN, and a warning says so.
"""

from __future__ import annotations

import argparse
import math

from landsight.core.errors import InputError
from landsight.renderers.beam_sensor import FIELD_RANGES as BEAM_RANGES
from landsight.renderers.ray_budget import BEAM_RAY_BYTES
from landsight.studies.cli.logs import get_logger
from landsight.studies.cli.options import (
    SCENE_BYTES_PER_CELL,
    THREADS_RANGE,
    add_body_option,
    add_dem_read_option,
    add_terrain_options,
    require_memory,
)
from landsight.studies.cli.renamed import add_removed_option
from landsight.studies.cli.sections import (
    add_config_flag,
    add_config_option,
    fill,
    option_value,
    terrain_section,
    threads_option,
)
from landsight.studies.config import build
from landsight.studies.config.body_defaults import body_for
from landsight.studies.config.options import ScanOptions
from landsight.studies.config.sizes import elevation_map_bytes
from landsight.studies.config.study import (
    LidarConfig,
    RadarConfig,
    SensorsConfig,
    SpacecraftConfig,
    StudyConfig,
    SurfaceConfig,
)
from landsight.studies.config.validation import allowed_interval
from landsight.studies.sensors.beam import elevation_cell_m

log = get_logger(__name__)


SENSORS = ("lidar", "radar")
#: Model field -> CLI option, for error messages.
_OPTION_OF = {"rows": "--beams", "cols": "--beams", "fov_x_deg": "--fov-deg",
              "fov_y_deg": "--fov-deg", "divergence_mrad": "--divergence-mrad",
              "beamwidth_deg": "--beamwidth-deg", "subrays": "--subrays",
              "noise_m": "--noise-m", "noise_range_frac": "--noise-range-frac",
              "range_resolution_m": "--range-resolution-m", "range_mode": "--range-mode",
              "jitter_deg": "--jitter-deg",
              "max_incidence_deg": "--max-incidence-deg", "seed": "--seed"}


def _common_options(p: argparse.ArgumentParser, sensor: str) -> None:
    t = p.add_argument_group("terrain")
    add_terrain_options(t, seed_option="--terrain-seed", old_cell_size=False)
    add_dem_read_option(t)
    add_body_option(t)
    add_config_option(t, "--normals", SurfaceConfig, "normals",
                      "shading normals of the mesh: smooth or faceted (the range and the "
                      "return power use the geometric face normal either way)",
                      "smooth|faceted")
    t.add_argument("--albedo", default=None, metavar="A|PATH",
                   help="surface albedo the return power scales with: a number in "
                        f"{allowed_interval(SurfaceConfig, ['albedo'])} (default "
                        f"{SurfaceConfig.model_fields['albedo'].default:g}), or PATH of a "
                        "one-band albedo raster in the DEM's "
                        "CRS, resampled onto its grid (as render's --albedo)")
    s = p.add_argument_group("pose")
    add_config_option(s, "--altitude", SpacecraftConfig, "altitude_m",
                      "sensor height above the terrain's median elevation, metres", "M")
    add_config_option(s, "--coordinates", StudyConfig, "coordinates",
                      "what --x and --y are measured from: the terrain's centre or the world "
                      "origin of its CRS (the study's coordinates key)",
                      choices=("terrain", "world"))
    for axis, where in (("x", "east"), ("y", "north")):  # on the body's map
        add_config_option(s, f"--{axis}", SpacecraftConfig, f"{axis}_m",
                          f"sensor {axis} ({where}) on the body's map, metres, from what "
                          "--coordinates says", "M")
    for name in ("roll", "pitch", "yaw"):
        add_config_option(s, f"--{name}", SpacecraftConfig, f"{name}_deg",
                          f"sensor {name}, degrees; all three 0: nadir, north up", "DEG")
    # the study's attitude jitter: the beam model's jitter_deg, the same range
    add_config_option(s, "--jitter-deg", SpacecraftConfig, "attitude_jitter_deg",
                      "per-frame attitude noise sigma on roll, pitch, yaw, degrees", "DEG")
    m = p.add_argument_group("sensor")
    section = LidarConfig if sensor == "lidar" else RadarConfig
    add_config_option(m, "--beams", section, "beams", "beams per side, or rows x cols (RxC, "
                      "each in the same range)", "N|RxC")
    add_config_option(m, "--fov-deg", section, "fov_deg", "full field of view, degrees",
                      "DEG", default="default: beams x beam width")
    if sensor == "lidar":
        add_config_option(m, "--divergence-mrad", section, "divergence_mrad",
                          "full 1/e^2 beam divergence, mrad", "MRAD")
    else:
        add_config_option(m, "--beamwidth-deg", section, "beamwidth_deg",
                          "full half-power beamwidth, degrees", "DEG")
    add_config_option(m, "--subrays", section, "subrays", "sub-rays per beam, at most "
                      "2^32 - 1 rays in all (one Dr.Jit launch)", "K")
    add_config_option(m, "--noise-m", section, "noise_m", "range noise sigma, metres", "M")
    add_config_option(m, "--range-mode", section, "range_mode", "beam range estimator",
                      choices=section.model_fields["range_mode"].annotation.__args__,
                      dest="range_mode")
    add_removed_option(m, "--return-mode", "--range-mode")
    add_config_option(m, "--seed", StudyConfig, "seed", "the study's seed: the sensor "
                      "noise's and jitter's random numbers (a sample's, as in landsight "
                      "run), and the terrain's unless --terrain-seed", "N")
    e = p.add_argument_group("elevation map")
    add_config_option(e, "--map-cell-size", section, "cell_size_m",
                      "elevation map cell size, metres", "M", dest="map_cell_size",
                      default="default: the beams' spacing on the ground, at least the "
                              "terrain's cell, as in a study")
    add_removed_option(e, "--cell-size", "--map-cell-size")
    add_config_option(e, "--reducer", section, "reducer", "per-cell combination of points",
                      choices=("mean", "min", "max"))
    add_config_flag(e, "--fill-holes", section, "fill_holes",
                    "fill enclosed UNKNOWN holes (marked as filled)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--variant", default=argparse.SUPPRESS,
                   help="Mitsuba variant (cuda_ad_rgb, llvm_ad_rgb)")
    p.add_argument("--threads", default=argparse.SUPPRESS, metavar="N",
                   help=f"ray-casting worker threads, {THREADS_RANGE.describe()}")
    p.set_defaults(func=_run, sensor=sensor)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scan", help="one lidar or radar range scan (EXR) and elevation map "
                                    "(GeoTIFF)",
                       description="Ray-cast one lidar or radar frame of a terrain into "
                                   "DIR/<sensor>.exr and grid its points into "
                                   "DIR/elevation.tif.")
    sensors = p.add_subparsers(dest="sensor_command", metavar="SENSOR", required=True)
    _common_options(sensors.add_parser("lidar", help="flash lidar (128 x 128 beams)"), "lidar")
    _common_options(sensors.add_parser("radar", help="radar (8 x 8 wide beams)"), "radar")


# --- option checks ------------------------------------------------------------------------
def _beams(value: str | None) -> int | list[int] | None:
    """``--beams N`` or ``RxC`` as the section's ``beams``: ``N`` or ``[R, C]`` (None when
    not given)."""
    if value is None:
        return None
    parts = [option_value(v, "--beams") for v in str(value).lower().split("x")]
    # "3x", "x3", "3.5": not whole numbers on either side of the x
    if len(parts) not in (1, 2) or not all(isinstance(v, int) for v in parts):
        raise InputError("--beams", f"must be N or ROWSxCOLS, integers in "
                                    f"{BEAM_RANGES['rows'].describe()}, got {value!r}")
    beams = fill(ScanOptions, {"rows": ("--beams", parts[0]), "cols": ("--beams", parts[-1])})
    return beams.rows if len(parts) == 1 else [beams.rows, beams.cols]


#: The study keys of a scan's run errors (a footprint off the terrain) -> its options.
COMMAND_KEYS = {"spacecraft.x_m": "--x/--y/--altitude/--roll/--pitch/--yaw",
                "surface.albedo_map": "--albedo",
                **dict.fromkeys(SENSORS, "--x/--y/--altitude/--roll/--pitch/--yaw")}


def study_config(args: argparse.Namespace) -> StudyConfig:
    """The one-sample study the options describe: the sensor alone over the terrain, every
    option a key of its section (``terrain``, ``surface``, ``spacecraft``,
    ``sensors.<sensor>``, the study's ``seed``, ``coordinates`` and ``body``), validated
    there. Touches neither the disk (but a DEM's header, for its body) nor Mitsuba.
    """
    sensor = args.sensor
    craft = fill(SpacecraftConfig, {"altitude_m": ("--altitude", args.altitude),
                                    "x_m": ("--x", args.x), "y_m": ("--y", args.y),
                                    "roll_deg": ("--roll", args.roll),
                                    "pitch_deg": ("--pitch", args.pitch),
                                    "yaw_deg": ("--yaw", args.yaw),
                                    "attitude_jitter_deg": ("--jitter-deg", args.jitter_deg)})
    keys = {"fov_deg": ("--fov-deg", args.fov_deg), "subrays": ("--subrays", args.subrays),
            "noise_m": ("--noise-m", args.noise_m), "range_mode": ("--range-mode",
                                                                   args.range_mode),
            "cell_size_m": ("--map-cell-size", args.map_cell_size),
            "reducer": ("--reducer", args.reducer),
            "fill_holes": ("--fill-holes", bool(args.fill_holes) or None),
            "beams": ("--beams", _beams(args.beams))}
    if sensor == "lidar":
        keys["divergence_mrad"] = ("--divergence-mrad", args.divergence_mrad)
        section = fill(LidarConfig, keys)
    else:
        keys["beamwidth_deg"] = ("--beamwidth-deg", args.beamwidth_deg)
        section = fill(RadarConfig, keys)
    try:
        model = (build.lidar if sensor == "lidar" else build.radar)(section)
    except InputError as exc:
        raise InputError(_OPTION_OF.get(exc.field, exc.field), exc.message) from None
    rays = model.rows * model.cols * model.subrays  # at most MAX_RAYS: the model checks
    require_memory("--subrays", BEAM_RAY_BYTES * rays, f"casting {model.rows} x {model.cols} "
                                                       f"beams of {model.subrays} sub-rays")
    seed = fill(StudyConfig, {"seed": ("--seed", args.seed)}).seed
    own_seed = args.terrain_seed is not None
    terrain = terrain_section(args, SCENE_BYTES_PER_CELL, "a scene", windowed=True,
                              seed=args.terrain_seed if own_seed else args.seed,
                              seed_option="--terrain-seed" if own_seed else "--seed")
    fov_x, fov_y = model.field_of_view_deg
    half = math.radians(min(max(fov_x, fov_y), 170.0) / 2)
    side_m = 2 * craft.altitude_m * math.tan(half)  # the nadir footprint's side
    # the default cell is at least the beams' spacing: their count bounds the map
    cell = section.cell_size_m or elevation_cell_m(0.0, craft.altitude_m, fov_x, model.cols)
    require_memory("--map-cell-size", elevation_map_bytes(side_m, cell),
                   f"an elevation map of {side_m:.4g} m at {cell:g} m cells")
    body_for(args.body, terrain.dem, "--body")  # a --body the DEM contradicts: said here
    coordinates = fill(StudyConfig, {"coordinates": ("--coordinates", args.coordinates)})
    return StudyConfig(name="scan", seed=seed, suite=[sensor], terrain=terrain,
                       body=args.body, coordinates=coordinates.coordinates,
                       surface=_surface(args), spacecraft=craft,
                       sensors=SensorsConfig(**{sensor: section}))


def _surface(args: argparse.Namespace) -> SurfaceConfig:
    """``--albedo A|PATH`` and ``--normals`` as the ``surface`` section; a number is checked
    by its range (the same [0, 1] as render's)."""
    from landsight.studies.cli.render import albedo_option

    scalar, path = albedo_option(getattr(args, "albedo", None))
    return fill(SurfaceConfig, {"albedo": ("--albedo", scalar),
                                "preset_albedo": ("--albedo", scalar is None),
                                "albedo_map": ("--albedo", path),
                                "normals": ("--normals", args.normals)})


def _run(args: argparse.Namespace) -> int:
    from landsight.studies.cli.output import result, say
    from landsight.studies.cli.render import check_out_dir, setup_backend
    from landsight.studies.cli.sample import sense_command

    config = study_config(args)
    out = check_out_dir(args.out)
    setup_backend(getattr(args, "variant", None), threads_option(args))
    sensed = sense_command(config, out, COMMAND_KEYS)
    sensor = args.sensor
    products = sensed.products[0]
    scan, emap = products.files[f"{sensor}.exr"], products.files[f"{sensor}_elevation.tif"]
    grid = emap.grid
    exr, tif = out / f"{sensor}.exr", out / f"{sensor}_elevation.tif"
    if scan.coverage == 0:
        log.warning("the %s saw no ground (no return in its range window at this altitude "
                    "and attitude): %s is all UNKNOWN", sensor, tif.name)
    say(args, f"wrote {exr} ({scan.coverage:.0%} of {scan.shape[0]}x{scan.shape[1]} beams "
              f"returned), {tif} ({emap.coverage:.0%} of {grid.rows}x{grid.cols} cells "
              f"known, {grid.cell_size_m:.3g} m cells) and {sensor}_hazard.exr")
    result(args, {"exr": str(exr), "elevation_tif": str(tif),
                  "hazard_exr": str(out / f"{sensor}_hazard.exr"), "sensor": sensor,
                  "beams": list(scan.shape), "coverage": float(scan.coverage),
                  "map": {"rows": grid.rows, "cols": grid.cols,
                          "cell_size_m": grid.cell_size_m,
                          "coverage": float(emap.coverage)}}, always=False)
    return 0

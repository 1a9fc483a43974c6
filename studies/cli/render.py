"""``landsight render``: one camera frame of a terrain, as a one-sample study.

The options fill the sections of a study with the camera alone (:func:`study_config`), and
the frame is that study's only sample (:mod:`landsight.studies.cli.sample`): the same
world, pose, seeds, camera object and writer as ``landsight run``, so DIR/camera.exr
(radiance, DN, per-pixel ground truth ``truth_safe``/``truth_hazard`` for the lander the
lander options give, else the study's), DIR/camera.png, DIR/camera.json (K, pose, sun,
CRS; :mod:`landsight.renderers.frame_meta`) and DIR/camera_hazard.exr (the frame's
T-hazard map in image space) are bit-identical to a study sample's with the same settings.
``--ortho`` adds DIR/camera_ortho.tif, the image orthorectified onto the DEM's grid
(georeferenced, the DEM's CRS), which ``landsight hazard --image`` takes as it is.

The terrain is procedural (``--terrain``, :func:`landsight.scenes.procedural.generate`) or a
real DEM (``--dem``, :func:`landsight.scenes.dem.load_dem`). The camera flies over the
terrain's centre, ``--altitude`` metres (the study's default 200 m) above its median
elevation. A DEM of more than 4096^2 posts is read by window as a study reads it
(``--dem-read``, :mod:`landsight.studies.experiment.windowing`). ``--seed`` is the study's seed (the
sampler's and the noise's streams, and the terrain's unless ``--terrain-seed``).

``--body`` (else the DEM's CRS radius, else mars; :mod:`landsight.studies.config.body_defaults`)
sets the sun's distance and irradiance and the default reflectance; the frame records it.

Radiometric fidelity: ``--reflectance`` picks the surface model (Lambert or the regolith
models of :mod:`landsight.renderers.regolith`, with ``--regolith-preset`` for the
documented Moon/Mars parameter sets and ``--reflectance-param KEY=VALUE`` for single
parameters), ``--sun-disc`` renders the sun as a disc (penumbrae; the EXR gains a
``shadow_fraction`` channel), and the sensor chain takes detector noise (``--noise`` and
its parameters), ``--exposure auto|SECONDS``, a PSF (``--psf``) and attitude jitter.

Every option is checked before anything is created: bad input is one line on stderr
naming the option and its allowed range, exit code 2, and ``--out`` is not created.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from landsight.core.errors import InputError
from landsight.scenes.terrain import Terrain
from landsight.studies.cli.logs import get_logger
from landsight.studies.cli.options import SCENE_BYTES_PER_CELL
from landsight.studies.cli.scene_options import (  # noqa: F401  (demo and scripts use them)
    DETECTOR_OPTIONS,
    FOOTPRINT_FILL,
    REFLECTANCES,
    add_fidelity_options,
    add_scene_options,
)
from landsight.studies.cli.sections import (
    fill,
    option_value,
    terrain_section,
    threads_option,
)
from landsight.studies.config.body_defaults import CLI_OPTIONS, resolve
from landsight.studies.config.study import (
    CameraConfig,
    LanderConfig,
    SensorsConfig,
    SpacecraftConfig,
    StudyConfig,
    SunConfig,
    SurfaceConfig,
)
from landsight.studies.config.validation import allowed_interval

log = get_logger(__name__)

#: The study keys of the render options, for errors raised past the options' own checks
#: (a footprint off the terrain, a window of the camera map): they name the option.
COMMAND_KEYS = {"spacecraft.x_m": "--altitude/--roll/--pitch/--yaw",
                "camera": "--altitude/--roll/--pitch/--yaw",
                "sensors.camera.window_m": "--plate-diameter",
                "surface.albedo_map": "--albedo"}

def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render one camera frame (EXR with ground truth + PNG)",
                       description="Render one physically based camera frame of a terrain "
                                   "into DIR/camera.exr (radiance, DN and per-pixel ground "
                                   "truth), DIR/camera.png (preview) and "
                                   "DIR/camera_hazard.exr (its T-hazard map): a one-sample "
                                   "study with the camera alone, the same files.")
    add_scene_options(p, dem_read=True)
    add_fidelity_options(p)
    p.add_argument("--ortho", action="store_true",
                   help="also write DIR/camera_ortho.tif: the image (DN) orthorectified onto "
                        "the DEM's grid, georeferenced, hidden and unseen cells nodata (the "
                        "--image of landsight hazard)")
    from landsight.studies.cli.options import add_lander_options
    from landsight.studies.cli.renamed import add_removed_option

    # the truth channels are always written now, as in a study: the lander options pick
    # the lander they are for
    add_removed_option(p, "--truth-channels", "the lander options (camera.exr always "
                                              "carries truth_safe and truth_hazard)")
    add_lander_options(p, headings=False)  # --yaw is the camera's here
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.set_defaults(func=_run)


def lander_section(args: argparse.Namespace) -> LanderConfig:
    """The study's ``lander`` section of the lander options (``--yaw`` is the camera's
    here: the truth samples every heading); the study's lander where the command has
    no lander options (``demo``)."""
    from landsight.studies.cli.sections import lander_section as section

    if not hasattr(args, "lander"):
        return LanderConfig()
    return section(argparse.Namespace(**{**vars(args), "yaw": None}))


# --- option parsing ---------------------------------------------------------------------
def albedo_option(value: str | None) -> tuple[int | float | None, str | None]:
    """``--albedo`` as ``(scalar, None)`` for a number (checked against [0, 1] by the
    camera section) or ``(None, path)`` for an existing albedo-map file."""
    if value is None:
        return None, None
    v = option_value(value, "--albedo")
    if isinstance(v, int | float):
        return v, None
    path = Path(value)
    if not path.is_file():
        raise InputError("--albedo", f"must be a number in "
                                     f"{allowed_interval(SurfaceConfig, ['albedo'])} or an "
                                     f"albedo map file, got {value!r} (no such file)")
    return None, str(path.resolve())


def surface_section(args: argparse.Namespace) -> SurfaceConfig:
    """The study's ``surface`` section of the surface options: ``--reflectance``,
    ``--regolith-preset``, ``--reflectance-param``, ``--albedo A|PATH`` and ``--normals``
    (absent options keep the section's defaults)."""
    opt = lambda name, default=None: getattr(args, name, default)  # noqa: E731
    scalar, path = albedo_option(args.albedo)
    return fill(SurfaceConfig, {
        "reflectance": ("--reflectance", opt("reflectance")),
        "regolith_preset": ("--regolith-preset", opt("regolith_preset")),
        "reflectance_params": ("--reflectance-param", _reflectance_params(args)),
        "albedo": ("--albedo", scalar),
        # --albedo A given: it replaces the preset's (a map leaves the scalar as it is)
        "preset_albedo": ("--albedo", scalar is None),
        "normals": ("--normals", opt("normals")),
        "albedo_map": ("--albedo", path)})


def _reflectance_params(args: argparse.Namespace) -> dict[str, float | str]:
    """``--reflectance-param KEY=VALUE`` (repeatable): numbers, or strings such as ``hg1``."""
    params: dict[str, float | str] = {}
    for item in getattr(args, "reflectance_param", []) or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError("--reflectance-param", f"must be KEY=VALUE, got {item!r}")
        v = option_value(value.strip(), "--reflectance-param")
        params[key.strip()] = float(v) if isinstance(v, int) else v
    return params


def _exposure_keys(args: argparse.Namespace) -> dict[str, tuple[str, object]]:
    """``--exposure auto|SECONDS`` fills two keys: the mode and the (first) exposure time."""
    value = getattr(args, "exposure", None)
    if value is None:  # the study camera's: sensors.camera.exposure and exposure_s
        return {}
    if value == "auto":
        return {"exposure": ("--exposure", "auto")}
    seconds = option_value(value, "--exposure")
    if not isinstance(seconds, int | float):
        raise InputError("--exposure", f"must be auto or seconds > 0, got {value!r}")
    return {"exposure": ("--exposure", "fixed"), "exposure_s": ("--exposure", seconds)}


def camera_section(args: argparse.Namespace) -> CameraConfig:
    """The ``sensors.camera`` section of the camera and sensor-chain options (absent
    options keep the section's defaults, as for ``demo``)."""
    opt = lambda name, default=None: getattr(args, name, default)  # noqa: E731
    keys = {
        "resolution_px": ("--resolution", args.resolution),
        "fov_deg": ("--fov-deg", args.fov_deg),
        "ifov_mrad": ("--ifov-mrad", args.ifov_mrad),
        "spp": ("--spp", args.spp),
        "integrator": ("--integrator", args.integrator),
        "max_depth": ("--max-depth", args.max_depth),
        "noise": ("--noise", bool(opt("noise", False))),
        **_exposure_keys(args),
    }
    for option, key, _, _ in DETECTOR_OPTIONS:
        if key != "exposure":
            keys[key] = (option, opt(key))
    return fill(CameraConfig, keys)


def sun_section(args: argparse.Namespace, elevation_deg: float | None = None) -> SunConfig:
    """The ``sun`` section of the sun options (``elevation_deg`` replaces
    ``--sun-elevation``)."""
    return fill(SunConfig, {
        "elevation_deg": ("--sun-elevation", elevation_deg if elevation_deg is not None
                          else args.sun_elevation),
        "azimuth_deg": ("--sun-azimuth", args.sun_azimuth),
        "irradiance_w_m2": ("--irradiance", args.irradiance),
        "sky_fraction": ("--sky-fraction", args.sky_fraction),
        "disc": ("--sun-disc", bool(getattr(args, "sun_disc", False))),
        "distance_au": ("--sun-distance-au", getattr(args, "sun_distance_au", None)),
    })


def study_config(args: argparse.Namespace,
                 sun_elevation_deg: float | None = None) -> StudyConfig:
    """The one-sample study the options describe: the camera alone over the terrain, every
    option a key of its section (``terrain``, ``sun``, ``surface``, ``sensors.camera``,
    ``spacecraft``, ``lander``, the study's ``seed`` and ``body``), validated there; the
    camera flies over the terrain's centre (``coordinates = "terrain"``) as in a study.
    Nothing is read from disk (``--albedo PATH`` is only checked to exist, a DEM's header
    gives its body) and Mitsuba is not touched. ``sun_elevation_deg`` replaces
    ``--sun-elevation`` (the demo sets its own).
    """
    seed = fill(StudyConfig, {"seed": ("--seed", args.seed)}).seed
    own_seed = getattr(args, "terrain_seed", None) is not None
    terrain = terrain_section(args, SCENE_BYTES_PER_CELL, "a scene", windowed=True,
                              seed=args.terrain_seed if own_seed else seed,
                              seed_option="--terrain-seed" if own_seed else "--seed")
    sun, surface = sun_section(args, sun_elevation_deg), surface_section(args)
    # --body against the DEM's and the surface options against the body's preset: their
    # errors name the options here (a study resolves the same again, unchanged)
    resolve(getattr(args, "body", None), terrain.dem, sun, surface, CLI_OPTIONS)
    craft = fill(SpacecraftConfig, {"altitude_m": ("--altitude", args.altitude),
                                    "roll_deg": ("--roll", args.roll),
                                    "pitch_deg": ("--pitch", args.pitch),
                                    "yaw_deg": ("--yaw", args.yaw)})
    return StudyConfig(name="render", seed=seed, suite=["camera"], terrain=terrain,
                       lander=lander_section(args), body=getattr(args, "body", None),
                       sun=sun, surface=surface, spacecraft=craft,
                       sensors=SensorsConfig(camera=camera_section(args)))


def check_out_dir(out: str) -> Path:
    """``--out`` must be a folder or not exist yet (it is created only after rendering)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError("--out", f"'{path}' exists and is not a folder")
    return path


def setup_backend(variant: str | None, threads: int | None) -> str:
    """Set the Mitsuba variant (a backend that cannot run here is bad ``--variant`` input)."""
    from landsight.renderers.backend import BackendError, set_variant

    try:
        return set_variant(variant, threads=threads)
    except BackendError as exc:
        raise InputError("--variant", str(exc)) from None
    except ImportError as exc:
        raise InputError("--variant", f"Mitsuba is not usable here: {exc}") from None


def write_ortho(frame, terrain: Terrain, path: Path) -> Path:
    """The frame's DN orthorectified onto the terrain's grid
    (:func:`landsight.fusion.orthorectify.orthorectify`), as a float32 GeoTIFF with the
    terrain's CRS; UNKNOWN (unseen, hidden, nodata) cells are NaN."""
    from landsight.fusion.orthorectify import orthorectify
    from landsight.scenes.dem import save_geotiff

    values, unknown = orthorectify(frame.dn, frame.image_grid(), terrain.elevation_m,
                                   terrain.grid, unknown=~frame.valid,
                                   dem_unknown=terrain.nodata_mask, range_m=frame.range_m)
    return save_geotiff(path, values, terrain.grid, nodata_mask=unknown,
                        crs=terrain.metadata.get("crs_wkt") or None)


def _run(args: argparse.Namespace) -> int:
    from landsight.studies.cli.output import result, say
    from landsight.studies.cli.sample import sense_command

    config = study_config(args)
    check_out_dir(args.out)
    log.info("Mitsuba variant %s", setup_backend(getattr(args, "variant", None),
                                                 threads_option(args)))
    out = Path(args.out)
    sensed = sense_command(config, out, COMMAND_KEYS)
    frame = sensed.products[0].files["camera.exr"]
    terrain = sensed.world.terrain
    exr, png = out / "camera.exr", out / "camera.png"
    shadow = float(frame.shadow[frame.valid].mean()) if frame.valid.any() else 0.0
    surface = sensed.world.scene.surface
    summary = {"exr": str(exr), "png": str(png), "hazard_exr": str(out / "camera_hazard.exr"),
               "terrain_fraction": float(frame.valid.mean()), "shadow_fraction": shadow,
               "body": frame.metadata["sun"]["body"], "reflectance": surface.reflectance,
               "exposure_s": float(frame.metadata["exposure_s"]),
               "variant": frame.metadata["variant"]}
    if getattr(args, "ortho", False):
        tif = write_ortho(frame, terrain, out / "camera_ortho.tif")
        summary["ortho_tif"] = str(tif)
        say(args, f"wrote {tif} (the image on the DEM's {terrain.grid.rows} x "
                  f"{terrain.grid.cols} cells of {terrain.grid.cell_size_m:g} m)")
    say(args, f"wrote {exr}, {png} and camera_hazard.exr ({frame.valid.mean():.0%} terrain, "
              f"{shadow:.0%} in shadow, {summary['body']}, {surface.reflectance}, "
              f"exposure {frame.metadata['exposure_s']:.4g} s, "
              f"variant {frame.metadata['variant']})")
    result(args, summary, always=False)
    return 0

"""``landsight render``: one camera frame of a terrain, as DIR/camera.exr and DIR/camera.png.

The terrain is procedural (``--terrain``, :func:`landsight.scenes.procedural.generate`) or a real
DEM (``--dem``, :func:`landsight.scenes.dem.load_dem`). The camera sits above the centre of the
terrain grid, ``--altitude`` metres above the terrain's median elevation. Without
``--altitude`` the height is chosen so that a nadir footprint spans 95 % of the
terrain's shorter side: the default image is all terrain (a project choice).

Radiometric fidelity (``render`` only): ``--reflectance`` picks the surface model
(Lambert or the regolith models of :mod:`landsight.renderers.regolith`, with ``--regolith-preset``
for the documented Moon/Mars parameter sets and ``--reflectance-param KEY=VALUE`` for
single parameters), ``--sun-disc`` renders the sun as a disc (penumbrae; the EXR gains a
``shadow_fraction`` channel), and the sensor chain takes detector noise (``--noise`` and
its parameters), ``--exposure auto|SECONDS``, a PSF (``--psf``) and attitude jitter.

Every option is checked before anything is created: bad input is one line on stderr
naming the option and its allowed range, exit code 2, and ``--out`` is not created.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.renderers.camera import SPP_RANGE, RenderSettings
from landsight.renderers.detector_noise import NoiseModel
from landsight.renderers.exposure import ExposureControl
from landsight.renderers.intrinsics import RESOLUTION_PX_RANGE, CameraModel
from landsight.renderers.optics import Optics
from landsight.renderers.sensor_model import SensorModel
from landsight.scenes.pose import Attitude
from landsight.scenes.sun import Sun
from landsight.scenes.surface import REFLECTANCE_MODELS, Surface
from landsight.scenes.terrain import Terrain
from landsight.studies import build
from landsight.studies.cli.options import SCENE_BYTES_PER_CELL, add_terrain_options, integer
from landsight.studies.cli.sections import (
    add_config_option,
    fill,
    option_value,
    terrain_section,
)
from landsight.studies.cli.sections import load_terrain as terrain_from
from landsight.studies.config import CameraConfig, SpacecraftConfig, SunConfig, TerrainConfig

#: The default camera footprint covers this fraction of the terrain's shorter side.
FOOTPRINT_FILL = 0.95


def add_scene_options(p: argparse.ArgumentParser, resolution: int, spp: int,
                      with_sun: bool = True) -> None:
    """Options shared by ``render`` and ``demo``."""
    g = p.add_argument_group("terrain")
    add_terrain_options(g)
    g.add_argument("--cell-size", dest="terrain_cell_size", metavar="M", default=argparse.SUPPRESS,
                   help="old spelling of --terrain-cell-size")
    g.add_argument("--albedo", default=None,
                   help="albedo (Lambert), normal albedo (Lommel-Seeliger, lunar-Lambert) or "
                        "single-scattering albedo w (Hapke), [0, 1] (default 0.25, or the "
                        "preset's)")
    s = p.add_argument_group("sun and sky")
    if with_sun:
        s.add_argument("--sun-elevation", default="30", metavar="DEG",
                       help="sun elevation, degrees in (0, 90] (default 30)")
    s.add_argument("--sun-azimuth", default="135", metavar="DEG",
                   help="sun azimuth, degrees clockwise from north (default 135)")
    s.add_argument("--irradiance", default="586.2", metavar="W_M2",
                   help="solar irradiance, W/m^2, > 0 (default 586.2, Mars mean)")
    s.add_argument("--sky-fraction", default="0", metavar="F",
                   help="weak diffuse sky as a fraction of the sun's irradiance, [0, 1) "
                        "(default 0)")
    c = p.add_argument_group("camera")
    c.add_argument("--altitude", default=None, metavar="M",
                   help="camera height above the terrain's median elevation, metres, > 0 "
                        "(default: footprint spans 95 %% of the terrain)")
    c.add_argument("--resolution", default=str(resolution), metavar="PX",
                   help="image width and height, pixels, "
                        f"{RESOLUTION_PX_RANGE.describe()} "
                        f"(default {resolution})")
    fov = c.add_mutually_exclusive_group()
    fov.add_argument("--ifov-mrad", default=None, metavar="MRAD",
                     help="instantaneous field of view, mrad per pixel, > 0 (default 1.25; "
                          "field of view = resolution * ifov)")
    fov.add_argument("--fov-deg", default=None, metavar="DEG",
                     help="full field of view, degrees in (0, 180), instead of --ifov-mrad")
    for name in ("roll", "pitch", "yaw"):
        c.add_argument(f"--{name}", default="0", metavar="DEG",
                       help=f"camera {name}, degrees in [-180, 180] "
                            "(default 0: nadir, north up)")
    r = p.add_argument_group("rendering")
    r.add_argument("--spp", default=str(spp), metavar="N",
                   help=f"samples per pixel, {SPP_RANGE.describe()} (default {spp})")
    r.add_argument("--seed", default="0", metavar="N",
                   help="seed of the terrain and the sampler, >= 0 (default 0)")
    r.add_argument("--integrator", default="direct",
                   help="direct (sun and sky, no interreflection; default) or path")
    r.add_argument("--max-depth", default="3", metavar="N",
                   help="path length for --integrator path, >= 1 (default 3)")
    # also accepted after the sub-command; SUPPRESS keeps the top-level value otherwise
    r.add_argument("--variant", default=argparse.SUPPRESS,
                   help="Mitsuba variant (cuda_ad_rgb, llvm_ad_rgb, scalar_rgb)")
    r.add_argument("--threads", default=argparse.SUPPRESS, metavar="N",
                   help="render worker threads, >= 1")


#: Detector, exposure and optics options of ``render``: (option, sensors.camera key, help,
#: metavar); the range and default in the help are the config's.
DETECTOR_OPTIONS = (
    ("--gain-e-per-dn", "gain_e_per_dn", "conversion gain, electrons per DN", "E"),
    ("--read-noise-e", "read_noise_e", "read noise, electrons RMS", "E"),
    ("--dark-current-e-s", "dark_current_e_s", "dark current, electrons/s", "E_S"),
    ("--full-well-e", "full_well_e", "full-well capacity, electrons", "E"),
    ("--prnu", "prnu", "photo-response non-uniformity, relative std", "F"),
    ("--dsnu-e-s", "dsnu_e_s", "dark-signal non-uniformity, e-/s std", "E_S"),
    ("--fpn-seed", "fpn_seed", "seed of the fixed-pattern maps", "N"),
    ("--exposure", "exposure", "", ""),
    ("--auto-percentile", "auto_percentile", "auto-exposure: metered histogram percentile",
     "P"),
    ("--auto-target", "auto_target", "auto-exposure: where the percentile lands, fraction of "
                                     "the range", "F"),
    ("--psf", "psf", "point-spread function: none, gaussian or airy", None),
    ("--psf-sigma-px", "psf_sigma_px", "Gaussian PSF sigma, pixels", "PX"),
    ("--airy-radius-px", "airy_radius_px", "Airy PSF first dark ring radius, pixels", "PX"),
    ("--jitter-rate-mrad-s", "jitter_rate_mrad_s", "line-of-sight drift rate during the "
                                                   "exposure, mrad/s", "MRAD_S"),
    ("--jitter-direction-deg", "jitter_direction_deg", "drift direction on the image, "
                                                       "degrees from image right toward up",
     "DEG"),
    ("--jitter-rms-mrad-s", "jitter_rms_mrad_s", "RMS of the random attitude rate per axis, "
                                                 "mrad/s", "MRAD_S"),
    ("--jitter-corner-hz", "jitter_corner_hz", "corner frequency of the attitude-rate "
                                               "spectrum, Hz", "HZ"),
)

#: Reflectance models of ``--reflectance``.
REFLECTANCES = REFLECTANCE_MODELS


def add_fidelity_options(p: argparse.ArgumentParser) -> None:
    """Reflectance, solar disc, detector noise, exposure and optics options (``render``)."""
    f = p.add_argument_group("surface reflectance and solar disc")
    f.add_argument("--reflectance", default="lambert",
                   help=f"surface model: {', '.join(REFLECTANCES)} (default lambert)")
    f.add_argument("--regolith-preset", default=None, metavar="BODY",
                   help="documented parameter set of the model for moon or mars "
                        "(renderers.regolith; --albedo overrides its albedo)")
    f.add_argument("--reflectance-param", action="append", default=[], metavar="KEY=VALUE",
                   help="one model parameter, repeatable (lunar-lambert: L, L1, L2, L3; hapke: "
                        "phase=hg1|hg2, b, c, xi, theta_bar_deg, B0, h)")
    f.add_argument("--sun-disc", action="store_true",
                   help="sun as a disc (penumbrae; EXR gains shadow_fraction, 0-1)")
    f.add_argument("--sun-distance-au", default="1.524", metavar="AU",
                   help="heliocentric distance, AU, > 0: sets the disc's size (default 1.524)")
    n = p.add_argument_group("detector, exposure and optics")
    n.add_argument("--noise", action="store_true",
                   help="detector noise: shot, read, dark, PRNU/DSNU, full well (seeded by "
                        "--seed)")
    for option, key, text, metavar in DETECTOR_OPTIONS:
        if option == "--exposure":
            n.add_argument("--exposure", default=None, metavar="auto|SECONDS",
                           help="integration time in seconds (> 0), or auto (default 0.01 s "
                                "fixed)")
        else:
            add_config_option(n, option, CameraConfig, key, text, metavar)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render one camera frame (EXR with ground truth + PNG)",
                       description="Render one physically based camera frame of a terrain "
                                   "into DIR/camera.exr (radiance, DN and per-pixel ground "
                                   "truth) and DIR/camera.png (preview).")
    add_scene_options(p, resolution=1024, spp=16)
    add_fidelity_options(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.set_defaults(func=_run)


# --- option parsing ---------------------------------------------------------------------
@dataclass(frozen=True)
class SceneRequest:
    """Everything a render needs, checked (built by :func:`parse_request`)."""

    terrain: TerrainConfig
    surface: Surface
    sun: Sun
    camera: CameraModel
    attitude: Attitude
    altitude_m: float | None
    settings: RenderSettings
    variant: str | None
    threads: int | None
    noise: NoiseModel | None = None
    exposure: ExposureControl | None = None
    optics: Optics | None = None
    sensor: SensorModel | None = None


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
    if value is None:
        return {}
    if value == "auto":
        return {"exposure": ("--exposure", "auto")}
    seconds = option_value(value, "--exposure")
    if not isinstance(seconds, int | float):
        raise InputError("--exposure", f"must be auto or seconds > 0, got {value!r}")
    return {"exposure": ("--exposure", "fixed"), "exposure_s": ("--exposure", seconds)}


def camera_section(args: argparse.Namespace) -> CameraConfig:
    """The ``sensors.camera`` section of the camera, surface and sensor-chain options
    (absent options keep the section's defaults, as for ``demo``)."""
    opt = lambda name, default=None: getattr(args, name, default)  # noqa: E731
    keys = {
        "resolution_px": ("--resolution", args.resolution),
        "fov_deg": ("--fov-deg", args.fov_deg),
        "ifov_mrad": ("--ifov-mrad", args.ifov_mrad),
        "spp": ("--spp", args.spp),
        "integrator": ("--integrator", args.integrator),
        "max_depth": ("--max-depth", args.max_depth),
        "reflectance": ("--reflectance", opt("reflectance")),
        "regolith_preset": ("--regolith-preset", opt("regolith_preset")),
        "reflectance_params": ("--reflectance-param", _reflectance_params(args)),
        "albedo": ("--albedo", args.albedo),
        # --albedo given: it replaces the preset's
        "preset_albedo": ("--albedo", args.albedo is None),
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


def parse_request(args: argparse.Namespace, sun_elevation_deg: float | None = None):
    """Check every option of ``args``; nothing touches the disk or Mitsuba here.

    The options fill study-config sections (``terrain``, ``sun``, ``sensors.camera``,
    the spacecraft's attitude and altitude), which validate them; the models come from
    those sections through :mod:`landsight.studies.build`, as in a study.
    ``sun_elevation_deg`` replaces ``--sun-elevation`` (the demo sets its own).
    """
    terrain = terrain_section(args, SCENE_BYTES_PER_CELL, "a scene")
    cc = camera_section(args)
    craft = fill(SpacecraftConfig, {"altitude_m": ("--altitude", args.altitude),
                                    "roll_deg": ("--roll", args.roll),
                                    "pitch_deg": ("--pitch", args.pitch),
                                    "yaw_deg": ("--yaw", args.yaw)})
    threads = getattr(args, "threads", None)
    threads = None if threads is None else integer(threads, "--threads", 1, 4096)
    return SceneRequest(
        terrain=terrain, surface=build.surface(cc), sun=build.sun(sun_section(args,
                                                                              sun_elevation_deg)),
        camera=build.camera(cc), attitude=Attitude(craft.roll_deg, craft.pitch_deg,
                                                   craft.yaw_deg),
        altitude_m=None if args.altitude is None else craft.altitude_m,
        settings=build.render_settings(cc, terrain.seed), variant=getattr(args, "variant", None),
        threads=threads, noise=build.noise(cc), exposure=build.exposure(cc),
        optics=build.optics(cc, terrain.seed), sensor=build.sensor(cc))


def check_out_dir(out: str) -> Path:
    """``--out`` must be a folder or not exist yet (it is created only after rendering)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError("--out", f"'{path}' exists and is not a folder")
    return path


def load_terrain(req: SceneRequest) -> Terrain:
    """The terrain of a request (procedural or DEM); raises InputError on bad input."""
    return terrain_from(req.terrain)


def setup_backend(req: SceneRequest) -> str:
    """Set the Mitsuba variant (a backend that cannot run here is bad ``--variant`` input)."""
    from landsight.renderers.backend import BackendError, set_variant

    try:
        return set_variant(req.variant, threads=req.threads)
    except BackendError as exc:
        raise InputError("--variant", str(exc)) from None
    except ImportError as exc:
        raise InputError("--variant", f"Mitsuba is not usable here: {exc}") from None


def camera_pose(req: SceneRequest, terrain):
    """Camera over the grid centre, ``altitude`` above the median valid elevation."""
    from landsight.renderers.intrinsics import nadir_altitude_for_footprint
    from landsight.scenes.pose import Pose

    cx, cy = terrain.grid.center_m
    z_ref = float(np.median(terrain.elevation_m[terrain.valid_mask]))
    altitude = req.altitude_m
    if altitude is None:
        side = min(terrain.grid.width_m, terrain.grid.height_m)
        altitude = nadir_altitude_for_footprint(req.camera, side, FOOTPRINT_FILL)
    return Pose(cx, cy, z_ref + altitude, req.attitude)


def write_outputs(frame, out: Path, stem: str = "camera") -> tuple[Path, Path]:
    """Write ``out/<stem>.exr`` and ``out/<stem>.png`` (creating ``out``)."""
    from landsight.renderers.frame import write_frame, write_preview_png

    out.mkdir(parents=True, exist_ok=True)
    return write_frame(frame, out / f"{stem}.exr"), write_preview_png(frame, out / f"{stem}.png")


def _run(args: argparse.Namespace) -> int:
    req = parse_request(args)
    out = check_out_dir(args.out)
    terrain = load_terrain(req)
    pose = camera_pose(req, terrain)
    setup_backend(req)
    from landsight.renderers.camera import render_frame
    from landsight.renderers.scene import build_scene

    tscene = build_scene(terrain, req.sun, req.surface)
    frame = render_frame(tscene, req.camera, pose, sensor=req.sensor, settings=req.settings,
                         noise=req.noise, exposure=req.exposure, optics=req.optics)
    exr, png = write_outputs(frame, out)
    print(f"wrote {exr} and {png} ({frame.valid.mean():.0%} terrain, "
          f"{frame.shadow[frame.valid].mean() if frame.valid.any() else 0:.0%} in shadow, "
          f"{req.surface.reflectance}, exposure {frame.metadata['exposure_s']:.4g} s, "
          f"variant {frame.metadata['variant']})")
    return 0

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
from landsight.studies.cli.options import SCENE_BYTES_PER_CELL, integer, number, require_memory

#: Terrain kinds of ``--terrain`` (scenes.procedural.TERRAIN_KINDS).
TERRAIN_KINDS = ("default", "rockfield", "craters", "cliff", "flat")
#: The default camera footprint covers this fraction of the terrain's shorter side.
FOOTPRINT_FILL = 0.95


def add_scene_options(p: argparse.ArgumentParser, resolution: int, spp: int,
                      with_sun: bool = True) -> None:
    """Options shared by ``render`` and ``demo``."""
    g = p.add_argument_group("terrain")
    g.add_argument("--terrain", default=None, metavar="KIND",
                   help=f"procedural terrain: {', '.join(TERRAIN_KINDS)} (default: default)")
    g.add_argument("--dem", default=None, metavar="PATH",
                   help="real DEM file (GeoTIFF, PDS3 IMG, ISIS3 cube) instead of --terrain")
    g.add_argument("--terrain-size", default="512", metavar="CELLS",
                   help="procedural terrain cells per side, [2, 16384] (default 512)")
    g.add_argument("--cell-size", default="0.5", metavar="M",
                   help="procedural terrain cell size, metres, > 0 (default 0.5)")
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
                   help=f"image width and height, pixels, >= 1 (default {resolution})")
    fov = c.add_mutually_exclusive_group()
    fov.add_argument("--ifov-mrad", default=None, metavar="MRAD",
                     help="instantaneous field of view, mrad per pixel, > 0 (default 1.25; "
                          "field of view = resolution * ifov)")
    fov.add_argument("--fov-deg", default=None, metavar="DEG",
                     help="full field of view, degrees in (0, 180), instead of --ifov-mrad")
    for name in ("roll", "pitch", "yaw"):
        c.add_argument(f"--{name}", default="0", metavar="DEG",
                       help=f"camera {name}, degrees"
                            f"{' in [-90, 90]' if name != 'yaw' else ''} "
                            "(default 0: nadir, north up)")
    r = p.add_argument_group("rendering")
    r.add_argument("--spp", default=str(spp), metavar="N",
                   help=f"samples per pixel, >= 1 (default {spp})")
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


#: Reflectance models of ``--reflectance``.
REFLECTANCES = ("lambert", "lommel-seeliger", "lunar-lambert", "hapke")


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
    n.add_argument("--gain-e-per-dn", default="4", metavar="E",
                   help="conversion gain, electrons per DN, > 0 (default 4)")
    n.add_argument("--read-noise-e", default="10", metavar="E",
                   help="read noise, electrons RMS, >= 0 (default 10)")
    n.add_argument("--dark-current-e-s", default="25", metavar="E_S",
                   help="dark current, electrons/s, >= 0 (default 25)")
    n.add_argument("--full-well-e", default="16000", metavar="E",
                   help="full-well capacity, electrons, > 0 (default 16000)")
    n.add_argument("--prnu", default="0.01", metavar="F",
                   help="photo-response non-uniformity, relative std, [0, 0.5] (default 0.01)")
    n.add_argument("--dsnu-e-s", default="5", metavar="E_S",
                   help="dark-signal non-uniformity, e-/s std, >= 0 (default 5)")
    n.add_argument("--fpn-seed", default="0", metavar="N",
                   help="seed of the fixed-pattern maps, >= 0 (default 0)")
    n.add_argument("--exposure", default=None, metavar="auto|SECONDS",
                   help="integration time in seconds (> 0), or auto (default 0.01 s fixed)")
    n.add_argument("--auto-percentile", default="99", metavar="P",
                   help="auto-exposure: metered histogram percentile, (0, 100] (default 99)")
    n.add_argument("--auto-target", default="0.8", metavar="F",
                   help="auto-exposure: where the percentile lands, fraction of the range, "
                        "(0, 1] (default 0.8)")
    n.add_argument("--psf", default="none", help="none (default), gaussian or airy")
    n.add_argument("--psf-sigma-px", default="0.5", metavar="PX",
                   help="Gaussian PSF sigma, pixels, (0, 64] (default 0.5)")
    n.add_argument("--airy-radius-px", default="1.22", metavar="PX",
                   help="Airy PSF first dark ring radius, pixels, (0, 64] (default 1.22)")
    n.add_argument("--jitter-rate-mrad-s", default="0", metavar="MRAD_S",
                   help="line-of-sight drift rate during the exposure, mrad/s, >= 0 "
                        "(default 0)")
    n.add_argument("--jitter-direction-deg", default="0", metavar="DEG",
                   help="drift direction on the image, degrees from image right toward up")
    n.add_argument("--jitter-rms-mrad-s", default="0", metavar="MRAD_S",
                   help="RMS of the random attitude rate per axis, mrad/s, >= 0 (default 0)")
    n.add_argument("--jitter-corner-hz", default="10", metavar="HZ",
                   help="corner frequency of the attitude-rate spectrum, Hz, > 0 (default 10)")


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

    terrain_kind: str | None
    dem: Path | None
    terrain_size: int
    cell_size_m: float
    seed: int
    surface: object
    sun: object
    camera: object
    attitude: object
    altitude_m: float | None
    settings: object
    variant: str | None
    threads: int | None
    noise: object = None
    exposure: object = None
    optics: object = None
    sensor: object = None


def _param_value(text: str):
    """A ``--reflectance-param`` value: a number, else the string (e.g. ``phase=hg1``)."""
    try:
        return float(text)
    except ValueError:
        return text


def parse_surface(args: argparse.Namespace):
    """The Surface of ``--reflectance``, ``--regolith-preset``, ``--reflectance-param``,
    ``--albedo`` (defaults where an option is absent, as for ``demo``)."""
    from landsight.renderers.regolith import make_surface

    model = getattr(args, "reflectance", "lambert")
    if model not in REFLECTANCES:
        raise InputError("--reflectance", f"must be one of {', '.join(REFLECTANCES)}, "
                                          f"got {model!r}")
    preset = getattr(args, "regolith_preset", None)
    if preset not in (None, "moon", "mars"):
        raise InputError("--regolith-preset", f"must be moon or mars, got {preset!r}")
    params = {}
    for item in getattr(args, "reflectance_param", []) or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise InputError("--reflectance-param", f"must be KEY=VALUE, got {item!r}")
        params[key.strip()] = _param_value(value.strip())
    albedo = None if args.albedo is None else number(args.albedo, "--albedo", 0.0, 1.0)
    try:
        return make_surface(model, albedo, params, preset)
    except InputError as exc:
        field = "--albedo" if exc.field == "albedo" else "--reflectance-param"
        raise InputError(field, f"{exc.field}: {exc.message}") from None


def parse_sensor_chain(args: argparse.Namespace):
    """``(sensor, noise, exposure, optics)`` of the detector/exposure/optics options."""
    from landsight.renderers.exposure import ExposureControl
    from landsight.renderers.noise import NoiseModel
    from landsight.renderers.optics import PSF_KINDS, JitterModel, Optics
    from landsight.renderers.sensor_model import SensorModel

    sensor, exposure = SensorModel(), ExposureControl()
    if getattr(args, "exposure", None) is not None:
        pct = number(args.auto_percentile, "--auto-percentile", 0.0, 100.0,
                     low_inclusive=False)
        tgt = number(args.auto_target, "--auto-target", 0.0, 1.0, low_inclusive=False)
        if args.exposure == "auto":
            exposure = ExposureControl("auto", pct, tgt)
        else:
            try:
                t = float(args.exposure)
            except ValueError:
                raise InputError("--exposure", f"must be auto or seconds > 0, "
                                               f"got {args.exposure!r}") from None
            sensor = SensorModel(exposure_s=number(t, "--exposure", 0.0, 1e3,
                                                   low_inclusive=False))
    noise = None
    if getattr(args, "noise", False):
        noise = NoiseModel(
            conversion_gain_e_per_dn=number(args.gain_e_per_dn, "--gain-e-per-dn", 0.0, None,
                                            low_inclusive=False),
            read_noise_e=number(args.read_noise_e, "--read-noise-e", 0.0),
            dark_current_e_s=number(args.dark_current_e_s, "--dark-current-e-s", 0.0),
            full_well_e=number(args.full_well_e, "--full-well-e", 0.0, None,
                               low_inclusive=False),
            prnu=number(args.prnu, "--prnu", 0.0, 0.5),
            dsnu_e_s=number(args.dsnu_e_s, "--dsnu-e-s", 0.0),
            fpn_seed=integer(args.fpn_seed, "--fpn-seed", 0, 2**32 - 1))
    optics = None
    if hasattr(args, "psf"):
        if args.psf not in PSF_KINDS:
            raise InputError("--psf", f"must be one of {', '.join(PSF_KINDS)}, got {args.psf!r}")
        jitter = JitterModel(
            rate_mrad_s=number(args.jitter_rate_mrad_s, "--jitter-rate-mrad-s", 0.0),
            direction_deg=number(args.jitter_direction_deg, "--jitter-direction-deg",
                                 -360.0, 360.0),
            rms_rate_mrad_s=number(args.jitter_rms_mrad_s, "--jitter-rms-mrad-s", 0.0),
            corner_hz=number(args.jitter_corner_hz, "--jitter-corner-hz", 0.0, None,
                             low_inclusive=False))
        o = Optics(args.psf, number(args.psf_sigma_px, "--psf-sigma-px", 0.0, 64.0,
                                    low_inclusive=False),
                   number(args.airy_radius_px, "--airy-radius-px", 0.0, 64.0,
                          low_inclusive=False), jitter if jitter.active else None)
        optics = o if (o.psf != "none" or o.jitter is not None) else None
    return sensor, noise, exposure, optics


def parse_request(args: argparse.Namespace, sun_elevation_deg: float | None = None):
    """Check every option of ``args``; nothing touches the disk or Mitsuba here.

    ``sun_elevation_deg`` replaces ``--sun-elevation`` (the demo sets its own).
    """
    from landsight.renderers.camera import (
        DEFAULT_IFOV_MRAD,
        INTEGRATORS,
        CameraModel,
        RenderSettings,
    )
    from landsight.scenes.pose import Attitude
    from landsight.scenes.sun import Sun

    if args.terrain is not None and args.dem is not None:
        raise InputError("--terrain", "give either --terrain or --dem, not both")
    kind = None
    if args.dem is None:
        kind = args.terrain or "default"
        if kind not in TERRAIN_KINDS:
            raise InputError("--terrain", f"must be one of {', '.join(TERRAIN_KINDS)}, "
                                          f"got {kind!r}")
    size = integer(args.terrain_size, "--terrain-size", 2, 16384)
    if args.dem is None:
        require_memory("--terrain-size", SCENE_BYTES_PER_CELL * size * size,
                       f"a {size} x {size} terrain scene")
    cell = number(args.cell_size, "--cell-size", 0.0, None, low_inclusive=False)
    seed = integer(args.seed, "--seed", 0, 2**32 - 1)
    surface = parse_surface(args)
    el = (sun_elevation_deg if sun_elevation_deg is not None else
          number(args.sun_elevation, "--sun-elevation", 0.0, 90.0, low_inclusive=False))
    az = number(args.sun_azimuth, "--sun-azimuth")
    irr = number(args.irradiance, "--irradiance", 0.0, None, low_inclusive=False)
    sky = number(args.sky_fraction, "--sky-fraction", 0.0, 1.0, high_inclusive=False)
    altitude = (None if args.altitude is None else
                number(args.altitude, "--altitude", 0.0, None, low_inclusive=False))
    res = integer(args.resolution, "--resolution", 1, 16384)
    if args.fov_deg is not None:
        fov = number(args.fov_deg, "--fov-deg", 0.0, 180.0, low_inclusive=False,
                     high_inclusive=False)
        camera = CameraModel.from_fov(fov, res, res)
    else:
        ifov = (DEFAULT_IFOV_MRAD if args.ifov_mrad is None else
                number(args.ifov_mrad, "--ifov-mrad", 0.0, None, low_inclusive=False))
        if not res * ifov * 1e-3 < np.pi:
            raise InputError("--ifov-mrad", f"resolution * ifov must be < pi rad (180 deg), "
                                            f"got {res} * {ifov:g} mrad")
        camera = CameraModel(res, res, ifov)
    attitude = Attitude(number(args.roll, "--roll", -90.0, 90.0),
                        number(args.pitch, "--pitch", -90.0, 90.0), number(args.yaw, "--yaw"))
    spp = integer(args.spp, "--spp", 1, 1 << 20)
    if args.integrator not in INTEGRATORS:
        raise InputError("--integrator", f"must be one of {', '.join(INTEGRATORS)}, "
                                         f"got {args.integrator!r}")
    depth = integer(args.max_depth, "--max-depth", 1, 64)
    threads = getattr(args, "threads", None)
    threads = None if threads is None else integer(threads, "--threads", 1, 4096)
    variant = getattr(args, "variant", None)
    distance = number(getattr(args, "sun_distance_au", "1.524"), "--sun-distance-au", 0.0,
                      None, low_inclusive=False)
    sensor, noise, exposure, optics = parse_sensor_chain(args)
    if optics is not None and optics.jitter is not None:
        # the blur kernel spans the line of sight's travel over the exposure, in pixels
        j = optics.jitter
        from landsight.renderers.sensor_model import SensorModel

        exposure_s = (sensor or SensorModel()).exposure_s  # auto exposure starts there too
        travel_px = (j.rate_mrad_s + 3.0 * j.rms_rate_mrad_s) * exposure_s / camera.ifov_mrad
        if travel_px > res:
            raise InputError("--jitter-rate-mrad-s", f"blurs the line of sight over "
                                                     f"{travel_px:.3g} px in the exposure, "
                                                     f"more than the {res} px image")
    return SceneRequest(
        terrain_kind=kind, dem=None if args.dem is None else Path(args.dem),
        terrain_size=size, cell_size_m=cell, seed=seed, surface=surface,
        sun=Sun(el, az, irr, sky_fraction=sky, distance_au=distance,
                disc=bool(getattr(args, "sun_disc", False))),
        camera=camera, attitude=attitude,
        altitude_m=altitude, settings=RenderSettings(spp, seed, args.integrator, depth),
        variant=variant, threads=threads, noise=noise, exposure=exposure, optics=optics,
        sensor=sensor)


def check_out_dir(out: str) -> Path:
    """``--out`` must be a folder or not exist yet (it is created only after rendering)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError("--out", f"'{path}' exists and is not a folder")
    return path


def load_terrain(req: SceneRequest):
    """The terrain of a request (procedural or DEM); raises InputError on bad input."""
    from landsight.scenes.source import load_terrain as terrain_from

    return terrain_from(req.terrain_kind, req.dem, seed=req.seed, size_cells=req.terrain_size,
                        cell_size_m=req.cell_size_m)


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
    from landsight.renderers.camera import nadir_altitude_for_footprint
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

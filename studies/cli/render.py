"""``landsight render``: one camera frame of a terrain, as DIR/camera.exr and DIR/camera.png.

The terrain is procedural (``--terrain``, :func:`scenes.procedural.generate`) or a real
DEM (``--dem``, :func:`scenes.dem.load_dem`). The camera sits above the centre of the
terrain grid, ``--altitude`` metres above the terrain's median elevation. Without
``--altitude`` the height is chosen so that a nadir footprint spans 95 % of the
terrain's shorter side: the default image is all terrain (a project choice).

Every option is checked before anything is created: bad input is one line on stderr
naming the option and its allowed range, exit code 2, and ``--out`` is not created.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenes.errors import InputError, require_range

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
    g.add_argument("--albedo", default="0.25", help="Lambertian albedo, [0, 1] (default 0.25)")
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


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render one camera frame (EXR with ground truth + PNG)",
                       description="Render one physically based camera frame of a terrain "
                                   "into DIR/camera.exr (radiance, DN and per-pixel ground "
                                   "truth) and DIR/camera.png (preview).")
    add_scene_options(p, resolution=1024, spp=16)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.set_defaults(func=_run)


# --- option parsing ---------------------------------------------------------------------
def number(value, option: str, low=None, high=None, low_inclusive=True,
           high_inclusive=True) -> float:
    """A float option in an interval, else :class:`InputError` naming ``option``."""
    v = require_range(option, value, low, high, low_inclusive=low_inclusive,
                      high_inclusive=high_inclusive and high is not None)
    if not np.isfinite(v):
        raise InputError(option, f"must be a finite number, got {value!r}")
    return v


def integer(value, option: str, low: int, high: int | None = None) -> int:
    """An integer option in ``[low, high]``."""
    allowed = f"[{low}, {high}]" if high is not None else f">= {low}"
    try:
        v = int(str(value), 10)
    except ValueError:
        raise InputError(option, f"must be an integer {allowed}, got {value!r}") from None
    if v < low or (high is not None and v > high):
        raise InputError(option, f"must be an integer {allowed}, got {value!r}")
    return v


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


def parse_request(args: argparse.Namespace, sun_elevation_deg: float | None = None):
    """Check every option of ``args``; nothing touches the disk or Mitsuba here.

    ``sun_elevation_deg`` replaces ``--sun-elevation`` (the demo sets its own).
    """
    from renderers.camera import DEFAULT_IFOV_MRAD, INTEGRATORS, CameraModel, RenderSettings
    from scenes.pose import Attitude
    from scenes.sun import Sun
    from scenes.surface import Surface

    if args.terrain is not None and args.dem is not None:
        raise InputError("--terrain", "give either --terrain or --dem, not both")
    kind = None
    if args.dem is None:
        kind = args.terrain or "default"
        if kind not in TERRAIN_KINDS:
            raise InputError("--terrain", f"must be one of {', '.join(TERRAIN_KINDS)}, "
                                          f"got {kind!r}")
    size = integer(args.terrain_size, "--terrain-size", 2, 16384)
    cell = number(args.cell_size, "--cell-size", 0.0, None, low_inclusive=False)
    seed = integer(args.seed, "--seed", 0, 2**32 - 1)
    albedo = number(args.albedo, "--albedo", 0.0, 1.0)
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
    return SceneRequest(
        terrain_kind=kind, dem=None if args.dem is None else Path(args.dem),
        terrain_size=size, cell_size_m=cell, seed=seed, surface=Surface(albedo=albedo),
        sun=Sun(el, az, irr, sky_fraction=sky), camera=camera, attitude=attitude,
        altitude_m=altitude, settings=RenderSettings(spp, seed, args.integrator, depth),
        variant=variant, threads=threads)


def check_out_dir(out: str) -> Path:
    """``--out`` must be a folder or not exist yet (it is created only after rendering)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError("--out", f"'{path}' exists and is not a folder")
    return path


def load_terrain(req: SceneRequest):
    """The terrain of a request (procedural or DEM); raises InputError on bad input."""
    if req.dem is not None:
        from scenes.dem import load_dem

        return load_dem(req.dem)
    from scenes.procedural import generate

    return generate(req.terrain_kind, seed=req.seed, size_cells=req.terrain_size,
                    cell_size_m=req.cell_size_m)


def setup_backend(req: SceneRequest) -> str:
    """Set the Mitsuba variant (a backend that cannot run here is bad ``--variant`` input)."""
    from renderers.backend import BackendError, set_variant

    try:
        return set_variant(req.variant, threads=req.threads)
    except BackendError as exc:
        raise InputError("--variant", str(exc)) from None
    except ImportError as exc:
        raise InputError("--variant", f"Mitsuba is not usable here: {exc}") from None


def camera_pose(req: SceneRequest, terrain):
    """Camera over the grid centre, ``altitude`` above the median valid elevation."""
    from renderers.camera import nadir_altitude_for_footprint
    from scenes.pose import Pose

    cx, cy = terrain.grid.center_m
    z_ref = float(np.median(terrain.elevation_m[terrain.valid_mask]))
    altitude = req.altitude_m
    if altitude is None:
        side = min(terrain.grid.width_m, terrain.grid.height_m)
        altitude = nadir_altitude_for_footprint(req.camera, side, FOOTPRINT_FILL)
    return Pose(cx, cy, z_ref + altitude, req.attitude)


def write_outputs(frame, out: Path, stem: str = "camera") -> tuple[Path, Path]:
    """Write ``out/<stem>.exr`` and ``out/<stem>.png`` (creating ``out``)."""
    from renderers.frame import write_frame, write_preview_png

    out.mkdir(parents=True, exist_ok=True)
    return write_frame(frame, out / f"{stem}.exr"), write_preview_png(frame, out / f"{stem}.png")


def _run(args: argparse.Namespace) -> int:
    req = parse_request(args)
    out = check_out_dir(args.out)
    terrain = load_terrain(req)
    pose = camera_pose(req, terrain)
    setup_backend(req)
    from renderers.camera import render_frame
    from renderers.scene import build_scene

    tscene = build_scene(terrain, req.sun, req.surface)
    frame = render_frame(tscene, req.camera, pose, settings=req.settings)
    exr, png = write_outputs(frame, out)
    print(f"wrote {exr} and {png} ({frame.valid.mean():.0%} terrain, "
          f"{frame.shadow[frame.valid].mean() if frame.valid.any() else 0:.0%} in shadow, "
          f"variant {frame.metadata['variant']})")
    return 0

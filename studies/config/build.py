"""From validated config sections to the models the layers below take.

This is the one place where a study's configuration (:mod:`landsight.studies.config.study`)
becomes terrain, sun, surface, camera, sensor-chain and mount objects. The study
pipeline and the CLI commands both call it: the CLI fills config sections from its
options (:mod:`landsight.studies.cli.sections`) instead of assembling models itself,
so that a value means the same thing, with the same valid range, wherever it is given.

Every function here is pure: no Mitsuba variant is set and nothing touches the disk
(a real DEM is read only by :func:`terrain`, an albedo map only by :func:`surface` and
:func:`with_albedo_map`).
"""

from __future__ import annotations

from dataclasses import replace

from landsight.core.errors import InputError
from landsight.renderers.camera import RenderSettings
from landsight.renderers.detector_noise import NoiseModel
from landsight.renderers.exposure import ExposureControl
from landsight.renderers.intrinsics import CameraModel
from landsight.renderers.lidar import LidarModel
from landsight.renderers.optics import JitterModel, Optics
from landsight.renderers.radar import RadarModel
from landsight.renderers.sensor_model import SensorModel
from landsight.scenes.pose import Attitude, Mount
from landsight.scenes.source import load_terrain
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain
from landsight.studies.config.study import (
    CameraConfig,
    LidarConfig,
    MountConfig,
    RadarConfig,
    SunConfig,
    SurfaceConfig,
    TerrainConfig,
)


def terrain(cfg: TerrainConfig, window=None) -> Terrain:
    """The terrain of ``cfg``: a procedural kind with its seed, or a real DEM (only its
    ``window``, a :class:`landsight.scenes.dem_window.DemWindow`, where given); with the
    sub-DEM detail keys (:mod:`landsight.scenes.detail`) added to the DEM after it is
    loaded, or replacing the procedural kind's own rocks and craters."""
    from landsight.scenes.detail import SubDemDetail, add_detail, procedural_overrides
    from landsight.scenes.grid import GeoGrid

    detail = SubDemDetail(cfg.rock_abundance, cfg.crater_density_per_km2,
                          cfg.detail_cell_size_m)
    overrides = {} if cfg.dem is not None else procedural_overrides(
        cfg.kind, GeoGrid.centered(cfg.size_cells, cfg.size_cells, cfg.cell_size_m), detail)
    loaded = load_terrain(cfg.kind, cfg.dem, seed=cfg.seed, size_cells=cfg.size_cells,
                          cell_size_m=cfg.cell_size_m, window=window, **overrides)
    return loaded if cfg.dem is None else add_detail(loaded, detail, cfg.seed)


def sun(cfg: SunConfig, body: str | None = None) -> Sun:
    """The sun of ``cfg`` (a point sun, or a disc with ``disc = true``) on ``body``
    (default :data:`landsight.scenes.body.DEFAULT_BODY`), whose distance and irradiance
    fill those ``cfg`` leaves out (:func:`landsight.studies.config.body_defaults.resolve_sun`)."""
    from landsight.scenes.body import DEFAULT_BODY, get_body
    from landsight.studies.config.body_defaults import resolve_sun

    b = get_body(body or DEFAULT_BODY)
    cfg = resolve_sun(cfg, b)
    return Sun(cfg.elevation_deg, cfg.azimuth_deg, cfg.irradiance_w_m2,
               sky_fraction=cfg.sky_fraction, distance_au=cfg.distance_au, disc=cfg.disc,
               body=b.name)


def mount(cfg: MountConfig) -> Mount:
    """A sensor's mounting on the spacecraft (offsets in m, attitude in deg)."""
    return Mount(cfg.offset_x_m, cfg.offset_y_m, cfg.offset_z_m,
                 Attitude(cfg.roll_deg, cfg.pitch_deg, cfg.yaw_deg))


def surface(sc: SurfaceConfig, terrain: Terrain | None = None) -> Surface:
    """The world's surface of the ``surface`` section: its reflectance model (a preset's
    albedo unless ``preset_albedo = false``), shading normals and albedo map.

    A map (``sc.albedo_map``) is read onto ``terrain``'s grid (:func:`with_albedo_map`),
    so ``terrain`` is needed then.
    """
    from landsight.renderers.regolith import make_surface

    if sc.reflectance is None:  # not resolved for a body: the default body's surface
        from landsight.scenes.body import BODIES, DEFAULT_BODY
        from landsight.studies.config.body_defaults import resolve_surface

        sc = resolve_surface(sc, BODIES[DEFAULT_BODY])
    albedo = None if (sc.regolith_preset and sc.preset_albedo) else sc.albedo
    base = replace(make_surface(sc.reflectance, albedo, sc.reflectance_params,
                                sc.regolith_preset), normals=sc.normals)
    if sc.albedo_map is None:
        return base
    if terrain is None:
        raise ValueError("an albedo map is read onto a terrain's grid: pass the terrain")
    return with_albedo_map(base, sc.albedo_map, terrain)


def with_albedo_map(base: Surface, path: str, terrain: Terrain,
                    field: str = "surface.albedo_map") -> Surface:
    """``base`` with the albedo raster ``path`` resampled onto ``terrain``'s grid
    (:func:`landsight.scenes.albedo_map.read_albedo_map`; cells it does not cover keep
    ``base.albedo``), checked against the model's energy bound; errors name ``field``."""
    from landsight.renderers.regolith import check_surface
    from landsight.scenes.albedo_map import read_albedo_map

    amap = read_albedo_map(path, terrain, base.albedo, field=field)
    mapped = replace(base, albedo_map=amap)
    try:
        check_surface(mapped)
    except InputError as exc:  # the scalar passed at load time: the map broke the bound
        raise InputError(field, exc.message) from None
    return mapped


def camera(cc: CameraConfig) -> CameraModel:
    """Square pinhole intrinsics: ``fov_deg``, else ``ifov_mrad``, else the default IFOV."""
    if cc.fov_deg is not None:
        return CameraModel.from_fov(cc.fov_deg, cc.resolution_px)
    if cc.ifov_mrad is not None:
        return CameraModel(cc.resolution_px, cc.resolution_px, cc.ifov_mrad)
    return CameraModel(cc.resolution_px, cc.resolution_px)


def render_settings(cc: CameraConfig, seed: int) -> RenderSettings:
    """How the radiance is rendered; ``seed`` seeds the sampler."""
    return RenderSettings(spp=cc.spp, seed=seed, integrator=cc.integrator,
                          max_depth=cc.max_depth)


def sensor(cc: CameraConfig) -> SensorModel:
    """The radiance-to-DN chain at the configured (or first auto) exposure time."""
    return SensorModel(exposure_s=cc.exposure_s)


def exposure(cc: CameraConfig) -> ExposureControl:
    """Fixed or automatic exposure control."""
    return ExposureControl(cc.exposure, cc.auto_percentile, cc.auto_target)


def noise(cc: CameraConfig) -> NoiseModel | None:
    """Detector noise (shot, read, dark, PRNU/DSNU, full well), or None without ``noise``."""
    if not cc.noise:
        return None
    return NoiseModel(cc.gain_e_per_dn, cc.read_noise_e, cc.dark_current_e_s, cc.full_well_e,
                      cc.prnu, cc.dsnu_e_s, fpn_seed=cc.fpn_seed)


def jitter(cc: CameraConfig, seed: int) -> JitterModel:
    """Line-of-sight motion during the exposure; ``seed`` draws its random part."""
    return JitterModel(cc.jitter_rate_mrad_s, cc.jitter_direction_deg, cc.jitter_rms_mrad_s,
                       cc.jitter_corner_hz, seed=seed)


def optics(cc: CameraConfig, seed: int) -> Optics | None:
    """PSF and jitter blur, or None where both are off (the frame is then not filtered)."""
    j = jitter(cc, seed)
    if cc.psf == "none" and not j.active:
        return None
    return Optics(cc.psf, cc.psf_sigma_px, cc.airy_radius_px, j if j.active else None)



def lidar(lc: LidarConfig, **extra) -> LidarModel:
    """A flash lidar of ``beams`` x ``beams`` or ``[rows, cols]`` (``extra``: further
    model fields the study config does not have, e.g. ``jitter_deg``)."""
    from landsight.studies.config.sensors import beam_grid

    rows, cols = beam_grid(lc)
    fields = {"rows": rows, "cols": cols, "fov_x_deg": lc.fov_deg,
              "fov_y_deg": lc.fov_deg, "divergence_mrad": lc.divergence_mrad,
              "subrays": lc.subrays, "range_mode": lc.range_mode, "noise_m": lc.noise_m}
    return LidarModel(**{**fields, **extra})


def radar(rc: RadarConfig, **extra) -> RadarModel:
    """A radar of ``beams`` x ``beams`` wide beams (``extra`` as for :func:`lidar`)."""
    from landsight.studies.config.sensors import beam_grid

    rows, cols = beam_grid(rc)
    fields = {"rows": rows, "cols": cols, "fov_x_deg": rc.fov_deg,
              "fov_y_deg": rc.fov_deg, "beamwidth_deg": rc.beamwidth_deg,
              "subrays": rc.subrays, "range_mode": rc.range_mode, "noise_m": rc.noise_m}
    return RadarModel(**{**fields, **extra})

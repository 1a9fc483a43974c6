"""From validated config sections to the models the layers below take.

This is the one place where a study's configuration (:mod:`landsight.studies.config`)
becomes terrain, sun, surface, camera, sensor-chain and mount objects. The study
pipeline and the CLI commands both call it: the CLI fills config sections from its
options (:mod:`landsight.studies.cli.sections`) instead of assembling models itself,
so that a value means the same thing, with the same valid range, wherever it is given.

Every function here is pure: no Mitsuba variant is set and nothing touches the disk
(a real DEM is read only by :func:`terrain`).
"""

from __future__ import annotations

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
from landsight.studies.config import (
    CameraConfig,
    LidarConfig,
    MountConfig,
    RadarConfig,
    SunConfig,
    TerrainConfig,
)


def terrain(cfg: TerrainConfig) -> Terrain:
    """The terrain of ``cfg``: a procedural kind with its seed, or a real DEM."""
    return load_terrain(cfg.kind, cfg.dem, seed=cfg.seed, size_cells=cfg.size_cells,
                        cell_size_m=cfg.cell_size_m)


def sun(cfg: SunConfig) -> Sun:
    """The sun of ``cfg`` (a point sun, or a disc with ``disc = true``)."""
    return Sun(cfg.elevation_deg, cfg.azimuth_deg, cfg.irradiance_w_m2,
               sky_fraction=cfg.sky_fraction, distance_au=cfg.distance_au, disc=cfg.disc)


def mount(cfg: MountConfig) -> Mount:
    """A sensor's mounting on the spacecraft (offsets in m, attitude in deg)."""
    return Mount(cfg.offset_x_m, cfg.offset_y_m, cfg.offset_z_m,
                 Attitude(cfg.roll_deg, cfg.pitch_deg, cfg.yaw_deg))


def surface(cc: CameraConfig) -> Surface:
    """The terrain's reflectance model of the camera section (a preset's albedo unless
    ``preset_albedo = false``)."""
    from landsight.renderers.regolith import make_surface

    albedo = None if (cc.regolith_preset and cc.preset_albedo) else cc.albedo
    return make_surface(cc.reflectance, albedo, cc.reflectance_params, cc.regolith_preset)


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
    """A square flash lidar of ``beams`` x ``beams`` (``extra``: further model fields the
    study config does not have, e.g. the CLI's ``rows``, ``cols`` or ``jitter_deg``)."""
    fields = {"rows": lc.beams, "cols": lc.beams, "fov_x_deg": lc.fov_deg,
              "fov_y_deg": lc.fov_deg, "divergence_mrad": lc.divergence_mrad,
              "subrays": lc.subrays, "range_mode": lc.range_mode, "noise_m": lc.noise_m}
    return LidarModel(**{**fields, **extra})


def radar(rc: RadarConfig, **extra) -> RadarModel:
    """A radar of ``beams`` x ``beams`` wide beams (``extra`` as for :func:`lidar`)."""
    fields = {"rows": rc.beams, "cols": rc.beams, "fov_x_deg": rc.fov_deg,
              "fov_y_deg": rc.fov_deg, "beamwidth_deg": rc.beamwidth_deg,
              "subrays": rc.subrays, "range_mode": rc.range_mode, "noise_m": rc.noise_m}
    return RadarModel(**{**fields, **extra})

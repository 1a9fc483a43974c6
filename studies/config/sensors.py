"""Study configuration, the sensor sections: camera, lidar, radar and their mounts.

Part of the study schema of :mod:`landsight.studies.config.study` (which re-exports every
class here); each value's range is the model's below it (renderers), stated once.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import ConfigDict, Field, model_validator

from landsight.core.errors import Bounds, InputError
from landsight.hazard.elevation_map import MAP_CELL_M_RANGE
from landsight.hazard.lander import FOOTPRINT_M_RANGE
from landsight.renderers.beam_sensor import FIELD_RANGES as BEAM_RANGES
from landsight.renderers.camera import MAX_DEPTH_RANGE, SPP_RANGE
from landsight.renderers.detector_noise import (
    DARK_CURRENT_E_S_RANGE,
    DSNU_E_S_RANGE,
    FULL_WELL_E_RANGE,
    GAIN_E_PER_DN_RANGE,
    PRNU_RANGE,
    READ_NOISE_E_RANGE,
    check_gain,
)
from landsight.renderers.intrinsics import RESOLUTION_PX_RANGE
from landsight.renderers.lidar import DIVERGENCE_MRAD_RANGE, LidarModel
from landsight.renderers.optics import JITTER_CORNER_HZ_RANGE, JITTER_RATE_MRAD_S_RANGE
from landsight.renderers.radar import BEAMWIDTH_DEG_RANGE, RadarModel
from landsight.renderers.ray_budget import check_ray_count
from landsight.studies.config.base import Angle, Strict, default_of, within
from landsight.studies.config.sensor_plugins import BUILT_IN_NAMES, plugin_names, plugin_section

#: A sensor's mounting offset from the spacecraft's reference point, metres: it sits on
#: the spacecraft, within 100 m of it.
MOUNT_OFFSET_M_RANGE = Bounds(-100.0, 100.0)


class MountConfig(Strict):
    """Sensor mounting on the spacecraft (the paper's o_x, o_y, theta_x, theta_y)."""

    offset_x_m: within(MOUNT_OFFSET_M_RANGE, float) = 0.0
    offset_y_m: within(MOUNT_OFFSET_M_RANGE, float) = 0.0
    offset_z_m: within(MOUNT_OFFSET_M_RANGE, float) = 0.0
    roll_deg: Angle = 0.0
    pitch_deg: Angle = 0.0
    yaw_deg: Angle = 0.0


#: The surface keys that were the camera's before the world owned its surface.
SURFACE_KEYS = ("albedo", "reflectance", "reflectance_params", "regolith_preset",
                "preset_albedo")


#: Study keys that were renamed or moved -> their keys now: refused naming the new one,
#: in a section and in a sweep alike (one spelling).
RENAMED_KEYS = {"sensors.lidar.return_mode": "sensors.lidar.range_mode",
                "sensors.radar.return_mode": "sensors.radar.range_mode",
                **{f"sensors.camera.{k}": f"surface.{k}" for k in SURFACE_KEYS}}


class CameraConfig(Strict):
    resolution_px: within(RESOLUTION_PX_RANGE) = 512
    fov_deg: Annotated[float, Field(gt=0, lt=180)] | None = None
    ifov_mrad: Annotated[float, Field(gt=0, le=100)] | None = None
    spp: within(SPP_RANGE) = 16
    integrator: Literal["direct", "path"] = "direct"
    #: Path length of the "path" integrator (3 = one bounce of interreflection).
    max_depth: within(MAX_DEPTH_RANGE) = 3
    window_m: within(FOOTPRINT_M_RANGE, float) | None = None  # spans a lander footprint
    mount: MountConfig = MountConfig()
    # the sensor chain (renderers.detector_noise / exposure / optics); the defaults
    # reproduce the noise-free camera. The surface it sees is the world's ([surface]).
    noise: bool = False
    gain_e_per_dn: within(GAIN_E_PER_DN_RANGE, float) = 4.0
    read_noise_e: within(READ_NOISE_E_RANGE, float) = 10.0
    dark_current_e_s: within(DARK_CURRENT_E_S_RANGE, float) = 25.0
    full_well_e: within(FULL_WELL_E_RANGE, float) = 16000.0
    prnu: within(PRNU_RANGE, float) = 0.01
    dsnu_e_s: within(DSNU_E_S_RANGE, float) = 5.0
    fpn_seed: Annotated[int, Field(ge=0, lt=2**32)] = 0
    exposure: Literal["fixed", "auto"] = "fixed"
    exposure_s: Annotated[float, Field(gt=0, le=1000)] = 0.01
    auto_percentile: Annotated[float, Field(gt=0, le=100)] = 99.0
    auto_target: Annotated[float, Field(gt=0, le=1)] = 0.8
    psf: Literal["none", "gaussian", "airy"] = "none"
    psf_sigma_px: Annotated[float, Field(gt=0, le=64)] = 0.5
    airy_radius_px: Annotated[float, Field(gt=0, le=64)] = 1.22
    jitter_rate_mrad_s: within(JITTER_RATE_MRAD_S_RANGE, float) = 0.0
    jitter_direction_deg: Annotated[float, Field(ge=-360, le=360)] = 0.0
    jitter_rms_mrad_s: within(JITTER_RATE_MRAD_S_RANGE, float) = 0.0
    jitter_corner_hz: within(JITTER_CORNER_HZ_RANGE, float) = 10.0

    @model_validator(mode="before")
    @classmethod
    def _moved_to_surface(cls, data):
        # the surface is the world's, which every sensor sees, not the camera's
        if isinstance(data, dict):
            for key in SURFACE_KEYS:
                if key in data:
                    raise InputError(key, f"is no longer a camera key: use surface.{key} (the "
                                          "world's surface, seen by every sensor)")
        return data

    @model_validator(mode="after")
    def _sizes(self) -> CameraConfig:
        # a DN step wider than the full well reads 0 DN everywhere; and the render's
        # samples must fit one Dr.Jit launch (renderers.ray_budget)
        check_gain(self.gain_e_per_dn, self.full_well_e, "gain_e_per_dn")
        n = self.resolution_px
        check_ray_count("spp", n * n * self.spp, f"{n} x {n} px x {self.spp} spp")
        return self

    @model_validator(mode="after")
    def _intrinsics(self) -> CameraConfig:
        from landsight.renderers.intrinsics import DEFAULT_IFOV_MRAD, CameraModel

        if self.fov_deg is not None and self.ifov_mrad is not None:
            raise InputError("fov_deg", "give fov_deg or ifov_mrad, not both")
        if self.fov_deg is None:
            CameraModel(self.resolution_px, self.resolution_px,
                        self.ifov_mrad or DEFAULT_IFOV_MRAD)  # field of view below 180 deg
        # the jitter blur kernel spans the line of sight's travel over the exposure
        ifov_mrad = (math.radians(self.fov_deg) * 1e3 / self.resolution_px if self.fov_deg
                     else self.ifov_mrad or DEFAULT_IFOV_MRAD)
        travel_px = ((self.jitter_rate_mrad_s + 3.0 * self.jitter_rms_mrad_s)
                     * self.exposure_s / ifov_mrad)
        if travel_px > self.resolution_px:
            raise InputError("jitter_rate_mrad_s",
                             f"blurs the line of sight over {travel_px:.3g} px in the exposure, "
                             f"more than the {self.resolution_px} px image")
        return self


BeamCount = within(BEAM_RANGES["rows"]) | Annotated[list[within(BEAM_RANGES["rows"])],
                                                   Field(min_length=2, max_length=2)]


class BeamConfig(Strict):
    """What the lidar's and the radar's sections share: the elevation map of a scan and
    the sensor's mount (the beam model's own keys are each section's)."""

    cell_size_m: within(MAP_CELL_M_RANGE, float) | None = None
    #: How the points of one elevation cell combine (:func:`landsight.hazard.
    #: elevation_map.grid_points`), and whether enclosed UNKNOWN holes are filled.
    reducer: Literal["mean", "min", "max"] = "mean"
    fill_holes: bool = False
    mount: MountConfig = MountConfig()
    #: Roughness beyond what the range noise explains (hazard.noise_roughness); false:
    #: the plain largest residual, the paper's reading.
    roughness_beyond_noise: bool = True

    @model_validator(mode="before")
    @classmethod
    def _beams(cls, data):
        return _check_beams(data)

    @model_validator(mode="after")
    def _rays(self) -> BeamConfig:
        return _beam_rays(self)


class LidarConfig(BeamConfig):
    """The lidar (:class:`landsight.renderers.lidar.LidarModel`; its ranges and defaults)."""

    #: Beams per side, or ``[rows, cols]``.
    beams: BeamCount = default_of(LidarModel, "rows")
    fov_deg: within(BEAM_RANGES["fov_x_deg"], float) | None = None
    divergence_mrad: within(DIVERGENCE_MRAD_RANGE, float) = default_of(LidarModel,
                                                                       "divergence_mrad")
    subrays: within(BEAM_RANGES["subrays"]) = default_of(LidarModel, "subrays")
    noise_m: within(BEAM_RANGES["noise_m"], float) = default_of(LidarModel, "noise_m")
    range_mode: Literal[LidarModel.RANGE_MODES] = default_of(LidarModel, "range_mode")

    @model_validator(mode="before")
    @classmethod
    def _renamed(cls, data):
        # the former name is refused naming the new one, not read as it (one spelling)
        if isinstance(data, dict) and "return_mode" in data:
            raise InputError("return_mode", "is no longer a key: use sensors.lidar.range_mode")
        return data


class RadarConfig(BeamConfig):
    """The radar (:class:`landsight.renderers.radar.RadarModel`; its ranges and defaults)."""

    #: Beams per side, or ``[rows, cols]``.
    beams: BeamCount = default_of(RadarModel, "rows")
    fov_deg: within(BEAM_RANGES["fov_x_deg"], float) | None = None
    beamwidth_deg: within(BEAMWIDTH_DEG_RANGE, float) = default_of(RadarModel, "beamwidth_deg")
    subrays: within(BEAM_RANGES["subrays"]) = default_of(RadarModel, "subrays")
    noise_m: within(BEAM_RANGES["noise_m"], float) = default_of(RadarModel, "noise_m")
    range_mode: Literal[RadarModel.RANGE_MODES] = default_of(RadarModel, "range_mode")


def _beam_rays(section):
    """A beam sensor's ``rows * cols * subrays`` must fit one Dr.Jit launch (its model checks
    the same; here it is refused when the study loads)."""
    (rows, cols), k = beam_grid(section), section.subrays
    check_ray_count("subrays", rows * cols * k, f"{rows} x {cols} beams x {k} sub-rays")
    return section


def _check_beams(data):
    """``beams``: a side or ``[rows, cols]``, each an integer in the model's range; refused
    in one line naming both forms (before pydantic's error per union branch)."""
    if not isinstance(data, dict) or "beams" not in data:
        return data
    b = data["beams"]
    bounds = BEAM_RANGES["rows"]
    sides = list(b) if isinstance(b, list | tuple) else [b]
    ok = isinstance(b, list | tuple) == (len(sides) == 2) and len(sides) in (1, 2)
    for v in sides if ok else ():
        try:
            ok = ok and isinstance(v, int) and bounds.check_integer("beams", v) == v
        except InputError:
            ok = False
    if not ok:
        raise InputError("beams", f"must be an integer in {BEAM_RANGES['rows'].describe()} "
                                  f"or [rows, cols] of such integers, got {b!r}")
    return data


def beam_grid(section) -> tuple[int, int]:
    """``(rows, cols)`` of a beam sensor section's ``beams`` (a side or ``[rows, cols]``)."""
    b = section.beams
    return (b, b) if isinstance(b, int) else (int(b[0]), int(b[1]))


class SensorsConfig(Strict):
    """One section per built-in sensor, and one per plugin sensor
    (:mod:`landsight.studies.config.sensor_plugins`) validated by the plugin's own model and kept
    as plain data with its defaults filled (``config.sensors.<name>``)."""

    # a plugin's section is an extra key; anything else is refused by the validator below
    model_config = ConfigDict(**{**Strict.model_config, "extra": "allow"})

    camera: CameraConfig = CameraConfig()
    lidar: LidarConfig = LidarConfig()
    radar: RadarConfig = RadarConfig()

    @model_validator(mode="before")
    @classmethod
    def _plugin_sections(cls, data):
        if not isinstance(data, dict):
            return data
        extra = [k for k in data if k not in BUILT_IN_NAMES]
        if not extra:
            return data
        plugins = plugin_names()
        out = dict(data)
        for name in extra:
            if name not in plugins:
                raise InputError(name, "no such sensor (built-in: "
                                       f"{', '.join(BUILT_IN_NAMES)}; plugins: "
                                       f"{', '.join(plugins) or 'none installed'})")
            out[name] = plugin_section(name, data[name])
        return out


#: The built-in sensors, in the order of their config sections.
SENSOR_NAMES = tuple(SensorsConfig.model_fields)


def sensor_names() -> tuple[str, ...]:
    """Every sensor a suite may name: the built-ins, then the installed plugins."""
    return SENSOR_NAMES + plugin_names()

"""Study configuration: a strict, versioned TOML schema validated by pydantic.

A study is one TOML file: terrain, lander, sun, spacecraft, sensors, rule sets,
site-selection policy and a sweep over any of those fields. Unknown keys are
errors; every value is range-checked; errors are reported as one line naming
the dotted key and what is allowed (:class:`landsight.core.errors.InputError`).

The sweep maps dotted keys (``"sun.elevation_deg"``) to a list of values or a
range (``{start, stop, num}`` inclusive, or ``{start, stop, step}``), plus the
special key ``"suite"`` (a list of sensor lists). It expands to the cartesian
product, in the order the keys are written, each sample with a stable id.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    AliasChoices,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from landsight.core.errors import InputError
from landsight.core.exr import COMPRESSIONS
from landsight.renderers.beam_sensor import FIELD_RANGES as BEAM_RANGES
from landsight.renderers.camera import MAX_DEPTH_RANGE, SPP_RANGE
from landsight.renderers.intrinsics import RESOLUTION_PX_RANGE
from landsight.renderers.lidar import DIVERGENCE_MRAD_RANGE, LidarModel
from landsight.renderers.radar import BEAMWIDTH_DEG_RANGE, RadarModel
from landsight.scenes.procedural import SIZE_CELLS_RANGE, TERRAIN_KINDS
from landsight.scenes.surface import REFLECTANCE_MODELS
from landsight.studies.config_types import Angle, Finite, PositiveFloat, Strict, default_of, within
from landsight.studies.provenance import config_hash, input_file_digests
from landsight.studies.validation import format_validation_error

SCHEMA_VERSION = 1
#: The sweep key that repeats every sample (independent random numbers, same parameters).
REPLICATES_KEY = "replicates"
MAX_REPLICATES = 1000


class TerrainConfig(Strict):
    """A procedural terrain (``kind`` + ``seed``) or a real DEM (``dem``), not both."""

    kind: Literal[TERRAIN_KINDS] = "default"
    dem: str | None = None
    seed: Annotated[int, Field(ge=0, lt=2**32)] = 0
    size_cells: within(SIZE_CELLS_RANGE) = 256
    cell_size_m: Annotated[float, Field(gt=0, le=100)] = 0.5


class LanderConfig(Strict):
    """The lander (:class:`landsight.hazard.lander.LanderSpec`): a preset, then any field given
    here.

    ``preset`` names a shipped preset (``hazard/landers/*.toml``) or a TOML file (relative
    paths resolve against the study file's folder). Every other key left out takes the
    preset's value, or the :class:`landsight.hazard.lander.LanderSpec` default without a preset:
    a 4 m plate (``footprint_m``) on four pads, 15 deg tilt limit (``slope_limit_deg``),
    0.5 m belly clearance (``obstacle_limit_m``), heading unknown. The ranges are
    :class:`landsight.hazard.lander.LanderSpec`'s, checked when the study loads.
    """

    preset: str | None = None
    footprint_m: PositiveFloat | None = None
    slope_limit_deg: PositiveFloat | None = None
    obstacle_limit_m: PositiveFloat | None = None
    pad_count: Annotated[int, Field(strict=True)] | None = None
    pad_diameter_m: PositiveFloat | None = None
    pad_angles_deg: list[float] | None = None
    yaw_deg: Annotated[float, Field(allow_inf_nan=False)] | None = None
    yaw_samples: Annotated[int, Field(strict=True)] | None = None

    @model_validator(mode="after")
    def _valid_spec(self) -> LanderConfig:
        try:
            self.spec()
        except InputError as exc:
            # the formatter below names the key: lander.preset or lander.<field>
            field = "preset" if exc.field == "lander" else exc.field.removeprefix("lander.")
            raise InputError(field, exc.message) from None
        return self

    def spec(self):
        """The resolved :class:`landsight.hazard.lander.LanderSpec`."""
        from landsight.hazard.lander import LanderSpec, load_lander

        fields = {k: v for k, v in self.model_dump().items() if k != "preset" and v is not None}
        if "pad_angles_deg" in fields:
            fields["pad_angles_deg"] = tuple(fields["pad_angles_deg"])
        if self.preset is not None:
            return load_lander(self.preset, **fields)
        return LanderSpec(**fields)


class SunConfig(Strict):
    elevation_deg: Annotated[float, Field(gt=0, le=90)] = 30.0
    azimuth_deg: Annotated[float, Field(ge=0, lt=360)] = 135.0
    irradiance_w_m2: PositiveFloat = 586.2
    sky_fraction: Annotated[float, Field(ge=0, lt=1)] = 0.0
    # solar disc (renderers.sun_disc): penumbrae and the shadow_fraction truth
    disc: bool = False
    distance_au: Annotated[float, Field(gt=0, le=100)] = 1.524


class SpacecraftConfig(Strict):
    """Spacecraft reference origin above the terrain, and its attitude."""

    altitude_m: Annotated[float, Field(gt=0, le=20000)] = 200.0
    x_m: Finite = 0.0
    y_m: Finite = 0.0
    roll_deg: Angle = 0.0
    pitch_deg: Angle = 0.0
    yaw_deg: Angle = 0.0
    attitude_jitter_deg: Annotated[float, Field(ge=0, le=10)] = 0.0


class MountConfig(Strict):
    """Sensor mounting on the spacecraft (the paper's o_x, o_y, theta_x, theta_y)."""

    offset_x_m: Finite = 0.0
    offset_y_m: Finite = 0.0
    offset_z_m: Finite = 0.0
    roll_deg: Angle = 0.0
    pitch_deg: Angle = 0.0
    yaw_deg: Angle = 0.0


class CameraConfig(Strict):
    resolution_px: within(RESOLUTION_PX_RANGE) = 512
    fov_deg: Annotated[float, Field(gt=0, lt=180)] | None = None
    ifov_mrad: Annotated[float, Field(gt=0, le=100)] | None = None
    spp: within(SPP_RANGE) = 16
    integrator: Literal["direct", "path"] = "direct"
    #: Path length of the "path" integrator (3 = one bounce of interreflection).
    max_depth: within(MAX_DEPTH_RANGE) = 3
    albedo: Annotated[float, Field(ge=0, le=1)] = 0.25
    window_m: Annotated[float, Field(gt=0)] | None = None
    mount: MountConfig = MountConfig()
    # radiometric fidelity (renderers.regolith / noise / exposure / optics); the defaults
    # reproduce the noise-free Lambertian camera
    reflectance: Literal[REFLECTANCE_MODELS] = "lambert"
    reflectance_params: dict[str, float | str] = {}
    regolith_preset: Literal["moon", "mars"] | None = None
    preset_albedo: bool = True  # with a preset: its albedo (true) or `albedo` (false)
    noise: bool = False
    gain_e_per_dn: Annotated[float, Field(gt=0)] = 4.0
    read_noise_e: Annotated[float, Field(ge=0)] = 10.0
    dark_current_e_s: Annotated[float, Field(ge=0)] = 25.0
    full_well_e: Annotated[float, Field(gt=0)] = 16000.0
    prnu: Annotated[float, Field(ge=0, le=0.5)] = 0.01
    dsnu_e_s: Annotated[float, Field(ge=0)] = 5.0
    fpn_seed: Annotated[int, Field(ge=0, lt=2**32)] = 0
    exposure: Literal["fixed", "auto"] = "fixed"
    exposure_s: Annotated[float, Field(gt=0, le=1000)] = 0.01
    auto_percentile: Annotated[float, Field(gt=0, le=100)] = 99.0
    auto_target: Annotated[float, Field(gt=0, le=1)] = 0.8
    psf: Literal["none", "gaussian", "airy"] = "none"
    psf_sigma_px: Annotated[float, Field(gt=0, le=64)] = 0.5
    airy_radius_px: Annotated[float, Field(gt=0, le=64)] = 1.22
    jitter_rate_mrad_s: Annotated[float, Field(ge=0)] = 0.0
    jitter_direction_deg: Annotated[float, Field(ge=-360, le=360)] = 0.0
    jitter_rms_mrad_s: Annotated[float, Field(ge=0)] = 0.0
    jitter_corner_hz: Annotated[float, Field(gt=0)] = 10.0

    @model_validator(mode="after")
    def _surface(self) -> CameraConfig:
        # the reflectance parameters are checked when the study loads, not when a sample
        # fails (an unknown name used to be accepted and ignored)
        from landsight.renderers.regolith import make_surface

        try:
            make_surface(self.reflectance, None if (self.regolith_preset and self.preset_albedo)
                         else self.albedo, self.reflectance_params, self.regolith_preset)
        except InputError as exc:
            raise InputError(exc.field if exc.field in ("albedo", "regolith_preset")
                             else "reflectance_params", exc.message) from None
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


class LidarConfig(Strict):
    """The lidar (:class:`landsight.renderers.lidar.LidarModel`; its ranges and defaults)."""

    beams: within(BEAM_RANGES["rows"]) = default_of(LidarModel, "rows")
    fov_deg: within(BEAM_RANGES["fov_x_deg"], float) | None = None
    divergence_mrad: within(DIVERGENCE_MRAD_RANGE, float) = default_of(LidarModel,
                                                                       "divergence_mrad")
    subrays: within(BEAM_RANGES["subrays"]) = default_of(LidarModel, "subrays")
    noise_m: within(BEAM_RANGES["noise_m"], float) = default_of(LidarModel, "noise_m")
    #: ``return_mode`` is its former name, still accepted
    range_mode: Literal[LidarModel.RANGE_MODES] = Field(
        default_of(LidarModel, "range_mode"),
        validation_alias=AliasChoices("range_mode", "return_mode"))
    cell_size_m: Annotated[float, Field(gt=0)] | None = None
    mount: MountConfig = MountConfig()
    #: Roughness beyond what the range noise explains (hazard.noise_roughness); false:
    #: the plain largest residual, the paper's reading.
    roughness_beyond_noise: bool = True


class RadarConfig(Strict):
    """The radar (:class:`landsight.renderers.radar.RadarModel`; its ranges and defaults)."""

    beams: within(BEAM_RANGES["rows"]) = default_of(RadarModel, "rows")
    fov_deg: within(BEAM_RANGES["fov_x_deg"], float) | None = None
    beamwidth_deg: within(BEAMWIDTH_DEG_RANGE, float) = default_of(RadarModel, "beamwidth_deg")
    subrays: within(BEAM_RANGES["subrays"]) = default_of(RadarModel, "subrays")
    noise_m: within(BEAM_RANGES["noise_m"], float) = default_of(RadarModel, "noise_m")
    range_mode: Literal[RadarModel.RANGE_MODES] = default_of(RadarModel, "range_mode")
    cell_size_m: Annotated[float, Field(gt=0)] | None = None
    mount: MountConfig = MountConfig()
    roughness_beyond_noise: bool = True


class SensorsConfig(Strict):
    """One section per sensor; a sensor added here (and to
    :data:`landsight.studies.sensing.SENSORS`) may appear in a suite."""

    camera: CameraConfig = CameraConfig()
    lidar: LidarConfig = LidarConfig()
    radar: RadarConfig = RadarConfig()


#: The sensors a study knows, in the order of their config sections.
SENSOR_NAMES = tuple(SensorsConfig.model_fields)


class RulesConfig(Strict):
    """Terrain rule bases per sensor by name (shipped TOML in hazard/rules) or path, and
    the family of certainty rules (fusion/rules).

    ``radar = "slope"`` (slope column of Table I) is this project's default: the paper's
    radar detects slope only (Table II), and a Table I roughness at cells of tens of
    metres would call every cell ROCKY.
    """

    lidar: str = "table1"
    radar: str = "slope"
    camera: str = "camera"
    certainty: Literal["paper", "sun-aware"] = "paper"
    fusion_form: Literal["literal", "general"] = "literal"


class FusionConfig(Strict):
    """Common grid and placement of the fusion.

    ``cell_size_m = None`` is the paper's choice (the coarsest sensor's cells); the
    default 1 m is this project's, so that the lander footprint spans several cells.
    """

    cell_size_m: Annotated[float, Field(gt=0, le=100)] | None = 1.0
    placement: Literal["general", "nadir"] = "general"
    resample: Literal["nearest", "area"] = "nearest"


class SiteConfig(Strict):
    """Site selection (:mod:`landsight.fusion.site`).

    ``rule = "footprint"`` (default) asks the whole lander footprint to be safe and
    certain; ``"paper"`` is the paper's one-cell rule. Where no site meets the
    thresholds the best reachable one is chosen and recorded with ``meets_threshold =
    false``; ``strict = true`` records no site instead.
    """

    target_x_m: Finite = 0.0
    target_y_m: Finite = 0.0
    min_certainty: Annotated[float, Field(ge=0, le=1)] = 0.0
    max_divert_m: Annotated[float, Field(gt=0)] | None = None
    rule: Literal["footprint", "paper"] = "footprint"
    strict: bool = False


class OutputConfig(Strict):
    """What the dataset files look like (not what is computed: metrics do not depend on it)."""

    #: EXR compression of every product (:data:`landsight.core.exr.COMPRESSIONS`, all
    #: lossless).
    #: Default "none": ZIP compressing a camera frame's float noise costs about as much as
    #: rendering it and only halves the file (15.7 -> 7.6 MB at 512 x 512); choose "zip"
    #: or "zstd" for archiving.
    exr_compression: Literal[tuple(COMPRESSIONS)] = "none"


class DescentConfig(Strict):
    """A descent: the spacecraft images the terrain at every step on its way down.

    Altitude falls at ``descent_rate_m_s`` from ``start_altitude_m`` to
    ``end_altitude_m`` in steps of ``time_step_s`` (the last step lands exactly on
    ``end_altitude_m``); between steps the spacecraft flies toward its current target
    at up to ``max_lateral_speed_m_s`` (a guidance proxy; 0 = no steering) and drifts at
    ``drift_x_m_s, drift_y_m_s``; with ``retarget``, each step aims at the site selected
    in the previous one (continuous retargeting). Attitude jitter is
    ``spacecraft.attitude_jitter_deg``, drawn anew at every step.
    """

    start_altitude_m: Annotated[float, Field(gt=0, le=20000)] = 600.0
    end_altitude_m: Annotated[float, Field(gt=0, le=20000)] = 60.0
    descent_rate_m_s: Annotated[float, Field(gt=0, le=1000)] = 30.0
    time_step_s: Annotated[float, Field(gt=0, le=600)] = 6.0
    max_lateral_speed_m_s: Annotated[float, Field(ge=0, le=200)] = 5.0
    drift_x_m_s: Annotated[float, Field(ge=-100, le=100)] = 0.0
    drift_y_m_s: Annotated[float, Field(ge=-100, le=100)] = 0.0
    retarget: bool = True
    save_steps: bool = False

    @model_validator(mode="after")
    def _order(self) -> DescentConfig:
        if self.end_altitude_m >= self.start_altitude_m:
            raise ValueError("end_altitude_m must be below start_altitude_m")
        if len(self.altitudes_m()) > 200:
            raise ValueError("more than 200 steps: raise descent_rate_m_s or time_step_s")
        return self

    def altitudes_m(self) -> list[float]:
        """Altitude of every step, from the start down to the end altitude."""
        drop = self.descent_rate_m_s * self.time_step_s
        n = int(math.ceil((self.start_altitude_m - self.end_altitude_m) / drop - 1e-9))
        alts = [self.start_altitude_m - k * drop for k in range(n)]
        return alts + [self.end_altitude_m]


class RangeSpec(Strict):
    start: float
    stop: float
    num: Annotated[int, Field(ge=1, le=100000)] | None = None
    step: Annotated[float, Field(gt=0)] | None = None

    @model_validator(mode="after")
    def _one_of(self) -> RangeSpec:
        if (self.num is None) == (self.step is None):
            raise ValueError("a range needs exactly one of 'num' or 'step'")
        return self

    def count(self) -> int:
        """How many values the range holds, without building them."""
        if self.num is not None:
            return int(self.num)
        return max(int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1, 0)

    def values(self) -> list[float]:
        if self.num is not None:
            if self.num == 1:
                return [self.start]
            return [self.start + (self.stop - self.start) * i / (self.num - 1)
                    for i in range(self.num)]
        n = int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1
        return [self.start + i * self.step for i in range(max(n, 0))]


class StudyConfig(Strict):
    """A whole study: the base sample plus the sweep."""

    schema_version: Literal[1] = SCHEMA_VERSION
    name: Annotated[str, Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")] = (
        "study")
    seed: Annotated[int, Field(ge=0)] = 0
    suite: list[Literal[SENSOR_NAMES]] = list(SENSOR_NAMES)
    terrain: TerrainConfig = TerrainConfig()
    lander: LanderConfig = LanderConfig()
    #: Ground-truth model the study is scored against (hazard.truth.TRUTH_MODELS).
    truth: Literal["contact", "plane-fit"] = "contact"
    #: Largest number of samples the sweep may expand to (a guard against typos such as
    #: a step of 1e-3 over 1e12).
    max_samples: Annotated[int, Field(ge=1, le=10**9)] = 1_000_000
    sun: SunConfig = SunConfig()
    #: What ``spacecraft.x_m, y_m`` and ``site.target_x_m, target_y_m`` are measured
    #: from: the terrain's centre ("terrain", default: a real DEM in projected
    #: coordinates works as is) or the world origin of the terrain's CRS ("world").
    coordinates: Literal["terrain", "world"] = "terrain"
    spacecraft: SpacecraftConfig = SpacecraftConfig()
    sensors: SensorsConfig = SensorsConfig()
    rules: RulesConfig = RulesConfig()
    fusion: FusionConfig = FusionConfig()
    site: SiteConfig = SiteConfig()
    output: OutputConfig = OutputConfig()
    descent: DescentConfig | None = None
    #: Swept keys -> values; the special key ``replicates`` (an integer) repeats every
    #: sample with independent random numbers (:mod:`landsight.studies.sweep`).
    sweep: dict[str, list[Any] | RangeSpec | int] = {}

    @field_validator("sweep")
    @classmethod
    def _replicates(cls, v: dict) -> dict:
        for key, spec in v.items():
            if key == REPLICATES_KEY:
                if isinstance(spec, bool) or not isinstance(spec, int) or not (
                        1 <= spec <= MAX_REPLICATES):
                    raise InputError(REPLICATES_KEY, f"must be an integer in [1, "
                                                     f"{MAX_REPLICATES}], got {spec!r}")
            elif isinstance(spec, int):
                raise InputError(key, "give a list of values or a range {start, stop, num}, "
                                      f"got {spec!r}")
        return v

    @field_validator("suite")
    @classmethod
    def _suite(cls, v: list[str]) -> list[str]:
        if not v:
            raise ValueError("a suite needs at least one sensor")
        if len(set(v)) != len(v):
            raise ValueError("a sensor appears twice in the suite")
        return v

    def base_dict(self) -> dict:
        """The config without the sweep, as plain data."""
        d = self.model_dump(mode="json")
        d.pop("sweep")
        return d

    def hash(self) -> str:
        """The study's identity: its config and the contents of every rule-base and lander
        file it can read (shipped or named by path), so that a changed rule file never
        resumes into a study scored with the old one."""
        return config_hash({"config": self.model_dump(mode="json"),
                            "files": input_file_digests(self)})


def parse_study(data: dict) -> StudyConfig:
    """Validate a study document (already parsed TOML) strictly."""
    terrain = data.get("terrain") if isinstance(data, dict) else None
    if isinstance(terrain, dict) and "kind" in terrain and terrain.get("dem") is not None:
        raise InputError("terrain.dem", "give a procedural 'kind' or a 'dem', not both (the "
                                        "DEM would silently win)")
    try:
        return StudyConfig.model_validate(data)
    except ValidationError as exc:
        raise format_validation_error(exc, StudyConfig) from None


def load_study(path: str | Path) -> StudyConfig:
    """Read and validate a study TOML file; relative DEM paths resolve against its folder."""
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), "study file does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(str(path), f"not valid TOML ({exc})") from None
    dem = data.get("terrain", {}).get("dem") if isinstance(data.get("terrain"), dict) else None
    if isinstance(dem, str) and not Path(dem).is_absolute():
        data["terrain"]["dem"] = str((path.parent / dem).resolve())
    sweep = data.get("sweep")
    if isinstance(sweep, dict) and isinstance(sweep.get("terrain.dem"), list):
        sweep["terrain.dem"] = [str((path.parent / v).resolve()) if isinstance(v, str)
                                and not Path(v).is_absolute() else v
                                for v in sweep["terrain.dem"]]
    lander = data.get("lander")
    preset = lander.get("preset") if isinstance(lander, dict) else None
    if isinstance(preset, str) and preset.endswith(".toml") and not Path(preset).is_absolute():
        lander["preset"] = str((path.parent / preset).resolve())
    study = parse_study(data)
    check_dem_paths(study)
    return study


def check_dem_paths(study: StudyConfig) -> None:
    """Every DEM the study or its sweep names exists (each distinct path once)."""
    spec = study.sweep.get("terrain.dem")
    dems = {study.terrain.dem} | (set(spec) if isinstance(spec, list) else set())
    for dem in sorted(d for d in dems if isinstance(d, str)):
        if not Path(dem).is_file():
            raise InputError("terrain.dem", f"file does not exist: {dem}")

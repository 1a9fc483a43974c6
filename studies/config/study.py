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
from typing import Annotated, Any, Literal

from pydantic import (
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from landsight.core.errors import Bounds, InputError
from landsight.core.exr import COMPRESSIONS
from landsight.hazard.lander import (
    FOOTPRINT_M_RANGE,
    OBSTACLE_M_RANGE,
    PAD_COUNT_RANGE,
    SLOPE_DEG_RANGE,
    YAW_DEG_RANGE,
    YAW_SAMPLES_RANGE,
)
from landsight.hazard.landing import DIVERT_M_RANGE
from landsight.scenes.body import BODY_NAMES, COORDINATE_M_RANGE, surface_choice
from landsight.scenes.dem_window import DEM_READS
from landsight.scenes.detail import CRATER_DENSITY_RANGE, DETAIL_CELL_RANGE, ROCK_ABUNDANCE_RANGE
from landsight.scenes.procedural import SIZE_CELLS_RANGE, TERRAIN_KINDS
from landsight.scenes.sun import IRRADIANCE_W_M2_RANGE
from landsight.scenes.surface import REFLECTANCE_MODELS, SHADING_NORMALS
from landsight.studies.config.base import Angle, Strict, within
from landsight.studies.config.provenance import config_hash, input_file_digests
from landsight.studies.config.sensors import (  # noqa: F401  (re-exported: one schema)
    SENSOR_NAMES,
    CameraConfig,
    LidarConfig,
    MountConfig,
    RadarConfig,
    SensorsConfig,
    sensor_names,
)
from landsight.studies.config.validation import format_validation_error

SCHEMA_VERSION = 1
#: The sweep key that repeats every sample (independent random numbers, same parameters).
REPLICATES_KEY = "replicates"
MAX_REPLICATES = 1000


class TerrainConfig(Strict):
    """A procedural terrain (``kind`` + ``seed``) or a real DEM (``dem``), not both.

    Sub-DEM detail (:mod:`landsight.scenes.detail`), on either: ``rock_abundance``
    (Golombek-Rapp ``k``, 0 = no rocks), ``crater_density_per_km2`` (craters >= 2 m per
    km^2), None = the kind's own (procedural) or none (DEM); ``detail_cell_size_m``
    refines a DEM first (a whole divisor of its cell). Drawn from ``seed``.

    ``dem_read`` (:mod:`landsight.scenes.dem_window`): "auto" reads a DEM of up to
    4096^2 posts whole and a larger one by window (what the sensors see, plus a
    low-resolution skirt); "whole" and "window" force either.
    """

    kind: Literal[TERRAIN_KINDS] = "default"
    dem: str | None = None
    seed: Annotated[int, Field(ge=0, lt=2**32)] = 0
    size_cells: within(SIZE_CELLS_RANGE) = 256
    cell_size_m: Annotated[float, Field(gt=0, le=100)] = 0.5
    rock_abundance: within(ROCK_ABUNDANCE_RANGE, float) | None = None
    crater_density_per_km2: within(CRATER_DENSITY_RANGE, float) | None = None
    detail_cell_size_m: within(DETAIL_CELL_RANGE, float) | None = None
    dem_read: Literal[DEM_READS] = "auto"

    @model_validator(mode="after")
    def _valid_detail(self) -> TerrainConfig:
        from landsight.scenes.detail import SubDemDetail

        try:
            SubDemDetail(self.rock_abundance, self.crater_density_per_km2,
                         self.detail_cell_size_m)
            if self.detail_cell_size_m is not None and self.dem is None:
                raise InputError("detail_cell_size_m", "refines a real DEM (terrain.dem) "
                                 "only; a procedural terrain's cell is cell_size_m")
        except InputError as exc:  # the formatter below names the key: terrain.<field>
            raise InputError(exc.field.removeprefix("terrain."), exc.message) from None
        return self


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
    footprint_m: within(FOOTPRINT_M_RANGE, float) | None = None
    slope_limit_deg: within(SLOPE_DEG_RANGE, float) | None = None
    obstacle_limit_m: within(OBSTACLE_M_RANGE, float) | None = None
    pad_count: within(Bounds(*PAD_COUNT_RANGE), int) | None = None
    # below the plate's diameter: the LanderSpec checks that
    pad_diameter_m: within(FOOTPRINT_M_RANGE._replace(high_inclusive=False), float) | None = None
    pad_angles_deg: list[float] | None = None
    yaw_deg: within(YAW_DEG_RANGE, float) | None = None
    yaw_samples: within(Bounds(*YAW_SAMPLES_RANGE), int) | None = None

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


class SurfaceConfig(Strict):
    """The world's surface, which every sensor sees: its reflectance model and albedo,
    shading normals and albedo map (:class:`landsight.scenes.surface.Surface`).

    ``reflectance``: the model (None: the body's, or the model of the
    ``regolith_preset``'s body; :mod:`landsight.studies.config.body_defaults`), with
    ``reflectance_params``; ``regolith_preset``: published photometric parameters
    (:mod:`landsight.renderers.regolith`), whose albedo is used unless ``preset_albedo =
    false``; ``albedo``: the single-scattering / Lambert albedo otherwise. ``normals``:
    shading normals, "smooth" (interpolated vertex normals of the DEM, default) or
    "faceted" (flat triangles); ranges, shadows and ground truth are the same for both.
    ``albedo_map``: a one-band raster of albedo in [0, 1] in the DEM's CRS
    (:mod:`landsight.scenes.albedo_map`; relative paths resolve against the study file's
    folder); cells it does not cover take the scalar albedo (``albedo``, or the preset's).
    """

    albedo: Annotated[float, Field(ge=0, le=1)] = 0.25
    reflectance: Literal[REFLECTANCE_MODELS] | None = None
    reflectance_params: dict[str, float | str] = {}
    regolith_preset: Literal["moon", "mars"] | None = None
    preset_albedo: bool = True  # with a preset: its albedo (true) or `albedo` (false)
    normals: Literal[SHADING_NORMALS] = "smooth"
    albedo_map: str | None = None

    @model_validator(mode="after")
    def _reflectance(self) -> SurfaceConfig:
        # the reflectance parameters are checked when the study loads, not when a sample
        # fails (an unknown name used to be accepted and ignored)
        from landsight.renderers.regolith import make_surface

        # without a model the preset's body names it; with neither, the study's body does
        # (checked when the body is known, studies.body_defaults)
        reflectance, _ = surface_choice(self.reflectance, self.regolith_preset, None)
        if reflectance is None:
            return self
        try:
            make_surface(reflectance, None if (self.regolith_preset and self.preset_albedo)
                         else self.albedo, self.reflectance_params, self.regolith_preset)
        except InputError as exc:
            raise InputError(exc.field if exc.field in ("albedo", "regolith_preset")
                             else "reflectance_params", exc.message) from None
        return self


class SunConfig(Strict):
    """The sun. ``irradiance_w_m2`` and ``distance_au`` left out (None) come from the body
    (:mod:`landsight.studies.config.body_defaults`): the mean distance and the published mean
    irradiance, or ``TSI / d^2`` where only the distance is given."""

    elevation_deg: Annotated[float, Field(gt=0, le=90)] = 30.0
    azimuth_deg: Annotated[float, Field(ge=0, lt=360)] = 135.0
    irradiance_w_m2: within(IRRADIANCE_W_M2_RANGE, float) | None = None
    sky_fraction: Annotated[float, Field(ge=0, lt=1)] = 0.0
    # solar disc (renderers.sun_disc): penumbrae and the shadow_fraction truth
    disc: bool = False
    distance_au: Annotated[float, Field(gt=0, le=100)] | None = None


class SpacecraftConfig(Strict):
    """Spacecraft reference origin above the terrain, and its attitude."""

    altitude_m: Annotated[float, Field(gt=0, le=20000)] = 200.0
    # a position on the body's map (an offset from the terrain's centre, or world metres)
    x_m: within(COORDINATE_M_RANGE, float) = 0.0
    y_m: within(COORDINATE_M_RANGE, float) = 0.0
    roll_deg: Angle = 0.0
    pitch_deg: Angle = 0.0
    yaw_deg: Angle = 0.0
    attitude_jitter_deg: Annotated[float, Field(ge=0, le=10)] = 0.0




class RulesConfig(Strict):
    """Terrain rule bases per sensor by name (shipped TOML in hazard/rules) or path, and
    the family of certainty rules (fusion/rules).

    ``radar = "radar"`` is the slope column of Table I calibrated at the radar's cells
    (``hazard/rules/radar.toml``; ``"slope"`` keeps the paper-reading sets): the paper's
    radar detects slope only (Table II), and a Table I roughness at cells of tens of
    metres would call every cell ROCKY.
    """

    lidar: str = "table1"
    radar: str = "radar"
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


#: How a sample's landing targets are drawn (:mod:`landsight.studies.experiment.targets`).
TARGET_MODES = ("fixed", "random", "hazardous")


class SiteConfig(Strict):
    """Site selection (:mod:`landsight.fusion.site`) and the landing targets
    (:mod:`landsight.studies.experiment.targets`).

    ``rule = "footprint"`` (default) lands on a landable cell of the fused map (its
    calibrated decision, which spans the lander) within the certainty and divert limits;
    ``"paper"`` is the paper's one-cell rule. Where no site meets the thresholds the best
    reachable one is chosen and recorded with ``meets_threshold = false``; ``strict =
    true`` records no site instead. ``targets``: ``"fixed"`` lands from
    ``(target_x_m, target_y_m)``; ``"random"`` and ``"hazardous"`` draw ``target_count``
    targets within ``target_radius_m`` of it (anywhere, or on truly unsafe ground only)
    from ``target_seed``, each landed from on the same fused map.
    """

    # on the body's map; a sample's target must also lie within its map's diagonal, as
    # select requires (checked when the study loads, studies.config_checks)
    target_x_m: within(COORDINATE_M_RANGE, float) = 0.0
    target_y_m: within(COORDINATE_M_RANGE, float) = 0.0
    targets: Literal[TARGET_MODES] = "fixed"
    target_count: Annotated[int, Field(strict=True, ge=1, le=10000)] = 1
    target_radius_m: Annotated[float, Field(gt=0, le=100000)] = 25.0
    target_seed: Annotated[int, Field(strict=True, ge=0, lt=2**32)] = 0
    min_certainty: Annotated[float, Field(ge=0, le=1)] = 0.0
    max_divert_m: within(DIVERT_M_RANGE, float) | None = None
    rule: Literal["footprint", "paper"] = "footprint"
    strict: bool = False

    @model_validator(mode="after")
    def _count(self) -> SiteConfig:
        if self.targets == "fixed" and self.target_count != 1:
            raise InputError("target_count", "draws targets only with targets = \"random\" "
                                             "or \"hazardous\" (a fixed target is one)")
        return self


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
    #: The study's seed: every sample's and sensor's random numbers derive from it
    #: (:func:`landsight.core.rng.derived_seed`); the terrain's range.
    seed: Annotated[int, Field(ge=0, lt=2**32)] = 0
    #: The sensors that image each step: built-ins and installed plugin sensors
    #: (:func:`landsight.studies.config.sensors.sensor_names`).
    suite: list[str] = list(SENSOR_NAMES)
    terrain: TerrainConfig = TerrainConfig()
    lander: LanderConfig = LanderConfig()
    #: Ground-truth model the study is scored against (hazard.truth.TRUTH_MODELS).
    truth: Literal["contact", "plane-fit"] = "contact"
    #: Largest number of samples the sweep may expand to (a guard against typos such as
    #: a step of 1e-3 over 1e12).
    max_samples: Annotated[int, Field(ge=1, le=10**9)] = 1_000_000
    #: The body the terrain lies on (scenes.body.BODIES): it sets the sun's distance and
    #: irradiance and the camera's default reflectance; None: from the DEM's CRS radius,
    #: else mars (:mod:`landsight.studies.config.body_defaults`).
    body: Literal[BODY_NAMES] | None = None
    sun: SunConfig = SunConfig()
    surface: SurfaceConfig = SurfaceConfig()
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
    #: sample with independent random numbers (:mod:`landsight.studies.experiment.sweep`).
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

    @model_validator(mode="after")
    def _descent_target(self) -> StudyConfig:
        if self.descent is not None and self.site.targets != "fixed":
            raise InputError("site.targets", "a descent flies to one target: keep "
                                             "targets = \"fixed\" (sweep the target instead)")
        return self

    @field_validator("suite")
    @classmethod
    def _suite(cls, v: list[str]) -> list[str]:
        if not v:
            raise ValueError("a suite needs at least one sensor")
        if len(set(v)) != len(v):
            raise ValueError("a sensor appears twice in the suite")
        known = sensor_names()
        for name in v:
            if name not in known:
                raise ValueError(f"no sensor {name!r}; known: {', '.join(known)} (plugins "
                                 "register under the entry-point group 'landsight.sensors')")
        return v

    @model_validator(mode="before")
    @classmethod
    def _plugin_sections(cls, data):
        """A plugin sensor named in the suite (or a swept suite) without its
        ``[sensors.<name>]`` section gets its model's defaults, so every sample has one."""
        if not isinstance(data, dict):
            return data
        suites = [data.get("suite")]
        sweep = data.get("sweep")
        if isinstance(sweep, dict) and isinstance(sweep.get("suite"), list):
            suites += sweep["suite"]
        named = {n for s in suites if isinstance(s, list) for n in s if isinstance(n, str)}
        plugins = [n for n in sorted(named) if n not in SENSOR_NAMES and n in sensor_names()]
        sensors = data.get("sensors", {})
        if not plugins or not isinstance(sensors, dict):
            return data
        missing = {n: {} for n in plugins if n not in sensors}
        return {**data, "sensors": {**sensors, **missing}} if missing else data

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

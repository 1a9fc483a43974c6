"""The sensor protocol: what every sensor of a suite is to the pipeline.

A sensor is an object built from its config section (:meth:`Sensor.from_config`) that
images the world from the spacecraft's pose (:meth:`Sensor.sense`, no file writes) and
turns what it measured into its T-hazard map (:meth:`Sensor.hazard_map`; Howard & Seraji
2004, section II-B/C). What it returns is a :class:`SensorProducts`: the products the
sensor declares in :attr:`Sensor.products` (file name -> what it holds), the hazard map,
and the :class:`~landsight.fusion.sensors.SensorMapInput` that places and weights the map
in the fusion (section II-D). The pipeline (:mod:`landsight.studies.experiment.step`) loops over
sensors with no sensor names in it; :func:`landsight.studies.sensors.writer.write_products`
writes every file of every sensor.

Conventions, stated once: ``pose`` is the spacecraft's world pose
(:class:`~landsight.scenes.pose.Pose`, metres, degrees); a sensor's own pose is its
mount applied to it. ``seed`` is the sensor's own stream
(:func:`landsight.core.rng.derived_seed` of the sample's seed and the sensor's name), so a
sensor's frame is the same in every suite that contains it (common random numbers).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from pydantic import BaseModel

from landsight.core.errors import InputError
from landsight.scenes.pose import Pose

if TYPE_CHECKING:  # the renderers and the hazard stack load on first use, not on import
    from landsight.fusion.sensors import SensorMapInput
    from landsight.hazard.lander import LanderSpec
    from landsight.hazard.maps import HazardMap
    from landsight.hazard.truth import TruthMaps
    from landsight.renderers.scene import TerrainScene
    from landsight.scenes.terrain import Terrain
    from landsight.studies.config.study import StudyConfig


class World(Protocol):
    """What a sensor sees of a sample's world
    (:class:`landsight.studies.experiment.world.World`)."""

    terrain: Terrain
    scene: TerrainScene
    lander: LanderSpec
    truth: TruthMaps


@dataclass(frozen=True)
class StudySettings:
    """The settings of a study that every sensor reads besides its own section.

    Parameters
    ----------
    altitude_m : float
        The spacecraft's height above the ground as measured on board (the paper's h),
        metres; travels with every map so that ``landsight fuse`` takes it on its own.
    terrain_rules : dict
        Terrain rule base per sensor name (``[rules]``: a shipped name or a TOML path).
    certainty_family : str
        The certainty rule-set family (``"paper"`` or ``"sun-aware"``).
    sun_elevation_deg, sun_azimuth_deg : float
        The sun's direction, degrees, for certainty rules that take it.
    exr_compression : str
        Compression of the EXR products (``[output]``).
    """

    altitude_m: float
    terrain_rules: dict = field(default_factory=dict)
    certainty_family: str = "paper"
    sun_elevation_deg: float = 30.0
    sun_azimuth_deg: float = 135.0
    exr_compression: str = "none"

    @classmethod
    def of(cls, config: StudyConfig) -> StudySettings:
        """The settings of a (resolved) study config."""
        rules = config.rules
        terrain_rules = {k: getattr(rules, k) for k in type(rules).model_fields
                         if k not in ("certainty", "fusion_form")}
        return cls(altitude_m=config.spacecraft.altitude_m, terrain_rules=terrain_rules,
                   certainty_family=rules.certainty,
                   sun_elevation_deg=config.sun.elevation_deg,
                   sun_azimuth_deg=config.sun.azimuth_deg,
                   exr_compression=config.output.exr_compression)

    @property
    def sun_context(self) -> dict:
        """The sun's direction as the certainty rules' context (the sun-aware camera's
        local incidence, :func:`landsight.fusion.multisensor.fuse_sensors`)."""
        return {"sun_elevation_deg": self.sun_elevation_deg,
                "sun_azimuth_deg": self.sun_azimuth_deg}


@dataclass(frozen=True, eq=False)
class SensorProducts:
    """What one sensor produced in one imaging step (nothing written yet).

    Parameters
    ----------
    sensor : str
        The sensor's name in the suite.
    files : dict
        File name -> product, each named in the sensor's :attr:`Sensor.products`: a
        camera frame (:class:`~landsight.renderers.camera.CameraFrame`), a range scan
        (:class:`~landsight.renderers.scan.Scan`), an elevation map
        (:class:`~landsight.hazard.elevation_map.ElevationMap`) or a hazard map
        (:class:`~landsight.hazard.maps.HazardMap`).
    fusion : SensorMapInput
        The hazard map with what places and weights it in the fusion.
    shadow_frame : object or None
        An image frame whose per-pixel ground-truth shadow the step scores shadow
        misclassification with (an image sensor's frame), else None.
    metadata : dict
        Anything else the sensor reports (coverage, notes).
    """

    sensor: str
    files: dict
    fusion: SensorMapInput
    shadow_frame: Any = None
    metadata: dict = field(default_factory=dict)

    @property
    def hazard(self) -> HazardMap:
        """The sensor's T-hazard map."""
        return self.fusion.hazard


class Sensor(ABC):
    """A sensor of a study's suite (module docstring).

    Subclasses set :attr:`config_model` (the pydantic model of their ``[sensors.<name>]``
    section, validated when the study loads), :attr:`products` (the files they write,
    ``{name}`` standing for the sensor's name in the suite) and implement
    :meth:`sense` and :meth:`hazard_map`. Registered under the entry-point group
    ``landsight.sensors`` (:mod:`landsight.studies.sensors.registry`), a subclass appears
    in study suites and in ``landsight fuse`` like the built-ins.
    """

    #: The model of the sensor's config section.
    config_model: ClassVar[type[BaseModel]]
    #: File name (``{name}`` = the sensor's name) -> what it holds: the product schema.
    products: ClassVar[dict[str, str]]
    #: The sensor's certainty rules for the paper's family (a name in ``fusion/rules/`` or
    #: a TOML path); None: its own name.
    certainty_rules: ClassVar[str | Path | None] = None
    #: Its terrain rule base when ``[rules]`` names none for it (a shipped name or a path).
    default_terrain_rules: ClassVar[str | Path | None] = None

    def __init__(self, name: str, section: BaseModel, settings: StudySettings) -> None:
        if not isinstance(section, self.config_model):
            raise InputError(f"sensors.{name}", f"must be a {self.config_model.__name__}, "
                                                f"got {type(section).__name__}")
        self.name = name
        self.section = section
        self.settings = settings

    @classmethod
    def from_config(cls, name: str, section: BaseModel | dict,
                    settings: StudySettings) -> Sensor:
        """The sensor of ``[sensors.<name>]`` (a validated model, or plain data that its
        :attr:`config_model` validates) in a study with ``settings``."""
        if isinstance(section, dict):
            from pydantic import ValidationError

            from landsight.studies.config.validation import format_validation_error

            try:
                section = cls.config_model.model_validate(section)
            except ValidationError as exc:
                err = format_validation_error(exc, cls.config_model)
                raise InputError(f"sensors.{name}.{err.field}", err.message) from None
        return cls(name, section, settings)

    @abstractmethod
    def sense(self, world: World, pose: Pose, seed: int) -> SensorProducts:
        """Image ``world`` from the spacecraft ``pose`` with the sensor's own ``seed``,
        and return every declared product, the T-hazard map among them."""

    @abstractmethod
    def view(self, pose: Pose) -> tuple[Pose, float, float]:
        """``(sensor pose, fov_x_deg, fov_y_deg)`` from the spacecraft ``pose``: what the
        sensor sees, for the DEM window a study reads
        (:mod:`landsight.studies.experiment.windowing`)."""

    @abstractmethod
    def hazard_map(self, measured: Any, lander: LanderSpec) -> HazardMap:
        """The T-hazard map of what the sensor measured (its frame or elevation map)."""

    def file_names(self) -> list[str]:
        """The names of the files the sensor writes, for its name in the suite."""
        return [f.format(name=self.name) for f in self.products]

    def terrain_rules(self) -> str | Path:
        """The terrain rule base the study gives this sensor (``[rules]``), else its own
        default; a name with a ``.toml`` suffix is a path."""
        ref = self.settings.terrain_rules.get(self.name) or self.default_terrain_rules
        if ref is None:
            raise InputError(f"rules.{self.name}", "no terrain rule base for this sensor")
        ref = str(ref)
        return Path(ref) if ref.endswith(".toml") else ref

    def certainty_rule_set(self) -> str:
        """The certainty rules the sensor uses in the study's family."""
        return certainty_rules_of(type(self), self.name, self.settings.certainty_family)


def certainty_rules_of(cls: type[Sensor] | None, name: str, family: str) -> str:
    """The certainty rules of sensor ``name`` (class ``cls``, None for one the registry
    does not know) in a rule-set family: the family's variant where it has one
    (``camera_sun``), else the sensor's own rules (a plugin's file), else its name in
    ``fusion/rules/``."""
    from landsight.fusion.certainty import rule_set_name

    family_name = rule_set_name(name, family)
    own = None if cls is None else cls.certainty_rules
    return str(own) if own is not None and family_name == name else family_name

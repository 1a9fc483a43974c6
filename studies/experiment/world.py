"""The world a sample images: terrain, Mitsuba scene and ground truth, built once and
shared by the samples that differ only in what does not change it.

Samples of a sweep over sun, altitude, sensors or rules share one world: building the
BVH and the ground truth once instead of per sample is most of a small sample's time.
The cache is keyed by :class:`WorldConfig`, the part of the study config the world
depends on (the sun's direction is not: :meth:`landsight.renderers.scene.TerrainScene.set_sun`
moves it in place), and, for a large DEM read by window, by the window the sample's
sensors see (:mod:`landsight.studies.experiment.windowing`, which says when samples share one).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from pydantic import BaseModel, ConfigDict

from landsight.scenes.terrain import Terrain
from landsight.studies.config import build
from landsight.studies.config.body_defaults import resolve_study
from landsight.studies.config.study import (
    LanderConfig,
    StudyConfig,
    SunConfig,
    SurfaceConfig,
    TerrainConfig,
)

if TYPE_CHECKING:  # the renderers and the hazard stack load on first use, not on import
    from landsight.hazard.lander import LanderSpec
    from landsight.hazard.truth import TruthMaps
    from landsight.renderers.scene import TerrainScene


class WorldConfig(BaseModel):
    """The part of a study config that the world depends on (compared by value): the
    study's sections of the same names, taken whole (:meth:`of`), so that a key added to
    any of them is part of the key without being listed here.

    The sun keeps its disc, distance, irradiance and sky; its direction is left out. The
    config is resolved for its body first (:func:`landsight.studies.config.body_defaults.
    resolve_study`), so the body's irradiance, distance and surface are part of the key.
    """

    model_config = ConfigDict(frozen=True)

    terrain: TerrainConfig
    lander: LanderConfig
    truth: str
    body: str
    sun: SunConfig
    surface: SurfaceConfig

    @classmethod
    def of(cls, config: StudyConfig) -> WorldConfig:
        config = resolve_study(config)
        fields = {name: getattr(config, name) for name in cls.model_fields}
        # a fixed direction: any sun direction gives the same world
        fields["sun"] = config.sun.model_copy(update={"elevation_deg": 90.0,
                                                      "azimuth_deg": 0.0})
        return cls(**fields)


@dataclass(frozen=True, eq=False)
class World:
    """What every imaging step of a sample shares: the world and its ground truth.

    The truth is computed on first use and kept: a command that only ranges the world
    (``landsight scan``) does not pay for it.
    """

    terrain: Terrain
    scene: TerrainScene
    lander: LanderSpec
    truth_model: str = "contact"

    @cached_property
    def truth(self) -> TruthMaps:
        """The lander-contact (or plane-fit) truth of the terrain for the lander."""
        from landsight.hazard.truth import ground_truth

        return ground_truth(self.terrain, self.lander, model=self.truth_model)


def build_world(config: StudyConfig, window=None) -> World:
    """Terrain, Mitsuba scene (with the config's sun) and ground truth of a sample;
    ``window`` (a :class:`landsight.scenes.dem_window.DemWindow`): the part of a large DEM
    to read, its skirt in the scene (the truth is the window's only)."""
    from landsight.renderers.scene import build_scene

    config = resolve_study(config)
    terrain = build.terrain(config.terrain, window=window)
    lander = config.lander.spec()
    ts = build_scene(terrain, build.sun(config.sun, config.body),
                     build.surface(config.surface, terrain),
                     skirt=None if window is None else window.skirt)
    return World(terrain=terrain, scene=ts, lander=lander, truth_model=config.truth)


class WorldMemo(threading.local):
    """The last few worlds built by this thread, by :class:`WorldConfig` and window.

    Thread-local, because a world's scene is changed in place (the sun), and bounded,
    because a world holds a whole scene.
    """

    def __init__(self, size: int = 2) -> None:
        self.size = size
        self.items: list[tuple[tuple, World]] = []  # ((WorldConfig, window key), world)

    def get(self, config: StudyConfig) -> World:
        from landsight.studies.experiment.windowing import study_window

        config = resolve_study(config)
        window = study_window(config)
        key = (WorldConfig.of(config), None if window is None else window.key)
        hit = next((i for i, (k, _) in enumerate(self.items) if k == key), None)
        if hit is None:
            world = build_world(config, window)
            del self.items[: max(0, len(self.items) - self.size + 1)]
        else:
            world = self.items.pop(hit)[1]
            world.scene.set_sun(build.sun(config.sun, config.body))
        self.items.append((key, world))
        return world


#: This process's worlds (one memo per thread).
WORLDS = WorldMemo()

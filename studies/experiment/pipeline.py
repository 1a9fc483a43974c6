"""One study sample end to end (paper Fig. 1 inside the simulation).

terrain -> Mitsuba scene -> each sensor of the suite images the terrain from the
spacecraft's pose (camera frame, lidar and radar range scans) -> T-hazard maps
(:mod:`landsight.hazard`) -> alignment, certainty, F-hazard and certainty maps, site selection
(:mod:`landsight.fusion`) -> scores against ground truth known from the terrain itself
(:mod:`landsight.studies.experiment.metrics`).

Only what the spacecraft would know places and fuses the maps (poses, intrinsics,
its own ranges); ground truth is computed separately and used for scoring only.
Every product is written atomically into the sample folder (see
:mod:`landsight.studies.products.store`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from landsight.core.rng import derived_seed
from landsight.scenes.terrain import Terrain
from landsight.studies.config.provenance import canonical_json
from landsight.studies.config.study import StudyConfig
from landsight.studies.experiment.descent import run_descent
from landsight.studies.experiment.step import run_step
from landsight.studies.experiment.sweep import Sample
from landsight.studies.experiment.world import WORLDS, World
from landsight.studies.sensors import SensorProducts

#: Swept keys that change what is done with the sensors' data, not the data itself:
#: samples that differ only in these share every random number (common random
#: numbers), so that suites, rule sets, truth models and site policies are compared on
#: the very same frames (paired comparisons).
PAIRED_KEYS = ("suite", "rules.", "site.", "fusion.", "output.", "truth", "lander.")


def sample_seed(study_seed: int, overrides: dict) -> int:
    """The seed of a sample: from the study seed and the sample's swept values, except
    the :data:`PAIRED_KEYS` (the replicate number counts, so replicates are independent).

    Two samples of one study that differ only in paired keys get the same seed, hence
    identical sensor frames; any other difference gives unrelated seeds.
    """
    params = {k: v for k, v in overrides.items() if not k.startswith(PAIRED_KEYS)}
    return derived_seed(study_seed, "sample", canonical_json(params))


def in_world_coordinates(config: StudyConfig, terrain: Terrain) -> StudyConfig:
    """``config`` with the spacecraft position and the site target in world metres: with
    ``coordinates = "terrain"`` they are offsets from the terrain's centre (0 for a
    procedural terrain, which is centred on the world origin; the whole DEM's centre for
    a window of a large DEM, :func:`landsight.scenes.dem_window.terrain_site`)."""
    from landsight.scenes.dem_window import terrain_site

    if config.coordinates == "world":
        return config
    cx, cy = terrain_site(terrain).center_m
    sc = config.spacecraft.model_copy(update={"x_m": config.spacecraft.x_m + cx,
                                              "y_m": config.spacecraft.y_m + cy})
    site = config.site.model_copy(update={"target_x_m": config.site.target_x_m + cx,
                                          "target_y_m": config.site.target_y_m + cy})
    return config.model_copy(update={"spacecraft": sc, "site": site, "coordinates": "world"})


def run_sample(sample: Sample, sdir: Path) -> dict:
    """Run one sample into ``sdir``; returns the record's ``seed`` and ``metrics``
    (and ``descent``, one row per step, for a descent)."""
    config = sample.config
    sdir = Path(sdir)
    seed = sample_seed(config.seed, sample.overrides)
    world = WORLDS.get(config)
    relative = config
    config = in_world_coordinates(config, world.terrain)
    # what the config's positions are measured from, in world metres (the record keeps the
    # config as written; figures add this to draw the target where it was)
    origin = {"origin_x_m": config.site.target_x_m - relative.site.target_x_m,
              "origin_y_m": config.site.target_y_m - relative.site.target_y_m}
    if config.descent is not None:
        return {"seed": seed, "replicate": sample.replicate, "coordinates_origin": origin,
                **run_descent(config, world, seed, sdir)}
    return {"seed": seed, "replicate": sample.replicate, "coordinates_origin": origin,
            "metrics": run_step(config, world, seed, sdir)}


@dataclass(frozen=True, eq=False)
class SensedSample:
    """What the sensing of a one-sample run gave (:func:`sense_one_sample`).

    Parameters
    ----------
    config : StudyConfig
        The config in world coordinates (:func:`in_world_coordinates`).
    world : World
        Its world (terrain, scene, lander; the truth on first use).
    seed : int
        The sample's seed (:func:`sample_seed`).
    products : list of SensorProducts
        One per sensor of the suite, in its order.
    """

    config: StudyConfig
    world: World
    seed: int
    products: list[SensorProducts]


def sense_one_sample(config: StudyConfig, out: Path | None) -> SensedSample:
    """The sensing of the only sample of a study of ``config`` (its sweep is ignored):
    the same world, seed, pose, sensors and writer as that sample's first step in
    ``landsight run``, so that the files under ``out`` are bit-identical to the sample's
    (``render`` and ``scan`` are this run; ``out`` None writes nothing)."""
    from landsight.studies.experiment.step import sense_suite

    config = config.model_copy(update={"sweep": {}})
    seed = sample_seed(config.seed, {})
    world = WORLDS.get(config)
    config = in_world_coordinates(config, world.terrain)
    return SensedSample(config, world, seed, sense_suite(config, world, seed, out))

"""One study sample end to end (paper Fig. 1 inside the simulation).

terrain -> Mitsuba scene -> each sensor of the suite images the terrain from the
spacecraft's pose (camera frame, lidar and radar range scans) -> T-hazard maps
(:mod:`landsight.hazard`) -> alignment, certainty, F-hazard and certainty maps, site selection
(:mod:`landsight.fusion`) -> scores against ground truth known from the terrain itself
(:mod:`landsight.studies.metrics`).

Only what the spacecraft would know places and fuses the maps (poses, intrinsics,
its own ranges); ground truth is computed separately and used for scoring only.
Every product is written atomically into the sample folder (see :mod:`landsight.studies.store`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from landsight.studies.sweep import Sample

if TYPE_CHECKING:  # the renderers and the hazard stack load on first use, not on import
    pass
from landsight.studies.descent import run_descent
from landsight.studies.step import run_step
from landsight.studies.world import WORLDS


def sample_seed(study_seed: int, index: int) -> int:
    """A stable 31-bit seed per sample (independent streams for every index)."""
    return int(np.random.SeedSequence([int(study_seed), int(index)]).generate_state(1)[0]
               & 0x7FFFFFFF)


def run_sample(sample: Sample, sdir: Path) -> dict:
    """Run one sample into ``sdir``; returns the record's ``seed`` and ``metrics``
    (and ``descent``, one row per step, for a descent)."""
    config = sample.config
    sdir = Path(sdir)
    seed = sample_seed(config.seed, sample.index)
    world = WORLDS.get(config)
    if config.descent is not None:
        return {"seed": seed, **run_descent(config, world, seed, sdir)}
    return {"seed": seed, "metrics": run_step(config, world, seed, sdir)}

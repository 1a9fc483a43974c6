"""The commands that sense (``render``, ``scan``) as one-sample studies.

A command fills the sections of a study config from its options and runs the sensing of
that study's only sample (:func:`landsight.studies.experiment.pipeline.sense_one_sample`): the same
world, pose, seeds, sensor objects and products writer as ``landsight run``, so that a
command and a one-sample study with the same settings write bit-identical files under the
same names. Errors that only the run can find (a footprint off the terrain) name the
command's option instead of the study key, and warnings are one line each on stderr.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from pathlib import Path

from landsight.core.errors import InputError
from landsight.studies.cli.logs import get_logger
from landsight.studies.config.study import StudyConfig
from landsight.studies.experiment.pipeline import SensedSample, sense_one_sample

log = get_logger(__name__)

#: Study keys of errors any sensing command can meet -> its options.
SHARED_KEYS = {"terrain.dem_read": "--dem-read", "band": "--dem", "terrain.dem": "--dem"}


def sense_command(config: StudyConfig, out: Path, option_of: Mapping[str, str]
                  ) -> SensedSample:
    """Sense the one sample of ``config`` into ``out`` (created once a sensor has sensed).

    Parameters
    ----------
    config : StudyConfig
        The command's study (its options as sections).
    out : Path
        The command's ``--out`` folder.
    option_of : mapping
        Study key -> the command's option, for the errors of the run.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        keys = {**SHARED_KEYS, **option_of}
        try:
            sensed = sense_one_sample(config, out)
        except InputError as exc:
            if exc.field in keys:
                raise InputError(keys[exc.field], exc.message) from None
            raise
    for w in caught:
        log.warning("%s", w.message)
    _say_views(sensed)
    return sensed


def _say_views(sensed: SensedSample) -> None:
    """The DEM window read (with ``-v``), and one warning per sensor whose footprint runs
    off the terrain (:func:`landsight.studies.cli.windows.crop_warnings`)."""
    from landsight.scenes.dem_window import View, terrain_site
    from landsight.studies.cli.windows import crop_warnings
    from landsight.studies.experiment.step import spacecraft_pose
    from landsight.studies.sensors import build_sensors

    terrain = sensed.world.terrain
    window = terrain.metadata.get("window")
    if window:
        log.info("DEM window of %d x %d posts at 1/%d resolution", window["rows"],
                 window["cols"], window["decimation"])
    pose = spacecraft_pose(sensed.config, terrain, sensed.seed)
    views = [View(*sensor.view(pose), sensor.name) for sensor in build_sensors(sensed.config)]
    for line in crop_warnings(views, terrain_site(terrain)):
        log.warning("%s", line)

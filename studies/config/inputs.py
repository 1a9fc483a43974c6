"""Checks of a study's input files when it loads, before any sample runs.

A DEM that cannot be read or a terrain rule base that does not parse would otherwise
fail every sample on its own, one traceback per sample, after the study folder was
created. :func:`check_study_inputs` reads what the samples will read - each DEM's header
(:func:`landsight.scenes.dem.dem_info`) and each terrain rule base
(:func:`landsight.hazard.rulebases.load_rule_base`), the base config's and every value a
sweep gives them - and raises one :class:`~landsight.core.errors.InputError` naming the
study key (``terrain.dem``, ``rules.lidar``, ...), not the CLI option the loaders name.
"""

from __future__ import annotations

from pathlib import Path

from landsight.core.errors import InputError
from landsight.studies.config.study import StudyConfig

#: The study keys of the terrain rule bases, one per sensor.
RULE_KEYS = ("rules.lidar", "rules.radar", "rules.camera")


def _values(study: StudyConfig, key: str, base) -> list:
    """``base`` and the values the sweep gives ``key`` (a list sweep), each once."""
    spec = study.sweep.get(key)
    extra = spec if isinstance(spec, list) else []
    return list(dict.fromkeys([base, *extra]))


def check_dems(study: StudyConfig) -> None:
    """Every DEM of the study and its sweep is a readable raster (its header is read).

    Raises
    ------
    InputError
        ``terrain.dem``: a folder, a missing file or a file that is not a raster.
    """
    from landsight.scenes.dem import dem_info

    for dem in sorted(d for d in _values(study, "terrain.dem", study.terrain.dem)
                      if isinstance(d, str)):
        if Path(dem).is_dir():
            raise InputError("terrain.dem", f"'{dem}' is a folder, not a DEM file")
        if not Path(dem).is_file():
            raise InputError("terrain.dem", f"file does not exist: {dem}")
        try:
            dem_info(dem)
        except InputError as exc:  # the loader names its CLI option (--dem)
            raise InputError("terrain.dem", exc.message) from None


def check_rule_bases(study: StudyConfig) -> None:
    """Every terrain rule base the study or its sweep names loads (shipped or a file).

    Raises
    ------
    InputError
        ``rules.lidar``, ``rules.radar`` or ``rules.camera``: an unknown name, a missing
        file, a file that is not TOML or not a rule base.
    """
    from landsight.hazard.rulebases import load_rule_base

    lander = study.lander.spec()
    for key in RULE_KEYS:
        for name in _values(study, key, getattr(study.rules, key.split(".")[1])):
            if not isinstance(name, str):
                continue  # a sweep value of the wrong type: the sweep's check names it
            if Path(name).is_dir():
                raise InputError(key, f"'{name}' is a folder, not a rule base file")
            try:
                load_rule_base(name, lander=lander)
            except InputError as exc:
                raise InputError(key, exc.message) from None
            except (ValueError, KeyError, TypeError) as exc:  # a document of the wrong shape
                raise InputError(key, f"{name}: not a terrain rule base ({exc})") from None


def check_study_inputs(study: StudyConfig) -> None:
    """:func:`check_dems` and :func:`check_rule_bases`: the input files a study loads."""
    check_dems(study)
    check_rule_bases(study)

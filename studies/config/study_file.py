"""Reading a study file: its relative paths resolved against its folder, the config
validated (:func:`landsight.studies.config.study.parse_study`), and the whole study checked when
it loads, before any sample runs - its input files
(:mod:`landsight.studies.config.inputs`) and every sample's sizes and target
(:mod:`landsight.studies.config.checks`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from landsight.core.errors import InputError
from landsight.studies.config.checks import check_samples
from landsight.studies.config.inputs import check_study_inputs
from landsight.studies.config.study import StudyConfig, parse_study


def load_study(path: str | Path) -> StudyConfig:
    """Read and validate a study TOML file; relative DEM (``terrain.dem``) and albedo-map
    (``surface.albedo_map``) paths resolve against its folder."""
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), "study file does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(str(path), f"not valid TOML ({exc})") from None
    if not data:  # a default study would run, which is not what an empty file asked for
        raise InputError(str(path), "study file is empty: give at least one section, e.g. "
                                    "[terrain] or [sweep] (docs/config.md)")
    dem = data.get("terrain", {}).get("dem") if isinstance(data.get("terrain"), dict) else None
    if isinstance(dem, str) and not Path(dem).is_absolute():
        data["terrain"]["dem"] = str((path.parent / dem).resolve())
    surface = data.get("surface")
    amap = surface.get("albedo_map") if isinstance(surface, dict) else None
    if isinstance(amap, str) and not Path(amap).is_absolute():
        surface["albedo_map"] = str((path.parent / amap).resolve())
    sweep = data.get("sweep")
    for key in ("terrain.dem", "surface.albedo_map"):
        if isinstance(sweep, dict) and isinstance(sweep.get(key), list):
            sweep[key] = [str((path.parent / v).resolve()) if isinstance(v, str)
                          and not Path(v).is_absolute() else v for v in sweep[key]]
    lander = data.get("lander")
    preset = lander.get("preset") if isinstance(lander, dict) else None
    if isinstance(preset, str) and preset.endswith(".toml") and not Path(preset).is_absolute():
        lander["preset"] = str((path.parent / preset).resolve())
    study = parse_study(data)
    check_study_inputs(study)  # unreadable DEMs and rule bases: refused here, not per sample
    check_dem_paths(study)
    spec = study.sweep.get("surface.albedo_map")
    for amap in [study.surface.albedo_map] + (spec if isinstance(spec, list) else []):
        if isinstance(amap, str) and not Path(amap).is_file():
            raise InputError("surface.albedo_map", f"file does not exist: {amap}")
    check_samples(study)  # every sample's memory and target, by the commands' estimates
    return study


def check_dem_paths(study: StudyConfig) -> None:
    """Every DEM the study or its sweep names exists (each distinct path once)."""
    spec = study.sweep.get("terrain.dem")
    dems = {study.terrain.dem} | (set(spec) if isinstance(spec, list) else set())
    for dem in sorted(d for d in dems if isinstance(d, str)):
        if not Path(dem).is_file():
            raise InputError("terrain.dem", f"file does not exist: {dem}")
        if study.terrain.detail_cell_size_m is not None:  # from the header: before any run
            from landsight.scenes.dem import dem_info
            from landsight.scenes.detail import refinement_factor

            refinement_factor(dem_info(dem).grid.cell_size_m, study.terrain.detail_cell_size_m)

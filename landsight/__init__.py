"""landsight: sensor fidelity studies for safe spacecraft landing.

Howard & Seraji's (2004) multi-sensor terrain classification inside a physically based
simulation (see ``docs/method.md``). The layers install under this one namespace:

========================  ==================================================================
``landsight.core``        errors and checks, atomic EXR/PNG/GeoTIFF I/O, named random streams
``landsight.scenes``      the world without Mitsuba: terrain, DEMs, sun, surface, grid, pose
``landsight.renderers``   everything Mitsuba: camera images, lidar and radar range
``landsight.hazard``      fuzzy engine, terrain characteristics, T-hazard maps, truth
``landsight.fusion``      alignment, certainty, F-hazard, landing-site selection
``landsight.studies``     configs, sweeps, datasets, metrics, reports and the CLI
========================  ==================================================================

The facade below is the short path for scripts::

    import landsight

    terrain = landsight.load_dem("dem.tif")                  # a GeoTIFF in metres
    hazard = landsight.hazard_map(terrain)                   # lidar-style T-hazard of the DEM
    site = landsight.select_site(hazard, None, 0.0, 0.0)     # nearest safe site to (0, 0)
    landsight.run_study("studies/configs/demo.toml", "out/demo")

Its names are imported on first use, so ``import landsight`` (and any of its layers)
stays cheap: the renderers load Mitsuba only when a study or a render needs it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: Facade name -> module that defines it.
_FACADE = {
    "load_dem": "landsight.scenes.dem",
    "hazard_map": "landsight.hazard.thazard",
    "select_site": "landsight.fusion.site",
    "run_study": "landsight.studies.experiment.runner",
    "load_study": "landsight.studies.config.study_file",
    "load_lander": "landsight.hazard.lander",
    "InputError": "landsight.core.errors",
}

__all__ = ["InputError", "hazard_map", "load_dem", "load_lander", "load_study", "run_study",
           "select_site"]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from landsight.core.errors import InputError
    from landsight.fusion.site import select_site
    from landsight.hazard.lander import load_lander
    from landsight.hazard.thazard import hazard_map
    from landsight.scenes.dem import load_dem
    from landsight.studies.config.study_file import load_study
    from landsight.studies.experiment.runner import run_study


def __getattr__(name: str):
    module = _FACADE.get(name)
    if module is None:
        raise AttributeError(f"module 'landsight' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_FACADE))

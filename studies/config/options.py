"""The command options that no study key holds, as strict models: one validation path.

A command fills these as it fills a study's sections
(:func:`landsight.studies.cli.sections.fill`), so that the CLI checks no number itself;
each range is the :class:`~landsight.core.errors.Bounds` the layer that uses the value
declares (the renderers' threads, a beam sensor's seed, the site selection's spacing...).
"""

from __future__ import annotations

from landsight.core.errors import Bounds
from landsight.fusion.site import ALTERNATIVES_RANGE, CERTAINTY_STEP_RANGE, SITE_SPACING_M_RANGE
from landsight.hazard.lander import FOOTPRINT_M_RANGE
from landsight.hazard.landing import MARGIN_M_RANGE, THRESHOLD_RANGE
from landsight.renderers.backend import THREADS_RANGE
from landsight.renderers.beam_sensor import FIELD_RANGES
from landsight.studies.config.base import Strict, within

#: Map panels a report draws (each a figure of one sample's maps).
MAX_PANELS_RANGE = Bounds(0, 1000)


class ThreadsOptions(Strict):
    """``--threads`` (one process's render and ray-cast threads) and ``--workers`` (Dask
    worker processes of ``run``)."""

    threads: within(THREADS_RANGE, int) | None = None
    workers: within(THREADS_RANGE, int) | None = None


class SelectOptions(Strict):
    """``select``'s options beyond a study's ``[site]`` section."""

    plate_diameter_m: within(SITE_SPACING_M_RANGE, float) | None = None
    safe_threshold: within(THRESHOLD_RANGE, float) | None = None
    margin_m: within(MARGIN_M_RANGE, float) | None = None
    certainty_step: within(CERTAINTY_STEP_RANGE, float) = 0.05
    alternatives: within(ALTERNATIVES_RANGE, int) = 3


class HazardOptions(Strict):
    """``hazard --window``: the plane-fit and eq. 1 window, a lander footprint's span."""

    window_m: within(FOOTPRINT_M_RANGE, float) | None = None


class ScanOptions(Strict):
    """``scan``'s beam grid (``--beams N|RxC``), each side in the beam models' range."""

    rows: within(FIELD_RANGES["rows"], int) | None = None
    cols: within(FIELD_RANGES["cols"], int) | None = None


class ReportOptions(Strict):
    """``report --max-panels``."""

    max_panels: within(MAX_PANELS_RANGE, int) = 3

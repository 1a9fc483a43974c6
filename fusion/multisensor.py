"""The whole fusion of one imaging step: align, weigh, blend (paper Fig. 1, right half).

Howard & Seraji 2004, sections II-D and II-E (docs/method.md sections 5-7): every sensor's
T-hazard map is placed on a common grid (:mod:`landsight.fusion.alignment`), given its
certainty factor per cell from its own rule set (:mod:`landsight.fusion.certainty`), and blended
into the F-hazard and certainty maps (:mod:`landsight.fusion.fuse`). Sensors are a list, so a
fourth sensor is one more :class:`landsight.fusion.sensors.SensorMapInput`.

Certainty rules that take the local sun incidence (``incidence_deg``, the sun-aware camera)
get it on the common grid from the best elevation the step has (:func:`step_elevation`:
the ``elevation_m`` layer of the finest ground sensor, the lidar in a study) and the sun
direction in the sensor's ``context``; where no elevation is known, flat ground.
"""

from __future__ import annotations

import numpy as np

from landsight.fusion.alignment import Alignment, Form, align
from landsight.fusion.certainty import (
    INCIDENCE_INPUT,
    SUN_AZIMUTH_INPUT,
    SUN_ELEVATION_INPUT,
    certainty_factor,
    certainty_inputs,
    flat_incidence_deg,
    incidence_from_elevation,
    load_certainty_rules,
)
from landsight.fusion.fuse import FusedMap, FusionForm, fuse_maps
from landsight.fusion.resample import resample_array
from landsight.fusion.sensors import check_inputs
from landsight.hazard.fuzzy.variables import FuzzyVariable
from landsight.scenes.grid import GeoGrid

#: Map layer holding a ground sensor's own elevation (as the study's lidar and radar maps).
ELEVATION_LAYER = "elevation_m"
#: ``incidence_source`` where no elevation is known.
FLAT_GROUND = "flat ground"


def step_elevation(sensors, al: Alignment) -> tuple[str, np.ndarray] | None:
    """The best elevation of the step on the common grid, or None when there is none.

    The ``elevation_m`` layer of the ground-grid sensor with the finest cell (the lidar
    beside the radar; ties keep the list order) that knows any cell, area-resampled from
    where it was placed onto ``al.grid``. One sensor only: two sensors' elevations side
    by side would make slopes out of their offset. Sensor ``"truth"`` never counts (the
    spacecraft does not know the truth).

    Returns
    -------
    (str, ndarray (rows, cols) float64) or None
        The sensor's name and the elevation in metres, NaN where it is unknown.
    """
    best = None
    for s, m in zip(sensors, al.placed, strict=True):
        if s.in_image_space or s.name == "truth" or ELEVATION_LAYER not in m.layers:
            continue
        z = np.asarray(m.layers[ELEVATION_LAYER], dtype=np.float64)
        if np.isfinite(z).any() and (best is None or m.grid.cell_size_m < best[1].grid.cell_size_m):
            best = (s, m, z)
    if best is None:
        return None
    s, m, z = best
    # area mean: the common cell is usually the coarser, and the facet is the cell's
    values, known = resample_array(z, np.isfinite(z), m.grid, al.grid, "area")
    return s.name, np.where(known, values, np.nan)


def _incidence(context: dict, elevation: tuple[str, np.ndarray] | None,
               grid: GeoGrid) -> tuple[np.ndarray, np.ndarray] | None:
    """Per-cell incidence for one sensor's context, and where it came from the terrain;
    None without a sun elevation (:func:`certainty_inputs` then names what is missing)."""
    if SUN_ELEVATION_INPUT not in context:
        return None
    el = float(context[SUN_ELEVATION_INPUT])
    flat = np.broadcast_to(flat_incidence_deg(el), grid.shape)
    if elevation is None or SUN_AZIMUTH_INPUT not in context:
        return np.array(flat), np.zeros(grid.shape, bool)
    inc = incidence_from_elevation(elevation[1], grid.cell_size_m, el,
                                   float(context[SUN_AZIMUTH_INPUT]))
    from_terrain = np.isfinite(inc)
    return np.where(from_terrain, inc, flat), from_terrain


def fuse_sensors(sensors, *, form: FusionForm = "literal", placement: Form = "general",
                 grid: GeoGrid | None = None, methods: str | dict | None = None,
                 cell_size_m: float | None = None, ground_z_m: float | None = None,
                 output: FuzzyVariable | None = None) -> FusedMap:
    """Fuse the T-hazard maps of one frame.

    Parameters
    ----------
    sensors : sequence of SensorMapInput
        One entry per sensor (the paper: n >= 3); each names its certainty rule set.
    form : {"literal", "general"}
        Eq. 5: the set of largest degree, or every activated set by its degree.
    placement : {"general", "nadir"}
        Data transformation by the full pose or by the paper's eqs. 2-4.
    grid : GeoGrid, optional
        Common grid asked for by the study (default: coarsest cell, all maps).
    methods : str or dict, optional
        Resampling per sensor (``"nearest"`` default, or ``"area"``).
    cell_size_m : float, optional
        Cell size of the default common grid.
    ground_z_m : float, optional
        Ground plane for image-space maps (default: measured by the active sensors).
    output : FuzzyVariable, optional
        Output sets (default: the hazard scale of docs/method.md section 2).

    Returns
    -------
    FusedMap
        With per-sensor aligned maps and betas; metadata records the forms, rule sets,
        altitudes and the common grid's provenance. When a sensor's rules take
        ``incidence_deg`` and neither its map nor its context has one, the incidence is
        computed on the common grid from :func:`step_elevation` and the context's
        ``sun_elevation_deg`` and ``sun_azimuth_deg`` (flat ground, ``90 - elevation``,
        where the elevation is unknown, on the grid's border, or without an azimuth);
        the metadata then has ``incidence_source`` (``"<sensor> elevation"`` where any
        cell came from it, else ``"flat ground"``) and ``incidence_share``, the share of
        those sensors' known cells on each.
    """
    sensors = check_inputs(sensors)
    rule_bases = [load_certainty_rules(s.certainty_rules) for s in sensors]
    # Only layers that feed a certainty rule set travel to the common grid.
    needed = {n for rb in rule_bases for n in rb.input_names}
    al: Alignment = align(sensors, form=placement, grid=grid, methods=methods,
                          cell_size_m=cell_size_m, ground_z_m=ground_z_m, layers=needed)
    elevation: tuple[str, np.ndarray] | None = None
    counts = None  # known cells of the sensors given a computed incidence: terrain, flat
    betas = []
    rule_sets = {}
    for s, m, rules in zip(sensors, al.maps, rule_bases, strict=True):
        rule_sets[s.name] = rules.name
        layers = dict(m.layers)
        if (INCIDENCE_INPUT in rules.input_names and INCIDENCE_INPUT not in layers
                and INCIDENCE_INPUT not in s.context):
            if counts is None:
                elevation, counts = step_elevation(sensors, al), [0, 0]
            got = _incidence(s.context, elevation, al.grid)
            if got is not None:
                layers[INCIDENCE_INPUT], from_terrain = got
                counts[0] += int((from_terrain & m.known).sum())
                counts[1] += int((~from_terrain & m.known).sum())
        inputs = certainty_inputs(rules, s.altitude_m, s.context, layers)
        betas.append(certainty_factor(rules, inputs, unknown=m.unknown, shape=al.grid.shape))
    meta = {"placement": placement, "certainty_rules": rule_sets,
            "altitude_m": {s.name: s.altitude_m for s in sensors},
            "ground_z_m": al.ground_z_m, "centroids_m": al.centroids_m.tolist()}
    if counts is not None:
        meta.update(_incidence_record(elevation, counts))
    return fuse_maps(al.maps, betas, names=[s.name for s in sensors], output=output,
                     form=form, metadata=meta)


def _incidence_record(elevation, counts) -> dict:
    """``incidence_source`` and ``incidence_share`` of the metadata (see fuse_sensors)."""
    total = max(sum(counts), 1)
    if elevation is None:
        return {"incidence_source": FLAT_GROUND, "incidence_share": {FLAT_GROUND: 1.0}}
    label = f"{elevation[0]} elevation"
    return {"incidence_source": label if counts[0] else FLAT_GROUND,
            "incidence_share": {label: counts[0] / total, FLAT_GROUND: counts[1] / total}}

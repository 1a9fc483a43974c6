"""The whole fusion of one imaging step: align, weigh, blend (paper Fig. 1, right half).

Howard & Seraji 2004, sections II-D and II-E (docs/method.md sections 5-7): every sensor's
T-hazard map is placed on a common grid (:mod:`landsight.fusion.alignment`), given its
certainty factor per cell from its own rule set (:mod:`landsight.fusion.certainty`), and blended
into the F-hazard and certainty maps (:mod:`landsight.fusion.fuse`). Sensors are a list, so a
fourth sensor is one more :class:`landsight.fusion.sensors.SensorMapInput`.
"""

from __future__ import annotations

from landsight.fusion.alignment import Alignment, Form, align
from landsight.fusion.certainty import certainty_factor, certainty_inputs, load_certainty_rules
from landsight.fusion.fuse import FusedMap, FusionForm, fuse_maps
from landsight.fusion.sensors import check_inputs
from landsight.hazard.fuzzy.variables import FuzzyVariable
from landsight.scenes.grid import GeoGrid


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
        altitudes and the common grid's provenance.
    """
    sensors = check_inputs(sensors)
    rule_bases = [load_certainty_rules(s.certainty_rules) for s in sensors]
    # Only layers that feed a certainty rule set travel to the common grid.
    needed = {n for rb in rule_bases for n in rb.input_names}
    al: Alignment = align(sensors, form=placement, grid=grid, methods=methods,
                          cell_size_m=cell_size_m, ground_z_m=ground_z_m, layers=needed)
    betas = []
    rule_sets = {}
    for s, m, rules in zip(sensors, al.maps, rule_bases, strict=True):
        rule_sets[s.name] = rules.name
        inputs = certainty_inputs(rules, s.altitude_m, s.context, m.layers)
        betas.append(certainty_factor(rules, inputs, unknown=m.unknown, shape=al.grid.shape))
    meta = {"placement": placement, "certainty_rules": rule_sets,
            "altitude_m": {s.name: s.altitude_m for s in sensors},
            "ground_z_m": al.ground_z_m, "centroids_m": al.centroids_m.tolist()}
    return fuse_maps(al.maps, betas, names=[s.name for s in sensors], output=output,
                     form=form, metadata=meta)

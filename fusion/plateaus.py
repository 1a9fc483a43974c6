"""Plateau values: the hazard values that whole classes of cells take.

A T-hazard map is continuous where its inputs cross set slopes, but wherever one rule
fires fully - every cell of flat, smooth ground, every cell of a cliff - it takes the
centroid of that rule's output set (Howard & Seraji 2004, Fig. 2): 28.3, 85, 170 or 226.7
on the default scale (:func:`t_plateaus`). Certainty factors likewise sit on the peaks
of their output sets (0.1, 0.5, 1; :func:`beta_plateaus`) wherever one certainty rule
fires fully. Eq. 5 then fuses such cells to a finite set of values
(:func:`fused_plateaus`, computed by :func:`landsight.fusion.fuse.fuse_hazard` itself).

A class edge or a landing threshold on one of these values decides whole classes of cells
by floating-point rounding. :mod:`landsight.hazard.classes` keeps its edges off them and
the calibrations (:mod:`landsight.studies.calibration.decision`) keep their thresholds off
them; the tests enumerate them for up to :data:`MAX_SENSORS` sensors.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence

import numpy as np

from landsight.fusion.fuse import FUSION_FORMS, fuse_hazard
from landsight.hazard.fuzzy.membership import Triangle
from landsight.hazard.scale import HAZARD_SETS

#: Most sensors a fusion's plateau values are enumerated for.
MAX_SENSORS = 4


def t_plateaus(sets: Mapping[str, Triangle] = HAZARD_SETS) -> tuple[float, ...]:
    """The centroid of each output set, ``(a + b + c) / 3``: a T map's value where one
    rule fires fully (centroid defuzzification of one whole triangle)."""
    return tuple(float((t.a + t.b + t.c) / 3.0) for t in sets.values())


def beta_plateaus(names: Sequence[str] | None = None) -> tuple[float, ...]:
    """The peaks of the certainty output sets of the shipped certainty rules (or of
    ``names``): a certainty factor where one rule fires fully."""
    from landsight.fusion.certainty import available_rule_sets, load_certainty_rules

    peaks = set()
    for name in names or available_rule_sets():
        out = load_certainty_rules(name).output
        peaks |= {float(s.peak) for s in out.sets.values()}
    return tuple(sorted(p for p in peaks if p > 0))


def fused_plateaus(form: str, n_sensors: int, t_values: Sequence[float] | None = None,
                   betas: Sequence[float] | None = None) -> np.ndarray:
    """Every value eq. 5 fuses ``n_sensors`` maps to when each sits on a plateau.

    Parameters
    ----------
    form : {"literal", "general"}
        Eq. 5 form.
    n_sensors : int
        Sensors seeing the cell, 1 .. :data:`MAX_SENSORS`.
    t_values, betas : sequence of float, optional
        Plateau T values and certainty factors (default :func:`t_plateaus`,
        :func:`beta_plateaus`).

    Returns
    -------
    ndarray float32
        The distinct fused values, ascending.
    """
    if form not in FUSION_FORMS:
        raise ValueError(f"form must be one of {FUSION_FORMS}, got {form!r}")
    if not 1 <= int(n_sensors) <= MAX_SENSORS:
        raise ValueError(f"n_sensors must be in [1, {MAX_SENSORS}], got {n_sensors!r}")
    states = list(itertools.product(t_values or t_plateaus(), betas or beta_plateaus()))
    combos = np.array(list(itertools.product(states, repeat=int(n_sensors))), np.float64)
    values = [combos[:, k, 0].astype(np.float32) for k in range(int(n_sensors))]
    bs = [combos[:, k, 1].astype(np.float32) for k in range(int(n_sensors))]
    unknown = [np.zeros(len(combos), bool)] * int(n_sensors)
    h, _ = fuse_hazard(values, unknown, bs, form=form)
    return np.unique(h)


def all_fused_plateaus(forms: Sequence[str] = FUSION_FORMS) -> np.ndarray:
    """The union of :func:`fused_plateaus` over ``forms`` and 1 .. MAX_SENSORS sensors."""
    return np.unique(np.concatenate([fused_plateaus(f, n) for f in forms
                                     for n in range(1, MAX_SENSORS + 1)]))

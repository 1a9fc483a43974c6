"""Held-out validation of a calibrated ground-sensor rule base and its landing decision.

The chosen rule base runs through the real engine
(:func:`landsight.hazard.thazard.active_sensor_hazard`, with the case's noise) on every
held-out case (:mod:`landsight.studies.calibration.cases`), its landable map
(:meth:`landsight.hazard.maps.HazardMap.landable`) is scored against the lander-contact
truth per held-out group (terrain x lidar noise level), and site trials select sites on
it. Every group reports precision and recall of the landable calls, and beside them the
missed hazards (truly unlandable cells called landable, over the truly unlandable) and
the false alarms (truly landable cells not called landable, over the truly landable).

:func:`targets_met` states the held-out targets per group; a group whose score cannot be
computed (no landable ground and no landable call) is *not assessable*, never met.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from landsight.hazard.lander import LanderSpec
from landsight.hazard.landing import LandingDecision
from landsight.studies.calibration.decision import rate

#: Held-out targets of every group.
TARGET_HELD_OUT_PRECISION = 0.98
TARGET_HELD_OUT_RECALL = 0.6
#: Site trials: divert radius (m), the truly landable share of its disc from which a
#: site must be found, and the targets as offsets from the map's centre (m).
TRIAL_DIVERT_M = 20.0
TRIAL_MIN_LANDABLE = 0.05
TRIAL_OFFSETS_M = tuple((dx, dy) for dx in (-15.0, 0.0, 15.0) for dy in (-15.0, 0.0, 15.0))


@dataclass(frozen=True)
class GroupScores:
    """The landable calls of one group against the truth (cell counts)."""

    tp: int = 0
    fp: int = 0
    fn: int = 0
    tn: int = 0

    def __add__(self, o: GroupScores) -> GroupScores:
        return GroupScores(self.tp + o.tp, self.fp + o.fp, self.fn + o.fn, self.tn + o.tn)

    @property
    def precision(self) -> float:
        return rate(self.tp, self.tp + self.fp)

    @property
    def recall(self) -> float:
        return rate(self.tp, self.tp + self.fn)

    @property
    def missed_hazard_rate(self) -> float:
        return rate(self.fp, self.fp + self.tn)

    @property
    def false_alarm_rate(self) -> float:
        return rate(self.fn, self.tp + self.fn)

    def summary(self) -> dict:
        def r(x):
            return None if math.isnan(x) else round(x, 4)

        return {"precision": r(self.precision), "recall": r(self.recall),
                "missed_hazard_rate": r(self.missed_hazard_rate),
                "false_alarm_rate": r(self.false_alarm_rate),
                "cells": self.tp + self.fp + self.fn + self.tn}


def group_scores(calls: np.ndarray, truth_safe: np.ndarray, evaluated: np.ndarray
                 ) -> GroupScores:
    """The counts of one map's ``calls`` (bool) over its ``evaluated`` cells."""
    e = np.asarray(evaluated, bool)
    ts = np.asarray(truth_safe, bool)
    c = np.asarray(calls, bool)
    return GroupScores(int((c & ts & e).sum()), int((c & ~ts & e).sum()),
                       int((~c & ts & e).sum()), int((~c & ~ts & e).sum()))


@dataclass(frozen=True)
class Validation:
    """Held-out scores of one rule base and decision (see :func:`validate`)."""

    name: str
    groups: dict  # group -> GroupScores
    trials: int
    trials_needing_site: int
    trials_found_when_needed: int
    sites_chosen: int
    sites_truly_landable: int

    def summary(self) -> dict:
        return {"rule_base": self.name,
                "landable_calls": {k: v.summary() for k, v in sorted(self.groups.items())},
                "site_trials": self.trials, "trials_needing_a_site": self.trials_needing_site,
                "found_when_needed": self.trials_found_when_needed,
                "sites_chosen": self.sites_chosen,
                "sites_truly_landable": self.sites_truly_landable}


def validate(data: Sequence, rule_base_doc: dict, decision: LandingDecision, name: str,
             lander: LanderSpec, sensor: str = "lidar") -> Validation:
    """Score a rule base and its decision through the real engine on held-out cases
    (``data`` of :func:`landsight.studies.calibration.cases.case_data`; ``sensor`` picks the
    lidar's or the radar's data): landable calls per group (terrain x lidar noise for the
    lidar, terrain for the radar and the DEM's own map, which do not depend on the
    lidar's noise), and site trials."""
    from landsight.fusion.site import NoSiteError, select_site
    from landsight.hazard.fuzzy.rules import RuleBase
    from landsight.hazard.noise_roughness import stated_k_sigma
    from landsight.hazard.thazard import active_sensor_hazard

    rb = RuleBase.from_dict(rule_base_doc, params=lander.params())
    k_sigma = stated_k_sigma(rule_base_doc)  # None: the exceedance level, as the pipeline
    groups: dict[str, GroupScores] = {}
    trials = needing = found_needed = chosen = landable = 0
    for d in data:
        if sensor != "lidar" and d.case.noise_m != data[0].case.noise_m:
            continue  # the radar's scan and the DEM do not change with the lidar's noise
        sd = getattr(d, sensor)
        em = sd.elevation
        hz = active_sensor_hazard(em.elevation_m, em.unknown, em.grid, lander, rule_base=rb,
                                  keep_strengths=False, noise_m=sd.noise, decision=decision,
                                  sensor=sensor, noise_k_sigma=k_sigma)
        calls = hz.landable()
        g = d.case.group if sensor == "lidar" else d.case.terrain  # one radar / DEM map
        groups[g] = groups.get(g, GroupScores()) + group_scores(calls, sd.truth_safe,
                                                                sd.evaluated)
        cx, cy = em.grid.center_m
        xs, ys = em.grid.meshgrid()
        for dx, dy in TRIAL_OFFSETS_M:
            tx, ty = cx + dx, cy + dy
            disc = ((xs - tx) ** 2 + (ys - ty) ** 2 <= TRIAL_DIVERT_M ** 2) & sd.evaluated
            if not disc.any():
                continue
            trials += 1
            need = sd.truth_safe[disc].mean() >= TRIAL_MIN_LANDABLE
            needing += bool(need)
            try:
                sel = select_site(hz, None, tx, ty, footprint_m=lander.footprint_m,
                                  max_divert_m=TRIAL_DIVERT_M, strict=True)
            except NoSiteError:
                continue
            found_needed += bool(need)
            chosen += 1
            r, c = em.grid.rc_of(sel.x_m, sel.y_m)
            landable += bool(sd.truth_safe[int(r), int(c)])
    return Validation(name, groups, trials, needing, found_needed, chosen, landable)


def group_targets(s: GroupScores) -> tuple[str, str]:
    """``(status, text)`` of one group's targets: status ``"met"``, ``"NOT met"`` or
    ``"not assessable"`` (no landable ground and no landable call: NaN scores)."""
    p, r = s.precision, s.recall
    if math.isnan(p) and math.isnan(r):
        return "not assessable", "no landable ground and no landable call"
    ok = (not math.isnan(p) and p >= TARGET_HELD_OUT_PRECISION) and \
        (not math.isnan(r) and r >= TARGET_HELD_OUT_RECALL)
    if math.isnan(p):
        p_txt = "no landable call"
    else:
        p_txt = f"precision {p:.3f}"
    r_txt = "no landable ground" if math.isnan(r) else f"recall {r:.3f}"
    return ("met" if ok else "NOT met"), f"{p_txt}, {r_txt}"


def targets_met(v: Validation) -> dict[str, bool]:
    """The held-out targets, one flag each: precision >= 0.98 and recall >= 0.6 on every
    group (a group that cannot be assessed is not met), a site found wherever >= 5 % of
    the divert disc is landable, >= 98 % of the chosen sites landable."""
    groups_ok = all(group_targets(s)[0] == "met" for s in v.groups.values())
    return {f"precision >= {TARGET_HELD_OUT_PRECISION:g} and recall >= "
            f"{TARGET_HELD_OUT_RECALL:g} on every held-out terrain and noise level": groups_ok,
            "a site wherever >= 5 % is landable":
                v.trials_found_when_needed == v.trials_needing_site,
            ">= 98 % of chosen sites landable": v.sites_chosen == 0
            or v.sites_truly_landable >= 0.98 * v.sites_chosen}


def comparison_lines(calibrated: Validation, other: Validation) -> list[str]:
    """Per held-out group, the calibrated scores beside another rule base's, printed per
    terrain and noise level (never pooled), and the targets."""
    lines = [f"{'held-out terrain (@ lidar noise)':<34} {'precision':>16} {'recall':>14} "
             f"{'missed hazards':>16} {'false alarms':>14}  target",
             f"{'':<34} {'cal / ' + other.name[:8]:>16}"]
    for g in sorted(set(calibrated.groups) | set(other.groups)):
        a = calibrated.groups.get(g, GroupScores())
        b = other.groups.get(g, GroupScores())

        def pair(x, y):
            return f"{_num(x):>6} / {_num(y):<6}"

        status, _ = group_targets(a)
        lines.append(f"{g:<34} {pair(a.precision, b.precision):>16} "
                     f"{pair(a.recall, b.recall):>14} "
                     f"{pair(a.missed_hazard_rate, b.missed_hazard_rate):>16} "
                     f"{pair(a.false_alarm_rate, b.false_alarm_rate):>14}  {status}")
    for v in (calibrated, other):
        lines.append(f"{v.name}: sites found where >= 5 % landable "
                     f"{v.trials_found_when_needed}/{v.trials_needing_site}, chosen sites "
                     f"landable {v.sites_truly_landable}/{v.sites_chosen}")
    lines += [f"  {'met' if ok else 'NOT met'}: {k}" for k, ok in targets_met(calibrated).items()]
    return lines


def _num(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.3f}"

"""The study report: figures of a finished study and one self-contained HTML page.

``build_report(DIR)`` reads a study output folder (layout: :mod:`landsight.studies.store`,
record schema: ``record.json`` of each sample) and writes

* ``DIR/report/<figure>.png`` and ``DIR/report/<figure>.csv`` (the numbers behind it),
* ``DIR/report.html``: one page, every figure embedded as a base64 ``data:`` URI, a
  table of the study parameters and provenance, a caption per figure. No script and
  no external resource, so it opens anywhere, offline.

Which figures appear depends on the sweep (the ``param.*`` columns of the manifest):

* error against ground truth (missed-hazard and false-alarm rates, mean certainty)
  per sensor and fused against each swept physical parameter (sun elevation,
  altitude, ...): paper section III, the "hazard maps versus ground truth" output;
* for a study without such a parameter (suite x targets x seeds), the same rates per
  group as bars, pooled by cell counts, with 95 % Wilson intervals;
* for descents (a ``[descent]`` study: one frame per step, continuous retargeting),
  the error against altitude during the descent (rates and certainty factors per
  sensor from each sample's ``descent.csv``; mean over descents with the range as a
  band, one row per group) and the trajectories of the selected site over the final
  F-hazard map (paper Fig. 9 at every step);
* shadow misclassification against sun elevation (camera and fused: truly safe
  cells called not safe, in shadow and lit), the weakness named in paper II-C;
* the share of samples whose selected site is truly safe, per sensor suite (or per
  group), with 95 % Wilson intervals: the paper's suite comparison;
* a confusion matrix per sensor (and fused per suite), summed over samples;
* map panels of a few samples in the style of paper Figs. 3 and 11-13;
* a 3-D view of the terrain coloured by the F-hazard with the chosen site
  (:mod:`landsight.studies.view3d`; when it cannot render here, the page says why instead).

Parameter roles: a swept numeric parameter that is not a replicate key (seeds,
landing targets, spacecraft position) is an x axis; a swept non-numeric parameter
(suite, rule set, terrain kind) is a group, drawn with its own line style; replicate
keys are pooled. Rates at one x value are pooled over samples by cell counts
(sum of errors / sum of cells), and the band shows the range of the per-sample rates.
A descent sample's record holds its final step, so every figure but the two descent
figures scores the final step (the final site, for the site-safety figure).
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.classes import CLASS_EDGES, CLASS_NAMES
from landsight.studies import plots
from landsight.studies.manifest import flatten
from landsight.studies.metrics import wilson_interval
from landsight.studies.store import RECORD_FILE, STUDY_FILE, StudyStore, atomic_write_bytes

REPORT_DIR = "report"
REPORT_FILE = "report.html"
SENSORS = ("camera", "lidar", "radar")
#: Swept keys that replicate a measurement (pooled), never an x axis.
REPLICATE_KEYS = frozenset({"seed", "terrain.seed", "site.target_x_m", "site.target_y_m",
                            "spacecraft.x_m", "spacecraft.y_m"})
#: Axis labels of well-known parameters (others are derived from the key's unit suffix).
PARAM_LABELS = {
    "sun.elevation_deg": "Sun elevation (deg)",
    "sun.azimuth_deg": "Sun azimuth (deg)",
    "spacecraft.altitude_m": "Altitude above terrain (m)",
    "spacecraft.attitude_jitter_deg": "Attitude jitter (deg)",
    "suite": "Sensor suite",
    "rules.certainty": "Certainty rules",
    "rules.fusion_form": "Fusion form",
}
_UNIT_SUFFIXES = (("_w_m2", "W m$^{-2}$"), ("_mrad", "mrad"), ("_deg", "deg"), ("_px", "px"),
                  ("_m", "m"))


# --- loading ---------------------------------------------------------------------------


@dataclass(frozen=True)
class StudyResults:
    """A study folder read back.

    Parameters
    ----------
    root : Path
        The study folder.
    study : dict
        ``study.json``.
    records : list of dict
        ``record.json`` of every finished sample, in sample-id order.
    failures : list of dict
        ``failed.json`` of samples that raised.
    params : dict of str to list
        Per swept key (dotted, without ``param.``), the value of each record (suites
        as ``"camera+lidar+radar"``), aligned with ``records``.
    """

    root: Path
    study: dict
    records: list
    failures: list
    params: dict

    def sample_dir(self, sample_id: str) -> Path:
        return StudyStore(self.root).sample_dir(sample_id)


def _param_value(v):
    """A swept value as a hashable scalar: suites as ``"camera+lidar"``, dicts as JSON."""
    if isinstance(v, list | tuple):
        return "+".join(map(str, v))
    if isinstance(v, dict):
        return json.dumps(v, sort_keys=True, default=str)
    return v


def load_results(root: str | os.PathLike) -> StudyResults:
    """Read a study folder; bad input raises :class:`InputError` (field ``DIR``).

    Raises
    ------
    InputError
        The folder does not exist, is not a study folder (no readable ``study.json``),
        or holds no finished sample.
    """
    root = Path(root)
    if not root.exists():
        raise InputError("DIR", f"{root} does not exist")
    if not root.is_dir():
        raise InputError("DIR", f"{root} is not a folder")
    sf = root / STUDY_FILE
    if not sf.is_file():
        raise InputError("DIR", f"{root} is not a study folder (no {STUDY_FILE}); give the "
                                "--out folder of 'landsight run'")
    try:
        study = json.loads(sf.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, OSError) as exc:
        raise InputError("DIR", f"{sf} is not readable JSON ({exc})") from None
    if not isinstance(study, dict) or "config" not in study:
        raise InputError("DIR", f"{sf} is not a landsight study document (no 'config')")
    store = StudyStore(root)
    try:
        records = store.records()
        failures = store.failures()
    except (json.JSONDecodeError, UnicodeDecodeError, OSError) as exc:
        raise InputError("DIR", f"a sample file under {root / 'samples'} is unreadable "
                                f"({exc})") from None
    records = [r for r in records if isinstance(r.get("metrics"), dict)]
    if not records:
        raise InputError("DIR", f"{root} holds no finished sample (no samples/*/{RECORD_FILE}"
                                f"; {len(failures)} failed); run the study first")
    keys: list[str] = list(study.get("config", {}).get("sweep", {}) or {})
    for r in records:
        for k in r.get("overrides", {}):
            if k not in keys:
                keys.append(k)
    params = {k: [_param_value(r.get("overrides", {}).get(k)) for r in records] for k in keys}
    return StudyResults(root=root, study=study, records=records, failures=failures,
                        params=params)


# --- sweep roles --------------------------------------------------------------------------


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class SweepRoles:
    """How each swept key is used: x axes, groups (line styles), replicates (pooled)."""

    x: tuple
    groups: tuple
    replicates: tuple


def sweep_roles(params: dict) -> SweepRoles:
    """Classify swept keys (see the module docstring)."""
    x, groups, reps = [], [], []
    for k, vals in params.items():
        distinct = {json.dumps(v, sort_keys=True, default=str) for v in vals}
        if len(distinct) < 2 or k in REPLICATE_KEYS:
            reps.append(k)
        elif all(_is_number(v) for v in vals):
            x.append(k)
        else:
            groups.append(k)
    return SweepRoles(tuple(x), tuple(groups), tuple(reps))


def param_label(key: str) -> str:
    """Axis label with units for a dotted key."""
    if key in PARAM_LABELS:
        return PARAM_LABELS[key]
    last = key.rsplit(".", 1)[-1]
    for suffix, unit in _UNIT_SUFFIXES:
        if last.endswith(suffix):
            return f"{key[: -len(suffix)]} ({unit})"
    return key


def _group_keys(res: StudyResults, groups: Sequence[str]) -> list[tuple]:
    return [tuple(res.params[g][i] for g in groups) for i in range(len(res.records))]


def _group_label(groups: Sequence[str], values: tuple) -> str:
    parts = []
    for g, v in zip(groups, values, strict=True):
        if g == "suite":
            parts.append(f"{v}")
        elif _is_number(v):  # e.g. "Sun elevation 20 deg" (a swept x value split into rows)
            name, _, unit = param_label(g).partition(" (")
            parts.append(f"{name} {v:g}" + (f" {unit.rstrip(')')}" if unit else ""))
        else:
            parts.append(f"{g.rsplit('.', 1)[-1]} {v}")
    return ", ".join(parts)


def _sensors_in(res: StudyResults) -> list[str]:
    found = {s for r in res.records for s in SENSORS if s in r["metrics"]}
    return [s for s in SENSORS if s in found]


def _f(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


# --- figure bookkeeping -----------------------------------------------------------------------


@dataclass(frozen=True)
class FigureItem:
    """One figure of the report (or the reason it could not be drawn).

    Parameters
    ----------
    key : str
        File stem under ``DIR/report/`` and HTML anchor.
    title, caption : str
        Shown on the page.
    png, csv : Path or None
        The written files; ``png`` is None when ``note`` says why there is no image.
    note : str
        Why the figure is missing (empty when it is there).
    """

    key: str
    title: str
    caption: str
    png: Path | None = None
    csv: Path | None = None
    note: str = ""


def _write_csv(path: Path, rows: list[dict]) -> Path:
    import pandas as pd

    return atomic_write_bytes(path, pd.DataFrame(rows).to_csv(index=False).encode())


def _save(fig, path: Path) -> Path:
    try:
        return plots.save_png(fig, path)
    finally:
        fig.clear()


# --- pooled rates -------------------------------------------------------------------------------


def _pooled(rates: list[float], counts: list[int]) -> tuple[float, float, float, int]:
    """Count-weighted rate over samples, and the range of the per-sample rates."""
    pairs = [(r, n) for r, n in zip(rates, counts, strict=True)
             if math.isfinite(r) and n and n > 0]
    if not pairs:
        return float("nan"), float("nan"), float("nan"), 0
    errors = sum(round(r * n) for r, n in pairs)
    cells = sum(n for _, n in pairs)
    per = [r for r, _ in pairs]
    return errors / cells, min(per), max(per), cells


def _mean_range(values: list[float]) -> tuple[float, float, float]:
    v = [x for x in values if math.isfinite(x)]
    if not v:
        return float("nan"), float("nan"), float("nan")
    return float(np.mean(v)), min(v), max(v)


def figure_error_curves(res: StudyResults, x_key: str, out_dir: Path) -> FigureItem:
    """Missed-hazard rate, false-alarm rate and mean certainty per sensor vs ``x_key``."""
    roles = sweep_roles(res.params)
    groups = [g for g in roles.groups]
    gkeys = _group_keys(res, groups)
    xs = res.params[x_key]
    series_names = _sensors_in(res) + ["fused"]
    metric_defs = (("missed_hazard_rate", "n_truly_unsafe", "Missed-hazard rate",
                    "truly unsafe cells called SAFE"),
                   ("false_alarm_rate", "n_truly_safe", "False-alarm rate",
                    "truly safe cells called not SAFE"),
                   ("certainty", None, "Mean certainty", "certainty factor (0..1)"))
    rows, panels = [], []
    distinct_groups = sorted(set(gkeys), key=str)
    for metric, count_key, title, ylabel in metric_defs:
        curves = []
        for gi, g in enumerate(distinct_groups):
            for sensor in series_names:
                xv, yv, lo, hi = [], [], [], []
                for x in sorted({v for v, k in zip(xs, gkeys, strict=True) if k == g}):
                    idx = [i for i in range(len(res.records)) if xs[i] == x and gkeys[i] == g
                           and sensor in res.records[i]["metrics"]]
                    if not idx:
                        continue
                    ms = [res.records[i]["metrics"][sensor] for i in idx]
                    if count_key is None:
                        # a sensor with no known cell has no mean certainty (not 0)
                        y, a, b = _mean_range([_f(m.get(metric)) for m in ms
                                               if int(m.get("n_known", 0) or 0) > 0])
                        cells = sum(int(m.get("n_known", 0) or 0) for m in ms)
                    else:
                        y, a, b, cells = _pooled([_f(m.get(metric)) for m in ms],
                                                 [int(m.get(count_key, 0) or 0) for m in ms])
                    xv.append(float(x))
                    yv.append(y)
                    lo.append(a)
                    hi.append(b)
                    row = {x_key: x, "sensor": sensor, "metric": metric, "value": y,
                           "sample_min": a, "sample_max": b, "n_samples": len(idx),
                           "n_cells": cells}
                    row.update({gk: gv for gk, gv in zip(groups, g, strict=True)})
                    rows.append(row)
                if not xv:
                    continue
                label = sensor if not groups else f"{sensor}, {_group_label(groups, g)}"
                band = any(hh != ll for ll, hh in zip(lo, hi, strict=True))
                curves.append(plots.Curve(
                    label=label, x=np.array(xv), y=np.array(yv), sensor=sensor,
                    lo=np.array(lo) if band else None, hi=np.array(hi) if band else None,
                    linestyle=plots.GROUP_LINESTYLES[gi % len(plots.GROUP_LINESTYLES)],
                    marker=plots.GROUP_MARKERS[gi % len(plots.GROUP_MARKERS)]))
        panels.append(plots.CurvePanel(title=title, ylabel=ylabel, curves=curves,
                                       ylim=(-0.02, 1.02)))
    key = f"errors_vs_{x_key.replace('.', '_')}"
    label = param_label(x_key)
    fig = plots.plot_curve_panels(panels, xlabel=label,
                                  title=f"Hazard-map error against ground truth vs "
                                        f"{label.split(' (')[0].lower()}")
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    n_per = len(res.records) / max(1, len(set(xs)))
    caption = (f"Cell-level errors of each sensor's T-hazard map and of the F-hazard map "
               f"against ground truth, per value of {x_key}. Missed-hazard rate: share of "
               f"truly unsafe cells (lander tolerance) classified SAFE; false-alarm rate: share "
               f"of truly safe cells classified not SAFE (UNKNOWN cells excluded); right: mean "
               f"certainty factor over known cells (fused: mean B, eq. 7; no point where the "
               f"sensor saw nothing). Rates are pooled over the samples at each value by cell "
               f"counts (about {n_per:.1f} samples per value)"
               + ("; shaded bands span the per-sample rates" if n_per > 1 else "")
               + (f"; line styles tell {', '.join(groups)} apart" if groups else "") + "."
               + (" Descents are scored at their final step (the error during the descent "
                  "is the figure against altitude)." if _descent_indices(res) else ""))
    return FigureItem(key, f"Errors against ground truth vs {label}", caption, png, csv)


def figure_shadow(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Truly safe cells called not safe, shadowed vs lit, against sun elevation."""
    x_key = "sun.elevation_deg"
    if x_key not in sweep_roles(res.params).x:
        return None
    if not any("shadow" in r["metrics"] for r in res.records):
        return None
    groups = list(sweep_roles(res.params).groups)
    gkeys = _group_keys(res, groups)
    xs = res.params[x_key]
    panels, rows = [], []
    for g in sorted(set(gkeys), key=str):
        curves = []
        for who in ("camera", "fused"):
            for cond, ls, mk in (("shadowed", "-", "o"), ("lit", "--", "s")):
                rate_key = f"{cond}_safe_called_unsafe"
                n_key = f"n_{cond}_safe"
                xv, yv, lo, hi = [], [], [], []
                for x in sorted({v for v, k in zip(xs, gkeys, strict=True) if k == g}):
                    ms = [res.records[i]["metrics"]["shadow"][who]
                          for i in range(len(res.records))
                          if xs[i] == x and gkeys[i] == g
                          and who in res.records[i]["metrics"].get("shadow", {})]
                    if not ms:
                        continue
                    y, a, b, cells = _pooled([_f(m.get(rate_key)) for m in ms],
                                             [int(m.get(n_key, 0) or 0) for m in ms])
                    xv.append(float(x))
                    yv.append(y)
                    lo.append(a)
                    hi.append(b)
                    row = {x_key: x, "map": who, "cells": cond, "called_not_safe_rate": y,
                           "sample_min": a, "sample_max": b, "n_samples": len(ms),
                           "n_cells": cells}
                    row.update({gk: gv for gk, gv in zip(groups, g, strict=True)})
                    rows.append(row)
                if xv:
                    band = any(hh != ll for ll, hh in zip(lo, hi, strict=True))
                    curves.append(plots.Curve(
                        label=f"{who}, {cond} safe cells", x=np.array(xv), y=np.array(yv),
                        sensor=who, lo=np.array(lo) if band else None,
                        hi=np.array(hi) if band else None, linestyle=ls, marker=mk))
        if not curves:  # e.g. a suite without the camera has no shadow scores
            continue
        title = _group_label(groups, g) if groups else "all samples"
        panels.append(plots.CurvePanel(title=title, ylabel="share called not SAFE",
                                       curves=curves, ylim=(-0.02, 1.02)))
    if not panels:
        return None
    fig = plots.plot_curve_panels(panels, xlabel=param_label(x_key),
                                  title="Shadow misclassification vs sun elevation")
    key = "shadow_vs_sun_elevation"
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    caption = ("Among truly safe cells, the share the camera T-hazard map and the F-hazard map "
               "classify as not SAFE, separately for cells in shadow (ground truth from the "
               "renderer's shadow channel) and lit cells. A gap between the solid (shadowed) "
               "and dashed (lit) curves is shadow misread as roughness (paper II-C); it should "
               "grow as the sun gets lower."
               + (f" One panel per {', '.join(groups)}." if groups else ""))
    return FigureItem(key, "Shadow misclassification vs sun elevation", caption, png, csv)


def figure_site_safety(res: StudyResults, out_dir: Path) -> FigureItem:
    """Share of samples whose selected site is truly safe, per suite or group."""
    roles = sweep_roles(res.params)
    if "suite" in res.params:
        groups = ["suite"]
    else:
        groups = list(roles.groups)
    gkeys = _group_keys(res, groups)
    labels, ks, ns, rows = [], [], [], []
    for g in sorted(set(gkeys), key=str):
        idx = [i for i, k in enumerate(gkeys) if k == g]
        sites = [res.records[i]["metrics"].get("site", {}) for i in idx]
        k = sum(1 for s in sites if s.get("truly_safe") is True)
        found = sum(1 for s in sites if s.get("found") is True)
        # records written before best-reachable sites had only qualifying sites
        meets = sum(1 for s in sites if s.get("found") is True
                    and s.get("meets_threshold", True) is True)
        n = len(idx)
        lo, hi = wilson_interval(k, n)
        label = (_group_label(groups, g) if groups else
                 "+".join(res.study.get("config", {}).get("suite", [])) or "all samples")
        labels.append(label)
        ks.append(k)
        ns.append(n)
        row = {"group": label, "n_samples": n, "n_site_found": found,
               "n_meets_threshold": meets, "n_truly_safe": k,
               "share_truly_safe": k / n if n else float("nan"),
               "wilson95_lo": lo, "wilson95_hi": hi}
        diverts = [_f(res.records[i]["metrics"].get("descent", {})
                      .get("final_divert_m_from_initial_target")) for i in idx]
        diverts = [d for d in diverts if math.isfinite(d)]
        if diverts:  # descents: how far continuous retargeting moved the site in all
            row["median_final_divert_from_initial_target_m"] = float(np.median(diverts))
        rows.append(row)
    if groups == ["suite"]:
        colors = [plots.SENSOR_COLORS["camera"] if "camera" in lab else
                  plots.SENSOR_COLORS["lidar"] for lab in labels]
    else:
        colors = ["#8C8C8C"] * len(labels)
    key = "site_safety"
    fig = plots.plot_proportions(labels, ks, ns, ylabel="share of samples with a truly safe site",
                                 title="Selected site truly safe" + (
                                     "\n(final site of each descent)"
                                     if _descent_indices(res) else ""), colors=colors)
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    by = "sensor suite" if groups == ["suite"] else (", ".join(groups) if groups else
                                                     "study (no suite or group swept)")
    descent = bool(_descent_indices(res))
    caption = (f"Share of samples whose selected landing site is truly safe for the lander "
               f"(ground truth), per {by}, with 95 % Wilson score intervals; "
               f"labels give safe/total. "
               + ("For a descent the site is the final one, chosen at the last step after "
                  "continuous retargeting. " if descent else "")
               + f"Where no site met the thresholds the best reachable one was chosen "
               f"({sum(r['n_meets_threshold'] for r in rows)} of {sum(ns)} samples had a site "
               f"that met them); a sample with no site at all counts as not safe "
               f"({sum(r['n_site_found'] for r in rows)} found one). "
               f"Other swept parameters are pooled.")
    return FigureItem(key, "Selected site truly safe, per "
                      + ("suite" if groups == ["suite"] else "group"), caption, png, csv)


def figure_confusion(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Confusion matrices ``C[true, pred]`` per sensor, summed over samples."""
    mats: dict[str, np.ndarray] = {}
    by_suite = "suite" in res.params and len(set(res.params["suite"])) > 1
    for i, r in enumerate(res.records):
        for s in [*SENSORS, "fused"]:
            m = r["metrics"].get(s, {}).get("confusion")
            if m is None:
                continue
            name = f"fused ({res.params['suite'][i]})" if (s == "fused" and by_suite) else s
            mats[name] = mats.get(name, 0) + np.asarray(m, dtype=np.int64)
    if not mats:
        return None
    order = [s for s in SENSORS if s in mats] + sorted(k for k in mats if k.startswith("fused"))
    mats = {k: mats[k] for k in order}
    fig = plots.plot_confusion_matrices(mats, CLASS_NAMES,
                                        title="Confusion matrices (summed over samples)")
    key = "confusion"
    png = _save(fig, out_dir / f"{key}.png")
    rows = [{"map": name, "true_class": CLASS_NAMES[t], "pred_class": CLASS_NAMES[p],
             "count": int(m[t, p])} for name, m in mats.items()
            for t in range(len(CLASS_NAMES)) for p in range(len(CLASS_NAMES))]
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    caption = ("Cell counts by true class (graded ground-truth hazard) and predicted class "
               "(largest output-set membership: UNSAFE < {:g} <= VERY-RISKY < {:g} <= RISKY "
               "< {:g} <= SAFE), over known cells, summed over all samples; colour is the "
               "share of the true class (each row sums to 100 %).".format(*CLASS_EDGES)
               + (" The fused map is shown per sensor suite." if by_suite else ""))
    return FigureItem(key, "Confusion matrices per sensor", caption, png, csv)


# --- descents -----------------------------------------------------------------------------------

#: Most rows (groups) of the error-against-altitude figure; the CSV holds every group.
MAX_DESCENT_ROWS = 6
#: Rate metrics of a descent step row, with panel titles and y labels.
_DESCENT_METRICS = (("missed_hazard_rate", "Missed-hazard rate", "truly unsafe cells called SAFE"),
                    ("false_alarm_rate", "False-alarm rate", "truly safe cells called not SAFE"),
                    ("certainty", "Certainty factor", "mean certainty over known cells"))


def descent_steps(res: StudyResults, i: int) -> list[dict]:
    """The per-step rows of a descent sample (``record["descent"]``, else ``descent.csv``);
    empty for a single-frame sample."""
    rec = res.records[i]
    rows = rec.get("descent")
    if isinstance(rows, list) and rows:
        return [r for r in rows if isinstance(r, dict)]
    f = res.sample_dir(rec["sample_id"]) / "descent.csv"
    if f.is_file():
        import pandas as pd

        try:
            df = pd.read_csv(f)
        except (ValueError, OSError) as exc:
            raise InputError("DIR", f"{f} is not a readable descent table ({exc})") from None
        return df.to_dict("records")
    return []


def _descent_indices(res: StudyResults) -> list[int]:
    return [i for i in range(len(res.records)) if descent_steps(res, i)]


def _descent_split(res: StudyResults) -> list[str]:
    """Keys that split descents into groups: the groups and any swept x parameter
    (pooling descents at different sun elevations, say, would mix their errors)."""
    roles = sweep_roles(res.params)
    return [*roles.groups, *roles.x]


def _altitude_axis(alts: Sequence[float]) -> str:
    """Log x when the altitudes span a factor 3 or more (the final approach then gets
    room), else linear."""
    a = [v for v in alts if math.isfinite(v) and v > 0]
    return "log" if a and max(a) / min(a) >= 3.0 else "linear"


def figure_descent_errors(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Missed-hazard and false-alarm rates and certainty per sensor against altitude
    during the descents, pooled over samples (mean and range), one row per group."""
    idx = _descent_indices(res)
    if not idx:
        return None
    split = _descent_split(res)
    keys = {i: tuple(res.params[k][i] for k in split) for i in idx}
    combos = sorted(set(keys.values()), key=str)
    series = _sensors_in(res) + ["fused"]
    rows, panels, all_alts = [], [], []
    for ci, combo in enumerate(combos):
        ids = [i for i in idx if keys[i] == combo]
        steps = {i: descent_steps(res, i) for i in ids}
        for metric, title, ylabel in _DESCENT_METRICS:
            curves = []
            for s in series:
                per_alt: dict[float, list[float]] = {}
                for i in ids:
                    for st in steps[i]:
                        v = _f(st.get(f"{s}.{metric}"))
                        # a sensor that saw nothing has no rate (NaN) and no certainty
                        # (the pipeline writes 0 there): no point, not a zero
                        if metric == "certainty" and not _f(st.get(f"{s}.coverage")) > 0:
                            continue
                        if math.isfinite(v):
                            per_alt.setdefault(round(_f(st.get("altitude_m")), 6), []).append(v)
                if not per_alt:
                    continue
                alts = sorted(per_alt, reverse=True)
                all_alts += alts
                mean = [float(np.mean(per_alt[a])) for a in alts]
                lo = [min(per_alt[a]) for a in alts]
                hi = [max(per_alt[a]) for a in alts]
                for a, m, a_lo, a_hi in zip(alts, mean, lo, hi, strict=True):
                    row = {"altitude_m": a, "sensor": s, "metric": metric, "mean": m,
                           "sample_min": a_lo, "sample_max": a_hi,
                           "n_samples": len(per_alt[a]), "n_descents": len(ids)}
                    row.update(dict(zip(split, combo, strict=True)))
                    rows.append(row)
                if ci >= MAX_DESCENT_ROWS:
                    continue
                band = any(h != lw for lw, h in zip(lo, hi, strict=True))
                # fused wide and underneath: it often equals one sensor's curve
                fused = s == "fused"
                curves.append(plots.Curve(label=s, x=np.array(alts), y=np.array(mean),
                                          sensor=s, lo=np.array(lo) if band else None,
                                          hi=np.array(hi) if band else None,
                                          linewidth=2.8 if fused else None,
                                          zorder=1.8 if fused else None,
                                          marker="s" if fused else "o"))
            if ci < MAX_DESCENT_ROWS:
                t = title if not split else f"{title}\n{_group_label(split, combo)}"
                panels.append(plots.CurvePanel(title=t, ylabel=ylabel, curves=curves,
                                               ylim=(-0.02, 1.02)))
    if not rows:
        return None
    key = "descent_errors_vs_altitude"
    xscale = _altitude_axis(all_alts)
    fig = plots.plot_curve_panels(panels, xlabel="Altitude above terrain (m)", ncols=3,
                                  xscale=xscale, invert_x=True,
                                  title="Error against altitude during descent")
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    n_shown = min(len(combos), MAX_DESCENT_ROWS)
    caption = (f"Each step of every descent ({len(idx)} descents) scores each sensor's T-hazard "
               f"map and the F-hazard map against ground truth, as the spacecraft comes down "
               f"(altitude decreases to the right{', log scale' if xscale == 'log' else ''}). "
               f"Missed-hazard rate: share of truly unsafe cells classified SAFE; false-alarm "
               f"rate: share of truly safe cells classified not SAFE (UNKNOWN cells excluded); "
               f"right: each sensor's certainty factor (fused: mean B, eq. 7) over its known "
               f"cells, from the paper's distance rules (Table II). Lines are the mean over "
               f"descents of the per-step rates at each altitude, shaded bands the range over "
               f"descents; no point where a sensor saw nothing (e.g. the radar below its "
               f"minimum range)."
               + (f" One row per {', '.join(split)}" + (
                   f" ({n_shown} of {len(combos)} shown; the CSV holds all)"
                   if n_shown < len(combos) else "") + "." if split else "")
               + " The numbers are the samples' descent.csv tables.")
    return FigureItem(key, "Error against altitude during descent", caption, png, csv)


def _square_view(xs: Sequence[float], ys: Sequence[float], margin_frac: float = 0.08,
                 min_side_m: float = 10.0) -> tuple[float, float, float, float]:
    """A square window (xmin, xmax, ymin, ymax) around the points, with a margin."""
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    side = max(x1 - x0, y1 - y0, min_side_m) * (1 + 2 * margin_frac)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return (cx - side / 2, cx + side / 2, cy - side / 2, cy + side / 2)


def _known_bounds(grid, unknown: np.ndarray) -> tuple[float, float, float, float] | None:
    """Outer edges (xmin, ymin, xmax, ymax) of the known cells of a map; None if none."""
    known = ~np.asarray(unknown, bool)
    if not known.any():
        return None
    r = np.flatnonzero(known.any(axis=1))
    c = np.flatnonzero(known.any(axis=0))
    cs = grid.cell_size_m
    return (grid.origin_x_m + c[0] * cs, grid.origin_y_m - (r[-1] + 1) * cs,
            grid.origin_x_m + (c[-1] + 1) * cs, grid.origin_y_m - r[0] * cs)


def choose_descents(res: StudyResults, max_samples: int = 6) -> list[int]:
    """Descents to draw as trajectories: taken in turn from each group, first ones first."""
    idx = _descent_indices(res)
    split = _descent_split(res)
    by: dict[tuple, list[int]] = {}
    for i in idx:
        by.setdefault(tuple(res.params[k][i] for k in split), []).append(i)
    queues = [by[k] for k in sorted(by, key=str)]
    out: list[int] = []
    while len(out) < max_samples and any(queues):
        for q in queues:
            if q and len(out) < max_samples:
                out.append(q.pop(0))
    return sorted(out)


def figure_descent_tracks(res: StudyResults, out_dir: Path, max_samples: int = 6
                          ) -> FigureItem | None:
    """The site selected at every step of the descents over the final F-hazard map."""
    from landsight.core.exr import read_exr
    from landsight.scenes.grid import GeoGrid

    idx = _descent_indices(res)
    if not idx:
        return None
    split = _descent_split(res)
    shown = choose_descents(res, max_samples)
    rows, panels = [], []
    n_safe = n_found = 0
    for i in idx:
        rec = res.records[i]
        steps = descent_steps(res, i)
        cfg = rec.get("config", {})
        tx = _f(cfg.get("site", {}).get("target_x_m", steps[0].get("target_x_m")))
        ty = _f(cfg.get("site", {}).get("target_y_m", steps[0].get("target_y_m")))
        last = steps[-1]
        found = _truthy(last.get("site.found"))
        safe = _truthy(last.get("site.truly_safe")) if found else None
        n_found += bool(found)
        n_safe += bool(safe)
        for st in steps:
            ok = _truthy(st.get("site.found"))
            row = {"sample_id": rec["sample_id"], **{k: res.params[k][i] for k in split},
                   "step": int(_f(st.get("step"))), "t_s": _f(st.get("t_s")),
                   "altitude_m": _f(st.get("altitude_m")), "nadir_x_m": _f(st.get("x_m")),
                   "nadir_y_m": _f(st.get("y_m")), "target_x_m": _f(st.get("target_x_m")),
                   "target_y_m": _f(st.get("target_y_m")), "site_found": ok,
                   "site_x_m": _f(st.get("site.x_m")) if ok else float("nan"),
                   "site_y_m": _f(st.get("site.y_m")) if ok else float("nan"),
                   "site_truly_safe": _truthy(st.get("site.truly_safe")) if ok else False,
                   "initial_target_x_m": tx, "initial_target_y_m": ty,
                   "shown": i in shown}
            rows.append(row)
        if i not in shown:
            continue
        mine = [r for r in rows if r["sample_id"] == rec["sample_id"]]
        sx = np.array([r["site_x_m"] for r in mine])
        sy = np.array([r["site_y_m"] for r in mine])
        nx = np.array([r["nadir_x_m"] for r in mine])
        ny = np.array([r["nadir_y_m"] for r in mine])
        pts_x = [tx, *sx[np.isfinite(sx)]]
        pts_y = [ty, *sy[np.isfinite(sy)]]
        bg = None
        foot = lander_footprint_m(cfg)
        fused = res.sample_dir(rec["sample_id"]) / "fused.exr"
        if fused.is_file():
            ch, meta = read_exr(fused)
            g = GeoGrid.from_dict(meta["grid"])
            unk = ch.get("unknown", np.zeros_like(ch["H"])) > 0.5
            bg = plots.MapPanel("final F-hazard", ch["H"], kind="hazard", unknown=unk,
                                extent=_extent(g))
        # zoomed on the track: retargeting moves the site by metres, the map spans hundreds
        view = _square_view(pts_x, pts_y, margin_frac=0.15, min_side_m=max(12.0, 6 * foot))
        label = _group_label(split, tuple(res.params[k][i] for k in split)) if split else ""
        verdict = {True: "final site truly safe", False: "final site NOT safe",
                   None: "no final site"}[safe]
        panels.append(plots.TrackPanel(
            title=f"{rec['sample_id']}" + (f" ({label})" if label else "") + f"\n{verdict}",
            site_x_m=sx, site_y_m=sy, altitude_m=np.array([r["altitude_m"] for r in mine]),
            target_xy_m=(tx, ty), final_truly_safe=safe, footprint_m=foot, background=bg,
            view=view, nadir_x_m=nx, nadir_y_m=ny))
    key = "descent_tracks"
    fig = plots.plot_track_panels(panels,
                                  title="Descent trajectories: site selected at each step")
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    caption = (f"Continuous retargeting during the descent: the landing site selected at each "
               f"step (dots coloured by the altitude of that step, joined in step order), the "
               f"initial target (blue cross) and the final site with the lander footprint ring "
               f"(green circle: truly safe over the whole footprint; vermillion cross: not). The "
               f"background is the sample's final F-hazard map (the last step's fused.exr; "
               f"UNKNOWN in dark red, pale blue outside the map), zoomed onto the track. "
               f"{n_safe} of "
               f"{len(idx)} descents ended on a truly safe site ({n_found} found a site at the "
               f"last step). Shown: {len(shown)} of {len(idx)} descents"
               + (f", taken in turn from each {', '.join(split)}" if split else "")
               + "; the CSV holds every step of every descent.")
    return FigureItem(key, "Descent trajectories", caption, png, csv)


def _truthy(v) -> bool:
    """A boolean from JSON (True/False), pandas (numpy bool) or CSV text ("True")."""
    if isinstance(v, str):
        return v.strip().lower() in ("true", "1")
    try:
        return bool(v) and not (isinstance(v, float) and math.isnan(v))
    except (TypeError, ValueError):
        return False


# --- error rates per group (no swept x parameter) -----------------------------------------------


def figure_error_bars(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Missed-hazard and false-alarm rates per sensor and fused, per group, pooled over
    samples by cell counts, with 95 % Wilson intervals (studies without an x axis)."""
    roles = sweep_roles(res.params)
    if roles.x:
        return None
    groups = list(roles.groups)
    gkeys = _group_keys(res, groups)
    series = _sensors_in(res) + ["fused"]
    distinct = sorted(set(gkeys), key=str)
    defs = (("missed_hazard_rate", "n_truly_unsafe", "Missed-hazard rate",
             "share of truly unsafe cells called SAFE"),
            ("false_alarm_rate", "n_truly_safe", "False-alarm rate",
             "share of truly safe cells called not SAFE"))
    labels = [_group_label(groups, g) if groups else
              ("+".join(res.study.get("config", {}).get("suite", [])) or "all samples")
              for g in distinct]
    rows, panels = [], []
    for metric, count_key, title, ylabel in defs:
        k = np.zeros((len(distinct), len(series)), np.int64)
        n = np.zeros_like(k)
        for gi, g in enumerate(distinct):
            for si, s in enumerate(series):
                ms = [res.records[i]["metrics"][s] for i in range(len(res.records))
                      if gkeys[i] == g and s in res.records[i]["metrics"]]
                pairs = [(_f(m.get(metric)), int(m.get(count_key, 0) or 0)) for m in ms]
                pairs = [(r, c) for r, c in pairs if c > 0 and math.isfinite(r)]
                if not ms:
                    continue
                k[gi, si] = sum(round(r * c) for r, c in pairs)
                n[gi, si] = sum(c for _, c in pairs)
                lo, hi = wilson_interval(int(k[gi, si]), int(n[gi, si]))
                per = [r for r, _ in pairs]
                rows.append({"group": labels[gi], "sensor": s, "metric": metric,
                             "errors": int(k[gi, si]), "cells": int(n[gi, si]),
                             "rate": k[gi, si] / n[gi, si] if n[gi, si] else float("nan"),
                             "wilson95_lo": lo, "wilson95_hi": hi, "n_samples": len(ms),
                             "n_samples_scored": len(pairs),
                             "sample_min": min(per) if per else float("nan"),
                             "sample_max": max(per) if per else float("nan")})
        panels.append(plots.RateBarPanel(title, ylabel, k, n))
    if not rows or not any(p.cells.any() for p in panels):
        return None
    descent = bool(_descent_indices(res))
    key = "error_rates_per_group"
    what = "suite" if groups == ["suite"] else ("group" if groups else "")
    fig = plots.plot_rate_bars(panels, labels, series,
                               title="Hazard-map error against ground truth, "
                               + (f"per {what}" if what else "all samples pooled")
                               + (" (final step of each descent)" if descent else ""))
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    caption = ("Cell-level errors of each sensor's T-hazard map and of the F-hazard map against "
               "ground truth" + (" at the final step of each descent" if descent else "")
               + (", per " + ", ".join(groups) if groups else
                  ", over the whole study (only replicates swept)")
               + ", pooled over its samples by cell counts (sum of errors / sum of cells; "
                 f"{len(res.records)} samples; other swept parameters "
                 f"({', '.join(roles.replicates) or 'none'}) are pooled). Error bars are 95 % "
                 "Wilson score intervals on those pooled counts: they treat cells as "
                 "independent, which neighbouring cells of one map are not, so they understate "
                 "the sample-to-sample spread (the CSV gives the per-sample range). A sensor "
                 "not in a suite, or that saw no scored cell, has no bar.")
    return FigureItem(key, f"Error rates per {what}" if what else "Error rates, all samples",
                      caption, png, csv)


# --- sample panels ---------------------------------------------------------------------------


def choose_samples(res: StudyResults, max_samples: int = 3) -> list[int]:
    """Indices of records to show as map panels.

    One per suite (same other parameters) when the suite is swept; else the lowest,
    middle and highest value of the first x parameter; else the first samples.
    """
    n = len(res.records)
    if max_samples < 1:
        return []
    roles = sweep_roles(res.params)
    if "suite" in roles.groups:
        other = [k for k in res.params if k != "suite"]
        first = tuple(res.params[k][0] for k in other)
        picks = [i for i in range(n) if tuple(res.params[k][i] for k in other) == first]
        seen, out = set(), []
        for i in picks:
            if res.params["suite"][i] not in seen:
                seen.add(res.params["suite"][i])
                out.append(i)
        return out[:max_samples]
    if roles.x:
        xk = roles.x[0]
        rest = [k for k in res.params if k != xk]
        first = tuple(res.params[k][0] for k in rest)
        cand = sorted((i for i in range(n) if tuple(res.params[k][i] for k in rest) == first),
                      key=lambda i: res.params[xk][i])
        if len(cand) <= max_samples:
            return cand
        pos = np.linspace(0, len(cand) - 1, max_samples).round().astype(int)
        return [cand[p] for p in dict.fromkeys(pos.tolist())]
    return list(range(min(n, max_samples)))


def _extent(grid) -> tuple[float, float, float, float]:
    xmin, ymin, xmax, ymax = grid.bounds
    return (xmin, xmax, ymin, ymax)


def _sample_title(res: StudyResults, i: int) -> str:
    r = res.records[i]
    parts = [f"{k}={res.params[k][i]}" for k in res.params]
    return f"sample {r['sample_id']}" + (f" ({', '.join(parts)})" if parts else "")


def _summary(name: str, file: str, channel: str, data, unknown, grid=None) -> dict:
    a = np.asarray(data, dtype=float)
    known = np.isfinite(a) if unknown is None else (~np.asarray(unknown, bool) & np.isfinite(a))
    vals = a[known]
    row = {"panel": name, "file": file, "channel": channel, "rows": a.shape[0],
           "cols": a.shape[1], "coverage": float(known.mean()) if a.size else float("nan"),
           "min": float(vals.min()) if vals.size else float("nan"),
           "mean": float(vals.mean()) if vals.size else float("nan"),
           "max": float(vals.max()) if vals.size else float("nan")}
    if grid is not None:
        row.update({"origin_x_m": grid.origin_x_m, "origin_y_m": grid.origin_y_m,
                    "cell_size_m": grid.cell_size_m})
    return row


def _site_markers(rec: dict) -> list:
    cfg = rec.get("config", {})
    site = rec["metrics"].get("site", {})
    marks = []
    tgt = cfg.get("site", {})
    if "target_x_m" in tgt:
        marks.append(plots.Marker(float(tgt["target_x_m"]), float(tgt.get("target_y_m", 0.0)),
                                  kind="target"))
    if site.get("found") and math.isfinite(_f(site.get("x_m"))):
        marks.append(plots.Marker(_f(site["x_m"]), _f(site["y_m"]), kind="site",
                                  radius_m=0.5 * lander_footprint_m(cfg)))
    return marks


def _zoom_view(grid, unknown: np.ndarray, marks: Sequence, min_share: float = 0.5
               ) -> tuple[float, float, float, float] | None:
    """Axes limits around the known cells and markers of a map whose known part is less
    than ``min_share`` of its width or height; None when the whole map reads fine."""
    kb = _known_bounds(grid, unknown)
    if kb is None:
        return None
    if (kb[2] - kb[0] >= min_share * grid.width_m
            and kb[3] - kb[1] >= min_share * grid.height_m):
        return None
    xs = [kb[0], kb[2], *[m.x_m for m in marks]]
    ys = [kb[1], kb[3], *[m.y_m for m in marks]]
    return _square_view(xs, ys, margin_frac=0.1, min_side_m=4 * grid.cell_size_m)


def figure_sample_panels(res: StudyResults, i: int, out_dir: Path) -> FigureItem:
    """Paper Figs. 3 and 11-13 for one sample: image, T-hazard maps, F-hazard, truth."""
    from landsight.core.exr import read_exr
    from landsight.hazard.maps import HazardMap
    from landsight.scenes.grid import GeoGrid

    rec = res.records[i]
    sid = rec["sample_id"]
    sdir = res.sample_dir(sid)
    key = f"panels_{sid}"
    panels, rows, missing = [], [], []
    marks = _site_markers(rec)
    sensors = [s for s in SENSORS if s in rec["metrics"]]
    if "camera" in sensors and (sdir / "camera.exr").is_file():
        ch, _ = read_exr(sdir / "camera.exr")
        if "DN" in ch:
            img, cname = ch["DN"], "DN"
        elif all(c in ch for c in "RGB"):
            img, cname = (ch["R"] + ch["G"] + ch["B"]) / 3.0, "R,G,B"
        else:
            img, cname = None, ""
        if img is not None:
            panels.append(plots.MapPanel("camera image", img, kind="image"))
            rows.append(_summary("camera image", "camera.exr", cname, img, None))
    for s in sensors:
        f = sdir / f"{s}_hazard.exr"
        if not f.is_file():
            missing.append(f.name)
            continue
        hm = HazardMap.read(f)
        # the camera map stays in image space until fusion places it (no world extent)
        image_space = hm.metadata.get("frame") == "image"
        blind = bool(np.all(hm.unknown))
        panels.append(plots.MapPanel(f"{s} T-hazard" + (" (image)" if image_space else "")
                                     + ("\n(saw nothing)" if blind else ""),
                                     hm.value, kind="hazard", unknown=hm.unknown,
                                     extent=None if image_space else _extent(hm.grid)))
        rows.append(_summary(f"{s} T-hazard", f.name, "T", hm.value, hm.unknown, hm.grid))
    suite = "+".join(sensors)
    view = None
    if (sdir / "fused.exr").is_file():
        ch, meta = read_exr(sdir / "fused.exr")
        g = GeoGrid.from_dict(meta["grid"])
        unk = ch.get("unknown", np.zeros_like(ch["H"])) > 0.5
        view = _zoom_view(g, unk, marks)
        panels.append(plots.MapPanel("F-hazard", ch["H"], kind="hazard", unknown=unk,
                                     extent=_extent(g), markers=marks, view=view))
        rows.append(_summary("F-hazard", "fused.exr", "H", ch["H"], unk, g))
        if "B" in ch:
            panels.append(plots.MapPanel("certainty B", ch["B"], kind="certainty",
                                         unknown=unk, extent=_extent(g), markers=marks,
                                         view=view))
            rows.append(_summary("certainty B", "fused.exr", "B", ch["B"], unk, g))
    else:
        missing.append("fused.exr")
    if (sdir / "truth.exr").is_file():
        ch, meta = read_exr(sdir / "truth.exr")
        g = GeoGrid.from_dict(meta["grid"])
        unk = ch.get("unknown", np.zeros_like(ch["T"])) > 0.5
        panels.append(plots.MapPanel("ground truth hazard", ch["T"], kind="hazard", unknown=unk,
                                     extent=_extent(g), markers=marks, view=view))
        rows.append(_summary("ground truth hazard", "truth.exr", "T", ch["T"], unk, g))
        if "safe" in ch:
            panels.append(plots.MapPanel("ground truth: lander-safe", ch["safe"] > 0.5,
                                         kind="safe", unknown=unk, extent=_extent(g),
                                         markers=marks, view=view))
            rows.append(_summary("ground truth safe", "truth.exr", "safe", ch["safe"], unk, g))
    else:
        missing.append("truth.exr")
    if not panels:
        return FigureItem(key, f"Maps of {sid}", "", note=f"sample {sid} has no map files "
                          f"({', '.join(missing)} missing)")
    site = rec["metrics"].get("site", {})
    for m in marks:
        rows.append({"panel": f"marker: {m.kind}", "x_m": m.x_m, "y_m": m.y_m,
                     "radius_m": m.radius_m})
    fig = plots.plot_map_panels(panels, ncols=4, title=_sample_title(res, i) + (
        "" if "suite" in res.params else f"; suite {suite}"))
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    desc = rec["metrics"].get("descent")
    if site.get("found"):
        if isinstance(desc, dict):  # divert_m of a descent is from the last step's target
            d_txt = (f"{_f(desc.get('final_divert_m_from_initial_target')):.1f} m from the "
                     f"initial target (blue cross; {_f(site.get('divert_m')):.1f} m at the last "
                     f"retargeting)")
        else:
            d_txt = f"{_f(site.get('divert_m')):.1f} m from the target (blue cross)"
        s_txt = (f"The selected site (orange ring: lander footprint) is at "
                 f"({_f(site.get('x_m')):.1f}, {_f(site.get('y_m')):.1f}) m, {d_txt}, and is "
                 f"{'truly safe' if site.get('truly_safe') else 'NOT truly safe'}.")
    else:
        s_txt = f"No site was found ({site.get('reason') or 'no reason recorded'})."
    if isinstance(desc, dict):
        s_txt = (f"These are the products of the final step of a {desc.get('n_steps', '?')}-step "
                 f"descent. " + s_txt)
    if view is not None:
        s_txt += (" The fused and truth panels are zoomed onto the known part of the F-hazard "
                  "map (the fused grid spans every sensor's grid, known or not).")
    caption = ("In the style of the paper's Figs. 3 and 11-13: the camera image, each sensor's "
               "T-hazard map and the F-hazard map in the paper's gray scale (0 black = unsafe, "
               "255 light = safe), the fused certainty B (eq. 7), and the ground truth on the "
               "fused grid; UNKNOWN cells in dark red. Maps are north-up in world metres. "
               + s_txt + (f" Missing: {', '.join(missing)}." if missing else "")
               + " The CSV lists, per panel, the source file and channel with its grid and "
                 "value range (the maps themselves are the sample's EXR files).")
    return FigureItem(key, f"Maps of {_sample_title(res, i)}", caption, png, csv)


# --- 3-D view ----------------------------------------------------------------------------------


def _terrain_elevation(rec: dict, sdir: Path):
    """The terrain DEM of a sample: regenerated from its config, else the lidar elevation map."""
    from pydantic import ValidationError

    from landsight.studies.config import TerrainConfig
    from landsight.studies.pipeline import make_terrain

    try:
        t = make_terrain(TerrainConfig.model_validate(rec.get("config", {}).get("terrain", {})))
        z = np.where(t.nodata_mask, np.nan, t.elevation_m) if t.nodata_mask is not None \
            else t.elevation_m
        return z, t.grid, "ground-truth terrain DEM"
    except (InputError, ValidationError, OSError):
        pass  # e.g. a DEM file that has moved since the study ran
    tif = sdir / "lidar_elevation.tif"
    if tif.is_file():
        from landsight.scenes.dem import load_dem

        t = load_dem(tif)
        return (np.where(t.nodata_mask, np.nan, t.elevation_m), t.grid,
                "lidar elevation map (the terrain DEM could not be rebuilt)")
    raise InputError("terrain", "no terrain DEM and no lidar_elevation.tif for the 3-D view")


def _crop_dem_to_known(z: np.ndarray, zgrid, hgrid, unknown: np.ndarray, points: Sequence,
                       context: float = 1.0):
    """Cut the DEM to a square window around the known fused cells (and ``points``),
    ``context`` times their extent on each side, when that is less than half the DEM.

    Returns ``(z, grid, cropped)``.
    """
    from landsight.scenes.grid import GeoGrid

    kb = _known_bounds(hgrid, unknown)
    if kb is None:
        return z, zgrid, False
    xs = [kb[0], kb[2], *[p[0] for p in points]]
    ys = [kb[1], kb[3], *[p[1] for p in points]]
    side = max(max(xs) - min(xs), max(ys) - min(ys)) * (1 + 2 * context)
    if side >= 0.5 * min(zgrid.width_m, zgrid.height_m):
        return z, zgrid, False
    cx, cy = 0.5 * (min(xs) + max(xs)), 0.5 * (min(ys) + max(ys))
    cs = zgrid.cell_size_m
    c0 = max(0, int(np.floor((cx - side / 2 - zgrid.origin_x_m) / cs)))
    c1 = min(zgrid.cols, int(np.ceil((cx + side / 2 - zgrid.origin_x_m) / cs)))
    r0 = max(0, int(np.floor((zgrid.origin_y_m - (cy + side / 2)) / cs)))
    r1 = min(zgrid.rows, int(np.ceil((zgrid.origin_y_m - (cy - side / 2)) / cs)))
    if r1 - r0 < 2 or c1 - c0 < 2:
        return z, zgrid, False
    g = GeoGrid(zgrid.origin_x_m + c0 * cs, zgrid.origin_y_m - r0 * cs, cs, r1 - r0, c1 - c0)
    return np.asarray(z)[r0:r1, c0:c1], g, True


def figure_view3d(res: StudyResults, i: int, out_dir: Path) -> FigureItem:
    """The terrain in 3-D, coloured by the F-hazard, with the selected site and target."""
    from landsight.core.exr import read_exr
    from landsight.scenes.grid import GeoGrid
    from landsight.studies.view3d import render_in_subprocess, terrain_view_data

    rec = res.records[i]
    sid = rec["sample_id"]
    sdir = res.sample_dir(sid)
    key = f"view3d_{sid}"
    title = f"3-D view of {sid}: terrain coloured by F-hazard"
    try:
        z, zgrid, source = _terrain_elevation(rec, sdir)
        ch, meta = read_exr(sdir / "fused.exr")
        hgrid = GeoGrid.from_dict(meta["grid"])
    except InputError as exc:
        return FigureItem(key, title, "", note=f"The 3-D view is missing: {exc}")
    site = rec["metrics"].get("site", {})
    site_xy = ((_f(site["x_m"]), _f(site["y_m"])) if site.get("found")
               and math.isfinite(_f(site.get("x_m"))) else None)
    scfg = rec.get("config", {}).get("site", {})
    target_xy = (_f(scfg.get("target_x_m", 0.0)), _f(scfg.get("target_y_m", 0.0)))
    foot = lander_footprint_m(rec.get("config", {}))
    unknown = ch.get("unknown", np.zeros_like(ch["H"])) > 0.5
    z, zgrid, cropped = _crop_dem_to_known(z, zgrid, hgrid, unknown,
                                           [p for p in (site_xy, target_xy) if p is not None])
    view = terrain_view_data(z, zgrid, ch["H"], unknown, hgrid, site_xy_m=site_xy,
                             target_xy_m=target_xy, footprint_m=foot)
    rows = {"x_m": view.x_m.ravel(), "y_m": view.y_m.ravel(), "z_m": view.z_m.ravel(),
            "f_hazard": view.hazard.ravel()}
    import pandas as pd

    csv = atomic_write_bytes(out_dir / f"{key}.csv",
                             pd.DataFrame(rows).to_csv(index=False).encode())
    png = out_dir / f"{key}.png"
    ok, why = render_in_subprocess(view, png)
    caption = (f"The {source} ({view.x_m.shape[1]} x {view.x_m.shape[0]} vertices drawn; "
               f"elevation {np.nanmin(view.z_m):.1f} to {np.nanmax(view.z_m):.1f} m, drawn "
               f"with vertical exaggeration {view.z_exaggeration:g}x) seen from the south-east, "
               f"coloured by the F-hazard in the paper's gray scale (black unsafe, light safe); "
               f"dark red where the fused map is UNKNOWN or does not reach. Orange: the "
               f"selected site (ring = {foot:g} m lander footprint); blue: the original target. "
               + ("The terrain is cut to a window around the known part of the F-hazard map "
                  "(a small part of the terrain at the final step of a low descent). "
                  if cropped else "")
               + "The CSV holds the drawn vertices and their F-hazard.")
    if not ok:
        return FigureItem(key, title, caption, None, csv, note=why)
    return FigureItem(key, title, caption, png, csv)


# --- HTML -------------------------------------------------------------------------------------


_CSS = """
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;max-width:1200px;margin:24px auto;
padding:0 16px;color:#1a1a1a;line-height:1.45}
h1{font-size:1.6em;margin-bottom:0.2em}h2{font-size:1.25em;border-bottom:1px solid #ccc;
padding-bottom:4px;margin-top:1.6em}h3{font-size:1.05em;margin:0.2em 0 0.4em}
table{border-collapse:collapse;font-size:0.85em;margin:8px 0}
td,th{border:1px solid #d0d0d0;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#f2f2f2}figure{margin:18px 0 28px;padding:0}
figure img{max-width:100%;height:auto;border:1px solid #e0e0e0}
figcaption{font-size:0.88em;color:#333;margin-top:6px;max-width:1000px}
.files{font-family:monospace;font-size:0.85em;color:#555}
.note{background:#fff4e5;border:1px solid #f0b56a;padding:10px 14px;border-radius:4px}
.meta{color:#555;font-size:0.9em}code{font-size:0.92em}
nav ul{columns:2;font-size:0.9em}details{margin:8px 0}summary{cursor:pointer}
"""


def _esc(v) -> str:
    return html.escape(str(v), quote=True)


def _kv_table(pairs: list[tuple[str, object]]) -> str:
    body = "".join(f"<tr><th>{_esc(k)}</th><td>{_esc(v)}</td></tr>" for k, v in pairs)
    return f"<table>{body}</table>"


def _fmt(v) -> str:
    if isinstance(v, float):
        return "NaN" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def _sample_table(res: StudyResults) -> str:
    cols = [f"param.{k}" for k in res.params]
    metric_cols = ["fused.missed_hazard_rate", "fused.false_alarm_rate", "fused.certainty",
                   "site.found", "site.truly_safe", "site.divert_m"]
    head = "".join(f"<th>{_esc(c)}</th>" for c in ["sample_id", *cols, *metric_cols, "seconds"])
    body = []
    for i, r in enumerate(res.records[:500]):
        flat = flatten(r["metrics"])
        cells = [r["sample_id"], *[res.params[k][i] for k in res.params],
                 *[flat.get(c, "") for c in metric_cols], r.get("seconds", "")]
        body.append("<tr>" + "".join(f"<td>{_esc(_fmt(c))}</td>" for c in cells) + "</tr>")
    more = (f"<p class='meta'>first 500 of {len(res.records)} samples shown; all are in "
            f"manifest.csv</p>" if len(res.records) > 500 else "")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>{more}"


def _figure_html(item: FigureItem, root: Path) -> str:
    files = [p for p in (item.png, item.csv) if p is not None]
    rel = " · ".join(_esc(os.path.relpath(p, root)) for p in files)
    parts = [f'<figure id="{_esc(item.key)}"><h3>{_esc(item.title)}</h3>']
    if item.png is not None:
        data = base64.b64encode(Path(item.png).read_bytes()).decode("ascii")
        parts.append(f'<img alt="{_esc(item.title)}" src="data:image/png;base64,{data}">')
    if item.note:
        parts.append(f'<div class="note">{_esc(item.note)}</div>')
    cap = _esc(item.caption)
    if rel:
        cap += f' <span class="files">[{rel}]</span>'
    parts.append(f"<figcaption>{cap}</figcaption></figure>")
    return "".join(parts)


def lander_footprint_m(config: dict) -> float:
    """The base plate diameter (m) of a sample's lander, from its config."""
    from landsight.studies.config import LanderConfig

    try:
        return LanderConfig.model_validate(config.get("lander", {})).spec().footprint_m
    except (ValueError, TypeError):
        return 4.0  # the LanderSpec default


def truth_description(config: dict) -> str:
    """Which truth model and lander scored a study (from its ``study.json`` config)."""
    from landsight.studies.config import LanderConfig

    # studies written before the contact truth have no "truth" key: they used the plane fit
    model = config.get("truth", "plane-fit")
    try:
        lander = LanderConfig.model_validate(config.get("lander", {})).spec().describe()
    except (ValueError, TypeError):  # an older lander section: show it as it is
        lander = json.dumps(config.get("lander", {}), default=str)
    swept = [k for k in (config.get("sweep") or {}) if k == "truth" or k.startswith("lander.")]
    note = f" (swept: {', '.join(swept)})" if swept else ""
    kind = ("lander contact (footpads, resting plane, belly clearance)" if model == "contact"
            else "plane fit over the footprint (slope, largest obstacle)")
    return f"{model}: {kind}; lander {lander}{note}"


def render_html(res: StudyResults, figures: Sequence[FigureItem]) -> str:
    """The report page (self-contained: inline CSS, images as data URIs, no script)."""
    st = res.study
    variants = sorted({str(r.get("variant")) for r in res.records})
    commits = sorted({str(r.get("git_commit")) for r in res.records})
    versions = st.get("versions") or (res.records[0].get("versions") or {})
    n_total = len(st.get("samples", [])) or len(res.records) + len(res.failures)
    roles = sweep_roles(res.params)
    sweep = st.get("config", {}).get("sweep", {}) or {}
    prov = [("study", st.get("name", "")),
            ("ground truth", truth_description(st.get("config", {}))),
            ("config hash", st.get("config_hash", "")),
            ("schema version", st.get("schema_version", "")),
            ("git commit (study)", st.get("git_commit")),
            ("git commit (samples)", ", ".join(commits)),
            ("Mitsuba variant", ", ".join(variants)),
            ("samples", f"{len(res.records)} finished, {len(res.failures)} failed, "
                        f"{n_total} in the study"),
            ("sample time", f"{sum(_f(r.get('seconds')) for r in res.records):.1f} s in total"),
            ("folder", str(res.root.resolve()))]
    sweep_rows = [(k, json.dumps(v, default=str)) for k, v in sweep.items()]
    role_rows = [("x axes", ", ".join(roles.x) or "none"),
                 ("groups", ", ".join(roles.groups) or "none"),
                 ("pooled replicates / constant", ", ".join(roles.replicates) or "none")]
    base = st.get("config", {})
    base_rows = [(k, _fmt(v)) for k, v in flatten({k: v for k, v in base.items()
                                                   if k != "sweep"}).items()]
    version_rows = [(k, v) for k, v in sorted(versions.items())]
    nav = "".join(f'<li><a href="#{_esc(f.key)}">{_esc(f.title)}</a></li>' for f in figures)
    fail_html = ""
    if res.failures:
        fail_html = "<h2>Failed samples</h2>" + _kv_table(
            [(f.get("sample_id", "?"), f.get("error", "")) for f in res.failures[:100]])
    body = "".join(_figure_html(f, res.root) for f in figures)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>landsight report: {_esc(st.get('name', ''))}</title>"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
        "<link rel=\"icon\" href=\"data:,\">"
        f"<style>{_CSS}</style></head><body>"
        f"<h1>landsight study report: {_esc(st.get('name', ''))}</h1>"
        "<p class=\"meta\">Multi-sensor terrain classification for safe landing (Howard &amp; "
        "Seraji 2004): sensor T-hazard maps, the fused F-hazard map and the selected site, "
        "scored against the ground truth of the simulated terrain.</p>"
        "<h2>Study and provenance</h2>" + _kv_table(prov)
        + "<h3>Sweep</h3>" + (_kv_table(sweep_rows) if sweep_rows else "<p>no sweep</p>")
        + _kv_table(role_rows)
        + "<details><summary>Full study configuration</summary>" + _kv_table(base_rows)
        + "</details><details><summary>Package versions</summary>" + _kv_table(version_rows)
        + "</details><details><summary>Samples</summary>" + _sample_table(res) + "</details>"
        + f"<h2>Figures</h2><nav><ul>{nav}</ul></nav>" + body + fail_html
        + "</body></html>\n")


# --- entry point ---------------------------------------------------------------------------


def build_report(root: str | os.PathLike, max_panels: int = 3, view3d: bool = True
                 ) -> Path:
    """Write ``DIR/report/*.png|csv`` and ``DIR/report.html``; return the HTML path.

    Parameters
    ----------
    root : path-like
        A study output folder (``landsight run ... --out DIR``).
    max_panels : int
        Most samples shown as map panels, >= 0 (default 3).
    view3d : bool
        Draw the 3-D view (pyvista off-screen) of the first panel sample.

    Raises
    ------
    InputError
        ``DIR`` is missing, not a study folder, or has no finished sample.
    """
    if max_panels < 0:
        raise InputError("--max-panels", f"must be >= 0, got {max_panels}")
    res = load_results(root)
    out_dir = res.root / REPORT_DIR
    out_dir.mkdir(exist_ok=True)
    roles = sweep_roles(res.params)
    figures: list[FigureItem] = []
    for x in roles.x:
        figures.append(figure_error_curves(res, x, out_dir))
    for optional in (figure_descent_errors, figure_descent_tracks, figure_error_bars):
        item = optional(res, out_dir)
        if item is not None:
            figures.append(item)
    shadow = figure_shadow(res, out_dir)
    if shadow is not None:
        figures.append(shadow)
    figures.append(figure_site_safety(res, out_dir))
    conf = figure_confusion(res, out_dir)
    if conf is not None:
        figures.append(conf)
    picks = choose_samples(res, max_panels)
    for i in picks:
        try:
            figures.append(figure_sample_panels(res, i, out_dir))
        except InputError as exc:  # one unreadable sample file must not sink the report
            sid = res.records[i]["sample_id"]
            figures.append(FigureItem(f"panels_{sid}", f"Maps of sample {sid}", "",
                                      note=f"the maps of {sid} could not be read: {exc}"))
    if view3d and picks:
        sid = res.records[picks[0]]["sample_id"]
        try:
            figures.append(figure_view3d(res, picks[0], out_dir))
        except Exception as exc:  # the 3-D view is optional: say why, never crash the report
            figures.append(FigureItem(f"view3d_{sid}", f"3-D view of {sid}", "",
                                      note=f"The 3-D view could not be drawn: "
                                           f"{type(exc).__name__}: {exc}"))
    page = render_html(res, figures)
    return atomic_write_bytes(res.root / REPORT_FILE, page.encode("utf-8"))

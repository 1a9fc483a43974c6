"""The study report: figures of a finished study and one self-contained HTML page.

``build_report(DIR)`` reads a study output folder (layout: :mod:`studies.store`,
record schema: ``record.json`` of each sample) and writes

* ``DIR/report/<figure>.png`` and ``DIR/report/<figure>.csv`` (the numbers behind it),
* ``DIR/report.html``: one page, every figure embedded as a base64 ``data:`` URI, a
  table of the study parameters and provenance, a caption per figure. No script and
  no external resource, so it opens anywhere, offline.

Which figures appear depends on the sweep (the ``param.*`` columns of the manifest):

* error against ground truth (missed-hazard and false-alarm rates, mean certainty)
  per sensor and fused against each swept physical parameter (sun elevation,
  altitude, ...): paper section III, the "hazard maps versus ground truth" output;
* shadow misclassification against sun elevation (camera and fused: truly safe
  cells called not safe, in shadow and lit), the weakness named in paper II-C;
* the share of samples whose selected site is truly safe, per sensor suite (or per
  group), with 95 % Wilson intervals: the paper's suite comparison;
* a confusion matrix per sensor (and fused per suite), summed over samples;
* map panels of a few samples in the style of paper Figs. 3 and 11-13;
* a 3-D view of the terrain coloured by the F-hazard with the chosen site
  (:mod:`studies.view3d`; when it cannot render here, the page says why instead).

Parameter roles: a swept numeric parameter that is not a replicate key (seeds,
landing targets, spacecraft position) is an x axis; a swept non-numeric parameter
(suite, rule set, terrain kind) is a group, drawn with its own line style; replicate
keys are pooled. Rates at one x value are pooled over samples by cell counts
(sum of errors / sum of cells), and the band shows the range of the per-sample rates.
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

from scenes.errors import InputError
from studies import plots
from studies.manifest import flatten
from studies.metrics import CLASS_NAMES, wilson_interval
from studies.store import RECORD_FILE, STUDY_FILE, StudyStore, atomic_write_bytes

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
        parts.append(f"{v}" if g == "suite" else f"{g.rsplit('.', 1)[-1]} {v}")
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
               + (f"; line styles tell {', '.join(groups)} apart" if groups else "") + ".")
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
        n = len(idx)
        lo, hi = wilson_interval(k, n)
        label = (_group_label(groups, g) if groups else
                 "+".join(res.study.get("config", {}).get("suite", [])) or "all samples")
        labels.append(label)
        ks.append(k)
        ns.append(n)
        rows.append({"group": label, "n_samples": n, "n_site_found": found,
                     "n_truly_safe": k, "share_truly_safe": k / n if n else float("nan"),
                     "wilson95_lo": lo, "wilson95_hi": hi})
    if groups == ["suite"]:
        colors = [plots.SENSOR_COLORS["camera"] if "camera" in lab else
                  plots.SENSOR_COLORS["lidar"] for lab in labels]
    else:
        colors = ["#8C8C8C"] * len(labels)
    key = "site_safety"
    fig = plots.plot_proportions(labels, ks, ns, ylabel="share of samples with a truly safe site",
                                 title="Selected site truly safe", colors=colors)
    png = _save(fig, out_dir / f"{key}.png")
    csv = _write_csv(out_dir / f"{key}.csv", rows)
    by = "sensor suite" if groups == ["suite"] else (", ".join(groups) if groups else
                                                     "study (no suite or group swept)")
    caption = (f"Share of samples whose selected landing site is truly safe over the whole "
               f"lander footprint (ground truth), per {by}, with 95 % Wilson score intervals; "
               f"labels give safe/total. A sample where no site was found counts as not safe "
               f"({sum(r['n_site_found'] for r in rows)} of {sum(ns)} samples found a site). "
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
               "(largest output-set membership: UNSAFE < 42.5 <= VERY-RISKY < 127.5 <= RISKY < "
               "212.5 <= SAFE), over known cells, summed over all samples; colour is the "
               "share of the true class (each row sums to 100 %)."
               + (" The fused map is shown per sensor suite." if by_suite else ""))
    return FigureItem(key, "Confusion matrices per sensor", caption, png, csv)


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
                                  radius_m=0.5 * _f(cfg.get("lander", {}).get("footprint_m",
                                                                                0.0))))
    return marks


def figure_sample_panels(res: StudyResults, i: int, out_dir: Path) -> FigureItem:
    """Paper Figs. 3 and 11-13 for one sample: image, T-hazard maps, F-hazard, truth."""
    from hazard.maps import HazardMap
    from scenes.exr import read_exr
    from scenes.grid import GeoGrid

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
        panels.append(plots.MapPanel(f"{s} T-hazard" + (" (image)" if image_space else ""),
                                     hm.value, kind="hazard", unknown=hm.unknown,
                                     extent=None if image_space else _extent(hm.grid)))
        rows.append(_summary(f"{s} T-hazard", f.name, "T", hm.value, hm.unknown, hm.grid))
    suite = "+".join(sensors)
    if (sdir / "fused.exr").is_file():
        ch, meta = read_exr(sdir / "fused.exr")
        g = GeoGrid.from_dict(meta["grid"])
        unk = ch.get("unknown", np.zeros_like(ch["H"])) > 0.5
        panels.append(plots.MapPanel("F-hazard", ch["H"], kind="hazard", unknown=unk,
                                     extent=_extent(g), markers=marks))
        rows.append(_summary("F-hazard", "fused.exr", "H", ch["H"], unk, g))
        if "B" in ch:
            panels.append(plots.MapPanel("certainty B", ch["B"], kind="certainty",
                                         unknown=unk, extent=_extent(g), markers=marks))
            rows.append(_summary("certainty B", "fused.exr", "B", ch["B"], unk, g))
    else:
        missing.append("fused.exr")
    if (sdir / "truth.exr").is_file():
        ch, meta = read_exr(sdir / "truth.exr")
        g = GeoGrid.from_dict(meta["grid"])
        unk = ch.get("unknown", np.zeros_like(ch["T"])) > 0.5
        panels.append(plots.MapPanel("ground truth hazard", ch["T"], kind="hazard", unknown=unk,
                                     extent=_extent(g), markers=marks))
        rows.append(_summary("ground truth hazard", "truth.exr", "T", ch["T"], unk, g))
        if "safe" in ch:
            panels.append(plots.MapPanel("ground truth: lander-safe", ch["safe"] > 0.5,
                                         kind="safe", unknown=unk, extent=_extent(g),
                                         markers=marks))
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
    if site.get("found"):
        s_txt = (f"The selected site (orange ring: lander footprint) is at "
                 f"({_f(site.get('x_m')):.1f}, {_f(site.get('y_m')):.1f}) m, "
                 f"{_f(site.get('divert_m')):.1f} m from the target (blue cross), and is "
                 f"{'truly safe' if site.get('truly_safe') else 'NOT truly safe'}.")
    else:
        s_txt = f"No site was found ({site.get('reason') or 'no reason recorded'})."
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

    from studies.config import TerrainConfig
    from studies.pipeline import make_terrain

    try:
        t = make_terrain(TerrainConfig.model_validate(rec.get("config", {}).get("terrain", {})))
        z = np.where(t.nodata_mask, np.nan, t.elevation_m) if t.nodata_mask is not None \
            else t.elevation_m
        return z, t.grid, "ground-truth terrain DEM"
    except (InputError, ValidationError, OSError):
        pass  # e.g. a DEM file that has moved since the study ran
    tif = sdir / "lidar_elevation.tif"
    if tif.is_file():
        from scenes.dem import load_dem

        t = load_dem(tif)
        return (np.where(t.nodata_mask, np.nan, t.elevation_m), t.grid,
                "lidar elevation map (the terrain DEM could not be rebuilt)")
    raise InputError("terrain", "no terrain DEM and no lidar_elevation.tif for the 3-D view")


def figure_view3d(res: StudyResults, i: int, out_dir: Path) -> FigureItem:
    """The terrain in 3-D, coloured by the F-hazard, with the selected site and target."""
    from scenes.exr import read_exr
    from scenes.grid import GeoGrid
    from studies.view3d import render_in_subprocess, terrain_view_data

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
    foot = _f(rec.get("config", {}).get("lander", {}).get("footprint_m", 4.0))
    view = terrain_view_data(z, zgrid, ch["H"], ch.get("unknown", np.zeros_like(ch["H"])) > 0.5,
                             hgrid, site_xy_m=site_xy, target_xy_m=target_xy,
                             footprint_m=foot)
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
               f"The CSV holds the drawn vertices and their F-hazard.")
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


def render_html(res: StudyResults, figures: Sequence[FigureItem]) -> str:
    """The report page (self-contained: inline CSS, images as data URIs, no script)."""
    st = res.study
    variants = sorted({str(r.get("variant")) for r in res.records})
    commits = sorted({str(r.get("git_commit")) for r in res.records})
    versions = st.get("versions") or (res.records[0].get("versions") or {})
    n_total = len(st.get("samples", [])) or len(res.records) + len(res.failures)
    roles = sweep_roles(res.params)
    sweep = st.get("config", {}).get("sweep", {}) or {}
    prov = [("study", st.get("name", "")), ("config hash", st.get("config_hash", "")),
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

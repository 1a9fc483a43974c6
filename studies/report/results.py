"""A finished study read back: its records, swept parameters and tidy result tables.

:func:`load_results` reads a study output folder (layout: :mod:`landsight.studies.products.store`;
record schema: ``record.json`` of each sample) into a :class:`StudyResults`. Its tables
are :class:`pandas.DataFrame` built once on first use, one row per observation:

* :attr:`StudyResults.scores`: one row per sample x map (each sensor's T-hazard map and
  the fused F-hazard map) x score, a rate or mean (``value``) and the cells it is over
  (``count``): missed-hazard rate over truly unsafe cells, false-alarm rate over truly
  safe cells, certainty over known cells, and for the camera and fused maps the share of
  truly safe cells called not safe in shadow and lit (paper section II-C);
* :attr:`StudyResults.sites`: one row per sample, the selected site's verdict;
* :attr:`StudyResults.confusion`: one row per sample x map x true class x predicted class;
* :attr:`StudyResults.descent_scores`: one row per descent step x map x score, from each
  descent sample's step table (``record["descent"]``, else ``descent.csv``).

Every table carries ``sample`` (the record's index), ``sample_id`` and one column per
swept key holding the swept values as written (object dtype: suites as
``"camera+lidar"``, numbers unconverted), so that grouping and ordering see exactly the
values of the study. :func:`sweep_roles` says which swept key is an x axis, a group or a
pooled replicate.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import pandas as pd

from landsight.core.errors import InputError
from landsight.studies.config.study import REPLICATES_KEY
from landsight.studies.experiment.sweep import REPLICATE_KEY
from landsight.studies.products.store import RECORD_FILE, STUDY_FILE, StudyStore

#: The built-in sensors, in the order tables and figures list them (plugin sensors follow).
SENSORS = ("camera", "lidar", "radar")
#: The maps scored per sample: each sensor's T-hazard map and the fused F-hazard map.
MAPS = (*SENSORS, "fused")


def sensor_order(names) -> list[str]:
    """``names`` in listing order: the built-ins as :data:`SENSORS`, then the others
    (plugin sensors) by name."""
    return sorted(set(names), key=lambda s: (SENSORS.index(s) if s in SENSORS
                                             else len(SENSORS), s))


def sensors_of(rec: dict) -> list[str]:
    """The sensors a record scores (its suite's, built-ins first)."""
    metrics = rec.get("metrics", {})
    suite = (rec.get("config") or {}).get("suite") or SENSORS
    return sensor_order(s for s in suite if s in metrics)
#: Scores of a map in a record and the record key of the cells each is over.
MAP_SCORES = {"missed_hazard_rate": "n_truly_unsafe", "false_alarm_rate": "n_truly_safe",
              "landable_precision": "n_landable_calls", "landable_recall": "n_truly_safe",
              "certainty": "n_known"}
#: Shadow scores (``record["metrics"]["shadow"][map]``) and the cells each is over.
SHADOW_SCORES = {f"{cond}_safe_called_unsafe": f"n_{cond}_safe" for cond in ("shadowed", "lit")}
#: Swept keys that replicate a measurement (pooled), never an x axis; ``replicate`` is
#: the replicate number of ``[sweep] replicates = N`` (:mod:`landsight.studies.experiment.sweep`).
REPLICATE_KEYS = frozenset({"seed", "terrain.seed", "site.target_x_m", "site.target_y_m",
                            "spacecraft.x_m", "spacecraft.y_m", REPLICATE_KEY})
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


def to_float(v) -> float:
    """A record value as a float; NaN where it is missing or not a number."""
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def truthy(v) -> bool:
    """A boolean from JSON (True/False), pandas (numpy bool) or CSV text ("True")."""
    if isinstance(v, str):
        return v.strip().lower() in ("true", "1")
    try:
        return bool(v) and not (isinstance(v, float) and math.isnan(v))
    except (TypeError, ValueError):
        return False


@dataclass(frozen=True)
class StudyResults:
    """A study folder read back (see the module docstring for its tables).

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
        """The folder of one sample's products."""
        return StudyStore(self.root).sample_dir(sample_id)

    def group_keys(self, keys) -> list[tuple]:
        """Per record, the tuple of its values of the swept ``keys``."""
        return [tuple(self.params[k][i] for k in keys) for i in range(len(self.records))]

    @cached_property
    def sensors(self) -> list[str]:
        """The sensors scored in any record, built-ins first (:func:`sensor_order`)."""
        return sensor_order(s for r in self.records for s in sensors_of(r))

    @cached_property
    def steps(self) -> list[list[dict]]:
        """Per record, the rows of its descent steps; empty for a single-frame sample.

        Raises
        ------
        InputError
            A sample's ``descent.csv`` is not a readable table.
        """
        return [_descent_steps(self, rec) for rec in self.records]

    @cached_property
    def descents(self) -> list[int]:
        """Indices of the records that are descents."""
        return [i for i, s in enumerate(self.steps) if s]

    @cached_property
    def replicates(self) -> list[int]:
        """Per record, its replicate number (0 for a study without replicates)."""
        reps = [to_float(r.get("replicate", 0)) for r in self.records]
        return [int(v) if math.isfinite(v) else 0 for v in reps]

    @cached_property
    def samples(self) -> pd.DataFrame:
        """One row per sample: ``sample``, ``sample_id`` and the swept keys."""
        return self._frame([[{}] for _ in self.records])

    @cached_property
    def scores(self) -> pd.DataFrame:
        """One row per sample x map x score: ``map``, ``metric``, ``value``, ``count``."""
        rows = [_scored(r["metrics"], (*sensors_of(r), "fused"), MAP_SCORES)
                + _scored(r["metrics"].get("shadow", {}), tuple(r["metrics"].get("shadow", {})),
                          SHADOW_SCORES)
                for r in self.records]
        return self._frame(rows, {"map": str, "metric": str, "value": float, "count": int})

    @cached_property
    def sites(self) -> pd.DataFrame:
        """One row per sample: ``found``, ``meets_threshold``, ``truly_safe`` (bool) and
        ``final_divert_m`` (m, from a descent's initial target; NaN for a single frame)."""
        rows = []
        for rec in self.records:
            s = rec["metrics"].get("site", {})
            found = s.get("found") is True
            # records written before best-reachable sites had only qualifying sites
            rows.append([{"found": found,
                          "meets_threshold": found and s.get("meets_threshold", True) is True,
                          "truly_safe": s.get("truly_safe") is True,
                          "final_divert_m": to_float(rec["metrics"].get("descent", {}).get(
                              "final_divert_m_from_initial_target"))}])
        return self._frame(rows, {"found": bool, "meets_threshold": bool, "truly_safe": bool,
                                  "final_divert_m": float})

    @cached_property
    def confusion(self) -> pd.DataFrame:
        """One row per sample x map x true class x predicted class: ``count`` cells."""
        rows = []
        for rec in self.records:
            mine = []
            for name in (*sensors_of(rec), "fused"):
                c = rec["metrics"].get(name, {}).get("confusion")
                if c is not None:
                    mine += [{"map": name, "true": t, "pred": p, "count": int(n)}
                             for t, row in enumerate(c) for p, n in enumerate(row)]
            rows.append(mine)
        return self._frame(rows, {"map": str, "true": int, "pred": int, "count": int})

    @cached_property
    def descent_scores(self) -> pd.DataFrame:
        """One row per descent step x map x score: ``step`` (its position),
        ``altitude_m`` (rounded to 1 um so that equal altitudes group), ``map``,
        ``metric``, ``value`` and the map's ``coverage`` at that step."""
        rows = []
        for rec, steps in zip(self.records, self.steps, strict=True):
            maps = (*sensors_of(rec), "fused")
            rows.append([{"step": k, "altitude_m": round(to_float(st.get("altitude_m")), 6),
                          "map": name, "metric": metric,
                          "value": to_float(st.get(f"{name}.{metric}")),
                          "coverage": to_float(st.get(f"{name}.coverage"))}
                         for k, st in enumerate(steps) for name in maps
                         for metric in MAP_SCORES])
        return self._frame(rows, {"step": int, "altitude_m": float, "map": str, "metric": str,
                                  "value": float, "coverage": float})

    def _frame(self, rows: list[list[dict]], dtypes: dict | None = None) -> pd.DataFrame:
        """A table of per-record ``rows`` with the record's index, id and swept values."""
        dtypes = dtypes or {}
        table = {"sample": [], "sample_id": [], **{k: [] for k in self.params},
                 **{c: [] for c in dtypes}}
        for i, (rec, mine) in enumerate(zip(self.records, rows, strict=True)):
            for row in mine:
                table["sample"].append(i)
                table["sample_id"].append(rec["sample_id"])
                for k in self.params:
                    table[k].append(self.params[k][i])
                for c in dtypes:
                    table[c].append(row[c])
        cols = {c: pd.Series(v, dtype=object if c in self.params else None)
                for c, v in table.items()}
        return pd.DataFrame(cols).astype({"sample": int, **dtypes})


def _scored(metrics: dict, maps, scores: dict) -> list[dict]:
    """Rows of ``scores`` (score -> key of its cells) of each of ``maps`` in ``metrics``."""
    return [{"map": name, "metric": metric, "value": to_float(metrics[name].get(metric)),
             "count": int(metrics[name].get(n_key, 0) or 0)}
            for name in maps if name in metrics for metric, n_key in scores.items()]


def _descent_steps(res: StudyResults, rec: dict) -> list[dict]:
    rows = rec.get("descent")
    if isinstance(rows, list) and rows:
        return [r for r in rows if isinstance(r, dict)]
    f = res.sample_dir(rec["sample_id"]) / "descent.csv"
    if f.is_file():
        try:
            df = pd.read_csv(f)
        except (ValueError, OSError) as exc:
            raise InputError("DIR", f"{f} is not a readable descent table ({exc})") from None
        return df.to_dict("records")
    return []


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
    records = [r for r in records if isinstance(r, dict) and isinstance(r.get("metrics"), dict)]
    check_membership(root, study, records + [f for f in failures if isinstance(f, dict)])
    if not records:
        raise InputError("DIR", f"{root} holds no finished sample (no samples/*/{RECORD_FILE}"
                                f"; {len(failures)} failed); run the study first")
    # "replicates = N" is a count, not a swept value: the records' overrides say
    # "replicate" (the number of each replicate) instead
    keys = [k for k in study.get("config", {}).get("sweep", {}) or {} if k != REPLICATES_KEY]
    for r in records:
        for k in r.get("overrides", {}):
            if k not in keys:
                keys.append(k)
    params = {k: [_param_value(r.get("overrides", {}).get(k)) for r in records] for k in keys}
    return StudyResults(root=root, study=study, records=records, failures=failures,
                        params=params)


def check_membership(root: Path, study: dict, docs: list[dict]) -> None:
    """Every sample file under ``root`` belongs to its ``study.json``: a listed sample id
    with the listed overrides and, where the file records it, the study's config hash.

    Raises
    ------
    InputError
        A sample that is not this study's (a folder copied in from another study).
    """
    listed = {s.get("sample_id"): s.get("overrides", {}) for s in study.get("samples", [])
              if isinstance(s, dict)}
    want = study.get("config_hash")
    for doc in docs:
        sid = doc.get("sample_id")
        why = None
        if sid not in listed:
            why = "its id is not in study.json"
        elif doc.get("config_hash") not in (None, want):
            why = f"it was run by another study (config hash {doc.get('config_hash')})"
        elif doc.get("overrides", {}) != listed[sid]:
            why = "its swept values differ from study.json's"
        if why is not None:
            raise InputError("DIR", f"{root}: sample {sid} does not belong to this study "
                                    f"({why}); remove it or rerun into another --out")


# --- sweep roles and labels -------------------------------------------------------------


def is_number(v) -> bool:
    """True for a finite int or float (not a bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class SweepRoles:
    """How each swept key is used: x axes, groups (line styles), replicates (pooled)."""

    x: tuple
    groups: tuple
    replicates: tuple

    def others(self, *keys: str) -> list[str]:
        """The swept keys that vary and are not pooled (groups, then x axes), less
        ``keys``: what a figure of ``keys`` must split into series or facets."""
        return [k for k in (*self.groups, *self.x) if k not in keys]


def sweep_roles(params: dict) -> SweepRoles:
    """Classify swept keys: a swept numeric key that is not a replicate key (seeds,
    landing targets, spacecraft position) is an x axis, a swept non-numeric key (suite,
    rule set, terrain kind) a group; replicate keys and constants are pooled."""
    x, groups, reps = [], [], []
    for k, vals in params.items():
        distinct = {json.dumps(v, sort_keys=True, default=str) for v in vals}
        if len(distinct) < 2 or k in REPLICATE_KEYS:
            reps.append(k)
        elif all(is_number(v) for v in vals):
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


def group_label(keys, values: tuple) -> str:
    """A legend or title text for one combination of group ``values`` of ``keys``."""
    parts = []
    for g, v in zip(keys, values, strict=True):
        if g == "suite":
            parts.append(f"{v}")
        elif is_number(v):  # e.g. "Sun elevation 20 deg" (a swept x value split into rows)
            name, _, unit = param_label(g).partition(" (")
            parts.append(f"{name} {v:g}" + (f" {unit.rstrip(')')}" if unit else ""))
        else:
            parts.append(f"{g.rsplit('.', 1)[-1]} {v}")
    return ", ".join(parts)


def target_world_m(rec: dict) -> tuple[float, float]:
    """The sample's site target in world metres: the config's target (metres from the
    terrain's centre by default) plus the record's ``coordinates_origin`` (absent in
    records of earlier versions, whose positions were world metres)."""
    tgt = rec.get("config", {}).get("site", {})
    origin = rec.get("coordinates_origin", {})
    return (to_float(tgt.get("target_x_m", 0.0)) + to_float(origin.get("origin_x_m", 0.0)),
            to_float(tgt.get("target_y_m", 0.0)) + to_float(origin.get("origin_y_m", 0.0)))


def lander_footprint_m(config: dict) -> float:
    """The base plate diameter (m) of a sample's lander, from its config."""
    from landsight.studies.config.study import LanderConfig

    try:
        return LanderConfig.model_validate(config.get("lander", {})).spec().footprint_m
    except (ValueError, TypeError):
        return 4.0  # the LanderSpec default

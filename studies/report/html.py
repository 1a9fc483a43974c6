"""The report page: one self-contained HTML document of a study's figures.

:func:`render_html` assembles the page: a table of the study parameters and provenance
(which truth model and lander scored it, :func:`truth_description`), the sweep and the
role of each swept key, the figures with their captions and file names, and the failed
samples. Every figure is embedded as a base64 ``data:`` URI and the CSS is inline: no
script and no external resource, so the page opens anywhere, offline.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

from landsight.core.errors import InputError
from landsight.studies.products.manifest import flatten
from landsight.studies.report.figures.item import FigureItem
from landsight.studies.report.results import StudyResults, sweep_roles, to_float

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
    # the series drawn per axes, for figures drawn by matplotlib
    series = (f' data-series="{",".join(map(str, item.series_per_axis))}" '
              f'data-max-series="{item.max_series}"' if item.series_per_axis else "")
    parts = [f'<figure id="{_esc(item.key)}"{series}><h3>{_esc(item.title)}</h3>']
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


def truth_description(config: dict) -> str:
    """Which truth model and lander scored a study (from its ``study.json`` config)."""
    from landsight.studies.config.study import LanderConfig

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


def _distinct(res: StudyResults, get) -> list:
    """The distinct values of ``get(config)`` over the records' resolved configs, in
    record order."""
    out = []
    for r in res.records:
        v = get(r.get("config") or res.study.get("config", {}))
        if v not in out:
            out.append(v)
    return out


def _rule_file(folder, name: str) -> str:
    """``name (path, sha256 ...)`` of a rule file as it is on disk now."""
    try:
        rf = folder.load(name)
    except InputError as exc:
        return f"{name} (not readable here: {exc.message})"
    shipped = rf.path.parent == folder.path.resolve()
    where = (f"{rf.path.parent.parent.name}/{rf.path.parent.name}/{rf.path.name}" if shipped
             else str(rf.path))
    return f"{name} ({where}, sha256 {rf.digest[:16]})"


def _digests_verified(study: dict) -> str:
    """Whether the rule files on disk are those that scored the study: its config hash
    covers their digests (:func:`landsight.studies.config.provenance.input_file_digests`)."""
    from pydantic import ValidationError

    from landsight.studies.config.provenance import input_file_digests
    from landsight.studies.config.study import StudyConfig
    from landsight.studies.config.validation import format_validation_error

    # study.json holds the config's full dump (every default, so a DEM study's kind too):
    # it is validated as the model it came from, not as a study file a user wrote
    try:
        config = StudyConfig.model_validate(study.get("config", {}))
    except ValidationError as exc:
        return f"cannot be checked ({format_validation_error(exc, StudyConfig)})"
    except InputError as exc:
        return f"cannot be checked ({exc.message})"
    recorded = study.get("input_files")
    if isinstance(recorded, dict):  # study.json records the digests themselves
        now = input_file_digests(config)
        changed = sorted(k for k in set(recorded) | set(now) if recorded.get(k) != now.get(k))
        if not changed:
            return (f"verified: the {len(recorded)} rule, certainty and lander files on disk "
                    "have the SHA-256 digests recorded in study.json")
        return ("NOT verified: changed since the study ran: " + ", ".join(changed[:6])
                + (" ..." if len(changed) > 6 else ""))
    same = config.hash() == study.get("config_hash")
    if same:
        return ("verified: the files above reproduce the study's config hash, which "
                "covers the digest of every rule, certainty and lander file")
    return ("NOT verified: the study's config hash differs from the one these files give "
            "now; a rule, certainty or lander file changed since the study ran, so the "
            "digests above may not be those that scored it")


def sensor_classes_here() -> dict:
    """The sensor classes installed here (a plugin that cannot load lists none: the
    report still says what the records name)."""
    from landsight.studies.sensors import sensor_classes

    try:
        return sensor_classes()
    except InputError:
        return {}


def scoring_rows(res: StudyResults) -> list[tuple[str, str]]:
    """What scored the study: truth model, lander, terrain rule bases, certainty rules
    and fusion form as resolved in the records (every value a sweep gave them), the
    rule files with the SHA-256 of their bytes, and whether those are verified."""
    from landsight.fusion.certainty import CERTAINTY_RULES
    from landsight.hazard.lander import LANDER_PRESETS
    from landsight.hazard.rulebases import TERRAIN_RULES
    from landsight.studies.sensors.base import certainty_rules_of

    rules = _distinct(res, lambda c: c.get("rules", {}))
    suites = _distinct(res, lambda c: tuple(c.get("suite", ())))
    # the built-ins in the order the rules list them, then any plugin sensor by name
    named = {s for su in suites for s in su}
    sensors = [s for s in ("lidar", "radar", "camera") if s in named] + sorted(
        named - {"lidar", "radar", "camera"})
    classes = sensor_classes_here()

    def terrain_refs(s: str) -> list[str]:
        refs = [r[s] for r in rules if s in r]
        own = getattr(classes.get(s), "default_terrain_rules", None)
        return refs or ([str(own)] if own is not None else [])

    terrain = [f"{s}: " + "; ".join(dict.fromkeys(_rule_file(TERRAIN_RULES, ref)
                                                  for ref in terrain_refs(s)))
               for s in sensors]
    families = list(dict.fromkeys(r.get("certainty", "paper") for r in rules))
    certainty = [f"{fam}: " + "; ".join(_rule_file(CERTAINTY_RULES,
                                                   certainty_rules_of(classes.get(s), s, fam))
                                        for s in sensors) for fam in families]
    presets = [p for p in _distinct(res, lambda c: (c.get("lander") or {}).get("preset"))
               if isinstance(p, str)]
    return [("ground truth", truth_description(res.study.get("config", {}))),
            ("lander preset file", "; ".join(_rule_file(LANDER_PRESETS, p) for p in presets)
             or "none (the lander is given in the config)"),
            ("terrain rule bases (calibrated files)", " | ".join(terrain)),
            ("certainty rules", " | ".join(certainty)),
            ("fusion form", ", ".join(dict.fromkeys(str(r.get("fusion_form")) for r in rules))),
            ("rule-file digests", _digests_verified(res.study))]


#: Most distinct values a config row lists before it stops.
_MAX_ROW_VALUES = 8


def config_rows(res: StudyResults) -> list[tuple[str, str]]:
    """The study configuration as the samples ran it: one row per key.

    ``study.json``'s config is the base before the sweep and before the values left to
    the body (``body``, the sun's distance, the camera's surface) are resolved, so its
    ``sun.elevation_deg 30`` for a swept key or ``body None`` were never used. Each row
    shows the distinct values of the samples' resolved configs instead (records, then
    failures); without any sample, the base value, a swept key marked as swept.
    """
    base = flatten({k: v for k, v in res.study.get("config", {}).items() if k != "sweep"})
    used = [flatten({k: v for k, v in (r.get("config") or {}).items() if k != "sweep"})
            for r in [*res.records, *res.failures] if r.get("config")]
    swept = set(res.study.get("config", {}).get("sweep") or {})
    rows = []
    for key, value in base.items():
        values = list(dict.fromkeys(_fmt(u.get(key, value)) for u in used))
        if len(values) == 1:
            text = values[0]
        elif values:
            text = (f"per sample: {', '.join(values[:_MAX_ROW_VALUES])}"
                    + (" ..." if len(values) > _MAX_ROW_VALUES else ""))
        elif key in swept:
            text = "swept (see Sweep)"
        elif key == "body" and value is None:
            text = "None (the DEM's CRS, else mars)"
        else:
            text = _fmt(value)
        rows.append((key, text))
    return rows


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
            ("config hash", st.get("config_hash", "")),
            ("schema version", st.get("schema_version", "")),
            ("git commit (study)", st.get("git_commit")),
            ("git commit (samples)", ", ".join(commits)),
            ("Mitsuba variant", ", ".join(variants)),
            ("samples", f"{len(res.records)} finished, {len(res.failures)} failed, "
                        f"{n_total} in the study"),
            ("sample time",
             f"{sum(to_float(r.get('seconds')) for r in res.records):.1f} s in total"),
            ("folder", str(res.root.resolve()))]
    sweep_rows = [(k, json.dumps(v, default=str)) for k, v in sweep.items()]
    role_rows = [("x axes", ", ".join(roles.x) or "none"),
                 ("groups", ", ".join(roles.groups) or "none"),
                 ("pooled replicates / constant", ", ".join(roles.replicates) or "none")]
    base_rows = config_rows(res)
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
        "<h2>What scored this study</h2>" + _kv_table(scoring_rows(res))
        + "<h2>Study and provenance</h2>" + _kv_table(prov)
        + "<h3>Sweep</h3>" + (_kv_table(sweep_rows) if sweep_rows else "<p>no sweep</p>")
        + _kv_table(role_rows)
        + "<details><summary>Full study configuration</summary>" + _kv_table(base_rows)
        + "</details><details><summary>Package versions</summary>" + _kv_table(version_rows)
        + "</details><details><summary>Samples</summary>" + _sample_table(res) + "</details>"
        + f"<h2>Figures</h2><nav><ul>{nav}</ul></nav>" + body + fail_html
        + "</body></html>\n")

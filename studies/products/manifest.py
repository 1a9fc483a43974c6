"""The study-level manifest (one CSV row per sample) and DATASET.md.

A row of ``manifest.csv`` holds the sample's id, status, ``seed``, ``replicate`` (0 for
a study without replicates) and ``folder`` (relative to the study), every resolved
parameter of its config as ``param.<dotted key>`` (the swept values as the sweep wrote
them, lists of names as ``"camera+lidar+radar"``, an empty table as ``{}``; a failed
sample's too, from its ``failed.json``), and every metric of its record with
the confusion matrices as one integer column per cell,
``<map>.confusion.<true class>.<predicted class>``.
"""

from __future__ import annotations

import io
import os

from landsight.hazard.classes import CLASS_NAMES
from landsight.studies.products.store import MANIFEST_FILE, StudyStore, atomic_write_bytes


def flatten(d: dict, prefix: str = "") -> dict:
    """Nested dicts to one level with dotted keys; lists are kept as JSON-like strings,
    an empty dict as ``"{}"`` (so that its key still has a column)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and not v:
            out[key] = "{}"
        elif isinstance(v, dict):
            out.update(flatten(v, f"{key}."))
        elif isinstance(v, list | tuple):
            out[key] = "+".join(map(str, v)) if all(isinstance(x, str) for x in v) else str(v)
        else:
            out[key] = v
    return out


def confusion_columns(metrics: dict) -> dict[str, int]:
    """The confusion matrices of a record's metrics (``metrics[map]["confusion"]``, rows
    true class, columns predicted) as ``{"<map>.confusion.<true>.<pred>": count}``."""
    out = {}
    for name, m in metrics.items():
        c = m.get("confusion") if isinstance(m, dict) else None
        if not isinstance(c, list):
            continue
        for t, row in enumerate(c):
            for q, n in enumerate(row):
                out[f"{name}.confusion.{CLASS_NAMES[t]}.{CLASS_NAMES[q]}"] = int(n)
    return out


def _metric_columns(metrics: dict) -> dict:
    """A record's metrics flattened, the confusion matrices as integer columns; the
    per-target sites (``metrics["sites"]``, in ``record.json``) are summed up in
    ``site.*`` and have no columns."""
    plain = {k: ({kk: vv for kk, vv in v.items() if kk != "confusion"}
                 if isinstance(v, dict) else v) for k, v in metrics.items() if k != "sites"}
    return {**flatten(plain), **confusion_columns(metrics)}


def _params(overrides: dict, config: dict) -> dict:
    """``param.*``: the swept values first (as written), then every other resolved leaf
    of the config (its sweep left out)."""
    row = flatten(overrides, "param.")
    for k, v in flatten({k: v for k, v in config.items() if k != "sweep"}, "param.").items():
        row.setdefault(k, v)
    return row


def manifest_rows(store: StudyStore) -> list[dict]:
    """One dict per finished sample, then one per failed sample (columns: module
    docstring)."""
    rows = []
    for rec in store.records():
        sid = rec["sample_id"]
        overrides = rec.get("overrides", {})
        row = {"sample_id": sid, "index": rec["index"], "status": "done",
               "seed": rec.get("seed"),
               "replicate": int(rec.get("replicate", overrides.get("replicate", 0))),
               "folder": rec.get("folder") or _folder(store, sid),
               "seconds": rec.get("seconds"), "variant": rec.get("variant")}
        row.update(_params(overrides, rec.get("config", {})))
        row.update(_metric_columns(rec.get("metrics", {})))
        rows.append(row)
    for fail in store.failures():
        overrides = fail.get("overrides", {})
        row = {"sample_id": fail["sample_id"], "status": "failed", "seed": fail.get("seed"),
               "replicate": int(fail.get("replicate", overrides.get("replicate", 0))),
               "folder": _folder(store, fail["sample_id"]), "error": fail["error"]}
        # failed.json of older runs holds the overrides only
        row.update(_params(overrides, fail.get("config", {})))
        rows.append(row)
    return rows


def _folder(store: StudyStore, sample_id: str) -> str:
    return os.path.relpath(store.sample_dir(sample_id), store.root)


def write_manifest(store: StudyStore):
    """Write ``manifest.csv`` atomically (readable with ``pandas.read_csv``)."""
    import pandas as pd

    df = pd.DataFrame(manifest_rows(store))
    if "index" in df:
        df = df.sort_values(["status", "sample_id"]).reset_index(drop=True)
    buf = io.StringIO()
    df.to_csv(buf, index=False)
    return atomic_write_bytes(store.root / MANIFEST_FILE, buf.getvalue().encode())


DATASET_MD = """# landsight study dataset

Written by `landsight run`. Every file was written atomically; a sample is
finished when its `record.json` exists.

## Layout
- `study.json`: the study config, its hash (`config_hash`), the expanded sample
  list and provenance (package versions, git commit).
- `manifest.csv`: one row per sample: `sample_id`, `status` (done / failed),
  `seed`, `replicate` (0-based; 0 without `[sweep] replicates`), `folder` (the
  sample's folder, relative to the study), `param.*` (every resolved parameter of the
  sample's config, the swept ones first; lists of names as `camera+lidar+radar`, an
  empty table as `{}`; failed samples too),
  metrics, timing, Mitsuba variant. Per map (`camera`, `lidar`, `radar`, `fused`): the
  landing decision against the lander-contact truth (`<map>.landable_precision`,
  `<map>.landable_recall`, `<map>.landable_false_alarm_rate`,
  `<map>.landable_missed_hazard_rate`, `<map>.n_landable_calls`), the SAFE-class rates
  (`<map>.missed_hazard_rate`, `<map>.false_alarm_rate`), every class call against the
  truth (`<map>.calls.truly_safe.<class>`, `<map>.calls.truly_unsafe.<class>`: RISKY
  calls of unsafe ground included), certainty and coverage, and the confusion matrix as
  integer columns
  `<map>.confusion.<true>.<predicted>` (classes UNSAFE, VERY-RISKY, RISKY, SAFE). The
  landing: `site.*` of the first target and, over all the sample's targets,
  `site.n_targets`, `site.safe_landing_rate`, `site.meets_threshold_rate`,
  `site.found_rate`, `site.mean_divert_m` (from the original targets) and
  `site.sensorless_safe_rate` (targets that are themselves truly safe: what a lander
  without sensors scores); the per-target outcomes are in `record.json`
  (`metrics.sites`).
  `pandas.read_csv("manifest.csv")`.
- `samples/<sample_id>/`:
  - `record.json`: resolved config, overrides, seed, replicate, metrics, provenance.
  - `failed.json`: the error and traceback, when the sample raised.
  - `camera.exr`: camera frame. Channels `R`, `G`, `B` (linear radiance,
    W m^-2 sr^-1), `DN` (sensor counts), `range` (m, Euclidean from the camera
    centre), `P.X`, `P.Y`, `P.Z` (hit point in the scene frame, m; world = P +
    `scene_frame_offset_m` of the header), `N.X`, `N.Y`, `N.Z` (surface normal, world
    axes), `incidence_deg`, `shadow` (1 = hit point cannot see the sun), `label`
    (ground-truth label id), `valid` (1 = the pixel saw terrain), `truth_safe` (1 = the
    lander centred on the pixel's hit point is truly safe, 0 unsafe, NaN = no terrain,
    off the truth grid or truth UNKNOWN) and `truth_hazard` (graded truth there, 0..255,
    255 = safe; NaN likewise): the truth in image space, no reprojection needed.
    Typed header attributes (any OpenEXR reader): `K` (3x3, pixels; pixel (row, col)
    centre at u = col + 0.5, v = row + 0.5), `image_size_px` (W, H), `camera_to_world`
    (4x4, OpenCV camera: x right, y down, z forward; world = east-north-up metres in the
    DEM's CRS), `camera_to_world_opengl` (x right, y up, z backward, as OpenGL/Blender),
    `quaternion_wxyz` (rotation of `camera_to_world`, scalar first, w >= 0), `sun_world`
    and `sun_camera` (unit vector toward the sun), `scene_frame_offset_m`, `crs` and
    `crs_wkt` (empty for procedural terrain), `body`, `seed`, `spp`.
  - `camera.json`: the same fields as JSON (float64), plus `channels` and `image`.
    `camera.png`: preview.
  - `lidar.exr`, `radar.exr`: range scans, one pixel per beam. Channels `range`
    (m), `valid` (1 = return), `P.X`, `P.Y`, `P.Z` (return point, m; world = P +
    `points_offset_m` of the header), `intensity`.
  - `lidar_elevation.tif`, `radar_elevation.tif`: elevation maps (GeoTIFF,
    nodata = UNKNOWN).
  - `camera_hazard.exr`, `lidar_hazard.exr`, `radar_hazard.exr`: T-hazard maps.
    Channel `T` (0..255, 255 = safe), `unknown` (1 = UNKNOWN), `landable` (1 = the
    map's calibrated landing decision lets the lander stand there), inputs such as
    `slope_deg`, `roughness_m`, `intensity_std`; the grid and the decision in the
    header.
  - `fused.exr`: F-hazard `H` (0..255), certainty `B` (0..1), `unknown`, `resolved`
    (1 = a sensor finer than the lander saw the cell), `landable` (the fused decision:
    exactly the cells site selection qualifies), and each sensor's certainty factor
    `B.camera`, `B.lidar`, `B.radar` (0 where it saw nothing).
  - `fused.tif` (`H`, `B`, nodata = UNKNOWN), `landable.tif` (255 landable, 0 not,
    nodata 127), `truth.tif` (255 safe, 0 unsafe, nodata 127): GeoTIFF on the fused grid
    with the DEM's CRS (none for procedural terrain).
  - `truth.exr`: ground truth on the fused grid, for the lander centred on each cell:
    `T` (graded truth hazard), `safe` (1 = truly safe for the lander), with the
    study's `truth = "contact"` (default) `tilt_deg` (tilt of the plane the footpads
    rest on) and `protrusion_m` (terrain above that plane under the base plate), with
    `truth = "plane-fit"` `slope_deg` and `obstacle_m` instead; `shadow` (share of the
    cell in camera shadow), `unknown`, `label` (terrain label at the cell centre: 0
    ground, 1.. craters, 1000000.. rocks, 4294967295 none). The header names the
    `truth_model` and the resolved `lander`.

For a study with a `[descent]` section each sample is a descent: the files above
are those of its final step, `descent.csv` has one row per step (altitude, spacecraft
position, target, each sensor's certainty, coverage, landable precision and recall,
missed-hazard and false-alarm rates, the site chosen and whether it is truly safe),
and with `save_steps = true` every step's files are in `steps/NN/`. With the solar
disc on, `camera.exr` also has `shadow_fraction` (visible share of the sun's disc, 0-1).

EXR files are uncompressed by default (`[output] exr_compression` in the study
config: "zip" or "zstd" roughly halve them, at about a render's cost per camera
frame); any EXR reader opens them either way.

All maps are on north-up grids: row 0 is north; the header's `grid` gives the
top-left corner (`origin_x_m`, `origin_y_m`) and `cell_size_m`, in metres.
"""


def write_dataset_docs(store: StudyStore):
    return atomic_write_bytes(store.root / "DATASET.md", DATASET_MD.encode())

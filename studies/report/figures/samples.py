"""The report's map panels of a few samples, in the style of paper Figs. 3 and 11-13.

:func:`choose_samples` picks the samples shown (one per suite, or the ends and middle of
the first swept x parameter); :func:`figure_sample_panels` draws one sample's camera
image, each sensor's T-hazard map, the F-hazard map with its certainty and the ground
truth, with the selected site and the target marked. Its CSV lists, per panel, the
source file and channel with the grid and the value range.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from landsight.studies.report.figures.item import FigureItem, write_figure
from landsight.studies.report.figures.maps import MapPanel, Marker, plot_map_panels
from landsight.studies.report.figures.windows import extent_of, zoom_view
from landsight.studies.report.results import (
    StudyResults,
    lander_footprint_m,
    sensors_of,
    sweep_roles,
    target_world_m,
    to_float,
)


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
        firsts = res.samples.loc[picks].drop_duplicates("suite")["sample"]
        return firsts.tolist()[:max_samples]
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
    tx, ty = target_world_m(rec)
    marks.append(Marker(tx, ty, kind="target"))
    if site.get("found") and math.isfinite(to_float(site.get("x_m"))):
        marks.append(Marker(to_float(site["x_m"]), to_float(site["y_m"]), kind="site",
                            radius_m=0.5 * lander_footprint_m(cfg)))
    return marks


def figure_sample_panels(res: StudyResults, i: int, out_dir: Path) -> FigureItem:
    """Paper Figs. 3 and 11-13 for one sample: image, T-hazard maps, F-hazard, truth."""
    from landsight.core.exr import read_exr
    from landsight.scenes.grid import GeoGrid
    from landsight.scenes.image_grid import ImageGrid
    from landsight.studies.products.mapfiles import read_hazard_map

    rec = res.records[i]
    sid = rec["sample_id"]
    sdir = res.sample_dir(sid)
    key = f"panels_{sid}"
    panels, rows, missing = [], [], []

    def add(panel: MapPanel, name: str, file: str, channel: str, data, grid=None) -> None:
        panels.append(panel)
        rows.append(_summary(name, file, channel, data, panel.unknown, grid))

    marks = _site_markers(rec)
    sensors = sensors_of(rec)
    if "camera" in sensors and (sdir / "camera.exr").is_file():
        ch, _ = read_exr(sdir / "camera.exr")
        if "DN" in ch:
            img, cname = ch["DN"], "DN"
        elif all(c in ch for c in "RGB"):
            img, cname = (ch["R"] + ch["G"] + ch["B"]) / 3.0, "R,G,B"
        else:
            img, cname = None, ""
        if img is not None:
            add(MapPanel("camera image", img, kind="image"), "camera image", "camera.exr",
                cname, img)
    for s in sensors:
        f = sdir / f"{s}_hazard.exr"
        if not f.is_file():
            missing.append(f.name)
            continue
        hm = read_hazard_map(f)
        # the camera map stays in image space until fusion places it (no world extent)
        image_space = isinstance(hm.grid, ImageGrid)
        blind = bool(np.all(hm.unknown))
        add(MapPanel(f"{s} T-hazard" + (" (image)" if image_space else "")
                     + ("\n(saw nothing)" if blind else ""), hm.value, kind="hazard",
                     unknown=hm.unknown, extent=None if image_space else extent_of(hm.grid)),
            # an image-space map has no ground origin or cell size to report
            f"{s} T-hazard", f.name, "T", hm.value, None if image_space else hm.grid)
    suite = "+".join(sensors)
    view = None
    if (sdir / "fused.exr").is_file():
        ch, meta = read_exr(sdir / "fused.exr")
        g = GeoGrid.from_dict(meta["grid"])
        unk = ch.get("unknown", np.zeros_like(ch["H"])) > 0.5
        view = zoom_view(g, unk, marks)
        on_map = {"unknown": unk, "extent": extent_of(g), "markers": marks, "view": view}
        add(MapPanel("F-hazard", ch["H"], kind="hazard", **on_map), "F-hazard", "fused.exr",
            "H", ch["H"], g)
        if "B" in ch:
            add(MapPanel("certainty B", ch["B"], kind="certainty", **on_map), "certainty B",
                "fused.exr", "B", ch["B"], g)
    else:
        missing.append("fused.exr")
    if (sdir / "truth.exr").is_file():
        ch, meta = read_exr(sdir / "truth.exr")
        g = GeoGrid.from_dict(meta["grid"])
        unk = ch.get("unknown", np.zeros_like(ch["T"])) > 0.5
        on_map = {"unknown": unk, "extent": extent_of(g), "markers": marks, "view": view}
        add(MapPanel("ground truth hazard", ch["T"], kind="hazard", **on_map),
            "ground truth hazard", "truth.exr", "T", ch["T"], g)
        if "safe" in ch:
            add(MapPanel("ground truth: lander-safe", ch["safe"] > 0.5, kind="safe", **on_map),
                "ground truth safe", "truth.exr", "safe", ch["safe"], g)
    else:
        missing.append("truth.exr")
    if not panels:
        return FigureItem(key, f"Maps of {sid}", "", note=f"sample {sid} has no map files "
                          f"({', '.join(missing)} missing)")
    site = rec["metrics"].get("site", {})
    for m in marks:
        rows.append({"panel": f"marker: {m.kind}", "x_m": m.x_m, "y_m": m.y_m,
                     "radius_m": m.radius_m})
    fig = plot_map_panels(panels, ncols=4, title=_sample_title(res, i) + (
        "" if "suite" in res.params else f"; suite {suite}"))
    desc = rec["metrics"].get("descent")
    if site.get("found"):
        if isinstance(desc, dict):  # a descent: from the initial target and the last retarget
            d0 = to_float(desc.get("final_divert_m_from_initial_target"))
            last = site.get("divert_from_retarget_m", site.get("divert_m"))  # older records
            d_txt = (f"{d0:.1f} m from the initial target (blue cross; "
                     f"{to_float(last):.1f} m at the last retargeting)")
        else:
            d_txt = f"{to_float(site.get('divert_m')):.1f} m from the target (blue cross)"
        s_txt = (f"The selected site (orange ring: lander footprint) is at "
                 f"({to_float(site.get('x_m')):.1f}, {to_float(site.get('y_m')):.1f}) m, "
                 f"{d_txt}, and is "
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
    return write_figure(fig, rows, out_dir, key, f"Maps of {_sample_title(res, i)}", caption)

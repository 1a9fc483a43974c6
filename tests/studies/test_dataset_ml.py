"""A study's ML-ready dataset: the camera frame carries the truth in image space (checked
against the truth map sampled here, independently, at P + offset), its sidecar JSON names the
DEM's CRS and offset, and the manifest holds seed, folder and every resolved parameter."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from landsight.scenes.grid import GeoGrid

X0, Y0 = 612_345.0, 4_012_345.0
STUDY = """schema_version = 1
name = "ml"
seed = 4
suite = ["camera"]
[terrain]
dem = "dem.tif"
[spacecraft]
altitude_m = 30.0
[sensors.camera]
resolution_px = 48
spp = 1
fov_deg = 40.0
"""


@pytest.fixture(scope="module")
def study(variant, tmp_path_factory):
    """One camera-only sample over a projected DEM (offset scene frame) with a nodata hole."""
    from landsight.scenes.dem import save_geotiff
    from landsight.studies.config.study_file import load_study
    from landsight.studies.experiment.runner import run_study_inline

    root = tmp_path_factory.mktemp("ml")
    n = 96
    yy, xx = np.mgrid[0:n, 0:n]
    # ridges steep enough (up to ~30 deg) that the truth has safe and unsafe ground
    z = (1500.0 + 2.0 * np.sin(xx / 7.0) * np.cos(yy / 11.0)).astype(np.float32)
    hole = np.zeros((n, n), bool)
    hole[44:50, 40:47] = True  # no terrain (missed rays) with UNKNOWN truth around it
    save_geotiff(root / "dem.tif", z, GeoGrid.centered(n, n, 0.5, X0, Y0), nodata_mask=hole,
                 crs="EPSG:32633")
    (root / "study.toml").write_text(STUDY)
    config = load_study(root / "study.toml")
    summary = run_study_inline(config, root / "out", threads=2)
    assert summary.failed == 0
    (sdir,) = (root / "out" / "samples").iterdir()
    return root, config, sdir


#: Hits this close to a cell edge (m; about 100 float32 ulps here) may round to either
#: cell on another CPU; they are marked EDGE and not compared.
EDGE_MARGIN_M = 1e-4
EDGE = -2.0


def _truth_at_hit_points(frame, truth, offset):
    """The nearest truth cell of each valid pixel's world hit point, by brute force over the
    cell centres (not through the grid's own index arithmetic)."""
    g = truth.grid
    x = frame.position_m[..., 0].astype(np.float64) + offset[0]
    y = frame.position_m[..., 1].astype(np.float64) + offset[1]
    safe = np.full(frame.shape, np.nan)
    hazard = np.full(frame.shape, np.nan)
    xc, yc = g.x_centers_m, g.y_centers_m
    half = 0.5 * g.cell_size_m
    for r, c in zip(*np.nonzero(frame.valid), strict=True):
        col = int(np.argmin(np.abs(xc - x[r, c])))
        row = int(np.argmin(np.abs(yc - y[r, c])))
        if abs(xc[col] - x[r, c]) > half or abs(yc[row] - y[r, c]) > half:
            continue  # off the grid
        if min(half - abs(xc[col] - x[r, c]), half - abs(yc[row] - y[r, c])) <= EDGE_MARGIN_M:
            safe[r, c] = hazard[r, c] = EDGE  # either neighbour is right: not compared
            continue
        if truth.unknown[row, col]:
            continue
        safe[r, c] = 1.0 if truth.binary.value[row, col] > 127.5 else 0.0
        hazard[r, c] = truth.graded.value[row, col]
    return safe, hazard


def test_camera_frame_truth_channels_match_the_truth_map(study):
    from landsight.hazard.truth import ground_truth
    from landsight.renderers.frame import read_frame
    from landsight.studies.config import build

    root, config, sdir = study
    frame = read_frame(sdir / "camera.exr")
    assert frame.truth_safe is not None and frame.truth_hazard is not None
    terrain = build.terrain(config.terrain.model_copy(update={"dem": str(root / "dem.tif")}))
    truth = ground_truth(terrain, config.lander.spec(), model=config.truth)
    offset = frame.scene_frame.offset
    assert np.all(offset[:2] != 0)
    want_safe, want_hazard = _truth_at_hit_points(frame, truth, offset)
    compared = want_safe != EDGE
    assert compared.mean() > 0.99
    np.testing.assert_array_equal(frame.truth_safe[compared],
                                  want_safe.astype(np.float32)[compared])
    np.testing.assert_array_equal(frame.truth_hazard[compared],
                                  want_hazard.astype(np.float32)[compared])
    known = ~np.isnan(want_safe)
    # the case mix the test needs: safe, unsafe, missed pixels and UNKNOWN truth on terrain
    assert (want_safe[known] == 1).any() and (want_safe[known] == 0).any()
    assert (~frame.valid).any() and (frame.valid & ~known).any()
    assert frame.metadata["truth"]["model"] == config.truth


def test_sidecar_names_the_dem_crs_and_the_offset(study):
    from landsight.renderers.frame import read_frame

    _, _, sdir = study
    side = json.loads((sdir / "camera.json").read_text())
    frame = read_frame(sdir / "camera.exr")
    assert side["crs"] == "EPSG:32633" and "UTM zone 33N" in side["crs_wkt"]
    assert side["scene_frame_offset_m"] == frame.scene_frame.offset.tolist()
    assert {"truth_safe", "truth_hazard"} <= set(side["channels"])
    assert side["seed"] == frame.metadata["seed"] and side["spp"] == 1


def _leaves(doc: dict, prefix: str = "") -> dict:
    """Every leaf of a nested config (an empty table is a leaf of its own)."""
    out = {}
    for k, v in doc.items():
        if isinstance(v, dict) and v:
            out.update(_leaves(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def test_manifest_has_seed_folder_and_every_resolved_parameter(study):
    root, _, sdir = study
    record = json.loads((sdir / "record.json").read_text())
    df = pd.read_csv(root / "out" / "manifest.csv")
    (row,) = df.to_dict("records")
    assert row["seed"] == record["seed"] and row["folder"] == f"samples/{sdir.name}"
    assert (root / "out" / row["folder"] / "camera.exr").is_file()
    leaves = _leaves({k: v for k, v in record["config"].items() if k != "sweep"})
    missing = [k for k in leaves if f"param.{k}" not in row]
    assert not missing, missing
    assert row["param.sensors.camera.resolution_px"] == 48
    assert row["param.surface.reflectance_params"] == "{}"
    assert row["param.suite"] == "camera"

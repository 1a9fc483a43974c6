"""The CLI steps chain: render --ortho -> hazard --sensor/--altitude -> fuse -> select, and
fuse on a study sample's folder reproduces the sample's own fused map."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from landsight.core.exr import read_exr
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main


def _dem(tmp_path):
    """A gently sloping DEM in projected coordinates, with a 1.5 m block on it."""
    grid = GeoGrid(500_000.0, 4_000_100.0, 0.5, 200, 200)
    x, y = grid.meshgrid()
    z = 100.0 + 0.03 * (x - grid.origin_x_m)
    cx, cy = grid.center_m
    z[(np.abs(x - cx - 10) < 2) & (np.abs(y - cy) < 2)] += 1.5
    return save_geotiff(tmp_path / "dem.tif", z, grid, crs="EPSG:32633"), grid


def test_render_ortho_is_georeferenced_and_matches_the_frame(tmp_path, capsys):
    import rasterio

    from landsight.renderers.frame import read_frame

    dem, grid = _dem(tmp_path)
    out = tmp_path / "cam"
    assert main(["render", "--dem", str(dem), "--altitude", "80", "--resolution", "96",
                 "--fov-deg", "45", "--spp", "2", "--ortho", "--out", str(out)]) == 0
    frame = read_frame(out / "camera.exr")
    with rasterio.open(out / "camera_ortho.tif") as ds:
        assert ds.crs.to_epsg() == 32633 and ds.transform == grid.to_affine()
        ortho = ds.read(1)
    known = np.isfinite(ortho)
    assert 0.2 < known.mean() < 1.0  # the camera sees part of the DEM
    # the ortho value of the cell under each valid pixel's hit point is that pixel's DN
    # up to bilinear interpolation: compare on the median over the image
    hit = frame.position_world_m[frame.valid]
    r, c = grid.rc_of(hit[:, 0], hit[:, 1])
    dn = frame.dn[frame.valid].astype(float)
    ok = known[r, c]
    rel = np.abs(ortho[r, c][ok] - dn[ok]) / max(dn.max(), 1.0)
    assert ok.mean() > 0.95 and np.median(rel) < 0.02


def test_hazard_tags_sensor_and_altitude_and_fuse_takes_them(tmp_path, capsys):
    dem, grid = _dem(tmp_path)
    cam = tmp_path / "cam"
    assert main(["render", "--dem", str(dem), "--altitude", "80", "--resolution", "96",
                 "--fov-deg", "45", "--spp", "2", "--ortho", "--out", str(cam)]) == 0
    hz = tmp_path / "hz"
    assert main(["hazard", "--dem", str(dem), "--image", str(cam / "camera_ortho.tif"),
                 "--sensor", "lidar", "--altitude", "80", "--out", str(hz)]) == 0
    ch, meta = read_exr(hz / "hazard.exr")
    assert meta["sensor"] == "lidar" and meta["metadata"]["altitude_m"] == 80.0
    assert {"T", "slope_deg", "roughness_m", "unknown", "elevation_m"} <= set(ch)
    cch, cmeta = read_exr(hz / "hazard_camera.exr")
    assert cmeta["sensor"] == "camera" and cmeta["metadata"]["altitude_m"] == 80.0
    # the camera map is the T_camera layer of hazard.exr, with its own UNKNOWN
    np.testing.assert_array_equal(np.isnan(ch["T_camera"]), cch["unknown"] > 0.5)
    capsys.readouterr()
    assert main(["fuse", str(hz), "--grid-cell-size", "0.5", "--out", str(tmp_path / "f")]) == 0
    fused = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert sorted(fused["sensors"]) == ["camera", "lidar"]
    # select defaults to the map's centre as target
    assert main(["select", "--hazard", str(tmp_path / "f" / "fused.exr"),
                 "--lander", "hda-reference"]) == 0
    site = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    x0, y0, x1, y1 = grid.bounds
    assert x0 < site["x_m"] < x1 and y0 < site["y_m"] < y1
    # --sensor camera: hazard.exr is the camera's map itself
    hc = tmp_path / "hc"
    assert main(["hazard", "--dem", str(dem), "--image", str(cam / "camera_ortho.tif"),
                 "--sensor", "camera", "--altitude", "80", "--out", str(hc)]) == 0
    ch2, meta2 = read_exr(hc / "hazard.exr")
    assert meta2["sensor"] == "camera"
    np.testing.assert_array_equal(ch2["T"], cch["T"])
    # the summary names only files that exist
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    named = [v for k, v in summary.items() if k in ("exr", "png", "tif", "exr_camera",
                                                      "png_camera")]
    assert "png_camera" not in summary and all(Path(v).is_file() for v in named)


def test_untagged_dem_map_is_refused_by_fuse_with_the_fix(tmp_path, capsys):
    dem, _ = _dem(tmp_path)
    assert main(["hazard", "--dem", str(dem), "--out", str(tmp_path / "h")]) == 0
    capsys.readouterr()
    assert main(["fuse", str(tmp_path / "h"), "--altitude", "100"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--sensor lidar|radar|camera" in err


@pytest.mark.parametrize("argv, message", [
    (["--sensor", "camera"], "--sensor: camera needs --image"),
    (["--sensor", "lidar", "--altitude", "-3"], "--altitude"),
])
def test_hazard_sensor_options_refuse_bad_input(tmp_path, capsys, argv, message):
    dem, _ = _dem(tmp_path)
    assert main(["hazard", "--dem", str(dem), *argv, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not (tmp_path / "x").exists()


def test_fuse_on_a_study_sample_folder_reproduces_its_fused_map(tmp_path, tiny_study):
    study = tmp_path / "tiny.toml"
    study.write_text(tiny_study(name="chain", sweep='"rules.certainty" = ["paper", '
                                                    '"sun-aware"]'))
    assert main(["run", str(study), "--out", str(tmp_path / "s"), "--workers", "1"]) == 0
    samples = sorted((tmp_path / "s" / "samples").iterdir())
    assert len(samples) == 2
    for sample in samples:
        out = tmp_path / f"fused-{sample.name}"
        assert main(["fuse", str(sample), "--out", str(out)]) == 0
        mine, _ = read_exr(out / "fused.exr")
        theirs, _ = read_exr(sample / "fused.exr")
        assert set(mine) == set(theirs)
        for name in theirs:
            np.testing.assert_array_equal(mine[name], theirs[name])

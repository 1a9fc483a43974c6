"""``landsight hazard`` end to end on synthetic and real DEMs."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

import landsight.fusion
from landsight.core.exr import read_exr
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main
from landsight.studies.products.colour_bar import BAR_HEIGHT_PX, MIN_WIDTH_PX, enlargement

SAFE_ONLY = 680.0 / 3.0
UNSAFE_ONLY = 85.0 / 3.0


def _dem(tmp_path, slope_deg=3.0, grid=None, name="dem.tif"):
    grid = grid or GeoGrid(1000.0, 2000.0, 0.5, 40, 48)
    x, y = grid.meshgrid()
    z = 10.0 + np.tan(np.radians(slope_deg)) * (x - 1000.0)
    return save_geotiff(tmp_path / name, z, grid), grid


def test_dem_only_channels_header_and_values(tmp_path, capsys):
    dem, grid = _dem(tmp_path)
    out = tmp_path / "out"
    assert main(["hazard", "--dem", str(dem), "--out", str(out)]) == 0
    ch, meta = read_exr(out / "hazard.exr")
    assert sorted(ch) == ["T", "landable", "roughness_m", "slope_deg", "unknown"]
    assert meta["grid"] == grid.to_dict()
    # a 3 deg plane is landable under the shipped decision (T = SAFE's plateau) except
    # within the decision's margin of the map's edge (beyond it nothing is known)
    decision = meta["metadata"]["decision"]
    assert decision["landing_threshold"] < SAFE_ONLY
    k = int(decision["margin_m"] / grid.cell_size_m)
    want = np.zeros(grid.shape, bool)
    want[k:grid.rows - k, k:grid.cols - k] = True
    np.testing.assert_array_equal(ch["landable"] == 1.0, want)
    import rasterio

    with rasterio.open(out / "landable.tif") as src:
        band = src.read(1)
        assert src.nodata == 127 and band.dtype == np.uint8
        np.testing.assert_array_equal(band, np.where(want, 255, 0))
    np.testing.assert_allclose(ch["slope_deg"], 3.0, atol=1e-3)
    np.testing.assert_allclose(ch["T"], SAFE_ONLY, atol=1e-3)
    assert not ch["unknown"].any()
    png = cv2.imread(str(out / "hazard.png"))
    k = enlargement(grid.shape)
    assert png.shape[:2] == (k * grid.rows + BAR_HEIGHT_PX, max(k * grid.cols, MIN_WIDTH_PX))
    assert int(png[5 * k, 5 * k, 0]) == int(SAFE_ONLY)
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["coverage"] == 1.0 and summary["n_no_rule_fired"] == 0


def test_lander_options_change_the_limits(tmp_path):
    dem, _ = _dem(tmp_path, slope_deg=12.0)
    out = tmp_path / "o"
    assert main(["hazard", "--dem", str(dem), "--tilt-limit", "10", "--out", str(out)]) == 0
    ch, meta = read_exr(out / "hazard.exr")
    np.testing.assert_allclose(ch["T"], UNSAFE_ONLY, atol=1e-3)  # 12 deg > 10 deg: STEEP
    assert meta["metadata"]["lander"]["slope_limit_deg"] == 10.0


def test_lander_preset_sets_limits_and_window(tmp_path):
    dem, _ = _dem(tmp_path, slope_deg=11.0)
    out = tmp_path / "p"
    # the reference lander tolerates 10 deg: an 11 deg ramp is STEEP for it
    assert main(["hazard", "--dem", str(dem), "--lander", "hda-reference",
                 "--out", str(out)]) == 0
    ch, meta = read_exr(out / "hazard.exr")
    np.testing.assert_allclose(ch["T"][~(ch["unknown"] > 0)], UNSAFE_ONLY, atol=1e-3)
    lander = meta["metadata"]["lander"]
    assert (lander["name"], lander["footprint_m"], lander["obstacle_limit_m"]) == (
        "hda-reference", 3.4, 0.39)
    # a value given beside the preset replaces the preset's
    assert main(["hazard", "--dem", str(dem), "--lander", "hda-reference", "--tilt-limit", "15",
                 "--out", str(out)]) == 0
    ch, meta = read_exr(out / "hazard.exr")
    assert meta["metadata"]["lander"]["slope_limit_deg"] == 15.0
    assert (ch["T"][~(ch["unknown"] > 0)] > UNSAFE_ONLY + 1).all()


def test_plain_image_and_geotiff_image(tmp_path):
    dem, grid = _dem(tmp_path)
    board = (np.indices((80, 96)).sum(axis=0) % 2 * 200).astype(np.uint8)  # 0.25 m pixels
    cv2.imwrite(str(tmp_path / "img.png"), board)
    out = tmp_path / "p"
    assert main(["hazard", "--dem", str(dem), "--image", str(tmp_path / "img.png"),
                 "--out", str(out)]) == 0
    ch, meta = read_exr(out / "hazard.exr")
    assert sorted(ch) == ["T", "T_camera", "intensity_std", "landable", "roughness_m",
                          "slope_deg", "unknown"]
    # a full-contrast checkerboard: V = 100 ~ half the white level -> ROCKY -> UNSAFE
    inner = (slice(4, -4), slice(4, -4))
    np.testing.assert_allclose(ch["T_camera"][inner], UNSAFE_ONLY, atol=1e-3)
    np.testing.assert_allclose(ch["intensity_std"][inner], 100.0, atol=1.0)
    assert meta["camera"]["image_grid"]["cell_size_m"] == 0.25
    # a GeoTIFF image with its own transform covering only the west half of the DEM
    half = GeoGrid(1000.0, 2000.0, 0.5, 40, 24)
    save_geotiff(tmp_path / "img.tif", np.full(half.shape, 0.3), half)
    out2 = tmp_path / "g"
    assert main(["hazard", "--dem", str(dem), "--image", str(tmp_path / "img.tif"),
                 "--out", str(out2)]) == 0
    ch2, _ = read_exr(out2 / "hazard.exr")
    np.testing.assert_allclose(ch2["T_camera"][:, :24], SAFE_ONLY, atol=1e-3)
    assert np.isnan(ch2["T_camera"][:, 24:]).all()  # outside the image: camera UNKNOWN
    assert (ch2["unknown"] == 0).all()


def test_real_dem(real_data, tmp_path):
    out = tmp_path / "r"
    assert main(["hazard", "--dem", str(real_data / "moon_shoemaker_5m" / "dem.tif"),
                 "--plate-diameter", "15", "--out", str(out)]) == 0
    ch, meta = read_exr(out / "hazard.exr")
    assert ch["T"].shape == (256, 256) and meta["grid"]["cell_size_m"] == pytest.approx(5.0)
    assert 0 < np.median(ch["slope_deg"]) < 15  # a gentle cratered plain


def _crs_dem(tmp_path):
    grid = GeoGrid(612_000.0, 4_012_000.0, 0.5, 40, 48)
    x, _ = grid.meshgrid()
    z = 10.0 + np.tan(np.radians(3.0)) * (x - grid.origin_x_m)
    z[:4, :4] = np.nan  # UNKNOWN corner
    return save_geotiff(tmp_path / "dem.tif", z, grid, crs="EPSG:32633"), grid


def test_hazard_tif_keeps_the_dem_crs_and_fuse_carries_it(tmp_path, capsys):
    import rasterio

    dem, grid = _crs_dem(tmp_path)
    with rasterio.open(dem) as ds:
        wkt = ds.crs.to_wkt()
    out = tmp_path / "out"
    assert main(["hazard", "--dem", str(dem), "--out", str(out)]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["tif"] == str(
        out / "hazard.tif")
    ch, meta = read_exr(out / "hazard.exr")
    assert meta["metadata"]["crs_wkt"] == wkt
    with rasterio.open(out / "hazard.tif") as ds:
        assert ds.crs.to_wkt() == wkt and ds.transform == grid.to_affine()
        t = ds.read(1, masked=True)
    unknown = ch["unknown"] > 0.5
    assert unknown[0, 0] and (np.ma.getmaskarray(t) == unknown).all()
    np.testing.assert_array_equal(t[~unknown], ch["T"][~unknown])
    # the CRS travels through hazard.exr to `landsight fuse`
    lidar_rules = Path(landsight.fusion.__file__).parent / "rules" / "lidar.toml"
    assert main(["fuse", str(out), "--altitude", "100",
                 "--sensor-rules", f"dem={lidar_rules}"]) == 0
    with rasterio.open(out / "fused.tif") as ds:
        assert ds.crs.to_wkt() == wkt and ds.descriptions == ("H", "B")
        assert ds.transform == grid.to_affine()


def test_real_dem_keeps_its_crs(real_data, tmp_path):
    import rasterio

    dem = real_data / "mars_gale_1m" / "dem.tif"
    if not dem.is_file():
        pytest.skip(f"{dem} not found")
    out = tmp_path / "gale"
    assert main(["hazard", "--dem", str(dem), "--out", str(out)]) == 0
    with rasterio.open(dem) as src, rasterio.open(out / "hazard.tif") as ds:
        assert ds.crs == src.crs and ds.transform == src.transform


def test_bad_inputs_exit_2(tmp_path, capsys):
    grid = GeoGrid(0.0, 20.0, 1.0, 20, 20)
    save_geotiff(tmp_path / "nan.tif", np.full(grid.shape, np.nan), grid)
    dem, _ = _dem(tmp_path)
    gap = tmp_path / "gap.toml"
    gap.write_text("""
[inputs.slope_deg]
range = [0, 90]
sets.FLAT = { type = "left_shoulder", points = [5, 10] }
sets.STEEP = { type = "right_shoulder", points = [20, 30] }
[inputs.roughness_m]
range = [0, 10]
sets.SMOOTH = { type = "left_shoulder", points = [0.2, 0.4] }
sets.ROCKY = { type = "right_shoulder", points = [0.3, 0.5] }
[output]
range = [0, 255]
sets.UNSAFE = { type = "triangle", points = [0, 0, 255] }
sets.SAFE = { type = "triangle", points = [0, 255, 255] }
[[rules]]
if = { slope_deg = "FLAT" }
then = "SAFE"
""")
    cases = [
        (["--dem", str(tmp_path / "nan.tif")], "no valid"),
        (["--dem", str(dem), "--window", "100"], "--window: window of 201 cells is larger than"),
        (["--dem", str(dem), "--plate-diameter", "-1"], "--plate-diameter"),
        (["--dem", str(dem), "--lander", "no-such-lander"], "--lander"),
        (["--dem", str(dem), "--rules", str(gap)], "do not cover"),
        (["--dem", str(tmp_path / "missing.tif")], "missing.tif"),
    ]
    for extra, msg in cases:
        assert main(["hazard", *extra, "--out", str(tmp_path / "x")]) == 2
        assert msg in capsys.readouterr().err
        assert not (tmp_path / "x").exists()  # a failed command creates no --out
    bad_image = tmp_path / "bad.png"
    bad_image.write_text("not a png")
    assert main(["hazard", "--dem", str(dem), "--image", str(bad_image), "--out",
                 str(tmp_path / "x")]) == 2
    assert "--image" in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_a_dem_too_large_for_memory_is_refused_up_front(tmp_path, capsys):
    import psutil
    import rasterio
    from rasterio.transform import from_origin

    side = 60_000  # a sparse file: the header says 3.6e9 posts, nothing is stored
    with rasterio.open(tmp_path / "huge.tif", "w", driver="GTiff", width=side, height=side,
                       count=1, dtype="float32", transform=from_origin(0, side, 1, 1),
                       tiled=True, sparse_ok=True):
        pass
    assert 100 * side * side > psutil.virtual_memory().available  # the case is real here
    assert main(["hazard", "--dem", str(tmp_path / "huge.tif"), "--out",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("landsight hazard: error: --dem: ")
    assert "GiB" in err and not (tmp_path / "o").exists()

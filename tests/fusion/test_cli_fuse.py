"""``landsight fuse`` end to end on hand-built hazard files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landsight.core.exr import read_exr
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main
from landsight.studies.products.mapfiles import read_fused_map, write_hazard_map

# Altitude 100 m is fully NEAR: beta camera 1 (HIGH), lidar 0.5 (MEDIUM), radar 0.1 (LOW).
B_C, B_L, B_R = 1.0, 0.5, 0.1


def write_frame(d, lidar_unknown_quadrant=True):
    fine = GeoGrid(0.0, 8.0, 1.0, 8, 8)
    coarse = GeoGrid(0.0, 8.0, 4.0, 2, 2)
    lu = np.zeros((8, 8), bool)
    if lidar_unknown_quadrant:
        lu[:4, :4] = True  # the lidar did not see the north-west quadrant
    write_hazard_map(d / "camera.hazard.exr",
                     HazardMap(np.full((8, 8), 255.0), np.zeros((8, 8), bool), fine, "camera"))
    write_hazard_map(d / "lidar.hazard.exr", HazardMap(np.full((8, 8), 170.0), lu, fine, "lidar"))
    write_hazard_map(d / "radar.hazard.exr",
                     HazardMap(np.full((2, 2), 85.0), np.zeros((2, 2), bool), coarse, "radar"))
    # Not sensor maps: a truth map and a raw frame without a grid are skipped.
    write_hazard_map(d / "truth.exr",
                     HazardMap(np.zeros((2, 2)), np.zeros((2, 2), bool), coarse, "truth"))
    from landsight.core.exr import write_exr

    write_exr(d / "camera.exr", {"R": np.zeros((4, 4))}, {"pose": {}})


def test_fuse_three_sensors_by_hand(tmp_path, capsys):
    write_frame(tmp_path)
    rc = main(["fuse", str(tmp_path), "--altitude", "100"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert sorted(summary["sensors"]) == ["camera", "lidar", "radar"]
    ch, meta = read_exr(tmp_path / "fused.exr")
    # no map records a lander: the paper's fusion (no resolution factor, no resolved mask)
    assert set(ch) == {"H", "B", "unknown", "landable", "B.camera", "B.lidar", "B.radar"}
    assert meta["grid"]["cell_size_m"] == 4.0  # coarsest cell
    fm = read_fused_map(tmp_path / "fused.exr")
    all3 = (B_C * 255 * 42.5 + B_L * 170 * 85 + B_R * 85 * 85) / (B_C * 42.5 + B_L * 85 + B_R * 85)
    no_lidar = (B_C * 255 * 42.5 + B_R * 85 * 85) / (B_C * 42.5 + B_R * 85)
    np.testing.assert_allclose(fm.hazard.value, [[no_lidar, all3], [all3, all3]], rtol=1e-5)
    np.testing.assert_allclose(fm.certainty, [[(B_C + B_R) / 3, (B_C + B_L + B_R) / 3],
                                              [(B_C + B_L + B_R) / 3] * 2], rtol=1e-5)
    # each sensor's certainty as B.<sensor>: the lidar's 0 where it saw nothing
    np.testing.assert_allclose(ch["B.lidar"], [[0.0, B_L], [B_L, B_L]], rtol=1e-6)
    np.testing.assert_allclose(dict(zip(fm.sensors, fm.betas, strict=True))["radar"], B_R)
    assert (tmp_path / "fused.png").is_file()
    import rasterio

    with rasterio.open(tmp_path / "fused.tif") as ds:  # no input records a CRS
        assert ds.crs is None and ds.descriptions == ("H", "B")
        np.testing.assert_allclose(ds.read(1), fm.hazard.value, rtol=1e-6)
        np.testing.assert_allclose(ds.read(2), fm.certainty, rtol=1e-6)


def test_fuse_sun_aware_low_sun_lowers_camera(tmp_path, capsys):
    write_frame(tmp_path, lidar_unknown_quadrant=False)
    out = tmp_path / "out"
    assert main(["fuse", str(tmp_path), "--altitude", "100", "--certainty-rules", "sun-aware",
                 "--sun-elevation", "5", "--out", str(out)]) == 0
    fm = read_fused_map(out / "fused.exr")
    # Camera certainty is LOW (peak 0.1) at a 5 deg sun.
    np.testing.assert_allclose(fm.certainty, (0.1 + B_L + B_R) / 3, rtol=1e-5)


@pytest.mark.parametrize("az, beta", [(270.0, 0.55), (90.0, 0.1)])
def test_fuse_sun_aware_sees_the_lidar_slope(tmp_path, capsys, az, beta):
    # The lidar measured a 21.8 deg slope rising east (facing west). Under a 20 deg sun in
    # the west the camera sees it lit (incidence 48 deg: the flat-ground 0.55 of a 20 deg
    # sun); with the sun in the east it faces away (92 deg: LOW, 0.1).
    write_frame(tmp_path, lidar_unknown_quadrant=False)
    fine = GeoGrid(0.0, 8.0, 1.0, 8, 8)
    x, _ = fine.meshgrid()
    write_hazard_map(tmp_path / "lidar.hazard.exr",
                     HazardMap(np.full((8, 8), 170.0), np.zeros((8, 8), bool), fine, "lidar",
                               layers={"elevation_m": 0.4 * x}))
    out = tmp_path / "out"
    assert main(["fuse", str(tmp_path), "--altitude", "100", "--certainty-rules", "sun-aware",
                 "--sun-elevation", "20", "--sun-azimuth", str(az), "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["incidence_source"] == "lidar elevation"
    assert summary["incidence_share"]["lidar elevation"] == 1.0
    fm = read_fused_map(out / "fused.exr")
    np.testing.assert_allclose(dict(zip(fm.sensors, fm.betas, strict=True))["camera"], beta,
                               rtol=1e-5)


@pytest.mark.parametrize("argv", [
    ["--altitude", "-5"],
    ["--certainty-rules", "sun-aware", "--altitude", "100"],
    ["--certainty-rules", "sun-aware", "--sun-elevation", "20", "--sun-azimuth", "360",
     "--altitude", "100"],
    ["--sensor-rules", "sonar", "--altitude", "100"],
])
def test_fuse_bad_input_exits_2(tmp_path, capsys, argv):
    write_frame(tmp_path)
    assert main(["fuse", str(tmp_path), *argv]) == 2
    assert "error" in capsys.readouterr().err


def test_fuse_empty_folder_and_missing_altitude_exit_2(tmp_path, capsys):
    assert main(["fuse", str(tmp_path), "--altitude", "100"]) == 2
    write_frame(tmp_path)
    assert main(["fuse", str(tmp_path)]) == 2  # no --altitude and none in metadata
    assert "--altitude" in capsys.readouterr().err


def test_fuse_places_an_image_space_camera_map(tmp_path, capsys):
    # Lidar on a world grid 8 x 8 m with an elevation layer at z = -2 m; the camera map is
    # in image space, nadir at z = 98 m (100 m above that ground), spanning exactly 8 m.
    grid = GeoGrid(0.0, 8.0, 1.0, 8, 8)
    write_hazard_map(tmp_path / "lidar.hazard.exr",
                     HazardMap(np.full((8, 8), 170.0), np.zeros((8, 8), bool), grid, "lidar",
                               layers={"elevation_m": np.full((8, 8), -2.0)}))
    fov = 2 * np.degrees(np.arctan(4.0 / 100.0))
    v = np.full((8, 8), 255.0)
    v[:, :4] = 0.0  # the west half of the image is UNSAFE
    meta = {"frame": "image", "sensor_pose": {"x_m": 4.0, "y_m": 4.0, "z_m": 98.0},
            "intrinsics": {"fov_deg": fov, "rows": 8, "cols": 8}}
    write_hazard_map(tmp_path / "camera.hazard.exr", HazardMap(
        v, np.zeros((8, 8), bool), GeoGrid(0, 0, 1, 8, 8), "camera", metadata=meta))
    assert main(["fuse", str(tmp_path), "--altitude", "100"]) == 0
    fm = read_fused_map(tmp_path / "fused.exr")
    assert fm.grid.shape == (8, 8)
    west = (B_C * 0 * 42.5 + B_L * 170 * 85) / (B_C * 42.5 + B_L * 85)
    east = (B_C * 255 * 42.5 + B_L * 170 * 85) / (B_C * 42.5 + B_L * 85)
    np.testing.assert_allclose(fm.hazard.value[:, :4], west, rtol=1e-5)
    np.testing.assert_allclose(fm.hazard.value[:, 4:], east, rtol=1e-5)


def test_maps_that_share_no_ground_exit_2(tmp_path, capsys):
    a = GeoGrid(0.0, 8.0, 1.0, 8, 8)
    far = GeoGrid(100000.0, 8.0, 1.0, 8, 8)  # 100 km east: an 11 x 100 000 grid otherwise
    write_hazard_map(tmp_path / "camera.hazard.exr",
                     HazardMap(np.full((8, 8), 255.0), np.zeros((8, 8), bool), a, "camera"))
    write_hazard_map(tmp_path / "lidar.hazard.exr",
                     HazardMap(np.full((8, 8), 170.0), np.zeros((8, 8), bool), far, "lidar"))
    out = tmp_path / "out"
    assert main(["fuse", str(tmp_path), "--altitude", "100", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "shares no ground" in err[0] and "--allow-disjoint" in err[0]
    assert not out.exists()
    assert main(["fuse", str(tmp_path), "--altitude", "100", "--out", str(out),
                 "--grid-cell-size", "100", "--allow-disjoint"]) == 0


def test_out_naming_a_file_exits_2(tmp_path, capsys):
    write_frame(tmp_path)
    f = tmp_path / "afile"
    f.write_text("mine")
    assert main(["fuse", str(tmp_path), "--altitude", "100", "--out", str(f)]) == 2
    assert "--out: " in capsys.readouterr().err and f.read_text() == "mine"

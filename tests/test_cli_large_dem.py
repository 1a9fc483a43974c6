"""``landsight render``/``scan`` on DEMs read by window (issue 17, point 5): an oblique view
sees the skirt instead of a void, a small DEM renders as before, a view past the DEM is a
stated crop, and a DEM too large to read whole is refused up front."""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import pytest
import rasterio
from affine import Affine

from landsight.studies.cli import main

ORIGIN = (20_000.0, 60_000.0)


def _write(path, n: int, cell: float = 1.0, overviews=(), sparse: bool = False):
    """An n x n float32 tiled GeoTIFF of smooth relief (``sparse``: no data written, the
    header of a huge file in a few kB)."""
    with rasterio.open(path, "w", driver="GTiff", width=n, height=n, count=1, dtype="float32",
                       transform=Affine(cell, 0, ORIGIN[0], 0, -cell, ORIGIN[1]), tiled=True,
                       blockxsize=256, blockysize=256, nodata=float("nan"), SPARSE_OK=True,
                       BIGTIFF="YES" if sparse else "IF_NEEDED") as ds:
        if not sparse:
            yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
            ds.write(-2000.0 + 8.0 * np.sin(xx / 60.0) * np.cos(yy / 45.0) + 0.01 * xx, 1)
    if overviews:
        from rasterio.enums import Resampling

        with rasterio.open(path, "r+") as ds:
            ds.build_overviews(list(overviews), Resampling.average)
    return path


def test_an_oblique_view_sees_the_skirt_from_overviews_not_a_void(variant, tmp_path, capsys):
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.frame import SKIRT_LABEL, read_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.scenes.dem_window import View, large_dem, load_window
    from landsight.scenes.pose import Pose
    from landsight.scenes.sun import Sun

    dem = _write(tmp_path / "big.tif", 2048, overviews=(2, 4, 8))
    out = tmp_path / "o"
    rc = main(["render", "--dem", str(dem), "--dem-read", "window", "--altitude", "10",
               "--pitch", "45", "--fov-deg", "100", "--resolution", "64", "--spp", "1",
               "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    frame = read_frame(out / "camera.exr")
    on_skirt = frame.label == SKIRT_LABEL  # through the EXR: 2**32 - 2
    assert on_skirt.any() and frame.valid[on_skirt].all()
    # the crop alone: the same window, pose and camera without the skirt
    big = large_dem(dem, read="window")
    assert big.skirt.grid.cell_size_m == 2.0  # 2048 posts, at most 1024 a side
    pose = Pose.from_dict(frame.metadata["pose"])
    window = big.window([View(pose, 100.0, 100.0, "camera")])
    terrain = load_window(dem, window)
    assert terrain.shape[0] * terrain.shape[1] < 2048**2 / 4
    crop = render_frame(build_scene(terrain, Sun(30.0, 135.0, 586.2)),
                        CameraModel.from_fov(100.0, 64), pose, settings=RenderSettings(spp=1))
    assert frame.valid.mean() > crop.valid.mean() + 0.01
    # the crop sees the pixels that hit the window: the skirt fills the void only (a ray
    # grazing the seam may fall either side on another CPU: two pixels of slack)
    assert int((crop.valid != (frame.valid & ~on_skirt)).sum()) <= 2
    # the skirt is never truth: no skirt pixel hits the window, every window pixel has a label
    g = terrain.grid
    world = frame.position_world_m
    inside = (np.abs(world[..., 0] - g.center_m[0]) <= 0.5 * (g.width_m - g.cell_size_m) + 1e-3) \
        & (np.abs(world[..., 1] - g.center_m[1]) <= 0.5 * (g.height_m - g.cell_size_m) + 1e-3)
    np.testing.assert_array_equal(on_skirt, frame.valid & ~inside)
    assert (frame.label[frame.valid & inside] == 0).all()


def test_a_small_dem_renders_as_before(variant, tmp_path, capsys):
    """The CLI's small-DEM render equals a render of the whole DEM built here by hand
    (the request's own sun, surface and camera): the camera over the grid centre, the
    altitude above the median elevation, no skirt."""
    import drjit as dr

    from landsight.core.rng import derived_seed
    from landsight.renderers.camera import render_frame
    from landsight.renderers.frame import read_frame
    from landsight.renderers.scene import build_scene
    from landsight.scenes.dem import load_dem
    from landsight.scenes.pose import Attitude, Pose
    from landsight.studies.cli import build_parser
    from landsight.studies.cli.render import study_config
    from landsight.studies.config import build
    from landsight.studies.config.body_defaults import resolve_study
    from landsight.studies.experiment.pipeline import sample_seed

    dem = _write(tmp_path / "small.tif", 300, cell=0.5)
    argv = ["render", "--dem", str(dem), "--altitude", "40", "--pitch", "10", "--resolution",
            "48", "--spp", "2", "--threads", "1", "--out", str(tmp_path / "cli")]
    before = dr.thread_count()
    try:
        assert main(argv) == 0, capsys.readouterr().err
        cli = read_frame(tmp_path / "cli" / "camera.exr")
        config = resolve_study(study_config(build_parser().parse_args(argv)))
        cc = config.sensors.camera
        whole = load_dem(dem)
        cx, cy = whole.grid.center_m
        pose = Pose(cx, cy, float(np.median(whole.elevation_m)) + 40.0, Attitude(0, 10, 0))
        dr.set_thread_count(1)
        seed = derived_seed(sample_seed(config.seed, {}), "sensor", "camera")
        ref = render_frame(build_scene(whole, build.sun(config.sun, config.body),
                                       build.surface(config.surface, whole)),
                           build.camera(cc), pose, sensor=build.sensor(cc),
                           settings=build.render_settings(cc, seed))
    finally:
        dr.set_thread_count(before)
    assert Pose.from_dict(cli.metadata["pose"]).position == pytest.approx(pose.position,
                                                                          abs=0.0)
    assert cli.metadata["terrain_grid"] == whole.grid.to_dict()  # the whole DEM, no window
    np.testing.assert_array_equal(cli.radiance, ref.radiance)
    np.testing.assert_array_equal(cli.label, ref.label)


def test_a_view_past_the_dem_is_a_stated_crop(variant, tmp_path, capsys):
    dem = _write(tmp_path / "small.tif", 200, cell=0.5)
    # 49 m up over the centre, 45 deg north: the boresight meets the ground 1 m short of
    # the DEM's northern edge, the upper part of the image past it
    rc = main(["render", "--dem", str(dem), "--altitude", "49", "--pitch", "45",
               "--resolution", "24", "--spp", "1", "--out", str(tmp_path / "o")])
    assert rc == 0
    err = capsys.readouterr().err.strip().splitlines()
    warned = [ln for ln in err if "of the camera's ground footprint falls off the terrain" in ln]
    assert len(warned) == 1 and warned[0].startswith("landsight render: warning: ")
    # nadir at the same altitude: the footprint lies on the terrain, nothing said
    assert main(["render", "--dem", str(dem), "--altitude", "49", "--resolution", "24",
                 "--spp", "1", "--out", str(tmp_path / "n")]) == 0
    assert "falls off" not in capsys.readouterr().err


def test_scan_of_a_large_dem_reads_a_window(variant, tmp_path, capsys):
    from landsight.scenes.dem import load_dem

    dem = _write(tmp_path / "big.tif", 1536, overviews=(2, 4))
    out = tmp_path / "s"
    rc = main(["-v", "scan", "lidar", "--dem", str(dem), "--dem-read", "window", "--altitude",
               "50", "--beams", "32", "--fov-deg", "30", "--subrays", "4", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err
    from landsight.studies.products.mapfiles import read_elevation_map

    z, unknown, grid = read_elevation_map(out / "lidar_elevation.tif")
    whole = load_dem(dem)
    cx, cy = whole.grid.center_m
    assert abs(grid.center_m[0] - cx) < 2.0 and abs(grid.center_m[1] - cy) < 2.0
    assert (~unknown).mean() > 0.8
    # the map's elevations are the DEM's (to the lidar's noise and its cells)
    r, c = whole.grid.rc_of(*grid.xy_of(*np.nonzero(~unknown)))
    assert np.abs(z[~unknown] - whole.elevation_m[r, c]).mean() < 0.3


@pytest.fixture
def small_machine(monkeypatch):
    """A machine with 8 GiB free, whatever this one has."""
    import psutil

    mem = namedtuple("mem", "available")
    monkeypatch.setattr(psutil, "virtual_memory", lambda: mem(8 * 2**30))


@pytest.mark.parametrize("argv", [["truth"], ["render", "--dem-read", "whole"]])
def test_a_dem_too_large_to_read_whole_is_refused_up_front(tmp_path, capsys, small_machine,
                                                          argv):
    dem = _write(tmp_path / "huge.tif", 20_000, sparse=True)
    assert dem.stat().st_size < 10**6
    out = tmp_path / "never"
    assert main([*argv, "--dem", str(dem), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--dem: " in err[0] and "20000 x 20000 DEM" in err[0]
    assert "GiB of memory are available" in err[0] and not out.exists()

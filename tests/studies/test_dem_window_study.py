"""A study on a DEM read by window (issue 17, point 5): a sample reads what its sensors see,
positions stay metres from the whole DEM's centre, the truth is the window's, and samples
that differ only in the sun share one world."""

from __future__ import annotations

import math

import numpy as np

from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.config.study_file import load_study

CENTRE = (612_345.0, 4_012_345.0)
N = 720  # posts of 0.5 m: 360 m across

STUDY = """schema_version = 1
name = "windowed"
seed = 2
suite = ["camera", "lidar"]
[terrain]
dem = "dem.tif"
dem_read = "window"
[spacecraft]
altitude_m = 50.0
x_m = 30.0
[sensors.camera]
resolution_px = 40
spp = 1
fov_deg = 40.0
[sensors.lidar]
beams = 20
subrays = 4
fov_deg = 30.0
[sensors.radar]
beams = 4
subrays = 16
[sweep]
"sun.elevation_deg" = [20.0, 50.0]
"""


def _study(tmp_path):
    yy, xx = np.mgrid[0:N, 0:N]
    z = (1500.0 + 0.8 * np.sin(xx / 7.0) * np.cos(yy / 9.0)).astype(np.float32)
    save_geotiff(tmp_path / "dem.tif", z, GeoGrid.centered(N, N, 0.5, *CENTRE),
                 crs="EPSG:32633")
    (tmp_path / "study.toml").write_text(STUDY)
    return load_study(tmp_path / "study.toml")


def test_a_sample_reads_the_window_its_sensors_see(tmp_path, variant):
    from landsight.scenes.dem_window import large_dem
    from landsight.scenes.footprint import ground_footprint
    from landsight.studies.experiment.pipeline import in_world_coordinates
    from landsight.studies.experiment.sweep import expand_sweep
    from landsight.studies.experiment.windowing import study_views, study_window
    from landsight.studies.experiment.world import WorldMemo

    study = _study(tmp_path)
    samples = list(expand_sweep(study))
    assert len(samples) == 2
    configs = [s.config for s in samples]
    windows = [study_window(c) for c in configs]
    assert windows[0].key == windows[1].key  # the sun moves no footprint: one world
    big = large_dem(configs[0].terrain.dem, read="window")
    views = study_views(configs[0], big.site)
    assert [v.name for v in views] == ["camera", "lidar", "radar"]
    x0, y0, x1, y1 = windows[0].bounds
    for v in views:  # every sensor's footprint is in the window, the lander around it too
        pts = ground_footprint(v.pose, v.fov_x_deg, v.fov_y_deg, windows[0].ground_z_m)
        assert (pts[:, 0] > x0 + 4).all() and (pts[:, 0] < x1 - 4).all()
        assert (pts[:, 1] > y0 + 4).all() and (pts[:, 1] < y1 - 4).all()
    # metres from the whole DEM's centre: x_m = 30 is 30 m east of it
    assert views[0].pose.x_m == CENTRE[0] + 30.0 and views[0].pose.y_m == CENTRE[1]
    memo = WorldMemo()
    world = memo.get(configs[0])
    assert memo.get(configs[1]) is world
    t = world.terrain
    assert t.shape[0] * t.shape[1] < N * N and t.grid.bounds == windows[0].bounds
    assert world.truth.binary.grid == t.grid  # the truth is the window's, not the skirt's
    assert world.scene.skirt is big.skirt
    placed = in_world_coordinates(configs[0], t)
    assert (placed.spacecraft.x_m, placed.spacecraft.y_m) == (CENTRE[0] + 30.0, CENTRE[1])
    # another altitude: another footprint, another window
    higher = configs[0].model_copy(update={"spacecraft": configs[0].spacecraft.model_copy(
        update={"altitude_m": 150.0})})
    w2 = study_window(higher)
    assert w2.key != windows[0].key and w2.bounds[2] - w2.bounds[0] > x1 - x0
    assert math.isclose(windows[0].reference_elevation_m, big.site.reference_elevation_m)


def test_a_windowed_study_runs_and_selects_a_site_near_the_target(tmp_path, variant):
    import json

    from landsight.studies.experiment.runner import run_study_inline

    summary = run_study_inline(_study(tmp_path), tmp_path / "out", threads=2)
    assert summary.done == 2, summary.failures
    for path in (tmp_path / "out" / "samples").glob("*/record.json"):
        site = json.loads(path.read_text())["metrics"]["site"]
        assert site["found"]
        assert math.hypot(site["x_m"] - CENTRE[0], site["y_m"] - CENTRE[1]) < 40.0

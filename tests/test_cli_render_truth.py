"""``landsight render`` with a lander: the truth channels in image space, the sidecar JSON,
and bad lander input (exit 2, nothing written)."""

from __future__ import annotations

import json

import numpy as np

from landsight.studies.cli import main

SMALL = ["--terrain", "rockfield", "--terrain-size", "64", "--resolution", "24", "--spp", "1",
         "--seed", "2"]


def test_render_with_a_lander_preset_writes_its_truth_per_pixel(variant, tmp_path, capsys):
    from landsight.hazard.lander import load_lander
    from landsight.hazard.truth import ground_truth
    from landsight.renderers.frame import read_frame
    from landsight.studies.config import build
    from landsight.studies.config.study import TerrainConfig

    out = tmp_path / "o"
    assert main(["render", *SMALL, "--lander", "apollo-lm", "--out", str(out)]) == 0, \
        capsys.readouterr().err
    frame = read_frame(out / "camera.exr")
    lander = load_lander("apollo-lm")
    assert frame.metadata["truth"]["lander"] == lander.to_dict()
    terrain = build.terrain(TerrainConfig(kind="rockfield", size_cells=64, seed=2))
    truth = ground_truth(terrain, lander)
    # nearest cell centre of every hit point, by brute force (procedural: no offset)
    world = frame.position_world_m
    g = truth.grid
    col = np.abs(world[..., 0, None] - g.x_centers_m).argmin(-1)
    row = np.abs(world[..., 1, None] - g.y_centers_m).argmin(-1)
    want = np.where(truth.unknown[row, col], np.nan, truth.safe[row, col].astype(float))
    want[~frame.valid] = np.nan
    # hits within 1e-4 m (about 100 float32 ulps) of a cell edge may round either way on
    # another CPU: compared where the cell is unambiguous
    clear = _clear_of_cell_edges(world, g)
    assert clear[frame.valid].mean() > 0.95  # a nadir view puts a row on x = 0, an edge
    np.testing.assert_array_equal(frame.truth_safe[clear], want.astype(np.float32)[clear])
    assert {0.0, 1.0} <= set(np.unique(frame.truth_safe[~np.isnan(frame.truth_safe)]))
    side = json.loads((out / "camera.json").read_text())
    from landsight.core.rng import derived_seed
    from landsight.studies.experiment.pipeline import sample_seed

    # the sampler's seed: the camera's stream of a one-sample study of seed 2
    assert {"truth_safe", "truth_hazard"} <= set(side["channels"])
    assert side["seed"] == derived_seed(sample_seed(2, {}), "sensor", "camera")


def _clear_of_cell_edges(world, grid, margin_m: float = 1e-4):
    """Pixels whose hit point lies more than ``margin_m`` from every cell edge (NaN: True)."""
    fx = (world[..., 0] - grid.x_centers_m[0]) / grid.cell_size_m + 0.5
    fy = (grid.y_centers_m[0] - world[..., 1]) / grid.cell_size_m + 0.5
    m = margin_m / grid.cell_size_m
    near = lambda f: np.abs(f - np.round(f)) <= m  # noqa: E731
    return ~(np.nan_to_num(near(fx)) | np.nan_to_num(near(fy))).astype(bool)


def test_render_always_writes_the_truth_of_the_default_lander(variant, tmp_path, capsys):
    """As in a study sample: without lander options the truth is the study's default
    lander's; the image itself does not depend on the lander."""
    from landsight.renderers.frame import read_frame
    from landsight.studies.config.study import LanderConfig

    out = tmp_path / "o"
    assert main(["render", *SMALL, "--out", str(out)]) == 0, capsys.readouterr().err
    frame = read_frame(out / "camera.exr")
    assert frame.truth_safe is not None and frame.metadata["truth"]["model"] == "contact"
    assert frame.metadata["truth"]["lander"] == LanderConfig().spec().to_dict()
    out2 = tmp_path / "t"
    assert main(["render", *SMALL, "--lander", "apollo-lm", "--out", str(out2)]) == 0
    other = read_frame(out2 / "camera.exr")
    assert other.metadata["truth"]["lander"] != frame.metadata["truth"]["lander"]
    np.testing.assert_array_equal(other.dn, frame.dn)  # the image itself is the same


def test_the_old_truth_channels_flag_is_refused_naming_the_lander_options(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["render", *SMALL, "--truth-channels", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--truth-channels" in err and "lander options" in err
    assert not out.exists()


def test_bad_lander_option_is_one_line_exit_2_nothing_written(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["render", *SMALL, "--tilt-limit", "95", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--tilt-limit" in err, err
    assert not out.exists()

"""``landsight select`` on hazard.exr and fused.exr files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landsight.fusion.fuse import fuse_maps
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main
from landsight.studies.products.mapfiles import write_fused_map, write_hazard_map


def _last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_select_on_hazard_exr(tmp_path, capsys):
    grid = GeoGrid(1000.0, 2000.0, 0.5, 20, 20)  # x 1000..1010, y 1990..2000
    v = np.full((20, 20), 255.0)
    v[8:12, 8:12] = 0.0  # a rock at the target
    path = write_hazard_map(tmp_path / "h.exr",
                            HazardMap(v, np.zeros((20, 20), bool), grid, "lidar"))
    rc = main(["select", "--hazard", str(path), "--target-x", "1005", "--target-y", "1995",
               "--plate-diameter", "2"])
    assert rc == 0
    site = _last_json(capsys)
    # the map's landable cells (its default decision: the SAFE class) are every cell but
    # the rock's; the T windows spanned the lander, so no footprint minimum is taken again:
    # the nearest cell centre off the rock (x, y in [1004, 1006] x [1994, 1996]), by brute force
    xs = 1000.25 + 0.5 * np.arange(20)
    ys = 2000 - 0.25 - 0.5 * np.arange(20)
    best = min((np.hypot(x - 1005, y - 1995), x, y) for y in ys for x in xs
               if not (1004 < x < 1006 and 1994 < y < 1996))
    assert site["divert_m"] == pytest.approx(best[0])
    assert site["certainty"] == 1.0 and site["hazard"] == 255.0
    assert {"x_m", "y_m", "hazard", "certainty", "divert_m", "landable"} <= set(site)
    assert not {"x", "y"} & set(site)  # one key per value: x_m, y_m only
    assert site["landable"] is True


def test_select_on_fused_exr_and_no_site(tmp_path, capsys):
    grid = GeoGrid(0.0, 2.0, 1.0, 2, 2)
    maps = [HazardMap(np.array([[255.0, 170.0], [170.0, 170.0]]), np.zeros((2, 2), bool), grid,
                      "camera"),
            HazardMap(np.full((2, 2), 255.0), np.array([[False, True], [True, True]]), grid,
                      "lidar")]
    fm = fuse_maps(maps, [0.9, 0.6])
    path = write_fused_map(tmp_path / "fused.exr", fm)
    # the fused decision's 1 m margin leaves no landable cell on a 1 m grid of one safe cell
    assert main(["select", "--hazard", str(path), "--target-x", "1.5", "--target-y", "0.5",
                 "--plate-diameter", "0"]) == 0
    assert _last_json(capsys)["meets_threshold"] is False
    assert main(["select", "--hazard", str(path), "--target-x", "1.5", "--target-y", "0.5",
                 "--plate-diameter", "0", "--margin", "0"]) == 0
    site = _last_json(capsys)
    assert (site["x_m"], site["y_m"]) == (0.5, 1.5)  # the only SAFE cell
    assert site["certainty"] == pytest.approx((0.9 + 0.6) / 2)
    assert site["divert_m"] == pytest.approx(np.sqrt(2.0))
    assert site["meets_threshold"] is True and site["hazard_class"] == "SAFE"
    # nothing certain enough: the best reachable site, flagged, unless --strict
    rc = main(["select", "--hazard", str(path), "--target-x", "1.5", "--target-y", "0.5",
               "--plate-diameter", "0", "--margin", "0", "--min-certainty", "0.9"])
    assert rc == 0
    best = _last_json(capsys)
    assert best["meets_threshold"] is False and best["shortfall"].startswith("all_uncertain")
    assert (best["x_m"], best["y_m"]) == (0.5, 1.5)
    rc = main(["select", "--hazard", str(path), "--target-x", "1.5", "--target-y", "0.5",
               "--plate-diameter", "0", "--margin", "0", "--min-certainty", "0.9",
               "--strict"])
    assert rc == 1
    err = _last_json(capsys)
    assert err["reason"] == "all_uncertain" and "certainty" in err["message"]
    assert err["min_certainty"] == 0.9


def test_select_bad_input_exits_2(tmp_path, capsys):
    assert main(["select", "--hazard", str(tmp_path / "none.exr"), "--target-x", "0",
                 "--target-y", "0"]) == 2
    path = write_hazard_map(tmp_path / "h.exr", HazardMap(
        np.full((2, 2), 255.0), np.zeros((2, 2), bool), GeoGrid(0, 2, 1, 2, 2)))
    assert main(["select", "--hazard", str(path), "--target-x", "0", "--target-y", "0",
                 "--min-certainty", "2"]) == 2
    assert "--min-certainty" in capsys.readouterr().err


def test_far_target_and_fused_map_without_certainty_exit_2(tmp_path, capsys):
    from landsight.core.exr import write_exr

    grid = GeoGrid(0.0, 10.0, 1.0, 10, 10)
    path = write_hazard_map(tmp_path / "hazard.exr",
                            HazardMap(np.full((10, 10), 255.0), np.zeros((10, 10), bool), grid))
    # on the body's map (1e9 m is not: refused by the range, tests/hostile), far off this one
    assert main(["select", "--hazard", str(path), "--target-x", "1e6", "--target-y", "0"]) == 2
    err = capsys.readouterr().err
    assert "--target-x: the target is 1e+06 m from the map" in err
    assert main(["select", "--hazard", str(path), "--target-x", "1e6", "--target-y", "0",
                 "--allow-far-target"]) == 0
    capsys.readouterr()
    # a fused map whose B channel was dropped is not taken as certainty 1
    bad = tmp_path / "fused.exr"
    write_exr(bad, {"H": np.full((10, 10), 255.0, np.float32),
                    "unknown": np.zeros((10, 10), np.float32)},
              {"grid": grid.to_dict(), "sensor": "fused"})
    assert main(["select", "--hazard", str(bad), "--target-x", "5", "--target-y", "5"]) == 2
    assert "without its certainty channel B" in capsys.readouterr().err

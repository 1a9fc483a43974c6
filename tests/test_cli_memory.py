"""In-range values that would exhaust memory are refused up front: one line, exit 2, the
estimate said, nothing written."""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import pytest

from landsight.core import exr
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main
from landsight.studies.products.mapfiles import write_hazard_map


@pytest.fixture
def small_machine(monkeypatch):
    """A machine with 8 GiB free, whatever this one has."""
    import psutil

    mem = namedtuple("mem", "available")
    monkeypatch.setattr(psutil, "virtual_memory", lambda: mem(8 * 2**30))


@pytest.mark.parametrize("argv,option", [
    (["render", "--terrain", "default", "--terrain-size", "16384"], "--terrain-size"),
    (["scan", "lidar", "--terrain", "flat", "--terrain-size", "16384"], "--terrain-size"),
    (["scan", "lidar", "--terrain", "flat", "--terrain-size", "64",
      "--map-cell-size", "1e-6"],
     "--map-cell-size"),
    (["truth", "--terrain", "flat", "--terrain-size", "8192"], "--terrain-size"),
])
def test_too_big_for_memory(tmp_path, capsys, small_machine, argv, option):
    out = tmp_path / "never"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{option}: " in err[0] and "GiB of memory are available" in err[0]
    assert not out.exists()


def test_select_footprint_and_fuse_cell_size(tmp_path, capsys, small_machine):
    grid = GeoGrid(0.0, 8.0, 1.0, 8, 8)
    write_hazard_map(tmp_path / "lidar.hazard.exr",
                     HazardMap(np.full((8, 8), 255.0), np.zeros((8, 8), bool), grid, "lidar"))
    h = tmp_path / "lidar.hazard.exr"
    assert main(["select", "--hazard", str(h), "--target-x", "4", "--target-y", "4",
                 "--plate-diameter", "100"]) == 2  # within a lander's plate range, not this map
    assert "--plate-diameter: 100 m is larger than the whole map" in capsys.readouterr().err
    out = tmp_path / "fused"
    assert main(["fuse", str(tmp_path), "--altitude", "100", "--grid-cell-size", "1e-5",
                 "--out", str(out)]) == 2
    assert "--grid-cell-size: a common grid" in capsys.readouterr().err and not out.exists()


def test_jitter_longer_than_the_image(tmp_path, capsys):
    out = tmp_path / "never"
    # within the rate's range (10 rad/s), but 4000 px of travel over a 1 s exposure
    assert main(["render", "--terrain", "flat", "--terrain-size", "64", "--resolution", "64",
                 "--exposure", "1", "--jitter-rate-mrad-s", "5000", "--out", str(out)]) == 2
    assert "--jitter-rate-mrad-s: blurs the line of sight over" in capsys.readouterr().err
    assert not out.exists()


def test_an_unwritable_out_is_one_line(tmp_path, capsys, monkeypatch):
    """A folder that cannot be written (read-only, full disk): one line, exit 2 (root
    writes anywhere, so the failure is injected where the first product is written)."""

    def refuse(path, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(exr, "write_exr", refuse)
    assert main(["truth", "--terrain", "flat", "--terrain-size", "32", "--out",
                 str(tmp_path / "ro")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Permission denied" in err[0] and "truth.exr" in err[0]

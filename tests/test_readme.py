"""The README's command chains run as written (a newcomer copies them)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _blocks(heading: str) -> str:
    """The first ``sh`` block after ``heading`` in README.md."""
    text = (ROOT / "README.md").read_text()
    start = text.index(heading)
    return re.search(r"```sh\n(.*?)```", text[start:], re.S).group(1)


def _run(block: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}"
                                f"{os.environ.get('PATH', '')}")
    return subprocess.run(["bash", "-euo", "pipefail", "-c", block], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def test_command_chain_runs_as_written(tmp_path):
    block = _blocks("## A command chain")
    done = _run(block, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    for f in ("out/chain/lidar/lidar_elevation.tif", "out/chain/hazard/hazard.exr",
              "out/chain/truth/truth.exr"):
        assert (tmp_path / f).is_file(), f


def test_real_dem_chain_runs_as_written(tmp_path, real_data):
    block = _blocks("### On a real DEM, from image to site")
    assert "../shared/data/real/" in block
    # the README names the data beside the checkout; the test runs in a scratch folder
    block = block.replace("../shared/data/real", str(real_data.resolve()))
    done = _run(block, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    import rasterio

    lines = [json.loads(t) for t in done.stdout.splitlines() if t.startswith("{")]
    site = lines[-1]
    fused = next(d for d in lines if "fused" in d)
    assert sorted(fused["sensors"]) == ["camera", "lidar", "radar"]  # fuse took all three
    with rasterio.open(real_data / "mars_gale_1m" / "dem.tif") as dem, \
            rasterio.open(tmp_path / "out/gale/fused/fused.tif") as fused:
        assert fused.crs == dem.crs
        x0, y0, x1, y1 = dem.bounds
        assert x0 < site["x_m"] < x1 and y0 < site["y_m"] < y1  # on the DEM, world metres
    assert (tmp_path / "out/gale/camera/camera_ortho.tif").is_file()
    assert (tmp_path / "out/gale/hazard/hazard_camera.exr").is_file()

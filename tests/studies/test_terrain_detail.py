"""The sub-DEM detail keys in a study and on the command line: ``terrain.rock_abundance``,
``terrain.crater_density_per_km2``, ``terrain.detail_cell_size_m`` and their options."""

from __future__ import annotations

import json

import numpy as np
import pytest
import rasterio
from affine import Affine

from landsight.core.errors import InputError
from landsight.studies.cli import main
from landsight.studies.config import build
from landsight.studies.config.study import TerrainConfig, parse_study
from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.runner import run_study_inline
from landsight.studies.experiment.world import WorldConfig

ORIGIN = (612_000.0, 4_012_000.0)


def _dem(path, n=64, cell=1.0):
    """A gentle real-looking DEM (UTM frame), 1 m posts."""
    yy, xx = np.mgrid[0:n, 0:n]
    z = 1500.0 + 0.5 * np.sin(xx / 9.0) * np.cos(yy / 7.0)
    with rasterio.open(path, "w", driver="GTiff", width=n, height=n, count=1,
                       dtype="float32", crs="EPSG:32633", nodata=-32767.0,
                       transform=Affine(cell, 0, ORIGIN[0], 0, -cell, ORIGIN[1])) as ds:
        ds.write(z.astype(np.float32), 1)
    return path


def _study(**terrain):
    return parse_study({"schema_version": 1, "name": "detail", "terrain": terrain})


def test_study_keys_build_a_dem_with_rocks(tmp_path):
    dem = str(_dem(tmp_path / "dem.tif"))
    cfg = _study(dem=dem, seed=3, rock_abundance=0.25, detail_cell_size_m=0.25)
    t = build.terrain(cfg.terrain)
    assert t.grid.cell_size_m == 0.25 and t.shape == (256, 256) and len(t.rocks) > 50
    assert t.metadata["detail"]["rocks"]["k"] == 0.25 and t.metadata["detail"]["seed"] == 3
    plain = build.terrain(_study(dem=dem).terrain)
    assert len(plain.rocks) == 0 and plain.shape == (64, 64)
    # the world memo tells them apart (a world is rebuilt for each abundance)
    other = _study(dem=dem, seed=3, rock_abundance=0.1, detail_cell_size_m=0.25)
    assert WorldConfig.of(cfg) != WorldConfig.of(other)
    assert WorldConfig.of(cfg) == WorldConfig.of(_study(dem=dem, seed=3, rock_abundance=0.25,
                                                        detail_cell_size_m=0.25))


def test_study_keys_on_a_procedural_kind():
    t = build.terrain(TerrainConfig(kind="flat", size_cells=128, rock_abundance=0.3,
                                    crater_density_per_km2=4000))
    assert len(t.rocks) > 0 and len(t.craters) > 0
    assert len(build.terrain(TerrainConfig(kind="rockfield", size_cells=64,
                                           rock_abundance=0)).rocks) == 0


@pytest.mark.parametrize(("terrain", "message"), [
    ({"rock_abundance": 2}, "terrain.rock_abundance: must be in [0, 0.4], got 2"),
    ({"rock_abundance": 0.001}, "terrain.rock_abundance: must be 0 (no rocks) or in "
                                "[0.01, 0.4]"),
    ({"crater_density_per_km2": -5.0}, "terrain.crater_density_per_km2: must be in [0, 320000]"),
    ({"detail_cell_size_m": 0.25}, "terrain.detail_cell_size_m: refines a real DEM"),
])
def test_bad_study_keys_are_one_line(terrain, message):
    with pytest.raises(InputError) as err:
        _study(**terrain)
    assert str(err.value).startswith(message)


def test_a_bad_detail_cell_names_the_key(tmp_path):
    cfg = _study(dem=str(_dem(tmp_path / "dem.tif")), detail_cell_size_m=0.3)
    with pytest.raises(InputError, match="whole number of times") as err:
        build.terrain(cfg.terrain)
    assert err.value.field == "terrain.detail_cell_size_m"


def test_a_bad_detail_cell_is_refused_when_the_study_loads(tmp_path):
    _dem(tmp_path / "dem.tif")
    (tmp_path / "s.toml").write_text(STUDY.replace("detail_cell_size_m = 0.5",
                                                   "detail_cell_size_m = 0.3"))
    with pytest.raises(InputError, match="1 m cell a whole number of times") as err:
        load_study(tmp_path / "s.toml")  # from the DEM's header, before any sample runs
    assert err.value.field == "terrain.detail_cell_size_m"
    (tmp_path / "s.toml").write_text(STUDY)
    assert load_study(tmp_path / "s.toml").terrain.detail_cell_size_m == 0.5


STUDY = """schema_version = 1
name = "dem-rocks"
seed = 1
suite = ["lidar"]
[terrain]
dem = "dem.tif"
detail_cell_size_m = 0.5
[spacecraft]
altitude_m = 60.0
[sensors.lidar]
beams = 24
subrays = 4
fov_deg = 30.0
[sweep]
"terrain.rock_abundance" = [0.0, 0.3]
"""


def test_a_study_sweeps_the_rock_abundance_on_a_dem(tmp_path, variant):
    _dem(tmp_path / "dem.tif")
    (tmp_path / "study.toml").write_text(STUDY)
    summary = run_study_inline(load_study(tmp_path / "study.toml"), tmp_path / "out",
                               threads=2)
    assert summary.done == 2, summary.failures
    safe = {}
    for record in (tmp_path / "out" / "samples").glob("*/record.json"):
        data = json.loads(record.read_text())
        k = data["config"]["terrain"]["rock_abundance"]
        with rasterio.open(record.parent / "truth.tif") as ds:
            truth = ds.read(1)
        safe[k] = float(np.mean(truth == 255))
    assert set(safe) == {0.0, 0.3}
    assert safe[0.3] < safe[0.0]  # the rocks the study added are hazards in its truth


def test_cli_options_fill_the_keys(tmp_path, capsys):
    dem = _dem(tmp_path / "dem.tif")
    outs = {}
    for k in ("0", "0.3"):
        out = tmp_path / f"truth{k}"
        assert main(["truth", "--dem", str(dem), "--rock-abundance", k, "--detail-cell-size",
                     "0.5", "--seed", "2", "--out", str(out)]) == 0
        outs[k] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert outs["0"]["cell_size_m"] == 0.5 and outs["0"]["rows"] == 128
    assert outs["0.3"]["safe_fraction"] < outs["0"]["safe_fraction"]


@pytest.mark.parametrize(("extra", "message"), [
    (["--rock-abundance", "2"], "--rock-abundance: must be in [0, 0.4], got 2"),
    (["--crater-density", "-1"], "--crater-density: must be in [0, 320000]"),
    (["--detail-cell-size", "0.3"], "--detail-cell-size: must divide the DEM's 1 m cell"),
    (["--crater-density", "1e10"], "--crater-density: must be in [0, 320000]"),
])
def test_bad_options_are_one_line_exit_2(tmp_path, capsys, extra, message):
    out = tmp_path / "never"
    dem = _dem(tmp_path / "dem.tif")
    assert main(["truth", "--dem", str(dem), *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_detail_cell_on_a_procedural_terrain_is_refused(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["render", "--terrain", "flat", "--terrain-size", "32", "--detail-cell-size",
                 "0.25", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--detail-cell-size: refines a real DEM" in err[0]


"""CLI conventions: ``--version``, ``scan``'s default map cell, ``hazard``'s window warning,
and the report's 3-D view from a relative study path."""

from __future__ import annotations

import importlib.metadata

import pytest

from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main


def test_version_prints_the_distribution_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"landsight {importlib.metadata.version('landsight')}\n"


def test_elevation_cell_is_the_beam_spacing_or_the_terrain_cell():
    from landsight.studies.sensors.beam import elevation_cell_m

    # 96 beams over 45 deg at 150 m: 2 * 150 * tan(22.5 deg) / 96 = 1.294 m on the ground
    assert elevation_cell_m(0.5, 150.0, 45.0, 96) == pytest.approx(1.2944, abs=1e-4)
    assert elevation_cell_m(4.0, 150.0, 45.0, 96) == 4.0


def test_scan_default_cell_follows_the_beams(variant, tmp_path, capsys):
    from landsight.studies.products.mapfiles import read_elevation_map

    argv = ["scan", "lidar", "--terrain", "flat", "--terrain-size", "320",
            "--terrain-cell-size", "0.5", "--altitude", "150", "--beams", "96",
            "--fov-deg", "45", "--subrays", "2", "--noise-m", "0"]
    assert main([*argv, "--out", str(tmp_path / "auto")]) == 0
    assert "1.29 m cells" in capsys.readouterr().out
    _, unknown, grid = read_elevation_map(tmp_path / "auto" / "lidar_elevation.tif")
    assert grid.cell_size_m == pytest.approx(1.2944, abs=1e-3)
    assert (~unknown).mean() > 0.8
    # an explicit cell still wins: at 0.5 m most cells hold no point
    assert main([*argv, "--map-cell-size", "0.5", "--out", str(tmp_path / "fine")]) == 0
    _, unknown, grid = read_elevation_map(tmp_path / "fine" / "lidar_elevation.tif")
    assert grid.cell_size_m == 0.5 and (~unknown).mean() < 0.25


def _plane_dem(tmp_path, cell_m: float):
    grid = GeoGrid(0.0, 0.0, cell_m, 40, 40)
    x, _ = grid.meshgrid()
    return save_geotiff(tmp_path / f"dem_{cell_m:g}.tif", 0.02 * x, grid)


@pytest.mark.parametrize(("cell_m", "warned"), [(0.5, False), (2.0, True)])
def test_hazard_warns_when_the_window_outgrows_the_footprint(tmp_path, capsys, cell_m, warned):
    dem = _plane_dem(tmp_path, cell_m)
    assert main(["hazard", "--dem", str(dem), "--plate-diameter", "3.4",
                 "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    if warned:  # 3.4 m at 2 m cells: at least 3 cells, 6 m
        assert err.count("\n") == 1 and err.startswith("landsight hazard: warning: ")
        assert "6 m" in err and "3.4 m lander footprint" in err
    else:
        assert err == ""


def test_report_of_a_relative_study_path_has_its_3d_view(tmp_path, monkeypatch, tiny_study):
    from landsight.studies.config.study_file import load_study
    from landsight.studies.experiment.runner import run_study_inline

    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(tiny_study(name="tiny-relative"))
    summary = run_study_inline(load_study(tmp_path / "tiny.toml"), "study", threads=2)
    assert summary.done == 2, summary.failures
    assert main(["report", "study"]) == 0
    page = (tmp_path / "study" / "report.html").read_text()
    assert "FileNotFoundError" not in page and "No such file" not in page
    if not list((tmp_path / "study" / "report").glob("view3d_*.png")):  # no GL here
        assert "could not be rendered" in page
    assert list((tmp_path / "study" / "report").glob("view3d_*.csv"))


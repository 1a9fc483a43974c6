"""Messages that name the right option, and options that are not silently ignored.

Each case is one command line whose one-line error (exit 2) must blame what the user
actually gave: a folder is not "missing", a lander file's value is not an option that
was never typed, a fused map's missing channel is the one that is missing, and so on.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

from landsight.core.exr import write_exr
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main


@pytest.fixture
def dem(tmp_path) -> Path:
    grid = GeoGrid(0.0, 0.0, 0.5, 24, 24)
    x, _ = grid.meshgrid()
    return save_geotiff(tmp_path / "dem.tif", 0.01 * x, grid)


def _error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err  # one line
    return err[0]


def test_a_folder_is_not_called_missing(tmp_path, dem, capsys):
    folder = tmp_path / "afolder"
    folder.mkdir()
    assert main(["truth", "--dem", str(folder), "--out", str(tmp_path / "o")]) == 2
    assert "is a folder, not a DEM file" in _error(capsys)
    assert main(["hazard", "--dem", str(dem), "--image", str(folder),
                 "--out", str(tmp_path / "o")]) == 2
    assert "--image: " in (e := _error(capsys)) and "is a folder, not an image" in e


def test_a_lander_file_value_names_the_file_not_an_option(tmp_path, dem, capsys):
    bad = tmp_path / "mine.toml"
    bad.write_text("footprint_m = -3\n")
    assert main(["truth", "--dem", str(dem), "--lander", str(bad),
                 "--out", str(tmp_path / "o")]) == 2
    err = _error(capsys)
    assert "--lander: " in err and "footprint_m" in err and "--plate-diameter" not in err
    # an option that is given keeps its own name
    assert main(["truth", "--dem", str(dem), "--plate-diameter", "-3",
                 "--out", str(tmp_path / "o")]) == 2
    assert "--plate-diameter: " in _error(capsys)


def test_terrain_seed_errors_name_terrain_seed(tmp_path, capsys):
    assert main(["scan", "lidar", "--terrain", "flat", "--terrain-seed", "-1",
                 "--out", str(tmp_path / "o")]) == 2
    err = _error(capsys)
    assert "--terrain-seed: " in err and "--seed:" not in err


def test_a_fused_map_without_h_is_called_so(tmp_path, capsys):
    grid = GeoGrid(0.0, 0.0, 1.0, 10, 10)
    bad = tmp_path / "fused.exr"
    write_exr(bad, {"B": np.ones((10, 10), np.float32),
                    "unknown": np.zeros((10, 10), np.float32)},
              {"grid": grid.to_dict(), "sensor": "fused"})
    assert main(["select", "--hazard", str(bad), "--target-x", "5", "--target-y", "5"]) == 2
    err = _error(capsys)
    assert "without its hazard channel H" in err and "certainty channel B" not in err


@pytest.mark.parametrize("extra, named", [
    (["--camera-rules", "x.toml"], ("--camera-rules", "--image")),
    (["--altitude", "100"], ("--altitude", "--sensor")),
])
def test_options_that_would_be_ignored_are_refused(tmp_path, dem, capsys, extra, named):
    out = tmp_path / "o"
    assert main(["hazard", "--dem", str(dem), *extra, "--out", str(out)]) == 2
    err = _error(capsys)
    assert err.startswith(f"landsight hazard: error: {named[0]}: ") and named[1] in err
    assert not out.exists()


def test_quiet_before_and_verbose_after_the_command_is_refused(tmp_path, dem, capsys):
    out = tmp_path / "o"
    assert main(["-q", "hazard", "--dem", str(dem), "--out", str(out), "-v"]) == 2
    err = _error(capsys)
    assert "-q" in err and "-v" in err and not out.exists()
    assert main(["-v", "hazard", "--dem", str(dem), "--out", str(out), "-q"]) == 2
    _error(capsys)


def test_a_dangling_out_symlink_is_named(tmp_path, dem, capsys):
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "nowhere" / "deeper")
    assert main(["hazard", "--dem", str(dem), "--out", str(link)]) == 2
    err = _error(capsys)
    assert "--out: " in err and "symlink" in err and "does not exist" in err


@pytest.mark.skipif(not sys.platform.startswith("linux") or not os.path.isdir("/proc"),
                    reason="needs /proc (a folder no file can be made in, even by root)")
def test_calibrate_refuses_an_unwritable_out_before_any_work(capsys):
    import time

    t0 = time.perf_counter()
    assert main(["calibrate", "--quick", "--out", "/proc/landsight-test.toml"]) == 2
    assert time.perf_counter() - t0 < 10.0  # refused up front, not after the scans
    assert "--out: " in (e := _error(capsys)) and "not writable" in e


# --- landsight run: refused at load, before --out is touched ---------------------------


def _tiny(tmp_path, tiny_study, extra: str = "") -> Path:
    study = tmp_path / "tiny.toml"
    text = tiny_study(sweep='"sun.elevation_deg" = [30.0]')
    study.write_text(text.replace("[sweep]", f"{extra}[sweep]", 1) if extra else text)
    return study


@pytest.mark.parametrize("section, key", [
    ('[rules]\nlidar = "{bad}"\n', "rules.lidar"),
    ('[rules]\ncamera = "no-such-rule-base"\n', "rules.camera"),
])
def test_run_refuses_a_bad_rule_base_at_load(tmp_path, tiny_study, capsys, section, key):
    bad = tmp_path / "bad.toml"
    bad.write_text("footprint_m = 3\n")  # TOML, but no rule base
    study = _tiny(tmp_path, tiny_study, section.format(bad=bad))
    out = tmp_path / "s"
    assert main(["run", str(study), "--out", str(out), "--workers", "1",
                 "--no-progress"]) == 2
    assert f"landsight run: error: {key}: " in _error(capsys)
    assert not out.exists()


@pytest.mark.parametrize("make", ["junk", "folder"])
def test_run_refuses_an_unreadable_dem_at_load(tmp_path, tiny_study, capsys, make):
    dem = tmp_path / "dem.tif"
    if make == "junk":
        dem.write_text("not a raster")
    else:
        dem.mkdir()
    study = tmp_path / "dem.toml"
    study.write_text(f'name = "d"\n[terrain]\ndem = "{dem}"\n')
    out = tmp_path / "s"
    assert main(["run", str(study), "--out", str(out), "--no-progress"]) == 2
    err = _error(capsys)
    assert err.startswith("landsight run: error: terrain.dem: ") and "--dem" not in err
    assert not out.exists()


def test_unreachable_scheduler_leaves_out_as_it_was(tmp_path, tiny_study, capsys,
                                                    monkeypatch):
    from landsight.core.errors import InputError
    from landsight.studies.experiment import runner

    def unreachable(scheduler, workers, n_tasks):
        if scheduler:
            raise InputError("--scheduler", f"cannot reach Dask scheduler {scheduler}")
        raise AssertionError("a local cluster was started")

    monkeypatch.setattr(runner, "_make_client", unreachable)
    out = tmp_path / "s"
    out.mkdir()  # another study's files, which --replace would delete
    (out / "study.json").write_text('{"config_hash": "another", "samples": []}')
    (out / "manifest.csv").write_text("sample_id\n")
    before = sorted(p.name for p in out.iterdir())
    assert main(["run", str(_tiny(tmp_path, tiny_study)), "--out", str(out), "--replace",
                 "--scheduler", "tcp://127.0.0.1:1", "--no-progress"]) == 2
    assert "--scheduler: cannot reach" in _error(capsys)
    assert sorted(p.name for p in out.iterdir()) == before


def test_worker_warnings_are_one_line_and_silenced_by_quiet(tmp_path, tiny_study, capfd):
    # 1 m cells hold 1 % of a k = 0.3 rock population: the sample warns, in a Dask worker
    study = tmp_path / "w.toml"
    study.write_text(tiny_study(sweep='"sun.elevation_deg" = [30.0]').replace(
        "cell_size_m = 0.5", "cell_size_m = 1.0\nrock_abundance = 0.3", 1))
    argv = ["run", str(study), "--workers", "1", "--no-progress"]
    # a real process: the workers' own stderr is what leaked (source lines and all)
    import subprocess

    proc = subprocess.run([sys.executable, "-m", "landsight.studies", "-q", *argv, "--out",
                           str(tmp_path / "q")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    err = proc.stderr
    assert "rock abundance" not in err and "Warning" not in err and ".py:" not in err
    assert main([*argv, "--out", str(tmp_path / "v")]) == 0
    lines = [t for t in capfd.readouterr().err.splitlines() if "rock abundance" in t]
    assert len(lines) == 1 and lines[0].startswith("landsight run: warning: rock abundance")

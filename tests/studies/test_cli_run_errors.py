"""``landsight run`` and ``select`` refuse bad options up front: one line, exit 2, nothing
created."""

from __future__ import annotations

from pathlib import Path

import pytest

from landsight.studies.cli import main

DEMO = Path(__file__).resolve().parents[2] / "studies" / "configs" / "demo.toml"


@pytest.mark.parametrize("extra,message", [
    (["--scheduler", "not a url"], "--scheduler: not a Dask scheduler address"),
    (["--workers", "0"], "--workers: must be in [1, 4096]"),
])
def test_run_refuses_bad_options(tmp_path, capsys, extra, message):
    out = tmp_path / "study"
    assert main(["run", str(DEMO), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not out.exists()


def test_run_refuses_an_unknown_variant(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["--variant", "bogus", "run", str(DEMO), "--out", str(out)]) == 2
    assert "--variant: must be one of" in capsys.readouterr().err
    assert not out.exists()


def test_select_infinite_target(tmp_path, capsys):
    import numpy as np

    from landsight.hazard.maps import HazardMap
    from landsight.scenes.grid import GeoGrid
    from landsight.studies.products.mapfiles import write_hazard_map

    path = write_hazard_map(tmp_path / "h.exr", HazardMap(
        np.full((4, 4), 255.0), np.zeros((4, 4), bool), GeoGrid(0.0, 4.0, 1.0, 4, 4)))
    assert main(["select", "--hazard", str(path), "--target-x", "inf", "--target-y", "0"]) == 2
    assert "--target-x: must be a finite number" in capsys.readouterr().err


def test_threads_option_is_checked(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["--threads", "0", "run", str(DEMO), "--out", str(out)]) == 2
    assert "--threads: must be in [1, 4096]" in capsys.readouterr().err
    assert main(["--threads", "2", "run", str(DEMO), "--out", str(out)]) == 2
    assert "--threads: has no effect on run" in capsys.readouterr().err
    assert not out.exists()


def test_run_refuses_an_empty_study_file(tmp_path, capsys):
    study, out = tmp_path / "empty.toml", tmp_path / "study"
    study.write_text("# nothing configured yet\n")
    assert main(["run", str(study), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "study file is empty" in err[0]
    assert not out.exists()

"""Issue 25 point 3: a command that senses is a one-sample study.

``landsight render`` and ``landsight scan lidar|radar`` with some options, and a study TOML
with the same settings run by the study runner, write bit-identical products under the
same file names (the sensors' declared products, :mod:`landsight.studies.sensors`).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from landsight.studies.cli import main
from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.runner import run_study_inline

#: One small world for every case: 64 x 64 cells of 0.5 m, seeds not the defaults.
TERRAIN_TOML = """
seed = 7
[terrain]
kind = "rockfield"
size_cells = 64
seed = 3
[spacecraft]
altitude_m = 60.0
roll_deg = 2.0
"""
TERRAIN_ARGS = ["--terrain", "rockfield", "--terrain-size", "64", "--terrain-seed", "3",
                "--seed", "7", "--altitude", "60", "--roll", "2", "--threads", "1"]

CASES = {
    "render": (["render", "--resolution", "40", "--spp", "2", "--sun-elevation", "25",
                "--plate-diameter", "2.5"],
               """suite = ["camera"]
[lander]
footprint_m = 2.5
[sun]
elevation_deg = 25.0
[sensors.camera]
resolution_px = 40
spp = 2
""", ["camera.exr", "camera.png", "camera_hazard.exr", "camera.json"]),
    "scan lidar": (["scan", "lidar", "--beams", "24x20", "--subrays", "2", "--noise-m",
                    "0.05", "--reducer", "max"],
                   """suite = ["lidar"]
[sensors.lidar]
beams = [24, 20]
subrays = 2
noise_m = 0.05
reducer = "max"
""", ["lidar.exr", "lidar_elevation.tif", "lidar_hazard.exr"]),
    "scan radar": (["scan", "radar", "--beams", "6", "--fill-holes"],
                   """suite = ["radar"]
[sensors.radar]
beams = 6
fill_holes = true
""", ["radar.exr", "radar_elevation.tif", "radar_hazard.exr"]),
}


def _sample_folder(out: Path) -> Path:
    (folder,) = [p for p in (out / "samples").iterdir() if p.is_dir()]
    return folder


@pytest.mark.parametrize("case", list(CASES))
def test_a_command_writes_the_files_of_a_one_sample_study_bit_for_bit(case, tmp_path,
                                                                      capsys):
    argv, toml, files = CASES[case]
    assert main([*argv, *TERRAIN_ARGS, "--out", str(tmp_path / "cmd")]) == 0, \
        capsys.readouterr().err
    # the study's top-level keys first (TOML tables last)
    head, _, tables = toml.partition("\n[")
    (tmp_path / "study.toml").write_text(head + TERRAIN_TOML + "\n[" + tables)
    summary = run_study_inline(load_study(tmp_path / "study.toml"), tmp_path / "study",
                               threads=1)
    assert (summary.done, summary.failed) == (1, 0)
    sample = _sample_folder(tmp_path / "study")
    written = sorted(p.name for p in (tmp_path / "cmd").iterdir())
    assert written == sorted(files)  # the sensor's products, nothing else
    for name in files:
        assert (tmp_path / "cmd" / name).read_bytes() == (sample / name).read_bytes(), name


def test_a_command_and_a_study_differ_when_a_setting_differs(tmp_path, capsys):
    """The comparison above can fail: another --seed gives another lidar file."""
    argv, toml, _ = CASES["scan lidar"]
    assert main([*argv, *TERRAIN_ARGS, "--out", str(tmp_path / "cmd")]) == 0
    head, _, tables = toml.partition("\n[")
    (tmp_path / "study.toml").write_text(head + TERRAIN_TOML.replace("seed = 7", "seed = 8", 1)
                                         + "\n[" + tables)
    run_study_inline(load_study(tmp_path / "study.toml"), tmp_path / "study", threads=1)
    sample = _sample_folder(tmp_path / "study")
    assert (tmp_path / "cmd" / "lidar.exr").read_bytes() != (sample / "lidar.exr").read_bytes()

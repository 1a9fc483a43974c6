"""The example sensor plugin (``examples/sensor_plugin``): installed into the venv, its
sensor ``lidar_lr`` runs in a study suite and fuses with ``landsight fuse`` like the
built-ins, through the same writer and the plugin's own section and certainty rules."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

#: it changes the venv every other test sees: `make test` runs it alone, after the rest
pytestmark = pytest.mark.venv_install

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = ROOT / "examples" / "sensor_plugin"
DIST = "landsight-lidar-lr"

STUDY = """name = "plugin"
seed = 2
suite = ["camera", "lidar_lr"]
[terrain]
kind = "rockfield"
size_cells = 96
cell_size_m = 0.5
[spacecraft]
altitude_m = 150.0
[sensors.camera]
resolution_px = 48
spp = 2
[sensors.lidar_lr]
beams = 24
subrays = 2
[sweep]
suite = [["camera", "lidar"], ["camera", "lidar_lr"]]
"""


def _pip(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pip", *args], capture_output=True,
                          text=True, timeout=300)


@pytest.fixture(scope="module")
def plugin_installed(tmp_path_factory):
    # built from a copy: the build leaves nothing in the repository's tree
    src = tmp_path_factory.mktemp("plugin") / "sensor_plugin"
    shutil.copytree(PLUGIN, src, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    proc = _pip("install", "-q", "--no-deps", "--no-build-isolation", str(src))
    assert proc.returncode == 0, proc.stderr[-2000:]
    from landsight.studies.config.sensor_plugins import plugin_sensor_classes

    plugin_sensor_classes.cache_clear()  # this process looks for plugins again
    try:
        yield
    finally:  # the venv is left as it was
        _pip("uninstall", "-y", "-q", DIST)
        plugin_sensor_classes.cache_clear()


def _landsight(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "landsight.studies", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_the_plugin_sensor_runs_in_a_study_and_in_fuse(plugin_installed, variant, tmp_path):
    from landsight.studies.config.provenance import input_file_digests
    from landsight.studies.config.study_file import load_study
    from landsight.studies.products.mapfiles import read_fused_map

    (tmp_path / "study.toml").write_text(STUDY)
    # the plugin's rule file is part of the study's identity (a changed file never resumes)
    digests = input_file_digests(load_study(tmp_path / "study.toml"))
    assert any(k.endswith("landsight_lidar_lr/certainty.toml") for k in digests), digests
    run = _landsight("run", "study.toml", "--out", "out", "--workers", "1", "--no-progress",
                     cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    paths = sorted((tmp_path / "out").glob("samples/*/record.json"))
    records = {tuple(r["config"]["suite"]): r for r in (json.loads(p.read_text()) for p in paths)}
    assert set(records) == {("camera", "lidar"), ("camera", "lidar_lr")}
    rec = records[("camera", "lidar_lr")]
    # the plugin's section: its own defaults (fov 8 deg, noise 0.08 m) under the study's keys
    section = rec["config"]["sensors"]["lidar_lr"]
    assert section["fov_deg"] == 8.0 and section["noise_m"] == 0.08 and section["beams"] == 24
    assert {"lidar_lr", "fused"} <= set(rec["metrics"])
    sdir = next(p.parent for p in (tmp_path / "out").glob("samples/*/record.json")
                if json.loads(p.read_text())["config"]["suite"] == ["camera", "lidar_lr"])
    for name in ("lidar_lr.exr", "lidar_lr_elevation.tif", "lidar_lr_hazard.exr"):
        assert (sdir / name).is_file(), name
    own = read_fused_map(sdir / "fused.exr")
    assert "lidar_lr" in own.sensors
    # its certainty rules are the plugin's file (the rule set's own name), not fusion/rules/
    assert own.metadata["certainty_rules"] == {"camera": "camera", "lidar_lr": "lidar_lr"}
    # the manifest has the plugin's columns
    header = (tmp_path / "out" / "manifest.csv").read_text().splitlines()[0].split(",")
    assert "lidar_lr.landable_precision" in header
    # landsight fuse of the sample folder finds the plugin's rules and equals the sample's
    fuse = _landsight("fuse", str(sdir), "--out", "refused", cwd=tmp_path)
    assert fuse.returncode == 0, fuse.stderr[-3000:]
    again = read_fused_map(tmp_path / "refused" / "fused.exr")
    assert again.sensors == own.sensors
    assert np.array_equal(again.hazard.value, own.hazard.value, equal_nan=True)
    assert np.array_equal(again.certainty, own.certainty, equal_nan=True)
    # the report's provenance lists the plugin's rule files beside the built-ins'
    from landsight.studies.report.html import scoring_rows
    from landsight.studies.report.results import load_results

    rows = dict(scoring_rows(load_results(tmp_path / "out")))
    assert "lidar_lr: table1 (" in rows["terrain rule bases (calibrated files)"]
    certainty = rows["certainty rules"]
    assert "landsight_lidar_lr/certainty.toml, sha256" in certainty and "camera (" in certainty


def test_an_unknown_sensor_without_the_plugin_is_one_line(tmp_path):
    (tmp_path / "study.toml").write_text(STUDY.replace("lidar_lr", "lidar_xx"))
    run = _landsight("run", "study.toml", "--out", "out", cwd=tmp_path)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert "sensors.lidar_xx: no such sensor" in lines[0] or "no sensor 'lidar_xx'" in lines[0]
    assert not (tmp_path / "out").exists()

"""A live run's folder is sacred (issue: reliability, second pass, points 1-3):
``--replace`` never deletes a folder a live run holds, deletes only what the old study
wrote, and ``report``/``compare`` refuse samples that are not their study's."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time

import pandas as pd

from landsight.studies.cli import main
from landsight.studies.products.store import LOCK_FILE


def _env() -> dict:
    return {**os.environ, "PYTHONUNBUFFERED": "1"}


def _run(study, out, *extra) -> int:
    return main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress",
                 *extra])


def test_replace_refuses_a_live_run_and_the_run_finishes_intact(tmp_path, capsys, tiny_study):
    elevations = [10.0 + 5.0 * k for k in range(12)]
    a = tmp_path / "a.toml"
    a.write_text(tiny_study(name="a", sweep=f'"sun.elevation_deg" = {elevations}'))
    b = tmp_path / "b.toml"
    b.write_text(tiny_study(name="b"))
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "landsight.studies", "run", str(a), "--out",
                             str(out), "--workers", "1", "--no-progress"], env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (out / LOCK_FILE).is_file() or \
            not (out / "study.json").is_file():
        time.sleep(0.02)
    assert proc.poll() is None, "the first run ended before the test could race it"
    for extra in ((), ("--wait",)):
        assert _run(b, out, "--replace", *extra) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "error: --replace: another landsight run" in err[0]
        assert f"PID {proc.pid} on {socket.gethostname()}" in err[0]
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr[-2000:]
    assert json.loads((out / "study.json").read_text())["name"] == "a"
    manifest = pd.read_csv(out / "manifest.csv")
    assert len(manifest) == len(elevations) and set(manifest["status"]) == {"done"}
    assert not (out / LOCK_FILE).exists()


def test_a_stale_lock_is_taken_over_by_replace(tmp_path, capsys, tiny_study):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(tiny_study(name="a"))
    b.write_text(tiny_study(name="b"))
    out = tmp_path / "o"
    assert _run(a, out) == 0
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / LOCK_FILE).write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname()}))
    assert _run(b, out, "--replace") == 0
    assert "removed the other study" in capsys.readouterr().out
    assert json.loads((out / "study.json").read_text())["name"] == "b"


def test_replace_never_deletes_user_files_inside_the_old_study(tmp_path, capsys, tiny_study):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(tiny_study(name="a"))
    b.write_text(tiny_study(name="b"))
    out = tmp_path / "o"
    assert _run(a, out) == 0
    assert main(["report", str(out), "--no-3d"]) == 0
    sample = sorted((out / "samples").iterdir())[0]
    mine = {sample / "notes.txt": "mine", out / "report" / "my_fig.png": "png"}
    for f, text in mine.items():
        f.write_text(text)
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    capsys.readouterr()
    assert _run(b, out, "--replace") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "notes.txt" in err[0] and "report/my_fig.png" in err[0]
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before  # nothing deleted
    # without them, the old study's files go, and only those
    shutil.move(sample / "notes.txt", tmp_path / "notes.txt")
    (out / "report" / "my_fig.png").unlink()
    assert _run(b, out, "--replace") == 0
    assert json.loads((out / "study.json").read_text())["name"] == "b"
    assert not (out / "report").exists() and not (out / "report.html").exists()


def test_report_and_compare_refuse_a_sample_of_another_study(tmp_path, capsys, tiny_study):
    a, c = tmp_path / "a.toml", tmp_path / "c.toml"
    a.write_text(tiny_study(name="a", sweep='"suite" = [["camera", "lidar"], ["lidar"]]'))
    # the same sweep (same sample ids), another base config
    c.write_text(tiny_study(name="c", sweep='"suite" = [["camera", "lidar"], ["lidar"]]')
                 .replace("seed = ", "seed = 9\n# was: seed = ", 1))
    out_a, out_c = tmp_path / "oa", tmp_path / "oc"
    assert _run(a, out_a) == 0 and _run(c, out_c) == 0
    victim = sorted((out_a / "samples").iterdir())[0]
    shutil.rmtree(victim)
    shutil.copytree(out_c / "samples" / victim.name, victim)
    capsys.readouterr()
    for argv in (["report", str(out_a), "--no-3d"], ["compare", str(out_a)]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and victim.name in err[0] and "does not belong" in err[0]


def test_a_study_json_that_is_not_a_study_is_one_line(tmp_path, capsys, tiny_study):
    a = tmp_path / "a.toml"
    a.write_text(tiny_study(name="a"))
    for text in ("[1, 2, 3]", "not json", '{"config_hash": 3}'):
        out = tmp_path / f"o{len(text)}"
        out.mkdir()
        (out / "study.json").write_text(text)
        for argv in (["run", str(a), "--out", str(out), "--no-progress"],
                     ["run", str(a), "--out", str(out), "--no-progress", "--replace"],
                     ["report", str(out)], ["compare", str(out)]):
            assert main(argv) == 2, argv
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and "study" in err[0], (argv, err)
        assert (out / "study.json").read_text() == text

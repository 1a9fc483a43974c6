"""The study runner end to end: real Dask (LocalCluster and a scheduler + 2 workers started
as processes), resumption after SIGKILL, determinism, refusal of a foreign --out folder."""

from __future__ import annotations

import hashlib
import json
import os
import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from landsight.core.exr import read_exr
from landsight.studies.cli import main


def _write_study(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def _hash_exr_pixels(folder: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(folder.rglob("*.exr")):
        channels, _ = read_exr(f)
        for name in sorted(channels):
            h.update(f"{f.relative_to(folder)}:{name}".encode())
            h.update(np.ascontiguousarray(channels[name]).tobytes())
    return h.hexdigest()


def _metrics(folder: Path) -> list[dict]:
    recs = []
    for f in sorted((folder / "samples").glob("*/record.json")):
        recs.append(json.loads(f.read_text())["metrics"])
    return recs


def test_run_local_cluster_and_determinism(tmp_path, tiny_study):
    study = _write_study(tmp_path, tiny_study())
    out1, out2 = tmp_path / "a", tmp_path / "b"
    assert main(["run", str(study), "--out", str(out1), "--workers", "2", "--no-progress"]) == 0
    assert main(["run", str(study), "--out", str(out2), "--workers", "1", "--no-progress"]) == 0
    df = pd.read_csv(out1 / "manifest.csv")
    assert len(df) == 2 and set(df["status"]) == {"done"}
    assert (out1 / "DATASET.md").is_file()
    for name in ("camera.exr", "lidar.exr", "radar.exr", "fused.exr", "truth.exr",
                 "record.json"):
        assert len(list(out1.glob(f"samples/*/{name}"))) == 2, name
    # same config, same variant, single-threaded workers: identical pixels and metrics
    assert _hash_exr_pixels(out1 / "samples") == _hash_exr_pixels(out2 / "samples")
    assert _metrics(out1) == _metrics(out2)


def test_rerun_skips_and_foreign_folder_refused(tmp_path, capsys, tiny_study):
    study = _write_study(tmp_path, tiny_study())
    out = tmp_path / "o"
    assert main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("samples/*/*")}
    assert main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert "2 already done" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in out.glob("samples/*/*")} == stamps
    other = _write_study(tmp_path, tiny_study(name="other"), "o.toml")
    assert main(["run", str(other), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "different study" in err and len(err.strip().splitlines()) == 1
    # --replace deletes the other study; it never deletes a folder that is not a study
    assert main(["run", str(other), "--out", str(out), "--workers", "1", "--no-progress",
                 "--replace"]) == 0
    assert "removed the other study" in capsys.readouterr().out
    import json

    doc = json.loads((out / "study.json").read_text())
    assert doc["name"] == "other" and len(list(out.glob("samples/*/record.json"))) == 2
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "notes.txt").write_text("mine")
    assert main(["run", str(other), "--out", str(plain), "--no-progress", "--replace"]) == 2
    assert (plain / "notes.txt").read_text() == "mine"


def test_bad_study_writes_nothing(tmp_path, capsys, tiny_study):
    bad = _write_study(tmp_path, tiny_study() + '\n[lander]\nfootprint_m = -1\n', "bad.toml")
    out = tmp_path / "never"
    assert main(["run", str(bad), "--out", str(out), "--no-progress"]) == 2
    assert "lander.footprint_m" in capsys.readouterr().err
    assert not out.exists()


def test_sigkill_midway_then_resume(tmp_path, tiny_study):
    """Killed twice at different points, with a second run refused while the first one
    writes: every finished sample survives, none is recomputed, the rerun completes."""
    # 24 samples: enough that the refused second run (a few seconds of start-up) cannot
    # outlast the first run on a fast machine
    elevations = [10.0 + 2.5 * k for k in range(24)]
    text = tiny_study(sweep=f'"sun.elevation_deg" = {elevations}')
    text = text.replace("resolution_px = 48\nspp = 2", "resolution_px = 160\nspp = 8")
    study = _write_study(tmp_path, text)
    out = tmp_path / "k"
    cmd = [sys.executable, "-m", "landsight.studies", "run", str(study), "--out", str(out),
           "--workers", "1", "--no-progress"]
    before: dict = {}
    rng = random.Random(7)  # kill points: after a few records, then a random moment
    for kill, after_records in enumerate((2, 14)):
        proc = subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        deadline = time.time() + 240
        while time.time() < deadline and len(list(out.glob("samples/*/record.json"))) < \
                after_records:
            time.sleep(0.01)
        if kill == 0:  # a concurrent second run on the same folder is refused, naming it
            second = subprocess.run(cmd, env=_env(), capture_output=True, text=True,
                                    timeout=120)
            assert second.returncode == 2
            assert f"another landsight run (PID {proc.pid}" in second.stderr
        time.sleep(rng.uniform(0.0, 0.4))  # mid-render, mid-write or between samples
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its Dask workers, mid-study
        proc.wait()
        finished = sorted(out.glob("samples/*/record.json"))
        assert after_records <= len(finished) < len(elevations)
        stamps = {p.parent.name: p.stat().st_mtime_ns for p in finished}
        assert all(stamps[k] == v for k, v in before.items())  # nothing recomputed
        before = stamps
        for f in out.rglob("*.exr"):  # every file left under its final name reads back
            if not f.name.startswith("."):  # .NAME.*.tmp.exr: a write the kill interrupted
                read_exr(f)
    r = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"{len(before)} already done" in r.stdout
    after = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("samples/*/record.json")}
    assert len(after) == len(elevations)
    assert all(after[k] == v for k, v in before.items())  # nothing recomputed
    assert len(pd.read_csv(out / "manifest.csv")) == len(elevations)
    assert not list(out.rglob(".*.tmp*"))  # the rerun swept interrupted writes away


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def dask_cluster(tmp_path):
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    bindir = Path(sys.executable).parent
    procs = [subprocess.Popen([str(bindir / "dask"), "scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"], env=_env(),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    time.sleep(2.0)
    for i in range(2):
        procs.append(subprocess.Popen(
            [str(bindir / "dask"), "worker", addr, "--nthreads", "1", "--nworkers", "1",
             "--no-dashboard", "--name", f"w{i}", "--local-directory", str(tmp_path / f"w{i}")],
            env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from distributed import Client

    with Client(addr, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
    yield addr
    for p in reversed(procs):
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()


def test_run_on_external_scheduler(tmp_path, dask_cluster, tiny_study):
    study = _write_study(tmp_path, tiny_study())
    out = tmp_path / "ext"
    assert main(["run", str(study), "--out", str(out), "--scheduler", dask_cluster,
                 "--no-progress"]) == 0
    recs = [json.loads(p.read_text()) for p in out.glob("samples/*/record.json")]
    assert len(recs) == 2


def test_failed_sample_is_recorded_and_the_rest_go_on(tmp_path, tiny_study):
    from landsight.scenes.dem import save_geotiff
    from landsight.scenes.procedural import generate

    t = generate("flat", seed=1, size_cells=64, cell_size_m=0.5)
    good = save_geotiff(tmp_path / "good.tif", t.elevation_m, t.grid)
    # a readable header (the study loads) over posts that are all nodata: the sample fails
    # when it reads them (an unreadable file is refused when the study loads)
    broken = save_geotiff(tmp_path / "broken.tif", np.full((64, 64), np.nan, np.float32),
                          t.grid)
    text = tiny_study(sweep=f'"terrain.dem" = ["{broken}", "{good}"]')
    study = _write_study(tmp_path, text)
    out = tmp_path / "f"
    assert main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 1
    failed = list(out.glob("samples/*/failed.json"))
    done = list(out.glob("samples/*/record.json"))
    assert len(failed) == 1 and len(done) == 1
    err = json.loads(failed[0].read_text())
    assert "broken.tif" in err["error"] and "Traceback" in err["traceback"]
    df = pd.read_csv(out / "manifest.csv")
    assert sorted(df["status"]) == ["done", "failed"]
    # the failed row has its seed and every resolved parameter too, as the done row
    fail_row = df[df["status"] == "failed"].iloc[0]
    params = {c for c in df.columns if c.startswith("param.")}
    assert fail_row["seed"] == err["seed"] and {"param.sensors.camera.spp",
                                                "param.terrain.dem"} <= params
    assert fail_row[sorted(params)].notna().sum() >= 0.8 * len(params)
    assert fail_row["param.sensors.camera.resolution_px"] == 48


def test_replace_deletes_only_what_the_other_study_wrote(tmp_path, capsys, tiny_study):
    study = _write_study(tmp_path, tiny_study())
    other = _write_study(tmp_path, tiny_study(name="other"), "o.toml")
    out = tmp_path / "o"
    assert main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    capsys.readouterr()
    # the user's notes beside the study: refused, nothing deleted
    (out / "notes.txt").write_text("mine")
    (out / "samples" / "my-extra").mkdir()
    assert main(["run", str(other), "--out", str(out), "--no-progress", "--replace"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "notes.txt" in err[0] and "samples/my-extra" in err[0]
    assert (out / "notes.txt").read_text() == "mine" and (out / "study.json").is_file()
    assert len(list(out.glob("samples/*/record.json"))) == 2
    # a study.json that is not a landsight study never licenses a deletion
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "study.json").write_text("not json")
    (fake / "data.bin").write_bytes(b"\\x00")
    assert main(["run", str(other), "--out", str(fake), "--no-progress", "--replace"]) == 2
    assert "not a landsight study document" in capsys.readouterr().err
    assert (fake / "data.bin").is_file()


def test_a_second_run_on_one_folder_is_refused_and_stale_locks_recovered(tmp_path, capsys,
                                                                          tiny_study):
    import json
    import os
    import shutil
    import socket
    import subprocess
    import sys

    from landsight.studies.products.store import LOCK_FILE

    study = _write_study(tmp_path, tiny_study())
    out = tmp_path / "o"
    assert main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    first = sorted(out.glob("samples/*"))[0]
    shutil.rmtree(first)  # one sample left to do
    capsys.readouterr()
    # a live run (this process's parent stands in for it) holds the folder
    (out / LOCK_FILE).write_text(json.dumps({"pid": os.getppid(),
                                             "host": socket.gethostname()}))
    assert main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"PID {os.getppid()}" in err[0] and "--wait" in err[0]
    assert not first.exists()  # nothing was done twice
    # a lock whose process is gone is stale: taken over, released at the end
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / LOCK_FILE).write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname()}))
    assert main(["run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert len(list(out.glob("samples/*/record.json"))) == 2
    assert not (out / LOCK_FILE).exists()


def test_sample_errors_name_the_study_key(tmp_path):
    from landsight.studies.config.study import parse_study
    from landsight.studies.experiment.runner import run_study_inline

    doc = {"name": "wide", "suite": ["camera"], "terrain": {"size_cells": 64},
           "spacecraft": {"altitude_m": 60.0},
           "sensors": {"camera": {"resolution_px": 32, "spp": 1, "fov_deg": 40.0,
                                  "window_m": 500.0}}}
    summary = run_study_inline(parse_study(doc), tmp_path / "o", threads=1)
    assert summary.failed == 1
    assert "sensors.camera.window_m: window" in summary.failures[0]["error"]


def test_runner_holds_a_bounded_number_of_tasks(tmp_path, monkeypatch, tiny_study):
    """The scheduler never holds more than a few tasks per worker, however long the
    study (here: 2 in flight for 6 samples on one worker)."""
    import threading

    import distributed

    import landsight.studies.experiment.runner as runner

    monkeypatch.setattr(runner, "TASKS_PER_WORKER", 1)
    monkeypatch.setattr(runner, "MIN_IN_FLIGHT", 2)
    lock, state = threading.Lock(), {"now": 0, "most": 0}
    real_submit = distributed.Client.submit

    def counting_submit(self, *args, **kwargs):
        fut = real_submit(self, *args, **kwargs)
        with lock:
            state["now"] += 1
            state["most"] = max(state["most"], state["now"])

        def done(_):
            with lock:
                state["now"] -= 1
        fut.add_done_callback(done)
        return fut

    monkeypatch.setattr(distributed.Client, "submit", counting_submit)
    text = tiny_study(sweep='"sun.elevation_deg" = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]')
    study = _write_study(tmp_path, text)
    assert main(["run", str(study), "--out", str(tmp_path / "o"), "--workers", "1",
                 "--no-progress"]) == 0
    assert len(list((tmp_path / "o").glob("samples/*/record.json"))) == 6
    # 2 in flight, plus at most one whose done-callback has not run yet when the next one
    # is submitted (all 6 at once without batches)
    assert state["most"] <= 3

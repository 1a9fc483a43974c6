"""Benchmark of the study engine (issue 6): Dask against a plain loop, and where time goes.

A 24-sample sweep (6 sun elevations x 4 altitudes) with a 512^2 camera, 128^2 lidar and
8^2 radar over a 512 m x 512 m procedural terrain (1 m cells), so that every sensor sees
ground at every altitude (120-400 m: above the radar's 100 m minimum range; the radar's
outermost sub-rays, 22 deg off nadir, land 162 m out at 400 m). Measured side by side in
one process, each run into its own fresh temporary folder:

* samples/s through Dask (:func:`landsight.studies.experiment.runner.run_study`, a LocalCluster of
2 worker
  processes x 1 thread) against a plain in-process loop over the same samples
  (:func:`landsight.studies.experiment.runner.run_study_inline`, 1 process, 2 Dr.Jit threads);
  their ratio
  (target >= 1.0: the engine costs nothing on one machine), both warm - the cluster up and
  its workers past one sample each, the loop past its warm-up sample - since that is
  what every sample of a long study sees; and, beside it, the same Dask run from a cold
  start (starting the cluster, its processes' imports, Dr.Jit kernels and terrain: a
  fixed cost per run, about 1.5-2 s here, that a 24-sample run cannot hide);
* the share of the sample time spent outside rendering and ray casting (target <= 25 %),
  in the Dask workers (one more warm run with the wrappers installed in each worker
  through ``Client.run``) and in the in-process loop: ``time.perf_counter`` wrappers,
  installed by monkeypatching, attribute time to the functions that call Mitsuba
  (:func:`landsight.renderers.camera.render_radiance`,
  :func:`landsight.renderers.truth_trace.trace_ground_truth` as the camera module calls it,
  the ray kernel of :func:`landsight.renderers.ray_trace.measure_beams`); further wrappers
  split the rest into stages (exclusive times: a stage's own time minus that of wrapped
  stages it calls) to name the hot spots outside rendering.

Before the timed runs one sample runs in this process into a throw-away folder (it fills
Dr.Jit's on-disk kernel cache, which the Dask workers then also use). Between timed runs
the finished runs' folders are deleted and the page cache flushed (``os.sync``): each run
writes about 0.5 GB of uncompressed EXR, and a run that writes while the kernel writes
back its predecessors' data measured its EXR writes three times slower.

Where it stands (2 cores): in the workers, which give every stage of a sample one core,
about 23-24 % of the sample time is outside Mitsuba (a sample writes about 20 MB of EXR,
infers a 512^2 camera T-hazard map, fuses, scores and records: about 90 ms beside about
300 ms of one-thread Mitsuba work at 512^2 and 16 spp). The in-process loop gives
Mitsuba both cores but the pipeline's numpy work only one, so there the share reads
about 36 %. The workers run without Dask's ``MALLOC_TRIM_THRESHOLD_=65536``
(:func:`landsight.studies.experiment.runner.local_worker_environment`); with it, their numpy stages
ran 2-3
times slower than in this process and the share read 40 %.

Run: ``.venv/bin/python benchmarks/bench_study.py [--workers 2] [--threads 2]`` (a few
minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import importlib
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SUN_ELEVATIONS_DEG = [10.0, 20.0, 30.0, 45.0, 60.0, 80.0]
ALTITUDES_M = [120.0, 200.0, 300.0, 400.0]

#: Functions that call Mitsuba to render or cast rays: (module, attribute).
MITSUBA_CALLS = (
    ("landsight.renderers.camera", "render_radiance"),
    ("landsight.renderers.camera", "trace_ground_truth"),
    ("landsight.renderers.ray_trace", "_trace_jit"),
    ("landsight.renderers.ray_trace", "_cast_numpy"),
)

#: Further stages of a sample, for the breakdown of the time outside Mitsuba. A function
#: imported by name into another module is patched there too (second and later entries).
STAGES = (
    ("terrain generation", [("landsight.studies.config.build", "terrain")]),
    ("scene build, BVH (renderers.scene.build_scene)",
     [("landsight.renderers.scene", "build_scene")]),
    ("ground truth (hazard.truth.ground_truth)", [("landsight.hazard.truth", "ground_truth")]),
    ("camera frame, rest (sensor chain)", [("landsight.renderers.camera", "render_frame")]),
    ("camera EXR write (renderers.frame.write_frame)",
     [("landsight.renderers.frame", "write_frame")]),
    ("camera PNG preview (renderers.frame.write_preview_png)",
     [("landsight.renderers.frame", "write_preview_png")]),
    ("camera T-hazard (hazard.thazard.camera_hazard)",
     [("landsight.hazard.thazard", "camera_hazard")]),
    ("lidar/radar frame, rest (noise, product)", [("landsight.renderers.lidar", "scan_frame"),
                                                  ("landsight.renderers.radar", "scan_frame")]),
    ("scan EXR writes", [("landsight.renderers.scan", "write_scan")]),
    ("elevation gridding", [("landsight.hazard.elevation_map", "elevation_from_scan")]),
    ("elevation GeoTIFF writes", [("landsight.studies.products.mapfiles", "write_elevation_map")]),
    ("lidar/radar T-hazard", [("landsight.hazard.thazard", "active_sensor_hazard")]),
    ("hazard-map EXR writes", [("landsight.studies.products.mapfiles", "write_hazard_map")]),
    ("fusion (align, certainty, F-hazard)", [("landsight.fusion.multisensor", "fuse_sensors")]),
    ("camera shadow on the fused grid", [("landsight.studies.experiment.step", "_shadow_on_grid")]),
    ("site selection", [("landsight.fusion.site", "select_site")]),
    ("metrics", [("landsight.studies.experiment.metrics", "cell_metrics")]),
)


def study_config(sun_elevations=SUN_ELEVATIONS_DEG, altitudes=ALTITUDES_M):
    """The benchmark study, built in code through
    :func:`landsight.studies.config.study.parse_study`."""
    from landsight.studies.config.study import parse_study

    return parse_study({
        "schema_version": 1,
        "name": "bench-study",
        "seed": 6,
        "suite": ["camera", "lidar", "radar"],
        "terrain": {"kind": "default", "seed": 6, "size_cells": 512, "cell_size_m": 1.0},
        "sun": {"elevation_deg": 30.0, "azimuth_deg": 135.0},
        "sensors": {"camera": {"resolution_px": 512, "spp": 16},
                    "lidar": {"beams": 128},
                    "radar": {"beams": 8}},
        "sweep": {"sun.elevation_deg": list(sun_elevations),
                  "spacecraft.altitude_m": list(altitudes)},
    })


class StageTimer:
    """Exclusive wall time per label of wrapped functions (nested wrapped calls are
    subtracted from their caller's time)."""

    def __init__(self) -> None:
        self.exclusive: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._stack: list[float] = []  # children time accumulated per open call

    def wrap(self, label: str, fn):
        def timed(*args, **kwargs):
            self._stack.append(0.0)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - t0
                children = self._stack.pop()
                self.exclusive[label] = self.exclusive.get(label, 0.0) + elapsed - children
                self.calls[label] = self.calls.get(label, 0) + 1
                if self._stack:
                    self._stack[-1] += elapsed

        timed.__wrapped__ = fn
        return timed


def _resolve(module: str, attr: str):
    owner = importlib.import_module(module)
    *path, name = attr.split(".")
    for p in path:
        owner = getattr(owner, p)
    return owner, name


@contextmanager
def instrumented(timer: StageTimer):
    """Install the wrappers of MITSUBA_CALLS and STAGES; restore the originals after."""
    targets = [(f"mitsuba: {m}.{a}", [(m, a)]) for m, a in MITSUBA_CALLS] + list(STAGES)
    saved = []
    try:
        for label, places in targets:
            for module, attr in places:
                owner, name = _resolve(module, attr)
                original = getattr(owner, name)
                saved.append((owner, name, original))
                setattr(owner, name, timer.wrap(label, original))
        yield timer
    finally:
        for owner, name, original in reversed(saved):
            setattr(owner, name, original)


def _install_timer(dask_worker) -> None:
    """On a Dask worker (``Client.run``): install the stage wrappers in its process."""
    timer = StageTimer()
    ctx = instrumented(timer)
    ctx.__enter__()
    dask_worker._landsight_bench_timer = (timer, ctx)


def _collect_timer(dask_worker) -> tuple[dict, dict]:
    """On a Dask worker: remove the wrappers; the exclusive times and call counts."""
    timer, ctx = dask_worker._landsight_bench_timer
    ctx.__exit__(None, None, None)
    return timer.exclusive, timer.calls


def _merge(per_worker: dict) -> StageTimer:
    """One timer with the sums of the workers' times and calls."""
    total = StageTimer()
    for exclusive, calls in per_worker.values():
        for k, v in exclusive.items():
            total.exclusive[k] = total.exclusive.get(k, 0.0) + v
        for k, v in calls.items():
            total.calls[k] = total.calls.get(k, 0) + v
    return total


def _settle(*done: Path) -> None:
    """Delete finished runs' folders and flush the page cache to disk, so that a timed run
    does not write while the kernel writes back the previous runs' gigabyte of EXR."""
    import os
    import shutil

    for d in done:
        shutil.rmtree(d, ignore_errors=True)
    os.sync()


def _coverage_by_altitude(out_dir: Path) -> dict:
    """Per altitude, the smallest over the sun elevations of: the camera's valid-pixel
    share and the lidar's and radar's returned-beam shares (sensor products read back)."""
    import json

    import numpy as np

    from landsight.renderers.frame import read_frame
    from landsight.renderers.scan import read_scan

    out: dict[float, dict[str, float]] = {}
    for sdir in sorted((out_dir / "samples").iterdir()):
        rec = json.loads((sdir / "record.json").read_text())
        alt = float(rec["overrides"]["spacecraft.altitude_m"])
        shares = {"camera": float(np.mean(read_frame(sdir / "camera.exr").valid)),
                  "lidar": read_scan(sdir / "lidar.exr").coverage,
                  "radar": read_scan(sdir / "radar.exr").coverage}
        cur = out.setdefault(alt, shares)
        for k, v in shares.items():
            cur[k] = min(cur[k], v)
    return dict(sorted(out.items()))


def _sample_seconds(out_dir: Path) -> float:
    """Sum of the samples' own times (``seconds`` in each record)."""
    import json

    return sum(json.loads(p.read_text())["seconds"]
               for p in (out_dir / "samples").glob("*/record.json"))


def _profile_hot_spots(study, out_dir: Path, threads: int, top: int = 12) -> list[str]:
    """cProfile of an in-process run of ``study``: the functions with the largest own
    time (``tottime``), as printable lines with their share of the profiled run."""
    import cProfile
    import pstats

    from landsight.studies.experiment.runner import run_study_inline

    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    run_study_inline(study, out_dir, threads=threads)
    prof.disable()
    total = time.perf_counter() - t0
    stats = pstats.Stats(prof).stats
    rows = sorted(stats.items(), key=lambda kv: -kv[1][2])[:top]
    lines = []
    for (file, line, func), (_, ncalls, tottime, _cum, _) in rows:
        where = file.replace(str(ROOT) + "/", "") if file.startswith(str(ROOT)) else (
            Path(file).name if file != "~" else "")
        name = f"{where}:{line}({func})" if where else func
        lines.append(f"  {name[:70]:70s} {tottime:6.2f} s own  {100 * tottime / total:5.1f} %  "
                     f"({ncalls} calls)")
    return [f"cProfile of 1 sample in process ({total:.2f} s with the profiler on), "
            "largest own times (numpy.array's includes waiting for Dr.Jit kernels, i.e. "
            "for Mitsuba):"] + lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="Dask worker processes (1 thread)")
    ap.add_argument("--threads", type=int, default=2, help="Dr.Jit threads of the inline loop")
    ap.add_argument("--quick", action="store_true",
                    help="2 sun elevations x 2 altitudes only (a smoke run, not the benchmark)")
    args = ap.parse_args(argv)
    suns, alts = ((SUN_ELEVATIONS_DEG[::5], ALTITUDES_M[::3]) if args.quick
                  else (SUN_ELEVATIONS_DEG, ALTITUDES_M))

    from landsight.renderers.backend import set_variant
    from landsight.studies.experiment.runner import run_study, run_study_inline
    from landsight.studies.experiment.sweep import expand_sweep

    variant = set_variant(threads=args.threads)
    study = study_config(suns, alts)
    n = len(expand_sweep(study))
    print(f"variant {variant}; study {study.name}: {n} samples "
          f"({len(suns)} sun elevations x {len(alts)} altitudes), "
          f"camera {study.sensors.camera.resolution_px}^2 at {study.sensors.camera.spp} spp, "
          f"lidar {study.sensors.lidar.beams}^2, radar {study.sensors.radar.beams}^2, "
          f"terrain {study.terrain.size_cells}^2 x {study.terrain.cell_size_m} m")

    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        warm = run_study_inline(study_config([30.0], [200.0]), tmp / "warmup",
                                threads=args.threads)
        print(f"warm-up: 1 sample in process, {time.perf_counter() - t0:.1f} s "
              f"({warm.done} done, {warm.failed} failed)")

        _settle()
        t0 = time.perf_counter()
        cold_sum = run_study(study, tmp / "dask-cold", workers=args.workers, progress=False)
        t_dask_cold = time.perf_counter() - t0
        _settle(tmp / "dask-cold")

        # the steady state of a long study: a cluster that is up and whose workers have
        # run a sample (imports, Dr.Jit kernels, the terrain's world), like the in-process
        # loop after its warm-up sample
        from distributed import Client, LocalCluster

        from landsight.studies.experiment.runner import local_worker_environment

        with local_worker_environment():  # as run_study's own LocalCluster
            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                   processes=True, dashboard_address=None, silence_logs=40)
        with cluster:
            warm_up = study_config(SUN_ELEVATIONS_DEG[: 2 * args.workers], ALTITUDES_M[:1])
            run_study(warm_up, tmp / "dask-warm-up", scheduler=cluster.scheduler_address,
                      progress=False)
            _settle(tmp / "dask-warm-up")
            t0 = time.perf_counter()
            dask_sum = run_study(study, tmp / "dask", scheduler=cluster.scheduler_address,
                                 progress=False)
            t_dask = time.perf_counter() - t0
            dask_sample_s = _sample_seconds(tmp / "dask")
            _settle(tmp / "dask")
            # the same study once more with the stage wrappers in the workers (not timed
            # as a whole: the wrappers cost a little)
            with Client(cluster.scheduler_address) as client:
                client.run(_install_timer)
                run_study(study, tmp / "dask-staged", scheduler=cluster.scheduler_address,
                          progress=False)
                worker_timer = _merge(client.run(_collect_timer))
        staged_sample_s = _sample_seconds(tmp / "dask-staged")
        _settle(tmp / "dask-staged")

        timer = StageTimer()
        with instrumented(timer):
            t0 = time.perf_counter()
            inline_sum = run_study_inline(study, tmp / "inline", threads=args.threads)
            t_inline = time.perf_counter() - t0

        for name, s in (("dask", dask_sum), ("dask, cold", cold_sum), ("inline", inline_sum)):
            if s.failed or s.done != n:
                print(f"WARNING: {name} run: {s.done} done, {s.failed} failed: "
                      f"{[f.get('error') for f in s.failures][:3]}")
        cover = _coverage_by_altitude(tmp / "inline")

        sample_s = _sample_seconds(tmp / "inline")

        hot = _profile_hot_spots(study_config(suns[:1], alts[-1:]), tmp / "profile",
                                 args.threads)

    rate_dask, rate_inline, rate_cold = n / t_dask, n / t_inline, n / t_dask_cold
    print(f"Dask LocalCluster {args.workers} workers x 1 thread, warm: {t_dask:7.1f} s  "
          f"{rate_dask:.3f} samples/s")
    print(f"in-process loop, 1 process x {args.threads} threads, warm: {t_inline:7.1f} s  "
          f"{rate_inline:.3f} samples/s")
    print(f"ratio Dask / in-process, both warm: {rate_dask / rate_inline:.3f}  (target >= 1.0)")
    print(f"  Dask: samples' own times {dask_sample_s:.1f} s on {args.workers} workers, i.e. "
          f"{dask_sample_s / args.workers:.1f} s each; the rest of the {t_dask:.1f} s is "
          f"scheduling, the manifest and load imbalance")
    print(f"Dask including a fresh cluster's start-up (a one-off per run: worker processes, "
          f"imports, kernels, terrain): {t_dask_cold:.1f} s  {rate_cold:.3f} samples/s, "
          f"ratio {rate_cold / rate_inline:.3f}")

    def share_outside(t: StageTimer, total_s: float) -> float:
        return 100.0 * (total_s - sum(v for k, v in t.exclusive.items()
                                      if k.startswith("mitsuba: "))) / total_s

    w_share = share_outside(worker_timer, staged_sample_s)
    i_share = share_outside(timer, sample_s)
    print("share of the sample time outside rendering and ray casting (Mitsuba calls):")
    print(f"  in the Dask workers (1 thread each, the engine's configuration): "
          f"{w_share:5.1f} %  (target <= 25 %)")
    print(f"  in the in-process loop (Mitsuba on {args.threads} threads, the rest mostly on "
          f"1): {i_share:5.1f} %")
    print(f"by stage, exclusive seconds and share of the sample time: Dask workers "
          f"({staged_sample_s:.1f} s in all) | in-process loop ({sample_s:.1f} s)")
    labels = sorted(set(worker_timer.exclusive) | set(timer.exclusive),
                    key=lambda k: (not k.startswith("mitsuba: "),
                                   -worker_timer.exclusive.get(k, 0.0)))
    rest_w, rest_i = staged_sample_s, sample_s
    for k in labels:
        vw, vi = worker_timer.exclusive.get(k, 0.0), timer.exclusive.get(k, 0.0)
        rest_w -= vw
        rest_i -= vi
        print(f"  {k:58s} {vw:6.2f} s {100 * vw / staged_sample_s:5.1f} % | "
              f"{vi:6.2f} s {100 * vi / sample_s:5.1f} %")
    print(f"  {'other (pipeline glue, JSON records, provenance, ...)':58s} {rest_w:6.2f} s "
          f"{100 * rest_w / staged_sample_s:5.1f} % | {rest_i:6.2f} s "
          f"{100 * rest_i / sample_s:5.1f} %")
    print("ground seen, smallest over the sun elevations (camera valid pixels / lidar and "
          "radar returned beams):")
    for alt, c in cover.items():
        print(f"  altitude {alt:5.0f} m: " + " / ".join(f"{c.get(s, float('nan')):.3f}"
                                                     for s in ("camera", "lidar", "radar")))
    print("\n".join(hot))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
